//! The `morphoseg` binary as a user runs it: exit codes, messages, JSON keys, conversions.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

mod bad_input;
mod batch;
mod psb_outputs;
mod retrieval;
mod view;

fn morphoseg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_morphoseg"))
        .args(args)
        .output()
        .unwrap()
}

use morphoseg_test_support::{repo_testdata as testdata, shared_testdata as shared};

/// Asserts that a run succeeded, showing its stderr otherwise.
fn succeeded(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn read_json(path: impl AsRef<Path>) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn info_json(path: &Path) -> serde_json::Value {
    let out = morphoseg(&["info", "--json", path.to_str().unwrap()]);
    succeeded(&out);
    serde_json::from_slice(&out.stdout).unwrap()
}

const REQUIRED_KEYS: &[&str] = &[
    "vertices",
    "faces",
    "edges",
    "boundary_edges",
    "nonmanifold_edges",
    "nonmanifold_vertices",
    "components",
    "degenerate_faces",
    "duplicate_faces",
    "unreferenced_vertices",
    "welded_vertices",
    "oriented",
    "closed",
    "manifold",
    "euler",
    "genus",
    "area",
    "bbox_min",
    "bbox_max",
];

#[test]
fn info_json_has_every_key_with_checked_values() {
    let report = info_json(&testdata("meshes/cube_quads.obj"));
    for key in REQUIRED_KEYS {
        assert!(report.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(report["vertices"], 8);
    assert_eq!(report["faces"], 12);
    assert_eq!(report["edges"], 18);
    assert_eq!(report["genus"], 0);
    assert_eq!(report["closed"], true);
    assert_eq!(report["area"], 6.0);
    assert_eq!(report["bbox_max"], serde_json::json!([1.0, 1.0, 1.0]));
    let open = info_json(&testdata("meshes/strip.ply"));
    assert_eq!(open["genus"], serde_json::Value::Null);
    assert_eq!(open["boundary_edges"], 6);
    let stl = info_json(&testdata("meshes/tet_ascii.stl"));
    assert_eq!(stl["welded_vertices"], 8);
}

#[test]
fn info_table_is_readable() {
    let out = morphoseg(&["info", testdata("meshes/tet_be.ply").to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("binary_big_endian"), "{text}");
    assert!(
        text.lines()
            .any(|l| l.starts_with("genus") && l.ends_with(" 0")),
        "{text}"
    );
}

#[test]
fn malformed_inputs_exit_1_with_one_line_naming_the_file() {
    for entry in std::fs::read_dir(testdata("malformed")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let out = morphoseg(&["info", path.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && stderr.contains(&name),
            "{name}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{name}: {stderr}");
        assert!(out.stdout.is_empty());
    }
}

#[test]
fn usage_errors_exit_2() {
    assert_eq!(morphoseg(&["info"]).status.code(), Some(2));
    assert_eq!(morphoseg(&["frobnicate"]).status.code(), Some(2));
    assert_eq!(
        morphoseg(&["info", "a.ply", "--frobnicate"]).status.code(),
        Some(2)
    );
    // A value outside its rule is bad input: one line, exit 1.
    let threads = morphoseg(&["--threads", "x", "info", "a.ply"]);
    assert_eq!(threads.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&threads.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
    assert_eq!(morphoseg(&["--help"]).status.code(), Some(0));
}

/// Issue 18: a command accepts exactly the options of the stages it runs, derived from the
/// table: an ancestor's options are there, a later stage's are not, and graph-watershed (a
/// plain graph: no thickness) refuses the thickness contrast.
/// An option that has no effect with the others (`--fill-holes` with the voxel repair,
/// `--rings` with Rusinkiewicz's curvature) is named in one warning, and `-q` silences it.
#[test]
fn options_without_effect_are_named_once() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = testdata("meshes/cube_quads.obj");
    let mesh = mesh.to_str().unwrap();
    let out = dir.path().join("o.ply");
    let out = out.to_str().unwrap();
    let warnings = |args: &[&str]| {
        let run = morphoseg(args);
        succeeded(&run);
        String::from_utf8_lossy(&run.stderr)
            .lines()
            .filter(|l| l.starts_with("warning: "))
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    let voxel = warnings(&[
        "repair",
        mesh,
        "-o",
        out,
        "--method",
        "voxel",
        "--resolution",
        "32",
        "--fill-holes",
        "0.5",
    ]);
    assert_eq!(voxel.len(), 1, "{voxel:?}");
    assert!(
        voxel[0].contains("--fill-holes (`fill_holes`) has no effect with this repair (voxel"),
        "{voxel:?}"
    );
    let rings = warnings(&["segment", mesh, "-o", out, "--rings", "3"]);
    assert_eq!(rings.len(), 1, "{rings:?}");
    assert!(rings[0].contains("--rings"), "{rings:?}");
    assert!(
        warnings(&[
            "segment", mesh, "-o", out, "--rings", "3", "--method", "quadric"
        ])
        .is_empty()
    );
    assert!(warnings(&["segment", mesh, "-o", out, "--rings", "3", "-q"]).is_empty());
}

#[test]
fn commands_take_the_options_of_the_stages_they_run() {
    let mesh = testdata("meshes/cube_quads.obj");
    let mesh = mesh.to_str().unwrap();
    // The options a command's --help lists (lines that start with one), aliases included.
    let help = |command: &str| {
        let out = morphoseg(&[command, "--help"]);
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(str::trim_start)
            .filter(|l| l.starts_with("--") || l.starts_with("-o,"))
            .map(|l| {
                l.split([' ', '<', ','])
                    .find(|w| w.starts_with("--"))
                    .unwrap_or("")
                    .to_owned()
            })
            .collect::<Vec<String>>()
    };
    for (command, present, absent) in [
        (
            "curvature",
            &["--repair", "--rings"][..],
            &["--map", "--attribute", "--regions"][..],
        ),
        (
            "graph",
            &["--repair", "--rings", "--map"],
            &["--attribute", "--sdf-rays"],
        ),
        (
            "tree",
            &["--repair", "--map", "--sdf-rays", "--merge-thickness"],
            &["--regions"],
        ),
        (
            "watershed",
            &["--repair", "--map", "--merge-thickness", "--regions"],
            &[],
        ),
        (
            "graph-watershed",
            &["--attribute", "--regions"],
            &["--merge-thickness", "--map"],
        ),
        (
            "repair",
            &["--method", "--resolution", "--weld"],
            &["--rings", "--map"],
        ),
    ] {
        let options = help(command);
        for option in present {
            assert!(
                options.iter().any(|o| o == option),
                "{command} --help lacks {option}"
            );
        }
        for option in absent {
            assert!(
                !options.iter().any(|o| o == option),
                "{command} --help shows {option}"
            );
        }
    }
    let later = morphoseg(&["curvature", mesh, "--map", "h", "--json"]);
    assert_eq!(later.status.code(), Some(2), "a later stage's option");
    let edges = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(edges.path(), "0 1 1\n1 2 2\n").unwrap();
    let labels = tempfile::NamedTempFile::new().unwrap();
    let contrast = morphoseg(&[
        "graph-watershed",
        edges.path().to_str().unwrap(),
        "--labels",
        labels.path().to_str().unwrap(),
        "--merge-thickness",
        "7",
    ]);
    assert_eq!(contrast.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&contrast.stderr).contains("no thickness stage"),
        "{}",
        String::from_utf8_lossy(&contrast.stderr)
    );
    // Every stage that ran has its status and time, the repair included.
    let graph = morphoseg(&["graph", mesh, "--json"]);
    succeeded(&graph);
    let report: serde_json::Value = serde_json::from_slice(&graph.stdout).unwrap();
    for stage in ["load", "repair", "curvature", "graph"] {
        assert_eq!(report["stages"][stage]["status"], "computed", "{stage}");
        assert!(report["timings_ms"][stage].is_number(), "{stage}");
    }
    assert_eq!(report["stages"]["tree"]["status"], "unused");
    assert_eq!(report["parameters"]["map"], "negk2c");
    assert!(report["parameters"].get("regions").is_none());
}

#[test]
fn convert_chain_keeps_the_mesh_and_artifacts_are_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    let source = testdata("meshes/mixed_polygons.off");
    let source_report = info_json(&source);
    for (from, to) in [
        (source.to_str().unwrap().to_string(), p("a.ply")),
        (p("a.ply"), p("b.obj")),
        (p("b.obj"), p("c.off")),
        (p("c.off"), p("d.art")),
    ] {
        let out = morphoseg(&["convert", &from, &to]);
        assert!(
            out.status.success(),
            "{from} -> {to}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let mut from_artifact = info_json(Path::new(&p("d.art")));
    let mut original = source_report;
    for report in [&mut from_artifact, &mut original] {
        for key in ["file", "format", "encoding", "polygons"] {
            report.as_object_mut().unwrap().remove(key);
        }
    }
    assert_eq!(from_artifact, original);
}

#[test]
fn convert_with_seg_colours_faces() {
    let dir = tempfile::tempdir().unwrap();
    let seg = dir.path().join("labels.seg");
    // One label per face of the file: the quad base and four triangles.
    std::fs::write(&seg, "0\n1\n1\n2\n2\n").unwrap();
    let mesh = testdata("meshes/mixed_polygons.off");
    let convert = |out: &Path| {
        morphoseg(&[
            "convert",
            mesh.to_str().unwrap(),
            out.to_str().unwrap(),
            "--seg",
            seg.to_str().unwrap(),
        ])
    };
    let ply = dir.path().join("coloured.ply");
    succeeded(&convert(&ply));
    let bytes = std::fs::read(&ply).unwrap();
    assert!(String::from_utf8_lossy(&bytes[..300]).contains("property int label"));
    // The quad stays a quad (issue 25): one face per label of the .seg, each with its colour.
    let off = dir.path().join("coloured.off");
    succeeded(&convert(&off));
    let text = std::fs::read_to_string(&off).unwrap();
    let faces: Vec<Vec<&str>> = text
        .lines()
        .skip(2 + 6)
        .map(|l| l.split(' ').collect())
        .collect();
    assert_eq!(text.lines().nth(1), Some("6 5 0"), "{text}");
    let corners: Vec<&str> = faces.iter().map(|f| f[0]).collect();
    assert_eq!(corners, ["4", "3", "3", "3", "3"], "{text}");
    let colours: Vec<&[&str]> = faces.iter().map(|f| &f[f.len() - 3..]).collect();
    assert_eq!(colours[1], colours[2]);
    assert_eq!(colours[3], colours[4]);
    assert_ne!(colours[0], colours[1]);
    assert_ne!(colours[1], colours[3]);
    // Labels and faces line up one to one in the PLY too.
    let info = info_json(&ply);
    assert_eq!(info["faces"], 6, "triangulated on reading");
    let header = String::from_utf8_lossy(&bytes[..300]);
    assert!(header.contains("element face 5\n"), "{header}");
    // A .seg of the wrong length is refused.
    std::fs::write(&seg, "0\n1\n").unwrap();
    let out = convert(&ply);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("2 labels for a mesh of 5 faces"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn outputs_do_not_depend_on_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let source = testdata("meshes/cube_quads.obj");
    let mut outputs = Vec::new();
    for threads in ["1", "2"] {
        let out_path = dir.path().join(format!("t{threads}.art"));
        let out = morphoseg(&[
            "--threads",
            threads,
            "convert",
            source.to_str().unwrap(),
            out_path.to_str().unwrap(),
        ]);
        assert!(out.status.success());
        let info = morphoseg(&[
            "--threads",
            threads,
            "info",
            "--json",
            source.to_str().unwrap(),
        ]);
        outputs.push((std::fs::read(&out_path).unwrap(), info.stdout));
    }
    assert_eq!(outputs[0], outputs[1]);
}

/// Acceptance: on a representative set of real meshes, `info --json` reports the files' own
/// vertex and face counts (from their headers where they have one).
#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn info_on_real_meshes_reports_file_counts() {
    let cases = [
        ("models/igea.ply", 134_345, 268_686),
        ("models/nefertiti.obj", 49_971, 99_938),
        ("models/plate_holes.stl", 618, 1252),
        ("models/bunny-lowres.off", 3485, 6966),
        ("psb/data/off/1.off", 4706, 9408),
        ("broken/bunny-trimesh.ply", 8171, 16_301),
        ("broken/chair-shapenet.off", 2564, 1804),
        ("broken/cycloidal.ply", 21_384, 43_368),
    ];
    for (name, vertices, faces) in cases {
        let path = shared(name);
        let report = info_json(&path);
        assert_eq!(
            (report["vertices"].as_u64(), report["faces"].as_u64()),
            (Some(vertices), Some(faces)),
            "{name}"
        );
    }
}

#[test]
fn curvature_and_graph_chain_through_artifacts_and_tsv() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    // A closed icosahedral mesh: the tetrahedron fixture has too few vertices for a quadric.
    let mesh = testdata("meshes/cube_quads.obj");
    let out = morphoseg(&[
        "curvature",
        mesh.to_str().unwrap(),
        "-o",
        &path("c.art"),
        "--export-tsv",
        &path("c.tsv"),
        "--json",
    ]);
    succeeded(&out);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["counts"]["vertices"], 8);
    assert_eq!(summary["method"], "rusinkiewicz");
    let tsv = std::fs::read_to_string(path("c.tsv")).unwrap();
    let lines: Vec<&str> = tsv.lines().collect();
    assert!(lines[0].starts_with("kmax\tkmin\t"));
    assert_eq!(lines.len(), 1 + 8);
    for row in &lines[1..] {
        let values: Vec<f64> = row.split('\t').map(|v| v.parse().unwrap()).collect();
        assert_eq!(values.len(), 11);
        assert!(
            values[0] >= values[1] && values[0] > 0.0,
            "convex cube corner: {row}"
        );
    }

    // The graph stage from the artifact and from the mesh give the same edges and weights.
    let from_artifact = morphoseg(&[
        "graph",
        &path("c.art"),
        "--map",
        "d",
        "--export-tsv",
        &path("a.tsv"),
    ]);
    succeeded(&from_artifact);
    let from_mesh = morphoseg(&[
        "graph",
        mesh.to_str().unwrap(),
        "--map",
        "d",
        "--export-tsv",
        &path("m.tsv"),
        "-o",
        &path("g.art"),
    ]);
    assert!(from_mesh.status.success());
    let edges = std::fs::read_to_string(path("a.tsv")).unwrap();
    assert_eq!(edges, std::fs::read_to_string(path("m.tsv")).unwrap());
    let rows: Vec<&str> = edges.lines().filter(|l| !l.starts_with('#')).collect();
    // 12 triangles, 18 interior edges.
    assert_eq!(rows.len(), 18);
    assert!(rows.iter().all(|r| r.split('\t').count() == 3));

    // A curvature artifact already has a method; asking for another is refused.
    let refused = morphoseg(&["graph", &path("c.art"), "--method", "quadric"]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("already holds curvature"));
    // An unknown map is a bad value: one line that lists the maps, exit 1.
    let usage = morphoseg(&["graph", mesh.to_str().unwrap(), "--map", "x"]);
    assert_eq!(usage.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&usage.stderr);
    assert!(
        stderr.contains("hinv") && stderr.trim_end().lines().count() == 1,
        "{stderr}"
    );
    // The mesh travels with the graph artifact: its curvature is the mesh's.
    let again = morphoseg(&["curvature", &path("g.art"), "--export-tsv", &path("g.tsv")]);
    succeeded(&again);
    assert_eq!(std::fs::read_to_string(path("g.tsv")).unwrap(), tsv);
}

#[test]
fn graph_of_a_nonmanifold_mesh_fails_naming_the_edge() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("fin.obj");
    // Three triangles on the edge 1–2.
    std::fs::write(
        &mesh,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3\nf 2 3 4\nf 2 3 5\n",
    )
    .unwrap();
    let out = morphoseg(&["graph", mesh.to_str().unwrap(), "--repair", "none"]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("fin.obj") && stderr.contains("non-manifold") && stderr.contains("repair"),
        "{stderr}"
    );
    // By default the mesh is repaired first (the fin is cut off into its own sheet).
    let out = morphoseg(&["graph", mesh.to_str().unwrap(), "--json"]);
    succeeded(&out);
}

#[test]
fn tree_and_watershed_give_exactly_the_requested_regions() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    // A bumpy closed surface with many curvature minima: the sample torus, jittered.
    let mesh = dir.path().join("torus.obj");
    let torus = morphoseg_core_torus_obj();
    std::fs::write(&mesh, torus).unwrap();
    let graph = morphoseg(&[
        "graph",
        mesh.to_str().unwrap(),
        "-o",
        &path("g.art"),
        "--map",
        "d",
    ]);
    succeeded(&graph);
    let all = morphoseg(&[
        "watershed",
        &path("g.art"),
        "--regions",
        "all",
        "-o",
        &path("all.art"),
        "--json",
    ]);
    succeeded(&all);
    let all: serde_json::Value = serde_json::from_slice(&all.stdout).unwrap();
    let minima = all["counts"]["regions"].as_u64().unwrap();
    assert!(minima > 4, "{all}");
    assert_eq!(all["counts"]["minima_before_filtering"], minima);
    for attribute in ["area", "depth", "volume"] {
        let tree = morphoseg(&[
            "tree",
            &path("g.art"),
            "--attribute",
            attribute,
            "-o",
            &path("t.art"),
            "--json",
        ]);
        succeeded(&tree);
        let summary: serde_json::Value = serde_json::from_slice(&tree.stdout).unwrap();
        assert_eq!(summary["counts"]["minima"], minima);
        let cut = morphoseg(&[
            "watershed",
            &path("t.art"),
            "--regions",
            "4",
            "--export-seg",
            &path("s.seg"),
            "--json",
        ]);
        assert!(cut.status.success());
        let summary: serde_json::Value = serde_json::from_slice(&cut.stdout).unwrap();
        assert_eq!(summary["counts"]["regions"], 4, "{attribute}");
        assert_eq!(summary["counts"]["minima_before_filtering"], minima);
        let labels: Vec<u32> = std::fs::read_to_string(path("s.seg"))
            .unwrap()
            .lines()
            .map(|l| l.parse().unwrap())
            .collect();
        assert_eq!(
            labels.len() as u64,
            all["counts"]["faces"].as_u64().unwrap()
        );
        assert_eq!(labels[0], 0);
        assert_eq!(*labels.iter().max().unwrap(), 3);
    }
    // More regions than minima: all of them, with a warning.
    let many = morphoseg(&[
        "watershed",
        &path("t.art"),
        "--regions",
        "100000",
        "--export-seg",
        &path("s.seg"),
    ]);
    assert!(many.status.success());
    assert!(String::from_utf8_lossy(&many.stderr).contains("only"));
    // The tree's attribute is fixed in the artifact.
    let refused = morphoseg(&[
        "watershed",
        &path("t.art"),
        "--attribute",
        "area",
        "--export-seg",
        &path("s.seg"),
    ]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("already holds tree"));
}

#[test]
fn stage_by_stage_equals_the_whole_pipeline() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let mesh = dir.path().join("torus.obj");
    std::fs::write(&mesh, morphoseg_core_torus_obj()).unwrap();
    let whole = morphoseg(&[
        "segment",
        mesh.to_str().unwrap(),
        "--regions",
        "4",
        "--seg",
        &path("whole.seg"),
    ]);
    succeeded(&whole);
    let graph = morphoseg(&["graph", mesh.to_str().unwrap(), "-o", &path("d.art")]);
    succeeded(&graph);
    let tree = morphoseg(&["tree", &path("d.art"), "-o", &path("t.art")]);
    succeeded(&tree);
    let cut = morphoseg(&[
        "watershed",
        &path("t.art"),
        "--regions",
        "4",
        "--export-seg",
        &path("parts.seg"),
    ]);
    succeeded(&cut);
    assert_eq!(
        std::fs::read(path("parts.seg")).unwrap(),
        std::fs::read(path("whole.seg")).unwrap()
    );
}

/// A small torus as OBJ text (a closed surface whose curvature map has several minima).
fn morphoseg_core_torus_obj() -> String {
    use std::fmt::Write;
    let (rings, sides) = (24u32, 12u32);
    let mut text = String::new();
    for i in 0..rings {
        for j in 0..sides {
            let u = std::f64::consts::TAU * f64::from(i) / f64::from(rings);
            let v = std::f64::consts::TAU * f64::from(j) / f64::from(sides);
            // A wavy tube radius gives minima of curvature along the ring.
            let r = 0.4 + 0.08 * (3.0 * u).sin();
            let rho = 1.0 + r * v.cos();
            writeln!(
                text,
                "v {} {} {}",
                rho * u.cos(),
                rho * u.sin(),
                r * v.sin()
            )
            .unwrap();
        }
    }
    for i in 0..rings {
        for j in 0..sides {
            let a = i * sides + j + 1;
            let b = i * sides + (j + 1) % sides + 1;
            let c = ((i + 1) % rings) * sides + j + 1;
            let d = ((i + 1) % rings) * sides + (j + 1) % sides + 1;
            writeln!(text, "f {a} {b} {d}\nf {a} {d} {c}").unwrap();
        }
    }
    text
}

#[test]
fn graph_watershed_on_an_edge_list() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    // Two components: a path 0–1–2–3 with minima at both ends, and the edge 4–5.
    std::fs::write(
        path("e.tsv"),
        "# u v w\n0 1 0\n1 2 5 # ridge\n2 3 1\n\n4\t5 2\n",
    )
    .unwrap();
    let (edges, labels, report) = (path("e.tsv"), path("l.txt"), path("r.json"));
    let run = |extra: &[&str]| {
        let mut args = vec![
            "graph-watershed",
            &edges,
            "--labels",
            &labels,
            "--report",
            &report,
        ];
        args.extend_from_slice(extra);
        morphoseg(&args)
    };
    let out = run(&[]);
    succeeded(&out);
    assert_eq!(
        std::fs::read_to_string(path("l.txt")).unwrap(),
        "0\n0\n1\n1\n2\n2\n"
    );
    let report: serde_json::Value = read_json(path("r.json"));
    assert_eq!(report["counts"]["regions"], 3);
    for stage in ["read", "tree", "watershed", "write", "total"] {
        assert!(
            report["timings_ms"][stage].as_f64().unwrap() >= 0.0,
            "{stage}"
        );
    }
    // One region asked, two components: one per component, with a warning.
    let out = run(&["--regions", "1", "--attribute", "depth"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("connected components"));
    assert_eq!(
        std::fs::read_to_string(path("l.txt")).unwrap(),
        "0\n0\n0\n0\n1\n1\n"
    );
    // An isolated vertex (--vertices 7) is a region of its own.
    let out = run(&["--vertices", "7"]);
    assert!(out.status.success());
    assert!(
        std::fs::read_to_string(path("l.txt"))
            .unwrap()
            .ends_with("2\n2\n3\n")
    );

    for (text, needle) in [
        ("0 1 1\n0 1\n", "line 2"),
        ("0 1 1\n1 9 1\n", "line 2: vertex 9"),
        ("0 1 nan\n", "line 1: weight NaN"),
        ("0 1 inf\n", "line 1: weight inf"),
        ("2 2 1\n", "line 1: self-loop"),
        ("", "no edges"),
    ] {
        std::fs::write(path("e.tsv"), text).unwrap();
        let out = run(if text.contains('9') {
            &["--vertices", "5"]
        } else {
            &[]
        });
        assert_eq!(out.status.code(), Some(1), "{text:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("e.tsv") && stderr.contains(needle),
            "{text:?}: {stderr}"
        );
    }
}

#[test]
fn segment_writes_every_output_and_caches_its_stages() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let mesh = dir.path().join("torus.obj");
    std::fs::write(&mesh, morphoseg_core_torus_obj()).unwrap();
    let mesh = mesh.to_str().unwrap().to_owned();
    let segment = |extra: &[&str]| {
        let mut args = vec!["segment", mesh.as_str(), "--regions", "3"];
        args.extend_from_slice(extra);
        morphoseg(&args)
    };
    let out = segment(&[
        "-o",
        &path("out.ply"),
        "--seg",
        &path("out.seg"),
        "--report",
        &path("r.json"),
        "--png",
        &path("out.png"),
        "--size",
        "400x120",
        "--work",
        &path("work"),
    ]);
    succeeded(&out);
    let report: serde_json::Value = read_json(path("r.json"));
    assert_eq!(report["counts"]["regions"], 3);
    assert_eq!(report["region_stats"].as_array().unwrap().len(), 3);
    // Every stage computed but two, not needed and so not computed: the thickness (off by
    // default) and the watershed cut, whose parameters alone the parts row reads.
    assert_eq!(
        report["cached_stages"],
        serde_json::json!(["thickness", "watershed"])
    );
    assert_eq!(report["stages"]["watershed"]["status"], "unused");
    assert_eq!(report["stages"]["parts"]["status"], "computed");
    for stage in [
        "load",
        "curvature",
        "graph",
        "tree",
        "watershed",
        "write",
        "total",
    ] {
        assert!(report["timings_ms"][stage].is_number(), "{stage}");
    }
    let faces: u64 = report["counts"]["faces"].as_u64().unwrap();
    let total: u64 = report["region_stats"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["faces"].as_u64().unwrap())
        .sum();
    assert_eq!(total, faces);
    let seg = std::fs::read_to_string(path("out.seg")).unwrap();
    assert_eq!(seg.lines().count() as u64, faces);
    // The PLY carries the labels, and reads back with the same face count.
    let info = info_json(&dir.path().join("out.ply"));
    assert_eq!(info["faces"].as_u64().unwrap(), faces);
    assert!(
        std::fs::read(path("out.png"))
            .unwrap()
            .starts_with(b"\x89PNG")
    );

    // Same parameters: everything from the cache, same labels.
    let again = segment(&[
        "--seg",
        &path("again.seg"),
        "--report",
        &path("r2.json"),
        "--work",
        &path("work"),
    ]);
    assert!(again.status.success());
    let report: serde_json::Value = read_json(path("r2.json"));
    assert_eq!(
        report["cached_stages"],
        serde_json::json!([
            "load",
            "repair",
            "curvature",
            "graph",
            "thickness",
            "tree",
            "watershed",
            "parts"
        ])
    );
    // The outputs need the parts row's segmentation alone: read from the cache, the cut it
    // was merged from is not read at all.
    assert_eq!(report["stages"]["parts"]["status"], "cached");
    assert_eq!(report["stages"]["watershed"]["status"], "unused");
    assert_eq!(std::fs::read_to_string(path("again.seg")).unwrap(), seg);
}

