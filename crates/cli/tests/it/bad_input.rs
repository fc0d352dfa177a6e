//! The bad-input matrix: every command against the committed corpus of bad inputs and odd
//! usages (`testdata/bad-input/cases.txt`, and every file of `testdata/malformed` through every
//! command that reads a mesh). Each case must exit 1 with one line naming the file, never
//! panic, and create or change no file.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output, Stdio};

use crate::testdata;

/// Every file under `dir` (recursively) with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let name = path.strip_prefix(dir).unwrap().display().to_string();
                files.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    files
}

/// A scratch copy of the corpus, with outputs of an earlier run that must survive.
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(testdata("bad-input")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.path().join(path.file_name().unwrap())).unwrap();
    }
    for (name, text) in [
        ("keep.seg", "precious\n"),
        ("keep.ply", "precious\n"),
        ("k.png", "x"),
    ] {
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    dir
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morphoseg"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Checks one failing case; returns a description of what went wrong, if anything.
fn check(dir: &Path, args: &[&str], code: i32, needle: &str) -> Option<String> {
    let before = snapshot(dir);
    let out = run_in(dir, args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| !l.starts_with("warning: "))
        .collect();
    let after = snapshot(dir);
    let problem = if out.status.code() != Some(code) {
        format!("exit {:?}, expected {code}", out.status.code())
    } else if stderr.contains("panicked") {
        "panicked".into()
    } else if lines.len() != 1 || !lines[0].starts_with("error: ") {
        "not one `error: ` line".into()
    } else if !lines[0].contains(needle) {
        format!("message lacks {needle:?}")
    } else if before != after {
        let changed: Vec<&String> = after
            .keys()
            .chain(before.keys())
            .filter(|k| before.get(*k) != after.get(*k))
            .collect();
        format!("files created or changed: {changed:?}")
    } else {
        return None;
    };
    Some(format!(
        "{}: {problem}\n    stderr: {}",
        args.join(" "),
        stderr.trim_end()
    ))
}

#[test]
fn every_case_of_the_matrix_fails_cleanly_and_touches_nothing() {
    let text = std::fs::read_to_string(testdata("bad-input/cases.txt")).unwrap();
    let dir = scratch();
    let mut failures = Vec::new();
    let mut count = 0;
    for line in text.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.splitn(3, " | ").collect();
        let [code, needle, args] = fields[..] else {
            panic!("malformed case line: {line}");
        };
        let args: Vec<&str> = args.split(' ').collect();
        count += 1;
        failures.extend(check(dir.path(), &args, code.parse().unwrap(), needle));
    }
    assert!(count >= 50, "{count} cases");
    assert!(
        failures.is_empty(),
        "{} of {count} cases:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn every_malformed_file_fails_every_command_that_reads_a_mesh() {
    let dir = scratch();
    let mut names: Vec<String> = std::fs::read_dir(testdata("malformed"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for name in &names {
        std::fs::copy(testdata("malformed").join(name), dir.path().join(name)).unwrap();
    }
    let commands: [&[&str]; 11] = [
        &["info"],
        &["convert", "{}", "out.ply"],
        &["repair", "{}", "-o", "out.off"],
        &["curvature", "{}", "-o", "out.art"],
        &["graph", "{}", "--export-tsv", "out.tsv"],
        &["tree", "{}", "-o", "out.art"],
        &["watershed", "{}", "--export-seg", "out.seg"],
        &[
            "segment", "{}", "--seg", "keep.seg", "-o", "keep.ply", "--report", "r.json",
        ],
        &["render", "{}", "-o", "k.png"],
        &["view", "{}", "-o", "k.html"],
        &["index", "build", "-o", "out.idx", "{}"],
    ];
    let mut failures = Vec::new();
    let mut count = 0;
    for name in &names {
        for command in commands {
            let mut args: Vec<&str> = command
                .iter()
                .map(|a| if *a == "{}" { name.as_str() } else { a })
                .collect();
            if !command.contains(&"{}") {
                args.push(name);
            }
            count += 1;
            failures.extend(check(dir.path(), &args, 1, name));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {count} cases:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn standard_streams_never_panic() {
    let dir = scratch();
    // A full device: one line, exit 1.
    let full = std::fs::File::create("/dev/full");
    if let Ok(full) = full {
        let out = Command::new(env!("CARGO_BIN_EXE_morphoseg"))
            .args(["info", "cube.obj"])
            .current_dir(dir.path())
            .stdout(full)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains("standard output"), "{stderr}");
    }
    // A closed pipe: quiet, like other Unix tools.
    let mut child = Command::new(env!("CARGO_BIN_EXE_morphoseg"))
        .args(["info", "cube.obj"])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // `-` is standard output for text outputs, and nothing else is written.
    let out = run_in(dir.path(), &["segment", "cube.obj", "--seg", "-"]);
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 6);
}

#[test]
fn odd_but_valid_inputs_are_read_for_what_they_are() {
    let dir = scratch();
    // A PLY named .obj is read as PLY, with a warning.
    std::fs::copy(testdata("meshes/tet_be.ply"), dir.path().join("tet.obj")).unwrap();
    let out = run_in(dir.path(), &["segment", "tet.obj", "--seg", "tet.seg"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("the content is PLY although the extension says OBJ"),
        "{stderr}"
    );
    // A label of 2e9 colours a picture without sizing anything by it.
    let out = run_in(
        dir.path(),
        &[
            "render",
            "cube.obj",
            "--seg",
            "big_label.seg",
            "-o",
            "b.png",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The header's vertex count keeps an isolated last vertex.
    let out = run_in(
        dir.path(),
        &["graph-watershed", "graph.tsv", "--labels", "g.txt"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let labels = std::fs::read_to_string(dir.path().join("g.txt")).unwrap();
    assert_eq!(labels.lines().count(), 4);
    // Any thread count is usable: more than four per core are not started (issue 20, case
    // 17: 100,000 hung), with a warning.
    let out = run_in(
        dir.path(),
        &["--threads", "100000", "segment", "cube.obj", "--seg", "-"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("--threads 100000: using"), "{stderr}");
}

#[test]
fn labels_do_not_depend_on_the_scale_of_the_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(testdata("meshes/wavy_torus.obj")).unwrap();
    let mut reference: Option<Vec<u8>> = None;
    // Every scale a double holds (issue 20, case 12: it held only to about 1e±150).
    for k in (-300..=300).step_by(20) {
        let factor = 10f64.powi(k);
        let scaled: String = text
            .lines()
            .map(|line| match line.strip_prefix("v ") {
                Some(rest) => {
                    let c: Vec<f64> = rest
                        .split_whitespace()
                        .map(|t| t.parse().unwrap())
                        .collect();
                    format!(
                        "v {:e} {:e} {:e}\n",
                        c[0] * factor,
                        c[1] * factor,
                        c[2] * factor
                    )
                }
                None => format!("{line}\n"),
            })
            .collect();
        let mesh = dir.path().join(format!("t{k}.obj"));
        std::fs::write(&mesh, scaled).unwrap();
        let seg = dir.path().join(format!("t{k}.seg"));
        let out = run_in(
            dir.path(),
            &[
                "segment",
                mesh.to_str().unwrap(),
                "--regions",
                "6",
                "--seg",
                seg.to_str().unwrap(),
            ],
        );
        assert!(
            out.status.success(),
            "1e{k}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let labels = std::fs::read(&seg).unwrap();
        match &reference {
            None => reference = Some(labels),
            Some(r) => assert!(*r == labels, "labels at scale 1e{k} differ from 1e-300"),
        }
    }
}
