//! The machine-checked rules of `ARCHITECTURE.md` and `guides/engineering.md`:
//!
//! - every crate under `crates/` has a `###` section in `ARCHITECTURE.md`;
//! - every Rust source file opens with a `//!` doc comment;
//! - member manifests take versions and lints from the workspace;
//! - stage crates depend on `morphoseg-core` only among internal crates, nothing on the CLI;
//! - stage crates do no IO and print nothing; `anyhow` only in the CLI;
//! - `core` prints nothing and touches the file system only in `core::io` and the artifact
//!   container (`artifact/mod.rs`);
//! - argument parsing and progress bars (`clap`, `indicatif`) only in the CLI;
//! - bench and test frameworks are dev-dependencies only;
//! - xtask's own manifest follows the same rules.

use std::fs;
use std::path::{Path, PathBuf};

/// Crates that are not stages: the shared core and the binary.
const NON_STAGE: &[&str] = &["core", "cli"];
/// Calls a stage crate must not make.
const STAGE_FORBIDDEN: &[&str] = &[
    "std::fs",
    "File::",
    "println!",
    "eprintln!",
    "print!(",
    "Command::new",
    "std::process",
];
const DEV_ONLY: &[&str] = &["criterion", "divan", "proptest", "bincode", "tempfile"];
/// Terminal crates: the CLI's alone.
const CLI_ONLY: &[&str] = &["anyhow", "clap", "indicatif"];
/// What `core` must not print.
const PRINTING: &[&str] = &["println!", "eprintln!", "print!(", "eprint!(", "dbg!("];
/// File-system calls `core` makes only in its IO module and the artifact container.
const FILE_SYSTEM: &[&str] = &["std::fs", "fs::", "File::"];

/// Every rule violation found, as one line each.
pub fn check(root: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    let architecture = fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap_or_default();
    if architecture.is_empty() {
        problems.push("ARCHITECTURE.md is missing".into());
    }
    let crates = crate_dirs(root);
    for dir in &crates {
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let heading = format!("### `crates/{name}`");
        if !architecture.lines().any(|l| l.starts_with(&heading)) {
            problems.push(format!("ARCHITECTURE.md has no `{heading}` section"));
        }
        check_manifest(dir, &name, &mut problems);
        for file in rust_files(&dir.join("src")) {
            check_source(&file, NON_STAGE.contains(&name.as_str()), &mut problems);
            if name == "core" {
                check_core_source(&dir.join("src"), &file, &mut problems);
            }
            if name == "cli" {
                check_cli_source(&file, &mut problems);
            }
        }
    }
    check_manifest(&root.join("xtask"), "xtask", &mut problems);
    for file in rust_files(&root.join("xtask/src")) {
        check_source(&file, true, &mut problems);
    }
    problems
}

/// File writes a command must leave to `Staged` (claimed before any work, put in place together).
const DIRECT_WRITES: &[&str] = &[
    "fs::write(",
    "File::create",
    "write_atomically",
    "write_mesh(",
];

/// The CLI prints only through `staged.rs` (no panic on a closed or full stream), and its
/// commands write files only through `Staged`.
fn check_cli_source(file: &Path, problems: &mut Vec<String>) {
    if file.ends_with("staged.rs") {
        return;
    }
    let text = fs::read_to_string(file).unwrap_or_default();
    let is_command = file.parent().is_some_and(|p| p.ends_with("commands"));
    for (number, code) in code_lines(&text) {
        if let Some(call) = PRINTING.iter().find(|f| code.contains(*f)) {
            problems.push(format!(
                "{}:{number}: print through `outln!` or `staged::eprint_line` (`{call}` panics on a closed stream)",
                file.display()
            ));
        }
        if is_command && let Some(call) = DIRECT_WRITES.iter().find(|f| code.contains(*f)) {
            problems.push(format!(
                "{}:{number}: write outputs through `Staged` (`{call}`)",
                file.display()
            ));
        }
    }
}