#[test]
fn a_new_region_count_or_contrast_reuses_what_it_can() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let mesh = path("torus.obj");
    std::fs::write(&mesh, morphoseg_core_torus_obj()).unwrap();
    // With the thickness contrast (off by default), so the thickness stage is cached too.
    succeeded(&morphoseg(&[
        "segment",
        &mesh,
        "--regions",
        "3",
        "--merge-thickness",
        "2",
        "--report",
        &path("r0.json"),
        "--work",
        &path("work"),
    ]));
    // The work directory keeps what re-runs read, not the curvature field or the graph, and
    // the report says how much it holds.
    let files: Vec<(String, u64)> = std::fs::read_dir(path("work"))
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                e.metadata().unwrap().len(),
            )
        })
        .collect();
    let stems: Vec<&str> = files
        .iter()
        .filter_map(|(n, _)| n.rsplit('.').nth(1))
        .collect();
    for stem in ["mesh", "repair", "hier", "parts", "sdf"] {
        assert!(stems.contains(&stem), "{files:?}");
    }
    // Nor the watershed cut, which the parts row does not read.
    assert!(
        !stems.contains(&"graph") && !stems.contains(&"curv") && !stems.contains(&"seg"),
        "{files:?}"
    );
    let report: serde_json::Value = read_json(path("r0.json"));
    assert_eq!(report["work"]["files"], files.len());
    assert_eq!(
        report["work"]["bytes"],
        files.iter().map(|(_, b)| b).sum::<u64>()
    );
    // Another region count.
    let fewer = morphoseg(&[
        "segment",
        &mesh,
        "--regions",
        "2",
        "--merge-thickness",
        "2",
        "--report",
        &path("r3.json"),
        "--work",
        &path("work"),
    ]);
    assert!(fewer.status.success());
    let report: serde_json::Value = read_json(path("r3.json"));
    // The tree and its ranked minima do not depend on the count: only the parts row runs
    // again (its one cut, at twice the count, and the merge); the watershed row's own cut is
    // not run at all.
    assert_eq!(
        report["cached_stages"],
        serde_json::json!([
            "load",
            "repair",
            "curvature",
            "graph",
            "thickness",
            "tree",
            "watershed"
        ])
    );
    assert_eq!(
        report["stages"]["parts"],
        serde_json::json!({"status": "computed", "reason": "changed", "ms": report["stages"]["parts"]["ms"]})
    );
    assert_eq!(report["counts"]["regions"], 2);
    // Another contrast weight: the thickness is reused, the tree recomputed (from the curvature
    // and the graph, which a work directory does not keep); other rays: the thickness too.
    let rerun = |extra: &[&str], report: &str| {
        let mut args = vec!["segment", &mesh, "--report", report, "--work"];
        let work = path("work");
        args.push(&work);
        args.extend_from_slice(extra);
        succeeded(&morphoseg(&args));
        read_json(report)
    };
    let report = rerun(&["--merge-thickness", "1"], &path("r4.json"));
    assert_eq!(report["stages"]["thickness"]["status"], "cached");
    assert_eq!(report["stages"]["tree"]["reason"], "changed");
    assert_eq!(report["stages"]["graph"]["reason"], "not_kept");
    let report = rerun(
        &["--merge-thickness", "1", "--sdf-rays", "8"],
        &path("r5.json"),
    );
    assert_eq!(report["stages"]["load"]["status"], "cached");
    assert_eq!(report["stages"]["thickness"]["reason"], "changed");
    assert_eq!(report["stages"]["tree"]["reason"], "changed");
    // Without the contrast the thickness stage is off: not computed, not read.
    let report = rerun(&["--merge-thickness", "0"], &path("r6.json"));
    assert_eq!(report["stages"]["thickness"]["status"], "unused");
}

