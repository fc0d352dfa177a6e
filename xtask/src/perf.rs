//! `cargo xtask perf`: a performance guard a noisy machine cannot fool. It counts the
//! instructions (callgrind) of fixed workloads run by the release binary on one thread, and
//! compares them with the budgets kept in `perf/budgets.json`: more than 10 % over a budget is
//! a failure. `--update` writes the counts measured as the new budgets (lower them when work
//! made things faster; raising one is a decision to explain in the commit).
//!
//! Instruction counts are the same from run to run for the same binary, input and environment,
//! whatever else the machine is doing; wall-clock times are not.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// How far over its budget a workload may go.
const TOLERANCE: f64 = 0.10;

/// One workload: a name and the arguments of `morphoseg` (run with `--threads 1`).
struct Workload {
    name: &'static str,
    args: Vec<String>,
}

/// Runs the guard; returns the lines to print and whether it passed.
pub fn run(root: &Path, args: &[String]) -> Result<(Vec<String>, bool), String> {
    let update = args.iter().any(|a| a == "--update");
    let binary = args.windows(2).find(|w| w[0] == "--binary").map_or_else(
        || root.join("target/release/morphoseg"),
        |w| PathBuf::from(&w[1]),
    );
    if !binary.is_file() {
        return Err(format!(
            "{}: no release binary (cargo build --release -p morphoseg-cli)",
            binary.display()
        ));
    }
    let scratch = std::env::temp_dir().join(format!("morphoseg-perf-{}", std::process::id()));
    std::fs::create_dir(&scratch)
        .map_err(|e| format!("cannot create {}: {e}", scratch.display()))?;
    let result = measure_all(&binary, &scratch);
    let _ = std::fs::remove_dir_all(&scratch);
    let measured = result?;
    let budgets_path = root.join("perf/budgets.json");
    let budgets = read_budgets(&budgets_path);
    let mut lines = Vec::new();
    let mut passed = true;
    for (name, &count) in &measured {
        if let Some(&budget) = budgets.get(name) {
            let ratio = count as f64 / budget as f64;
            let verdict = if ratio > 1.0 + TOLERANCE {
                passed = false;
                "OVER BUDGET"
            } else if ratio < 1.0 - TOLERANCE {
                "under budget: lower it with --update"
            } else {
                "ok"
            };
            lines.push(format!(
                "{name}: {} instructions, budget {} ({:+.1} %): {verdict}",
                group(count),
                group(budget),
                100.0 * (ratio - 1.0)
            ));
        } else {
            passed &= update;
            lines.push(format!("{name}: {} instructions, no budget", group(count)));
        }
    }
    if update {
        write_budgets(&budgets_path, &measured)?;
        lines.push(format!("wrote {}", budgets_path.display()));
        passed = true;
    }
    Ok((lines, passed))
}

/// Every workload's instruction count, by name (the ones whose data is absent are skipped).
fn measure_all(binary: &Path, scratch: &Path) -> Result<BTreeMap<String, u64>, String> {
    let mut measured = BTreeMap::new();
    for workload in workloads(scratch)? {
        let count =
            instructions(binary, &workload.args).map_err(|e| format!("{}: {e}", workload.name))?;
        measured.insert(workload.name.to_owned(), count);
    }
    Ok(measured)
}

/// An OBJ cone: an apex joined to `rim` vertices on the unit circle, closed by one polygon.
fn cone_obj(rim: usize) -> String {
    use std::fmt::Write as _;
    let mut text = String::from("v 0 0 1\n");
    for i in 0..rim {
        let a = std::f64::consts::TAU * i as f64 / rim as f64;
        let _ = writeln!(text, "v {} {} 0", a.cos(), a.sin());
    }
    for i in 0..rim {
        let _ = writeln!(text, "f 1 {} {}", 2 + i, 2 + (i + 1) % rim);
    }
    text.push('f');
    for i in (0..rim).rev() {
        let _ = write!(text, " {}", 2 + i);
    }
    text.push('\n');
    text
}

