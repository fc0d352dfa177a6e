//! The machine-checked rules of `ARCHITECTURE.md` and `guides/engineering.md`:
//!
//! - every crate under `crates/` has a `###` section in `ARCHITECTURE.md`;
//! - every Rust source file opens with a `//!` doc comment;
//! - member manifests take versions and lints from the workspace;
//! - the layers: each crate's internal normal dependencies are within its layer's allow-list
//!   ([`LAYERS`]); nothing depends on the CLI; the test-support crate is a dev-dependency only;
//! - `cargo tree -e normal` of the mesh model and of every stage crate shows no file-format,
//!   compression, encoding or terminal crate ([`NOT_BELOW_IO`]), nor any hashing crate for the
//!   model;
//! - stage crates and the model do no IO and print nothing; the IO, artifact and pipeline
//!   libraries print nothing; `anyhow` and `indicatif` only in the CLI; `clap` in the CLI, or
//!   optional behind a `clap` feature (parameter structs derive it for the CLI);
//! - the CLI prints only through `staged.rs` and its commands write files only through
//!   `Staged`;
//! - bench and test frameworks are dev-dependencies only;
//! - xtask's own manifest follows the same rules.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The layers, bottom up: each crate (directory under `crates/`) and the internal crates its
/// normal dependencies may name. `*` stands for every stage crate.
const LAYERS: &[(&str, &[&str])] = &[
    ("mesh", &[]),
    ("build-id", &[]),
    ("test-support", &["mesh"]),
    ("io", &["mesh"]),
    ("artifact", &["mesh", "io"]),
    ("pipeline", &["mesh", "io", "artifact", "*"]),
    ("pgindex", &["mesh", "*"]),
    // A page format (HTML, JSON, base64) over the model and the pictures' colours.
    ("view", &["mesh", "render"]),
    (
        "cli",
        &["mesh", "io", "artifact", "pipeline", "pgindex", "view", "*"],
    ),
    ("python", &["mesh", "io", "artifact", "pipeline", "*"]),
];

/// Every crate not in [`LAYERS`] is a stage crate: it may depend on the model only.
const STAGE_DEPENDENCIES: &[&str] = &["mesh"];

/// Libraries that touch the file system (and print nothing).
const DOES_IO: &[&str] = &["io", "artifact", "pipeline"];

/// Crates that must not show up in `cargo tree -e normal` of the model or a stage crate.
const NOT_BELOW_IO: &[&str] = &[
    "ply-rs-bw",
    "flate2",
    "png",
    "toml",
    "serde_json",
    "wincode",
    "bincode",
    "glob",
    "clap",
    "indicatif",
    "anyhow",
];
/// Hashing crates, which the model does without.
const HASHING: &[&str] = &["blake3"];

/// Calls a stage crate or the model must not make.
const STAGE_FORBIDDEN: &[&str] = &[
    "std::fs",
    "File::",
    "println!",
    "eprintln!",
    "print!(",
    "Command::new",
    "std::process",
];
const DEV_ONLY: &[&str] = &[
    "criterion",
    "divan",
    "proptest",
    "bincode",
    "tempfile",
    "morphoseg-test-support",
];
/// Terminal crates: the CLI's alone (`clap` also as an optional feature, see below).
const CLI_ONLY: &[&str] = &["anyhow", "indicatif"];
/// What the libraries must not print with.
const PRINTING: &[&str] = &["println!", "eprintln!", "print!(", "eprint!(", "dbg!("];

/// Every rule violation found, as one line each.
pub fn check(root: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    let architecture = fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap_or_default();
    if architecture.is_empty() {
        problems.push("ARCHITECTURE.md is missing".into());
    }
    let crates = crate_dirs(root);
    let names: Vec<String> = crates.iter().map(|d| dir_name(d)).collect();
    let stages: Vec<&str> = names
        .iter()
        .map(String::as_str)
        .filter(|n| is_stage(n))
        .collect();
    for dir in &crates {
        let name = dir_name(dir);
        let heading = format!("### `crates/{name}`");
        if !architecture.lines().any(|l| l.starts_with(&heading)) {
            problems.push(format!("ARCHITECTURE.md has no `{heading}` section"));
        }
        check_manifest(dir, &name, &stages, &mut problems);
        for file in rust_files(&dir.join("src")) {
            check_source(&file, &name, &mut problems);
            if name == "cli" {
                check_cli_source(&file, &mut problems);
            }
        }
    }
    check_manifest(&root.join("xtask"), "xtask", &stages, &mut problems);
    for file in rust_files(&root.join("xtask/src")) {
        check_source(&file, "xtask", &mut problems);
    }
    let mut below_io: Vec<String> = vec!["morphoseg-mesh".into()];
    below_io.extend(stages.iter().map(|s| format!("morphoseg-{s}")));
    check_trees(root, &below_io, &mut problems);
    problems
}