#[test]
fn segment_output_is_byte_identical_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = dir.path().join("torus.obj");
    std::fs::write(&mesh, morphoseg_core_torus_obj()).unwrap();
    segment_on_one_and_two_threads(&mesh, &[]);
}

#[test]
fn a_scattered_mesh_is_written_in_file_order_whatever_the_thread_count() {
    // The load renumbers a mesh this scattered (its vertices in first-use order) and the
    // curvature computes it on a copy in locality order; the outputs are the file's own
    // vertices and faces, in the file's order.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sphere.ply");
    let sphere = morphoseg_test_support::shapes::benchmark_icosphere(6);
    assert!(morphoseg_mesh::locality::is_scattered(&sphere));
    morphoseg_io::write_mesh(&path, &sphere, &morphoseg_io::WriteOptions::default()).unwrap();
    let (ply, seg) = segment_on_one_and_two_threads(&path, &["--regions", "5"]);
    assert_eq!(morphoseg_io::read_mesh(&ply).unwrap().mesh, sphere);
    let labels = std::fs::read_to_string(seg).unwrap();
    assert_eq!(labels.lines().count(), sphere.faces.len());
}

#[test]
fn a_scattered_mesh_renumbered_by_the_load_is_shown_in_file_order() {
    // The stages run on the sphere with its vertices renumbered (`MeshArtifact::
    // renumbered_for_locality`); the curvature's rows and the meshes `repair` and `convert`
    // write are the file's vertices, in the file's order.
    let dir = tempfile::tempdir().unwrap();
    let sphere = morphoseg_test_support::shapes::benchmark_icosphere(6);
    let order = morphoseg_mesh::locality::LocalityOrder::of(&sphere);
    let local = order.apply(&sphere);
    assert!(morphoseg_mesh::locality::is_scattered(&sphere));
    assert!(!morphoseg_mesh::locality::is_scattered(&local));
    let rows = |mesh: &morphoseg_mesh::Mesh, name: &str| -> Vec<Vec<f64>> {
        let (path, tsv) = (
            dir.path().join(name),
            dir.path().join(format!("{name}.tsv")),
        );
        morphoseg_io::write_mesh(&path, mesh, &morphoseg_io::WriteOptions::default()).unwrap();
        let args = ["curvature", path.to_str().unwrap(), "--export-tsv"];
        succeeded(&morphoseg(&[&args[..], &[tsv.to_str().unwrap()]].concat()));
        let text = std::fs::read_to_string(tsv).unwrap();
        let row = |line: &str| line.split('\t').map(|x| x.parse().unwrap()).collect();
        text.lines().skip(1).map(row).collect()
    };
    let (scattered, in_order) = (rows(&sphere, "scattered.ply"), rows(&local, "local.ply"));
    assert_eq!(scattered.len(), sphere.positions.len());
    for (v, row) in scattered.iter().enumerate() {
        // The same vertex in the other file: the same curvatures and normal, up to the order
        // of the sums (a sphere's principal directions are any two: not compared).
        let same = &in_order[order.new_vertex[v] as usize];
        for k in [0, 1, 8, 9, 10] {
            let (a, b) = (row[k], same[k]);
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                "vertex {v}: {row:?} {same:?}"
            );
        }
    }
    let input = dir.path().join("scattered.ply");
    for command in ["repair", "convert"] {
        let output = dir.path().join(format!("{command}.ply"));
        let (from, to) = (input.to_str().unwrap(), output.to_str().unwrap());
        let args = match command {
            "repair" => vec![command, from, "-o", to],
            _ => vec![command, from, to],
        };
        succeeded(&morphoseg(&args));
        assert_eq!(
            morphoseg_io::read_mesh(&output).unwrap().mesh,
            sphere,
            "{command}"
        );
    }
}