/// The workloads: `segment` of a fixed 81,920-face bumpy sphere (written here, so it needs no
/// data), a cached re-run of it with another region count, `segment` of a cone of slivers, and
/// `psb` on three shared models.
fn workloads(scratch: &Path) -> Result<Vec<Workload>, String> {
    let mesh = scratch.join("bumpy-81920.ply");
    morphoseg_io::write_mesh(
        &mesh,
        &bumpy_sphere(6),
        &morphoseg_io::WriteOptions::default(),
    )
    .map_err(|e| e.to_string())?;
    let text = |p: &Path| p.display().to_string();
    let work = scratch.join("work");
    let seg = scratch.join("out.seg");
    let owned = |args: &[&str]| args.iter().map(|&a| a.to_owned()).collect::<Vec<String>>();
    let (mesh, seg, work) = (text(&mesh), text(&seg), text(&work));
    let mut list = vec![
        Workload {
            name: "segment bumpy sphere, 81,920 faces, to .seg",
            args: owned(&["segment", &mesh, "--seg", &seg]),
        },
        Workload {
            name: "segment, first run with --work",
            args: owned(&["segment", &mesh, "--seg", &seg, "--work", &work]),
        },
        Workload {
            name: "segment, cached re-run with a new --regions",
            args: owned(&[
                "segment",
                &mesh,
                "--seg",
                &seg,
                "--work",
                &work,
                "--regions",
                "7",
            ]),
        },
    ];
    // A fan of slivers around one vertex of degree 3,000 (a cone closed by one polygon): each
    // stage must stay linear in a vertex's degree and a face's size.
    let cone = scratch.join("cone-3000.obj");
    std::fs::write(&cone, cone_obj(3000)).map_err(|e| e.to_string())?;
    list.push(Workload {
        name: "segment a cone of 3,000 slivers, quadric curvature",
        args: owned(&[
            "segment",
            &text(&cone),
            "--method",
            "quadric",
            "--sdf-samples",
            "300",
            "--seg",
            &seg,
        ]),
    });
    let shared = morphoseg_test_support::data::shared_root().join("psb/data");
    if shared.is_dir() {
        let data = scratch.join("psb");
        for model in ["125", "353", "398"] {
            link(
                &shared.join(format!("off/{model}.off")),
                &data.join(format!("off/{model}.off")),
            )?;
            link(
                &shared.join(format!("seg/Benchmark/{model}")),
                &data.join(format!("seg/Benchmark/{model}")),
            )?;
        }
        list.push(Workload {
            name: "psb on models 125, 353 and 398",
            args: owned(&["psb", "--data", &text(&data)]),
        });
    }
    Ok(list)
}

/// A symbolic link at `link` to `target`, creating its folder.
fn link(target: &Path, link: &Path) -> Result<(), String> {
    if let Some(parent) = link.parent() {
        std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
    }
    std::os::unix::fs::symlink(target, link)
        .map_err(|e| format!("cannot link {}: {e}", link.display()))
}

/// The icosphere of `subdivisions` with a radial bump `1 + 0.08 sin 5x sin 6y sin 7z`: the
/// shape of `tools/bench_segment.py`, smaller.
fn bumpy_sphere(subdivisions: u32) -> morphoseg_mesh::Mesh {
    let mut mesh = morphoseg_test_support::shapes::icosphere(subdivisions);
    for p in &mut mesh.positions {
        let r = 1.0 + 0.08 * (5.0 * p[0]).sin() * (6.0 * p[1]).sin() * (7.0 * p[2]).sin();
        *p = p.map(|c| c * r);
    }
    mesh
}

/// The instructions `morphoseg --threads 1 ARGS` executes, by callgrind.
fn instructions(binary: &Path, args: &[String]) -> Result<u64, String> {
    let out = Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(binary)
        .args(["--threads", "1", "--quiet"])
        .args(args)
        .output()
        .map_err(|e| format!("cannot run valgrind ({e}); install it (Debian: valgrind)"))?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return Err(format!("morphoseg failed under callgrind:\n{stderr}"));
    }
    stderr
        .lines()
        .find_map(|l| l.split("I   refs:").nth(1))
        .and_then(|n| n.trim().replace(',', "").parse().ok())
        .ok_or_else(|| format!("no instruction count in callgrind's output:\n{stderr}"))
}

/// `{"name": count, …}`, one entry a line (a small, diff-friendly file without a JSON crate).
fn read_budgets(path: &Path) -> BTreeMap<String, u64> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return BTreeMap::new();
    };
    let mut budgets = BTreeMap::new();
    for line in text.lines() {
        let line = line.trim().trim_end_matches(',');
        let Some((name, count)) = line.rsplit_once(':') else {
            continue;
        };
        let name = name.trim().trim_matches('"');
        if let Ok(count) = count.trim().parse() {
            budgets.insert(name.to_owned(), count);
        }
    }
    budgets
}

fn write_budgets(path: &Path, budgets: &BTreeMap<String, u64>) -> Result<(), String> {
    let body: Vec<String> = budgets
        .iter()
        .map(|(name, count)| format!("  \"{name}\": {count}"))
        .collect();
    let text = format!("{{\n{}\n}}\n", body.join(",\n"));
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
    }
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// `1,234,567`.
fn group(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}
