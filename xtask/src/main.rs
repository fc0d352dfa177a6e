//! Repository chores: `cargo xtask test` runs every test suite (the README's test command and
//! CI's); `cargo xtask tidy` checks the written rules of the workspace (also a `#[test]`); `cargo
//! xtask perf` counts the instructions of fixed workloads against the budgets in `perf/`.
//!
//! This crate reads the repository and runs its tools; nothing depends on it.

mod perf;
mod suites;
mod tidy;

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("tidy") => tidy_main(),
        Some("perf") => perf_main(&args[1..]),
        Some("test") => test_main(&args[1..]),
        _ => {
            eprintln!(
                "usage: cargo xtask test [--list] [--keep-going] [SUITE...] | cargo xtask tidy | \
                 cargo xtask perf [--update] [--binary PATH]"
            );
            ExitCode::from(2)
        }
    }
}

fn perf_main(args: &[String]) -> ExitCode {
    match perf::run(&repository_root(), args) {
        Ok((lines, passed)) => {
            for line in lines {
                println!("perf: {line}");
            }
            if passed {
                ExitCode::SUCCESS
            } else {
                eprintln!(
                    "perf: a workload is more than 10 % over its budget, or has none (perf/budgets.json)"
                );
                ExitCode::FAILURE
            }
        }
        Err(error) => {
            eprintln!("perf: {error}");
            ExitCode::FAILURE
        }
    }
}

fn test_main(args: &[String]) -> ExitCode {
    match suites::run(&repository_root(), args) {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(error) => {
            eprintln!("test: {error}");
            ExitCode::from(2)
        }
    }
}

fn tidy_main() -> ExitCode {
    let problems = tidy::check(&repository_root());
    for problem in &problems {
        eprintln!("tidy: {problem}");
    }
    if problems.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn repository_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[cfg(test)]
mod tests {
    #[test]
    fn workspace_is_tidy() {
        let problems = super::tidy::check(&super::repository_root());
        assert!(
            problems.is_empty(),
            "tidy problems:\n{}",
            problems.join("\n")
        );
    }
}