/// Runs `segment MESH EXTRA... -o .ply --seg .seg` on one thread and on two, beside `mesh`,
/// asserts the outputs are byte-identical and returns the one-thread run's paths.
fn segment_on_one_and_two_threads(
    mesh: &Path,
    extra: &[&str],
) -> (std::path::PathBuf, std::path::PathBuf) {
    let out = |threads: &str, ext: &str| mesh.with_extension(format!("t{threads}.{ext}"));
    for threads in ["1", "2"] {
        let (ply, seg) = (out(threads, "ply"), out(threads, "seg"));
        let mut args = vec!["--threads", threads, "segment", mesh.to_str().unwrap()];
        args.extend_from_slice(extra);
        args.extend(["-o", ply.to_str().unwrap(), "--seg", seg.to_str().unwrap()]);
        succeeded(&morphoseg(&args));
    }
    for ext in ["ply", "seg"] {
        assert_eq!(
            std::fs::read(out("1", ext)).unwrap(),
            std::fs::read(out("2", ext)).unwrap(),
            "{ext}"
        );
    }
    (out("1", "ply"), out("1", "seg"))
}

#[test]
fn segment_refuses_nonmanifold_and_handles_components_and_boundaries() {
    let dir = tempfile::tempdir().unwrap();
    let fin = dir.path().join("fin.obj");
    std::fs::write(
        &fin,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3\nf 2 3 4\nf 2 3 5\n",
    )
    .unwrap();
    let seg = dir.path().join("x.seg");
    let out = morphoseg(&[
        "segment",
        fin.to_str().unwrap(),
        "--seg",
        seg.to_str().unwrap(),
        "--repair",
        "none",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("non-manifold"));
    // Repaired by default: one label per input face, and the report says what ran.
    let report = dir.path().join("x.json");
    let out = morphoseg(&[
        "segment",
        fin.to_str().unwrap(),
        "--seg",
        seg.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    succeeded(&out);
    assert_eq!(std::fs::read_to_string(&seg).unwrap().lines().count(), 3);
    let report = read_json(&report);
    assert_eq!(report["repair"]["method"], "voxel", "{report}");
    assert!(
        report["repair"]["reason"]
            .as_str()
            .unwrap()
            .contains("split"),
        "{report}"
    );
    // Two disjoint open strips and one region asked: one region per component, with a warning.
    let two = dir.path().join("two.obj");
    std::fs::write(
        &two,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\nv 6 1 0\nf 1 2 3\nf 2 4 3\nf 5 6 7\nf 6 8 7\n",
    )
    .unwrap();
    let seg = dir.path().join("two.seg");
    let out = morphoseg(&[
        "segment",
        two.to_str().unwrap(),
        "--regions",
        "1",
        "--seg",
        seg.to_str().unwrap(),
    ]);
    succeeded(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("connected components"));
    assert_eq!(std::fs::read_to_string(&seg).unwrap(), "0\n0\n1\n1\n");
}

#[test]
fn eval_and_render_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let mesh = dir.path().join("torus.obj");
    std::fs::write(&mesh, morphoseg_core_torus_obj()).unwrap();
    let mesh = mesh.to_str().unwrap().to_owned();
    assert!(
        morphoseg(&["segment", &mesh, "--regions", "3", "--seg", &path("a.seg")])
            .status
            .success()
    );
    assert!(
        morphoseg(&["segment", &mesh, "--regions", "2", "--seg", &path("b.seg")])
            .status
            .success()
    );
    let out = morphoseg(&[
        "eval",
        "--mesh",
        &mesh,
        "--seg",
        &path("a.seg"),
        "--truth",
        &path("a.seg"),
        &path("b.seg"),
        "--json",
    ]);
    succeeded(&out);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["truths"][0]["metrics"]["rand_index"], 0.0);
    assert!(
        report["truths"][1]["metrics"]["rand_index"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    let out = morphoseg(&[
        "render",
        &mesh,
        "--seg",
        &path("a.seg"),
        "-o",
        &path("p.png"),
        "--size",
        "300x100",
        "--views",
        "3",
    ]);
    succeeded(&out);
    let png = std::fs::read(path("p.png")).unwrap();
    // IHDR: width and height, big endian, at bytes 16..24.
    assert_eq!(&png[16..24], &[0, 0, 1, 44, 0, 0, 0, 100]);
    let bad = morphoseg(&["render", &mesh, "-o", &path("p.jpg")]);
    assert_eq!(bad.status.code(), Some(1));
    let short = std::fs::write(path("short.seg"), "0\n1\n")
        .map(|()| {
            morphoseg(&[
                "eval",
                "--mesh",
                &mesh,
                "--seg",
                &path("short.seg"),
                "--truth",
                &path("a.seg"),
            ])
        })
        .unwrap();
    assert_eq!(short.status.code(), Some(1));
}

#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn psb_scores_a_benchmark_folder() {
    let psb = shared("psb/data");
    // Two models of the subset in a folder of the benchmark's layout.
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("off")).unwrap();
    std::fs::create_dir_all(dir.path().join("seg/Benchmark")).unwrap();
    for model in ["125", "353"] {
        std::fs::copy(
            psb.join(format!("off/{model}.off")),
            dir.path().join(format!("off/{model}.off")),
        )
        .unwrap();
        let target = dir.path().join(format!("seg/Benchmark/{model}"));
        std::fs::create_dir_all(&target).unwrap();
        for entry in std::fs::read_dir(psb.join(format!("seg/Benchmark/{model}"))).unwrap() {
            let entry = entry.unwrap();
            std::fs::copy(entry.path(), target.join(entry.file_name())).unwrap();
        }
    }
    let out = morphoseg(&["psb", "--data", dir.path().to_str().unwrap(), "--json"]);
    succeeded(&out);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["models"], 2);
    let ours = summary["overall"]["ours"]["rand_index"].as_f64().unwrap();
    let none = summary["overall"]["none"]["rand_index"].as_f64().unwrap();
    assert!(ours < none, "{ours} vs None {none}");
    // The ByModel k recomputed from the human files equals the benchmark's nSeg-ByModel.txt.
    let k_file = std::fs::read_to_string(psb.join("../parameters/nSeg-ByModel.txt")).unwrap();
    let k_of = |model: usize| {
        k_file
            .split_whitespace()
            .nth(model - 1)
            .unwrap()
            .parse::<u64>()
            .unwrap()
    };
    for row in summary["per_model"].as_array().unwrap() {
        let model = row["model"].as_u64().unwrap() as usize;
        assert_eq!(row["k"].as_u64().unwrap(), k_of(model), "model {model}");
        assert_eq!(row["regions"], row["k"]);
    }
}

