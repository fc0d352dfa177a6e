//! `cargo xtask test`: every test suite of the project, in order, each installing what it needs
//! (the Python venv of `tools/`, Debian packages) — the README's test command and the body of
//! `.ci/run`. A suite that cannot run here (the shared data is missing) is reported as not run,
//! never as passed.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// What a suite needs before its script runs; each is prepared once per `cargo xtask test`.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Need {
    /// `$python`: the interpreter of `tools/.venv` with the pinned reference tools.
    Venv,
    /// `target/debug/morphoseg`, built.
    DebugBinary,
    /// `target/release/morphoseg`, built.
    ReleaseBinary,
    /// `../shared/testdata` (or `$MORPHOSEG_TESTDATA`): without it the suite does not run.
    SharedData,
}

/// One suite: a bash script run from the repository root (`set -euo pipefail`).
struct Suite {
    name: &'static str,
    checks: &'static str,
    needs: &'static [Need],
    script: &'static str,
}

use Need::{DebugBinary, ReleaseBinary, SharedData, Venv};

const SUITES: &[Suite] = &[
    Suite {
        name: "rust",
        checks: "the workspace's unit, integration, property and doc tests (cargo test)",
        needs: &[],
        script: "cargo test --workspace --locked",
    },
    Suite {
        name: "shared-data",
        checks: "the Rust tests on the real meshes of ../shared/testdata (ignored by a plain cargo test)",
        needs: &[SharedData],
        script: "cargo test --workspace --locked --tests -- --ignored --skip measure_",
    },
    Suite {
        name: "curvature",
        checks: "curvature against libigl and pymeshlab (small analytic meshes)",
        needs: &[Venv, DebugBinary],
        script: "\"$python\" tools/curvature_reference.py --morphoseg target/debug/morphoseg --sizes small --check",
    },
    Suite {
        name: "higra",
        checks: "component trees and watersheds against Higra (random graphs, and 3 PSB meshes when the shared data is there)",
        needs: &[Venv, DebugBinary],
        script: "\"$python\" tools/higra_reference.py --morphoseg target/debug/morphoseg --graphs 15 --psb \"$MORPHOSEG_TESTDATA/psb\" --psb-meshes 3",
    },
    Suite {
        name: "python",
        checks: "the Python package: build (maturin), stubs (mypy, stubtest), tests against the CLI and Higra, example",
        needs: &[Venv, DebugBinary],
        script: r#""$python" -m pip install --quiet --disable-pip-version-check ./crates/python
(cd /tmp && "$python" -m mypy.stubtest morphoseg._native)
"$python" -m mypy --strict crates/python/tests
"$python" -m mypy examples
MORPHOSEG_BIN=target/debug/morphoseg "$python" -m pytest -q -rs crates/python/tests
example_out="$(mktemp -d)"
"$python" examples/segment_with_trimesh.py testdata/meshes/figure.obj "$example_out/figure-regions.ply"
rm -rf "$example_out""#,
    },
    Suite {
        name: "workflow",
        checks: "the Snakemake workflow on a collection: merged index = one build, nothing to redo, a killed run resumed",
        needs: &[Venv, DebugBinary],
        script: "MORPHOSEG_BIN=target/debug/morphoseg \"$python\" -m pytest -q -rs workflow",
    },
    Suite {
        name: "pgvector",
        checks: "the pgvector index against the file index (a real PostgreSQL + pgvector from pgserver, the 95 labelled models)",
        needs: &[Venv, DebugBinary, SharedData],
        script: "\"$python\" tools/pgvector_check.py --morphoseg target/debug/morphoseg --check",
    },
    Suite {
        name: "gltf",
        checks: "glTF output: the Khronos validator and Blender's importer (headless)",
        needs: &[DebugBinary],
        script: "bash tools/gltf/check.sh target/debug/morphoseg",
    },
    Suite {
        name: "viewer",
        checks: "the viewer: the committed bundle is what tools/view/src builds; pages in a real browser (Debian's chromium)",
        needs: &[Venv, DebugBinary],
        script: r#"if ! command -v chromium > /dev/null; then
  (apt-get update -qq && apt-get install -y -qq chromium) > /dev/null
fi
if ! command -v node > /dev/null; then
  (apt-get update -qq && apt-get install -y -qq nodejs npm) > /dev/null
fi
bash tools/view/bundle.sh --check
"$python" tools/view/browser_check.py --morphoseg target/debug/morphoseg"#,
    },
    Suite {
        name: "repair",
        checks: "repair against manifold3d, pymeshfix and alpha wrap (files under 300 kB)",
        needs: &[Venv, DebugBinary, SharedData],
        script: "\"$python\" tools/repair_reference.py --morphoseg target/debug/morphoseg --data \"$MORPHOSEG_TESTDATA\" --files small --check",
    },
    Suite {
        name: "retrieval",
        checks: "retrieval scores on the shared labelled subset (printed, not a gate: targets in README)",
        needs: &[DebugBinary, SharedData],
        script: "target/debug/morphoseg --quiet retrieval-eval --data \"$MORPHOSEG_TESTDATA/retrieval/psb-seg-subset\" --labels labels.tsv",
    },
    Suite {
        name: "perf",
        checks: "performance guard: instruction counts against perf/budgets.json (cargo xtask perf)",
        needs: &[ReleaseBinary],
        script: r"if ! command -v valgrind > /dev/null; then
  (apt-get update -qq && apt-get install -y -qq valgrind) > /dev/null
fi
cargo run --quiet --locked -p xtask -- perf",
    },
    Suite {
        name: "soup",
        checks: "reliability: segment a 2M-triangle unwelded soup within 2 GiB (issue 20, case 14)",
        needs: &[Venv, ReleaseBinary],
        script: "\"$python\" tools/soup_check.py --morphoseg target/release/morphoseg",
    },
    Suite {
        name: "benches",
        checks: "the benches compile",
        needs: &[],
        script: "cargo bench --workspace --no-run --locked",
    },
];