/// `core` prints nothing; only `io/` and the artifact container touch the file system.
fn check_core_source(src: &Path, file: &Path, problems: &mut Vec<String>) {
    let relative = file.strip_prefix(src).unwrap_or(file);
    let may_touch_files = relative.starts_with("io") || relative == Path::new("artifact/mod.rs");
    let text = fs::read_to_string(file).unwrap_or_default();
    for (number, code) in code_lines(&text) {
        if let Some(call) = PRINTING.iter().find(|f| code.contains(*f)) {
            problems.push(format!(
                "{}:{number}: core prints nothing (`{call}`): return the message",
                file.display()
            ));
        }
        if !may_touch_files && let Some(call) = FILE_SYSTEM.iter().find(|f| code.contains(*f)) {
            problems.push(format!(
                "{}:{number}: core touches files only in core::io and the artifact container (`{call}`)",
                file.display()
            ));
        }
    }
}

/// `(line number, code before any // comment)` for every line outside `#[cfg(test)]` modules.
fn code_lines(text: &str) -> Vec<(usize, &str)> {
    let mut lines = Vec::new();
    for (number, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            break; // unit tests sit at the end of a file and may print or use temp files
        }
        lines.push((number + 1, line.split("//").next().unwrap_or_default()));
    }
    lines
}

fn crate_dirs(root: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = fs::read_dir(root.join("crates"))
        .map(|entries| {
            entries
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_dir())
                .collect()
        })
        .unwrap_or_default();
    dirs.sort();
    dirs
}

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.filter_map(Result::ok) {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

fn check_source(file: &Path, may_do_io: bool, problems: &mut Vec<String>) {
    let text = fs::read_to_string(file).unwrap_or_default();
    if !text.starts_with("//!") {
        problems.push(format!(
            "{}: does not open with a `//!` comment",
            file.display()
        ));
    }
    if !may_do_io {
        for (number, code) in code_lines(&text) {
            if let Some(call) = STAGE_FORBIDDEN.iter().find(|f| code.contains(*f)) {
                problems.push(format!(
                    "{}:{number}: stage crates do no IO and print nothing (`{call}`)",
                    file.display()
                ));
            }
        }
    }
}

/// `(section, dependency name, line)` for every dependency line of a manifest.
fn dependencies(manifest: &str) -> Vec<(String, String, String)> {
    let mut section = String::new();
    let mut out = Vec::new();
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line.trim_matches(['[', ']']).to_string();
        } else if section.ends_with("dependencies") && line.contains('=') && !line.starts_with('#')
        {
            let name = line
                .split(['=', '.'])
                .next()
                .unwrap_or_default()
                .trim()
                .to_string();
            out.push((section.clone(), name, line.to_string()));
        }
    }
    out
}

fn check_manifest(dir: &Path, name: &str, problems: &mut Vec<String>) {
    let path = dir.join("Cargo.toml");
    let manifest = fs::read_to_string(&path).unwrap_or_default();
    let shown = path.display();
    if !manifest.contains("[lints]\nworkspace = true") {
        problems.push(format!("{shown}: needs `[lints]` with `workspace = true`"));
    }
    let package = if name == "xtask" {
        "name = \"xtask\"".to_owned()
    } else {
        format!("name = \"morphoseg-{name}\"")
    };
    if !manifest.contains(&package) {
        problems.push(format!("{shown}: package must be named `morphoseg-{name}`"));
    }
    let is_stage = !NON_STAGE.contains(&name);
    for (section, dependency, line) in dependencies(&manifest) {
        if !line.contains("workspace = true") {
            problems.push(format!(
                "{shown}: `{line}`: take the version from the workspace"
            ));
        }
        if dependency == "morphoseg-cli" {
            problems.push(format!("{shown}: nothing may depend on the CLI"));
        }
        let internal = dependency.starts_with("morphoseg-");
        if internal && name == "core" {
            problems.push(format!("{shown}: core depends on no other morphoseg crate"));
        }
        if internal && is_stage && dependency != "morphoseg-core" && section == "dependencies" {
            problems.push(format!(
                "{shown}: stage crates depend on morphoseg-core only, not {dependency}"
            ));
        }
        if CLI_ONLY.contains(&dependency.as_str()) && name != "cli" {
            problems.push(format!("{shown}: {dependency} belongs to the CLI only"));
        }
        if DEV_ONLY.contains(&dependency.as_str()) && section == "dependencies" {
            problems.push(format!("{shown}: {dependency} must be a dev-dependency"));
        }
    }
}