#[test]
fn run_executes_a_declared_pipeline_over_many_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = dir.path().join("meshes");
    std::fs::create_dir_all(&meshes).unwrap();
    for name in ["a", "b", "c"] {
        std::fs::write(
            meshes.join(format!("{name}.obj")),
            morphoseg_core_torus_obj(),
        )
        .unwrap();
    }
    // One broken mesh: the others still run, the summary lists it, the exit code is 1.
    std::fs::write(meshes.join("broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let pipeline = dir.path().join("pipeline.toml");
    std::fs::write(
        &pipeline,
        "meshes = [\"meshes/*.obj\"]\nwork = \"work\"\nformats = [\"seg\", \"json\"]\n\n[segment]\nregions = 3\n",
    )
    .unwrap();
    let out = morphoseg(&["run", pipeline.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (summary["meshes"].as_u64(), summary["succeeded"].as_u64()),
        (Some(4), Some(3))
    );
    assert!(
        summary["failed"][0][0]
            .as_str()
            .unwrap()
            .ends_with("broken.obj")
    );
    for name in ["a", "b", "c"] {
        let seg = std::fs::read_to_string(dir.path().join(format!("out/{name}.seg"))).unwrap();
        assert_eq!(seg.lines().count(), 576);
        assert!(dir.path().join(format!("out/{name}.json")).is_file());
    }
    // Unknown keys are errors that name the line.
    std::fs::write(
        &pipeline,
        "meshes = [\"meshes/a.obj\"]\nformat = [\"seg\"]\n",
    )
    .unwrap();
    let out = morphoseg(&["run", pipeline.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("line 2"));
}

/// Issue 9: a polygon file gives one label per polygon on every path, stage by stage too.
#[test]
fn per_face_outputs_are_per_input_polygon_on_every_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let cube = testdata("meshes/cube_quads.obj");
    let cube = cube.to_str().unwrap();
    succeeded(&morphoseg(&["graph", cube, "-o", &path("g.art")]));
    succeeded(&morphoseg(&["tree", &path("g.art"), "-o", &path("t.art")]));
    succeeded(&morphoseg(&[
        "watershed",
        &path("t.art"),
        "--regions",
        "2",
        "--export-seg",
        &path("q.seg"),
        "-o",
        &path("s.art"),
    ]));
    let staged = std::fs::read_to_string(path("q.seg")).unwrap();
    assert_eq!(staged.lines().count(), 6, "{staged}");
    succeeded(&morphoseg(&[
        "segment",
        cube,
        "--regions",
        "2",
        "--seg",
        &path("whole.seg"),
        "--report",
        &path("r.json"),
    ]));
    assert_eq!(std::fs::read_to_string(path("whole.seg")).unwrap(), staged);
    let report = read_json(path("r.json"));
    assert_eq!(report["counts"]["faces"], 6);
    let faces: u64 = report["region_stats"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["faces"].as_u64().unwrap())
        .sum();
    assert_eq!(faces, 6);
    // The segmentation artifact carries its mesh: eval and render read the same labels.
    let evaluated = morphoseg(&[
        "eval",
        "--mesh",
        cube,
        "--seg",
        &path("q.seg"),
        "--truth",
        &path("whole.seg"),
        "--json",
    ]);
    succeeded(&evaluated);
    let evaluated: serde_json::Value = serde_json::from_slice(&evaluated.stdout).unwrap();
    assert_eq!(evaluated["mean"]["rand_index"], 0.0);
    succeeded(&morphoseg(&[
        "render",
        cube,
        "--seg",
        &path("q.seg"),
        "-o",
        &path("q.png"),
        "--size",
        "80x40",
    ]));
    // Per-triangle labels (12) are not labels of this file.
    let twelve = "0\n".repeat(12);
    std::fs::write(path("twelve.seg"), twelve).unwrap();
    let refused = morphoseg(&[
        "render",
        cube,
        "--seg",
        &path("twelve.seg"),
        "-o",
        &path("x.png"),
    ]);
    assert_eq!(refused.status.code(), Some(1));
}

/// `segment` of the bundled torus in `dir` with a work directory there (`dir/work`), writing
/// `dir/SEG` and `dir/REPORT`, with `extra` options.
fn segment_torus_with_work(dir: &Path, seg: &str, report: &str, extra: &[&str]) -> Output {
    let mesh = dir.join("torus.obj");
    if !mesh.exists() {
        std::fs::write(&mesh, morphoseg_core_torus_obj()).unwrap();
    }
    let path = |name: &str| dir.join(name).to_str().unwrap().to_owned();
    let (mesh, seg, report, work) = (path("torus.obj"), path(seg), path(report), path("work"));
    let mut args = vec!["segment", mesh.as_str()];
    args.extend_from_slice(extra);
    args.extend(["--seg", &seg, "--report", &report, "--work", &work]);
    morphoseg(&args)
}

/// The file of `dir/work` whose name ends with `suffix` (one stage's cached artifact).
fn cached_file(dir: &Path, suffix: &str) -> std::path::PathBuf {
    std::fs::read_dir(dir.join("work"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().ends_with(suffix))
        .unwrap()
}

#[test]
fn a_damaged_cache_artifact_is_recomputed_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let segment = |seg: &str, report: &str| {
        segment_torus_with_work(dir.path(), seg, report, &["--regions", "3"])
    };
    succeeded(&segment("a.seg", "a.json"));
    let graph = cached_file(dir.path(), ".hier.art");
    let mut bytes = std::fs::read(&graph).unwrap();
    let last = bytes.len() - 3;
    bytes[last] ^= 0x55;
    std::fs::write(&graph, bytes).unwrap();
    // The labels come from the cached segmentation; the report needs the hierarchy, which is
    // damaged: recomputed, with a warning naming the file.
    let out = segment("b.seg", "b.json");
    succeeded(&out);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("checksum") && stderr.contains("recomputed"),
        "{stderr}"
    );
    let report = read_json(path("b.json"));
    assert_eq!(report["stages"]["tree"]["status"], "computed");
    assert_eq!(report["stages"]["tree"]["reason"], "damaged");
    assert_eq!(
        std::fs::read(path("a.seg")).unwrap(),
        std::fs::read(path("b.seg")).unwrap()
    );
}

#[test]
fn a_cache_artifact_of_an_older_build_is_recomputed_without_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let segment = |seg: &str, report: &str| segment_torus_with_work(dir.path(), seg, report, &[]);
    succeeded(&segment("a.seg", "a.json"));
    let cached = cached_file(dir.path(), ".mesh.art");
    // The loaded mesh as a build before the vertex order wrote it: section kind 1.
    let mut bytes = std::fs::read(&cached).unwrap();
    let kind = morphoseg_artifact::HEADER_LEN;
    bytes[kind..kind + 4].copy_from_slice(&1u32.to_le_bytes());
    std::fs::write(&cached, bytes).unwrap();
    let out = segment("b.seg", "b.json");
    succeeded(&out);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = read_json(path("b.json"));
    assert_eq!(report["stages"]["load"]["status"], "computed");
    assert_eq!(report["stages"]["load"]["reason"], "changed");
    assert_eq!(
        std::fs::read(path("a.seg")).unwrap(),
        std::fs::read(path("b.seg")).unwrap()
    );
}