/// How one suite ended.
enum Outcome {
    Passed,
    Failed,
    NotRun(String),
}

/// `cargo xtask test [--list] [--keep-going] [SUITE…]`; returns whether nothing failed.
pub fn run(root: &Path, args: &[String]) -> Result<bool, String> {
    let mut keep_going = false;
    let mut chosen: Vec<&Suite> = Vec::new();
    for arg in args {
        match arg.as_str() {
            "--list" => {
                for suite in SUITES {
                    println!("{:<12} {}", suite.name, suite.checks);
                }
                return Ok(true);
            }
            "--keep-going" => keep_going = true,
            name => chosen.push(
                SUITES
                    .iter()
                    .find(|s| s.name == name)
                    .ok_or_else(|| format!("no suite {name:?} (cargo xtask test --list)"))?,
            ),
        }
    }
    if chosen.is_empty() {
        chosen = SUITES.iter().collect();
    }
    let mut ready = Prepared::default();
    let mut outcomes = Vec::new();
    for suite in chosen.iter().copied() {
        println!("== {}: {}", suite.name, suite.checks);
        let started = Instant::now();
        let outcome = run_suite(root, suite, &mut ready)?;
        let seconds = started.elapsed().as_secs_f64();
        let failed = matches!(outcome, Outcome::Failed);
        match &outcome {
            Outcome::Passed => println!("== {}: passed in {seconds:.0} s", suite.name),
            Outcome::Failed => println!("== {}: FAILED after {seconds:.0} s", suite.name),
            Outcome::NotRun(why) => println!("== {}: not run ({why})", suite.name),
        }
        outcomes.push((suite.name, outcome));
        if failed && !keep_going {
            break;
        }
    }
    for suite in &chosen[outcomes.len()..] {
        outcomes.push((
            suite.name,
            Outcome::NotRun("an earlier suite failed".to_owned()),
        ));
    }
    print_summary(&outcomes);
    Ok(!outcomes.iter().any(|(_, o)| matches!(o, Outcome::Failed)))
}

fn print_summary(outcomes: &[(&str, Outcome)]) {
    let names = |wanted: fn(&Outcome) -> bool| -> Vec<&str> {
        outcomes
            .iter()
            .filter(|(_, o)| wanted(o))
            .map(|(n, _)| *n)
            .collect()
    };
    let passed = names(|o| matches!(o, Outcome::Passed));
    let failed = names(|o| matches!(o, Outcome::Failed));
    let not_run = names(|o| matches!(o, Outcome::NotRun(_)));
    let list = |v: &[&str]| {
        if v.is_empty() {
            String::new()
        } else {
            format!(" ({})", v.join(", "))
        }
    };
    println!(
        "test suites: {} passed, {} failed{}, {} not run{}",
        passed.len(),
        failed.len(),
        list(&failed),
        not_run.len(),
        list(&not_run)
    );
}

/// What has been prepared so far in this run.
#[derive(Default)]
struct Prepared {
    python: Option<String>,
    debug: bool,
    release: bool,
}

fn run_suite(root: &Path, suite: &Suite, ready: &mut Prepared) -> Result<Outcome, String> {
    let shared = morphoseg_test_support::data::shared_root();
    if suite.needs.contains(&SharedData) && !shared.is_dir() {
        return Ok(Outcome::NotRun(format!(
            "needs the shared test data, not found at {}; set MORPHOSEG_TESTDATA",
            shared.display()
        )));
    }
    if suite.needs.contains(&Venv) && ready.python.is_none() {
        let out = Command::new("bash")
            .arg("tools/setup-venv.sh")
            .current_dir(root)
            .output()
            .map_err(|e| format!("tools/setup-venv.sh: {e}"))?;
        if !out.status.success() {
            eprint!("{}", String::from_utf8_lossy(&out.stderr));
            return Ok(Outcome::Failed);
        }
        ready.python = Some(String::from_utf8_lossy(&out.stdout).trim().to_owned());
    }
    for (needed, built, profile) in [
        (DebugBinary, &mut ready.debug, None),
        (ReleaseBinary, &mut ready.release, Some("--release")),
    ] {
        if suite.needs.contains(&needed) && !*built {
            let mut cargo = Command::new("cargo");
            cargo.args(["build", "--quiet", "--locked", "-p", "morphoseg-cli"]);
            cargo.args(profile);
            if !status_ok(cargo.current_dir(root), "cargo build")? {
                return Ok(Outcome::Failed);
            }
            *built = true;
        }
    }
    let mut bash = Command::new("bash");
    bash.args(["-euo", "pipefail", "-c", suite.script])
        .current_dir(root)
        .env("MORPHOSEG_TESTDATA", &shared);
    if let Some(python) = &ready.python {
        bash.env("python", python);
    }
    Ok(if status_ok(&mut bash, suite.name)? {
        Outcome::Passed
    } else {
        Outcome::Failed
    })
}

fn status_ok(command: &mut Command, what: &str) -> Result<bool, String> {
    command
        .status()
        .map(|s| s.success())
        .map_err(|e| format!("{what}: {e}"))
}