fn dir_name(dir: &Path) -> String {
    dir.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn is_stage(name: &str) -> bool {
    !LAYERS.iter().any(|(n, _)| *n == name)
}

/// The internal crates `name` may depend on (normal dependencies).
fn allowed_dependencies(name: &str, stages: &[&str]) -> Vec<String> {
    let listed = LAYERS
        .iter()
        .find(|(n, _)| *n == name)
        .map_or(STAGE_DEPENDENCIES, |(_, deps)| *deps);
    listed
        .iter()
        .flat_map(|d| if *d == "*" { stages.to_vec() } else { vec![*d] })
        .map(|d| format!("morphoseg-{d}"))
        .collect()
}

/// `cargo tree -e normal` of each crate in `packages` (features as when it is built alone):
/// no crate of [`NOT_BELOW_IO`], and no hashing crate in the model's.
fn check_trees(root: &Path, packages: &[String], problems: &mut Vec<String>) {
    for package in packages {
        let output = Command::new(env!("CARGO"))
            .current_dir(root)
            .args([
                "tree",
                "--offline",
                "-e",
                "normal",
                "--prefix",
                "none",
                "-p",
            ])
            .arg(package)
            .output();
        let text = match output {
            Ok(out) if out.status.success() => String::from_utf8_lossy(&out.stdout).into_owned(),
            Ok(out) => {
                problems.push(format!(
                    "cargo tree -p {package} failed: {}",
                    String::from_utf8_lossy(&out.stderr).trim()
                ));
                continue;
            }
            Err(e) => {
                problems.push(format!("cannot run cargo tree: {e}"));
                continue;
            }
        };
        let banned: Vec<&str> = if package == "morphoseg-mesh" {
            NOT_BELOW_IO.iter().chain(HASHING).copied().collect()
        } else {
            NOT_BELOW_IO.to_vec()
        };
        for line in text.lines() {
            let dependency = line.split_whitespace().next().unwrap_or_default();
            if banned.contains(&dependency) {
                problems.push(format!(
                    "cargo tree -p {package} -e normal shows {dependency}: formats, encodings, \
                     compression and terminals belong above the model and the stages"
                ));
            }
        }
    }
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
                .filter(|p| p.join("Cargo.toml").is_file())
                .collect()
        })
        .unwrap_or_default();
    dirs.sort();
    dirs
}

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    morphoseg_build_id::files_below(dir)
        .into_iter()
        .filter(|path| path.extension().is_some_and(|e| e == "rs"))
        .collect()
}

/// Every file opens with `//!`; the model and the stages do no IO and print nothing; the IO
/// libraries print nothing.
fn check_source(file: &Path, crate_name: &str, problems: &mut Vec<String>) {
    let text = fs::read_to_string(file).unwrap_or_default();
    if !text.starts_with("//!") {
        problems.push(format!(
            "{}: does not open with a `//!` comment",
            file.display()
        ));
    }
    let (forbidden, why) = if ["xtask", "cli", "test-support", "build-id"].contains(&crate_name) {
        return;
    } else if DOES_IO.contains(&crate_name) {
        (PRINTING, "libraries print nothing: return the message")
    } else {
        (
            STAGE_FORBIDDEN,
            "the model and the stage crates do no IO and print nothing",
        )
    };
    for (number, code) in code_lines(&text) {
        if let Some(call) = forbidden.iter().find(|f| code.contains(*f)) {
            problems.push(format!("{}:{number}: {why} (`{call}`)", file.display()));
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

fn check_manifest(dir: &Path, name: &str, stages: &[&str], problems: &mut Vec<String>) {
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
    let allowed = allowed_dependencies(name, stages);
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
        if internal
            && section == "dependencies"
            && name != "xtask"
            && !allowed.contains(&dependency)
        {
            problems.push(format!(
                "{shown}: crates/{name} may depend on {} only, not {dependency} (ARCHITECTURE.md, \
                 crate dependency rules)",
                if allowed.is_empty() {
                    "no morphoseg crate".to_owned()
                } else {
                    allowed.join(", ")
                }
            ));
        }
        if CLI_ONLY.contains(&dependency.as_str()) && name != "cli" {
            problems.push(format!("{shown}: {dependency} belongs to the CLI only"));
        }
        if dependency == "clap"
            && name != "cli"
            && section == "dependencies"
            && !line.contains("optional = true")
        {
            problems.push(format!(
                "{shown}: clap outside the CLI only as an optional dependency behind a `clap` feature"
            ));
        }
        // xtask is a tool, not shipped: it builds its perf workloads with the test shapes.
        let tool_use = name == "xtask" && dependency == "morphoseg-test-support";
        if DEV_ONLY.contains(&dependency.as_str()) && section == "dependencies" && !tool_use {
            problems.push(format!("{shown}: {dependency} must be a dev-dependency"));
        }
    }
}