/// Issue 10: `morphoseg repair` writes a manifold, its face map and a report, and its artifact
/// carries the map back to the input's faces into `segment`.
#[test]
fn repair_writes_a_manifold_a_face_map_and_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    // A fin (three faces on one edge) and a flipped face.
    std::fs::write(
        path("fin.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3\nf 2 3 4\nf 2 3 5\nf 1 4 2\n",
    )
    .unwrap();
    let out = morphoseg(&[
        "repair",
        &path("fin.obj"),
        "--method",
        "local",
        "-o",
        &path("fixed.ply"),
        "--face-map",
        &path("map.txt"),
        "--report",
        &path("r.json"),
    ]);
    succeeded(&out);
    let report = read_json(path("r.json"));
    assert_eq!(report["repair"]["method"], "local");
    assert_eq!(report["before"]["nonmanifold_edges"], 1);
    assert_eq!(report["after"]["faces"], 4);
    for key in ["input_to_output", "output_to_input"] {
        let max = report["distances"][key]["max"].as_f64().unwrap();
        assert!(max < 1e-9, "{key}: nothing moved, {max}");
    }
    assert!(
        report["steps_ms"]["cut into sheets"].is_number(),
        "{report}"
    );
    assert_eq!(
        std::fs::read_to_string(path("map.txt")).unwrap(),
        "0\n1\n2\n3\n"
    );
    let fixed = info_json(Path::new(&path("fixed.ply")));
    assert_eq!(fixed["nonmanifold_edges"], 0);
    // Voxel, into an artifact that segment reads: labels come back per input face.
    succeeded(&morphoseg(&[
        "repair",
        &path("fin.obj"),
        "--method",
        "voxel",
        "--resolution",
        "32",
        "-o",
        &path("closed.art"),
        "--json",
    ]));
    let closed = info_json(Path::new(&path("closed.art")));
    assert_eq!(closed["closed"], true);
    assert_eq!(closed["manifold"], true);
    succeeded(&morphoseg(&[
        "segment",
        &path("closed.art"),
        "--seg",
        &path("s.seg"),
    ]));
    assert_eq!(
        std::fs::read_to_string(path("s.seg"))
            .unwrap()
            .lines()
            .count(),
        4
    );
}

#[test]
fn repair_refuses_what_it_cannot_repair() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    std::fs::write(path("nofaces.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\n").unwrap();
    std::fs::write(
        path("flat.obj"),
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 2\n",
    )
    .unwrap();
    for (file, needle) in [("nofaces.obj", "no faces"), ("flat.obj", "degenerate")] {
        let out = morphoseg(&["repair", &path(file), "-o", &path("out.ply")]);
        assert_eq!(out.status.code(), Some(1), "{file}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(file) && stderr.contains(needle), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(!Path::new(&path("out.ply")).exists(), "no partial output");
    }
    for resolution in ["0", "513", "4096"] {
        let out = morphoseg(&[
            "repair",
            &path("flat.obj"),
            "-o",
            &path("out.ply"),
            "--resolution",
            resolution,
        ]);
        assert_eq!(out.status.code(), Some(1), "{resolution}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("--resolution") && stderr.contains("1 to 512"),
            "{stderr}"
        );
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(!Path::new(&path("out.ply")).exists(), "no partial output");
    }
}

#[test]
fn the_quick_start_figure_comes_apart_into_its_four_parts() {
    // README's quick start: body, head and two thin arms, each joined to the body along a
    // concave crease (scripts/make-figure-mesh.py).
    let mesh_path = testdata("meshes/figure.obj");
    let dir = tempfile::tempdir().unwrap();
    let seg = dir.path().join("figure.seg");
    succeeded(&morphoseg(&[
        "segment",
        mesh_path.to_str().unwrap(),
        "--regions",
        "4",
        "--seg",
        seg.to_str().unwrap(),
    ]));
    let labels: Vec<u32> = std::fs::read_to_string(&seg)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    let mesh = morphoseg_io::read_mesh(&mesh_path).unwrap().mesh;
    // The part of each face, from where its centroid lies; faces within about 0.15 of a
    // crease may go either way.
    let part = |f: usize| {
        let t = mesh.triangle(f);
        let c: [f64; 3] = std::array::from_fn(|i| (t[0][i] + t[1][i] + t[2][i]) / 3.0);
        if c[0] > 1.1 {
            Some(0) // right arm
        } else if c[0] < -1.1 {
            Some(1) // left arm
        } else if c[2] > 1.05 {
            Some(2) // head (the crease circle is at z = 0.91)
        } else if c[0].abs() < 0.8 && c[2] < 0.75 {
            Some(3) // body
        } else {
            None
        }
    };
    let mut label_of_part = [None; 4];
    for (f, &label) in labels.iter().enumerate() {
        let Some(p) = part(f) else {
            continue;
        };
        let expected = *label_of_part[p].get_or_insert(label);
        assert_eq!(label, expected, "face {f} of part {p}");
    }
    let mut distinct: Vec<u32> = label_of_part.iter().map(|l| l.unwrap()).collect();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), 4, "{label_of_part:?}");
}

/// Issue 20 (case 3): `--seg /dev/stdout >> log` and `--report /dev/stderr 2>> err` append to
/// what the shell opened instead of replacing the file behind it.
#[cfg(unix)]
#[test]
fn standard_streams_by_name_append_to_redirected_files() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.txt");
    let err = dir.path().join("err.txt");
    std::fs::write(&log, "earlier\n").unwrap();
    std::fs::write(&err, "earlier\n").unwrap();
    let append = |path: &Path| std::fs::OpenOptions::new().append(true).open(path).unwrap();
    let mesh = testdata("meshes/figure.obj");
    let status = Command::new(env!("CARGO_BIN_EXE_morphoseg"))
        .args(["segment", mesh.to_str().unwrap(), "--seg", "/dev/stdout"])
        .args(["--report", "/dev/stderr"])
        .stdout(append(&log))
        .stderr(append(&err))
        .status()
        .unwrap();
    assert!(status.success());
    let log = std::fs::read_to_string(&log).unwrap();
    assert!(log.starts_with("earlier\n"), "{}", &log[..20]);
    assert_eq!(
        log.lines().count(),
        1 + 3360,
        "one label per face after the old line"
    );
    let err = std::fs::read_to_string(&err).unwrap();
    assert!(err.starts_with("earlier\n{"), "{}", &err[..20]);
    assert!(err.contains("\"command\": \"segment\""));
}

/// Issue 20 (case 19): `--seg -` with standard output closed fails with one line instead of
/// exiting 0 with the labels lost; `> /dev/null` still succeeds.
#[cfg(target_os = "linux")]
#[test]
fn a_closed_standard_output_is_an_error_and_dev_null_is_not() {
    let mesh = testdata("meshes/figure.obj");
    let run = |redirect: &str| {
        let script = format!(
            "exec '{}' segment '{}' --seg - {redirect}",
            env!("CARGO_BIN_EXE_morphoseg"),
            mesh.display()
        );
        Command::new("sh").args(["-c", &script]).output().unwrap()
    };
    let closed = run(">&-");
    let stderr = String::from_utf8_lossy(&closed.stderr);
    assert_eq!(closed.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("standard output is closed"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    let null = run("> /dev/null");
    assert!(
        null.status.success(),
        "{}",
        String::from_utf8_lossy(&null.stderr)
    );
}

/// Issue 20 (case 15): streams are read with a bound tied to what a mesh needs: `/dev/zero`
/// stops at its (binary STL) header, `yes |` at the bound on lines without mesh data; a mesh
/// through a pipe still reads.
#[cfg(target_os = "linux")]
#[test]
fn endless_streams_fail_early_and_a_mesh_through_a_pipe_reads() {
    let zero = morphoseg(&["info", "/dev/zero"]);
    let stderr = String::from_utf8_lossy(&zero.stderr);
    assert_eq!(zero.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("its STL header counts"), "{stderr}");
    let bin = env!("CARGO_BIN_EXE_morphoseg");
    let yes = Command::new("sh")
        .args(["-c", &format!("yes | '{bin}' info /dev/stdin")])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&yes.stderr);
    assert_eq!(yes.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("lines without mesh data"), "{stderr}");
    let mesh = testdata("meshes/figure.obj");
    let piped = Command::new("sh")
        .args([
            "-c",
            &format!("cat '{}' | '{bin}' info /dev/stdin", mesh.display()),
        ])
        .output()
        .unwrap();
    assert!(
        piped.status.success(),
        "{}",
        String::from_utf8_lossy(&piped.stderr)
    );
    assert!(String::from_utf8_lossy(&piped.stdout).contains("3360"));
}

/// Issue 20 (case 11): the figure with one unreferenced vertex far away (at 10³ or 10⁶)
/// segments exactly as the figure.
#[test]
fn a_stray_vertex_far_away_changes_no_label() {
    let dir = tempfile::tempdir().unwrap();
    let figure = std::fs::read_to_string(testdata("meshes/figure.obj")).unwrap();
    let labels = |text: &str, name: &str| {
        let mesh = dir.path().join(name);
        std::fs::write(&mesh, text).unwrap();
        let out = morphoseg(&["segment", mesh.to_str().unwrap(), "--seg", "-"]);
        succeeded(&out);
        out.stdout
    };
    let plain = labels(&figure, "figure.obj");
    for far in ["1000", "1000000"] {
        let stray = format!("{figure}\nv {far} 0 0\n");
        assert_eq!(labels(&stray, &format!("far{far}.obj")), plain, "{far}");
    }
}

/// Issue 20 (case 18): past a file size limit (`ulimit -f`) the command fails with one line
/// and leaves no temporary, instead of dying by SIGXFSZ.
#[cfg(unix)]
#[test]
fn a_file_size_limit_is_an_error_not_a_signal() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("big.ply");
    let script = format!(
        "ulimit -f 10; exec '{}' segment '{}' -o '{}'",
        env!("CARGO_BIN_EXE_morphoseg"),
        testdata("meshes/figure.obj").display(),
        out.display()
    );
    let run = Command::new("bash").args(["-c", &script]).output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("File too large"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Issue 21 (CAD parts): the 12-triangle cube gives its six faces with `--regions 6` and with
/// `--regions auto` (the sharp-crease term), and one region without that term.
#[test]
fn a_cube_is_cut_along_its_edges() {
    let dir = tempfile::tempdir().unwrap();
    let seg = dir.path().join("cube.seg");
    let seg = seg.to_str().unwrap();
    let cube = testdata("meshes/cube_quads.obj");
    let cube = cube.to_str().unwrap();
    let labels = |extra: &[&str]| {
        let mut args = vec!["segment", cube, "--seg", seg];
        args.extend_from_slice(extra);
        succeeded(&morphoseg(&args));
        std::fs::read_to_string(seg)
            .unwrap()
            .lines()
            .map(|l| l.parse::<u32>().unwrap())
            .collect::<Vec<u32>>()
    };
    for regions in ["6", "auto"] {
        // One label per input polygon: the file's six quads, each a side of the cube.
        let mut sides = labels(&["--regions", regions]);
        assert_eq!(sides.len(), 6);
        sides.sort_unstable();
        sides.dedup();
        assert_eq!(sides.len(), 6, "--regions {regions}: {sides:?}");
    }
    let without = labels(&["--regions", "6", "--sharp", "0"]);
    assert!(without.iter().all(|&l| l == without[0]), "{without:?}");
}

#[test]
fn vertex_colours_are_for_ply_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let figure = testdata("meshes/figure.obj");
    let ply = dir.path().join("figure.ply");
    succeeded(&morphoseg(&[
        "-q",
        "segment",
        figure.to_str().unwrap(),
        "--regions",
        "4",
        "-o",
        ply.to_str().unwrap(),
        "--vertex-colours",
    ]));
    let bytes = std::fs::read(&ply).unwrap();
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(600)]);
    let vertex_part =
        &header[header.find("element vertex").unwrap()..header.find("element face").unwrap()];
    assert!(vertex_part.contains("property uchar red"), "{header}");
    let obj = dir.path().join("figure.obj");
    let out = morphoseg(&[
        "segment",
        figure.to_str().unwrap(),
        "-o",
        obj.to_str().unwrap(),
        "--vertex-colours",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--vertex-colours is for PLY output"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!obj.exists());
}

#[test]
fn repair_says_what_it_wrote_with_or_without_a_report() {
    let dir = tempfile::tempdir().unwrap();
    let figure = testdata("meshes/figure.obj");
    let out_path = dir.path().join("r.ply");
    let report = dir.path().join("r.json");
    let args = [
        "repair",
        figure.to_str().unwrap(),
        "-o",
        out_path.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ];
    let out = morphoseg(&args);
    succeeded(&out);
    assert_eq!(
        String::from_utf8(out.stdout).unwrap(),
        format!(
            "{} → {}: none (none needed: already a clean 2-manifold), 3360 faces, a closed 2-manifold\n",
            figure.display(),
            out_path.display()
        )
    );
    assert_eq!(read_json(&report)["command"], "repair");
    let quiet = morphoseg(&[&["-q"], &args[..]].concat());
    succeeded(&quiet);
    assert!(quiet.stdout.is_empty());
}

#[test]
fn segment_says_what_it_wrote_and_keeps_stdout_clean_for_labels() {
    let dir = tempfile::tempdir().unwrap();
    let figure = testdata("meshes/figure.obj");
    let seg = dir.path().join("f.seg");
    let out = morphoseg(&[
        "segment",
        figure.to_str().unwrap(),
        "--regions",
        "4",
        "--seg",
        seg.to_str().unwrap(),
    ]);
    succeeded(&out);
    let line = String::from_utf8(out.stdout).unwrap();
    let expected = format!(
        "{}: 4 regions (3360 faces) → {} in ",
        figure.display(),
        seg.display()
    );
    assert!(
        line.starts_with(&expected) && line.ends_with(" s\n"),
        "{line}"
    );
    // Labels on standard output: the summary moves to standard error.
    let out = morphoseg(&[
        "segment",
        figure.to_str().unwrap(),
        "--regions",
        "4",
        "--seg",
        "-",
    ]);
    succeeded(&out);
    assert_eq!(out.stdout, std::fs::read(&seg).unwrap());
    assert!(
        String::from_utf8(out.stderr)
            .unwrap()
            .contains("4 regions (3360 faces) → -")
    );
}
