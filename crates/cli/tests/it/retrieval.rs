//! `index build|add|info`, `query` and `retrieval-eval` as a user runs them.

use std::path::{Path, PathBuf};

use morphoseg_io::{WriteOptions, write_mesh};
use morphoseg_mesh::Mesh;
use morphoseg_test_support::shapes;

use super::{morphoseg, shared, succeeded, testdata};

/// A few distinct closed meshes written into `dir`: two tori, a stretched sphere and the
/// bundled wavy torus.
fn meshes(dir: &Path) -> Vec<PathBuf> {
    let stretched = {
        let mut m = shapes::icosphere(3);
        for p in &mut m.positions {
            *p = [2.0 * p[0], p[1], 0.7 * p[2] + 0.3 * p[0] * p[0]];
        }
        m
    };
    let made: [(&str, Mesh); 3] = [
        ("fat_torus.off", shapes::torus(3.0, 1.2, 48, 24)),
        ("thin_torus.off", shapes::torus(3.0, 0.4, 48, 24)),
        ("egg.ply", stretched),
    ];
    let mut paths: Vec<PathBuf> = made
        .iter()
        .map(|(name, mesh)| {
            let path = dir.join(name);
            write_mesh(&path, mesh, &WriteOptions::default()).unwrap();
            path
        })
        .collect();
    paths.push(testdata("meshes/wavy_torus.obj"));
    paths
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn one_line_error(out: &std::process::Output, needle: &str) {
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains(needle), "{needle:?} not in {stderr}");
}

#[test]
fn an_index_finds_each_of_its_meshes_first_and_grows_with_add() {
    let dir = tempfile::tempdir().unwrap();
    let paths = meshes(dir.path());
    let index = dir.path().join("shapes.idx");
    let mut args = vec!["index", "build", "-o", s(&index), "--json"];
    args.extend(paths[..3].iter().map(|p| s(p)));
    let out = morphoseg(&args);
    succeeded(&out);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["counts"]["objects"], 3);
    assert_eq!(summary["command"], "index build");

    let add = morphoseg(&["index", "add", s(&index), s(&paths[3]), s(&paths[0])]);
    succeeded(&add);
    assert!(String::from_utf8_lossy(&add.stderr).contains("already in the index"));
    let info = morphoseg(&["index", "info", s(&index), "--json"]);
    succeeded(&info);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["objects"], 4);
    assert!(info["regions"].as_u64().unwrap() >= 4);
    assert_eq!(info["object_layout"]["egi"], 162);
    assert_eq!(info["object_layout"]["egi_level"], 2);
    // The text form reads as English: sizes in kB, bins by part name, no Rust debug text.
    let text = morphoseg(&["index", "info", s(&index)]);
    succeeded(&text);
    let text = String::from_utf8(text.stdout).unwrap();
    assert!(text.contains("\nobject bins   cords-alpha 16, "), "{text}");
    assert!(text.contains(" kB in all: "), "{text}");
    assert!(!text.contains('{'), "{text}");
    // Indexes segment without the thickness contrast and the sharp-crease term unless asked
    // (index build --help).
    assert_eq!(info["pipeline"]["merge_thickness"], 0.0);
    assert_eq!(info["pipeline"]["sharp"], 0.0);

    let mut args = vec!["query", s(&index), "--json", "-k", "4"];
    args.extend(paths.iter().map(|p| s(p)));
    let out = morphoseg(&args);
    succeeded(&out);
    let results: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let results = results.as_array().unwrap();
    assert_eq!(results.len(), 4);
    for (query, path) in results.iter().zip(&paths) {
        assert_eq!(query["query"], s(path));
        let hits = query["results"].as_array().unwrap();
        assert_eq!(hits.len(), 4);
        assert_eq!(hits[0]["rank"], 1);
        assert_eq!(hits[0]["path"], s(path), "{query}");
        assert_eq!(hits[0]["distance"], 0.0);
        let distances: Vec<f64> = hits
            .iter()
            .map(|h| h["distance"].as_f64().unwrap())
            .collect();
        assert!(distances.is_sorted(), "{distances:?}");
    }

    // The same query twice gives the same bytes, whatever the thread count.
    let one = morphoseg(&["--threads", "1", "query", s(&index), s(&paths[1]), "--json"]);
    let two = morphoseg(&["--threads", "2", "query", s(&index), s(&paths[1]), "--json"]);
    assert_eq!(one.stdout, two.stdout);

    // A region the query does not have.
    let out = morphoseg(&["query", s(&index), s(&paths[0]), "--regions", "0,999"]);
    one_line_error(&out, "no region 999");
    // Restricted to a region that exists, the regions mode runs.
    let out = morphoseg(&["query", s(&index), s(&paths[0]), "--regions", "0", "--json"]);
    succeeded(&out);
    let results: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(results[0]["mode"], "regions");
}

#[test]
fn damaged_indexes_and_failed_builds_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let paths = meshes(dir.path());
    let index = dir.path().join("a.idx");
    succeeded(&morphoseg(&[
        "index",
        "build",
        s(&paths[0]),
        s(&paths[1]),
        "-o",
        s(&index),
    ]));
    let bytes = std::fs::read(&index).unwrap();
    let query = |file: &Path| morphoseg(&["query", s(file), s(&paths[0])]);

    let truncated = dir.path().join("truncated.idx");
    std::fs::write(&truncated, &bytes[..bytes.len() - 10]).unwrap();
    one_line_error(&query(&truncated), "truncated");

    // A flipped byte in the object table fails every query.
    let flipped = |name: &str, at: usize| {
        let mut damaged = bytes.clone();
        damaged[at] ^= 0x40;
        let path = dir.path().join(name);
        std::fs::write(&path, &damaged).unwrap();
        path
    };
    let info = morphoseg(&["index", "info", s(&index), "--json"]);
    succeeded(&info);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let bytes_of = |key: &str| info[key].as_u64().unwrap() as usize;
    // The region table is the last section: its 8-byte length prefix, then the blocks and
    // views.
    let rows_end = bytes.len() - 8 - bytes_of("region_bytes") - bytes_of("view_bytes");
    let mid = flipped("corrupt-mid.idx", rows_end - bytes_of("object_bytes") / 2);
    let fragment = |file: &Path| morphoseg(&["query", s(file), s(&paths[0]), "--mode", "regions"]);
    for out in [query(&mid), fragment(&mid)] {
        assert_eq!(out.status.code(), Some(1));
        assert_eq!(
            String::from_utf8_lossy(&out.stderr)
                .trim_end()
                .lines()
                .count(),
            1
        );
    }
    // One in the last payload (the region table ends with the last object's views): a
    // whole-object query does not read views and answers as before; a fragment query reads
    // them and names the damage.
    let end = flipped("corrupt-end.idx", bytes.len() - 3);
    let (whole, intact) = (query(&end), query(&index));
    succeeded(&whole);
    assert_eq!(whole.stdout, intact.stdout);
    one_line_error(&fragment(&end), "views checksum mismatch");

    // Another container version.
    let mut old = bytes.clone();
    old[8..12].copy_from_slice(&1u32.to_le_bytes());
    let path = dir.path().join("old.idx");
    std::fs::write(&path, &old).unwrap();
    one_line_error(&query(&path), "rebuild");

    // A mesh artifact is not an index.
    let art = dir.path().join("mesh.art");
    succeeded(&morphoseg(&["convert", s(&paths[0]), s(&art)]));
    one_line_error(&query(&art), "not a morphoseg index");

    // A list naming an unreadable mesh: the others are indexed, the failure reported, exit 1.
    let list = dir.path().join("list.txt");
    std::fs::write(
        &list,
        format!(
            "# meshes\n{}\n\n{}\n",
            s(&paths[2]),
            s(&dir.path().join("missing.obj"))
        ),
    )
    .unwrap();
    let partial = dir.path().join("partial.idx");
    let out = morphoseg(&["index", "build", "--list", s(&list), "-o", s(&partial)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.obj"));
    let info = morphoseg(&["index", "info", s(&partial), "--json"]);
    succeeded(&info);
    assert_eq!(
        serde_json::from_slice::<serde_json::Value>(&info.stdout).unwrap()["objects"],
        1
    );

    // Nothing indexable: nothing written.
    let none = dir.path().join("none.idx");
    let out = morphoseg(&[
        "index",
        "build",
        s(&dir.path().join("missing.obj")),
        "-o",
        s(&none),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!none.exists());
    // An output into a missing folder: an error, no partial file anywhere.
    let out = morphoseg(&[
        "index",
        "build",
        s(&paths[0]),
        "-o",
        s(&dir.path().join("no/such/dir.idx")),
    ]);
    assert_eq!(out.status.code(), Some(1));
    // The index may not replace one of its meshes.
    let out = morphoseg(&["index", "build", s(&paths[0]), "-o", s(&paths[0])]);
    one_line_error(&out, "is also an input of this command");
    assert!(paths[0].exists());
}

#[test]
fn an_empty_index_is_refused_with_advice() {
    use morphoseg_artifact::{ArtifactKind, Bundle, CacheKey, NO_STAGE};
    let dir = tempfile::tempdir().unwrap();
    let paths = meshes(dir.path());
    let builder = morphoseg_retrieval::IndexBuilder::new(
        String::new(),
        morphoseg_descriptors::OBJECT_LAYOUT,
        morphoseg_descriptors::REGION_LAYOUT,
        0,
    );
    let (catalog, objects, regions) = builder.finish();
    let mut bundle = Bundle::new();
    let key = CacheKey::default();
    bundle
        .add_payload(ArtifactKind::IndexCatalog, NO_STAGE, &catalog, key)
        .unwrap();
    bundle
        .add_payload(ArtifactKind::IndexObjects, NO_STAGE, &objects, key)
        .unwrap();
    bundle
        .add_payload(ArtifactKind::IndexRegions, NO_STAGE, &regions, key)
        .unwrap();
    let path = dir.path().join("empty.idx");
    std::fs::write(&path, bundle.encode()).unwrap();
    one_line_error(
        &morphoseg(&["query", s(&path), s(&paths[0])]),
        "index is empty",
    );
}

/// A label table of three classes of three models (the first three of each in the shared
/// table) in `dir`, and the collection's folder.
fn small_collection(dir: &Path) -> (PathBuf, PathBuf) {
    let root = shared("retrieval/psb-seg-subset");
    let table = std::fs::read_to_string(root.join("labels.tsv")).unwrap();
    let mut lines = table.lines();
    let mut kept = vec![lines.next().unwrap().to_owned()];
    for class in ["Human", "Cup", "Ant"] {
        kept.extend(
            lines
                .clone()
                .filter(|l| l.split('\t').nth(1) == Some(class))
                .take(3)
                .map(str::to_owned),
        );
    }
    let labels = dir.join("labels.tsv");
    std::fs::write(&labels, kept.join("\n") + "\n").unwrap();
    (root, labels)
}

/// `retrieval-eval --json` on a collection, with `extra` arguments.
fn retrieval_eval(root: &Path, labels: &Path, extra: &[&str]) -> serde_json::Value {
    let args = [
        &[
            "retrieval-eval",
            "--data",
            s(root),
            "--labels",
            s(labels),
            "--json",
        ],
        extra,
    ]
    .concat();
    let out = morphoseg(&args);
    succeeded(&out);
    serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
}

#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn retrieval_eval_scores_a_small_labelled_collection() {
    let dir = tempfile::tempdir().unwrap();
    let (root, labels) = small_collection(dir.path());
    let eval = |extra: &[&str]| retrieval_eval(&root, &labels, extra);
    let report = eval(&[]);
    assert_eq!(report["models"], 9);
    assert_eq!(report["classes"], 3);
    let rows = report["rows"].as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r[0].as_str().unwrap()).collect();
    assert!(
        names.contains(&"egi") && names.contains(&"combined (default)"),
        "{names:?}"
    );
    for row in rows {
        let whole = &row[1]["whole"];
        for key in ["nn", "ft", "st", "e", "dcg"] {
            let v = whole[key].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&v), "{key} {v}");
        }
        let source = row[1]["source_first"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&source));
    }
    // Three well-separated classes: the combined distance gets the nearest neighbour right
    // for most queries.
    let combined = rows.iter().find(|r| r[0] == "combined (default)").unwrap();
    assert!(
        combined[1]["whole"]["nn"].as_f64().unwrap() >= 0.6,
        "{combined}"
    );
    // The human segments and the three kinds of fragment, each cut from every model that has
    // one: human segments, a planar break and a scan from every model, keeping 30-70 % and
    // some of the area.
    let kinds = report["fragment_kinds"].as_array().unwrap();
    let kind_names: Vec<&str> = kinds.iter().map(|k| k["kind"].as_str().unwrap()).collect();
    assert_eq!(
        kind_names,
        [
            "human segments",
            "region set",
            "planar break",
            "partial scan"
        ]
    );
    let counted: u64 = kinds.iter().map(|k| k["fragments"].as_u64().unwrap()).sum();
    assert_eq!(report["fragments"], counted);
    assert_eq!(kinds[0]["fragments"], 9);
    for k in kinds {
        let share = k["mean_area_share"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&share), "{k}");
        for key in ["source_first", "class_first"] {
            assert!((0.0..=1.0).contains(&k[key].as_f64().unwrap()), "{k}");
        }
    }
    assert_eq!(kinds[2]["fragments"], 9);
    assert!((0.3..=0.71).contains(&kinds[2]["mean_area_share"].as_f64().unwrap()));
    assert_eq!(kinds[3]["fragments"], 9);
    // The same seed gives the same fragments, another seed others.
    assert_eq!(eval(&[])["fragment_kinds"], report["fragment_kinds"]);
    let other = eval(&["--fragment-seed", "2"]);
    assert_ne!(
        other["fragment_kinds"][2]["mean_area_share"],
        report["fragment_kinds"][2]["mean_area_share"]
    );
    // Cross-validated (without views, for speed; the fragments are the same): every fragment is
    // held out once, and the fit is compared with the defaults on each of them.
    let cv = &eval(&["--cross-validate", "--views", "0"])["cross_validation"];
    for key in ["source_first_gain", "class_first_gain"] {
        let gain = &cv[key];
        assert_eq!(gain["queries"], report["fragments"], "{key}: {gain}");
        let changed = gain["gained"].as_f64().unwrap() - gain["lost"].as_f64().unwrap();
        let queries = gain["queries"].as_f64().unwrap();
        assert!(
            (gain["gain"].as_f64().unwrap() - changed / queries).abs() < 1e-9,
            "{gain}"
        );
        assert!(gain["standard_error"].as_f64().unwrap() >= 0.0);
    }
    let defaults = &cv["defaults_held_out"]["whole"]["nn"];
    assert!((0.0..=1.0).contains(&defaults.as_f64().unwrap()), "{cv}");
}

#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn retrieval_eval_views_change_only_the_fragments_ranks() {
    let dir = tempfile::tempdir().unwrap();
    let (root, labels) = small_collection(dir.path());
    let plain = retrieval_eval(&root, &labels, &["--views", "0"]);
    let viewed = retrieval_eval(&root, &labels, &["--views", "6"]);
    // The same fragments, the same whole-object scores.
    let whole = |r: &serde_json::Value| {
        r["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|row| row[1]["whole"].clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(whole(&viewed), whole(&plain));
    let kinds = |r: &serde_json::Value| r["fragment_kinds"].as_array().unwrap().clone();
    for (a, b) in kinds(&viewed).iter().zip(&kinds(&plain)) {
        assert_eq!(a["fragments"], b["fragments"]);
        assert_eq!(a["mean_area_share"], b["mean_area_share"]);
    }
    let too_many = morphoseg(&[
        "retrieval-eval",
        "--data",
        s(&root),
        "--labels",
        s(&labels),
        "--views",
        "65",
    ]);
    assert!(!too_many.status.success());
}

/// Issue 20 (case 2): concurrent `index add`s each keep the others' additions.
#[test]
fn concurrent_adds_lose_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let paths: Vec<PathBuf> = (0..8)
        .map(|j| {
            let path = dir.path().join(format!("torus{j}.off"));
            let mesh = shapes::torus(3.0, 0.5 + 0.15 * f64::from(j), 24, 12);
            write_mesh(&path, &mesh, &WriteOptions::default()).unwrap();
            path
        })
        .collect();
    let index = dir.path().join("i.idx");
    succeeded(&morphoseg(&[
        "index",
        "build",
        "-o",
        s(&index),
        s(&paths[0]),
    ]));
    let adds: Vec<std::process::Child> = paths[1..]
        .iter()
        .map(|p| {
            std::process::Command::new(env!("CARGO_BIN_EXE_morphoseg"))
                .args(["index", "add", s(&index), s(p), "-q"])
                .spawn()
                .unwrap()
        })
        .collect();
    for mut add in adds {
        assert!(add.wait().unwrap().success());
    }
    let info = morphoseg(&["index", "info", s(&index), "--json"]);
    succeeded(&info);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(info["objects"], 8, "{info}");
}

/// Shards built apart and merged give the index of one build, byte for byte; a shard built
/// with other parameters is refused with the difference named; a path already merged is
/// skipped; a shard is never the output.
#[test]
fn merged_shards_are_the_index_of_one_build() {
    let dir = tempfile::tempdir().unwrap();
    let paths = meshes(dir.path());
    let build = |name: &str, meshes: &[PathBuf], extra: &[&str]| {
        let index = dir.path().join(name);
        let mut args = vec!["index", "build", "-q", "-o", s(&index)];
        args.extend(extra);
        args.extend(meshes.iter().map(|p| s(p)));
        succeeded(&morphoseg(&args));
        index
    };
    let whole = build("whole.idx", &paths, &[]);
    let first = build("first.idx", &paths[..1], &[]);
    let rest = build("rest.idx", &paths[1..], &[]);
    let merged = dir.path().join("merged.idx");
    let out = morphoseg(&[
        "index",
        "merge",
        s(&first),
        s(&rest),
        "-o",
        s(&merged),
        "--json",
    ]);
    succeeded(&out);
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["counts"]["objects"], paths.len());
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&merged).unwrap()
    );

    // The first shard again: its object is skipped, the result unchanged.
    let again = dir.path().join("again.idx");
    let out = morphoseg(&[
        "index",
        "merge",
        s(&first),
        s(&first),
        s(&rest),
        "-o",
        s(&again),
    ]);
    succeeded(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("already in an earlier shard"));
    assert_eq!(
        std::fs::read(&whole).unwrap(),
        std::fs::read(&again).unwrap()
    );

    let other = build("other.idx", &paths[1..2], &["--sharp", "0.5"]);
    let refused = dir.path().join("refused.idx");
    let out = morphoseg(&["index", "merge", s(&first), s(&other), "-o", s(&refused)]);
    one_line_error(&out, "sharp = 0.5 there, 0.0 in the first");
    assert!(!refused.exists());

    let before = std::fs::read(&first).unwrap();
    let out = morphoseg(&["index", "merge", s(&first), s(&rest), "-o", s(&first)]);
    one_line_error(&out, "is also an input");
    assert_eq!(std::fs::read(&first).unwrap(), before);
}

/// The faces of `path`'s mesh whose centroids have x below the median: an open half, written
/// as `name` in `dir`.
fn half_of(path: &Path, dir: &Path, name: &str) -> PathBuf {
    let mesh = morphoseg_io::read_mesh(path).unwrap().mesh;
    let x = |f: usize| morphoseg_mesh::mesh::triangle_centroid(mesh.triangle(f))[0];
    let mut xs: Vec<f64> = (0..mesh.faces.len()).map(x).collect();
    xs.sort_by(f64::total_cmp);
    let median = xs[xs.len() / 2];
    let half = morphoseg_retrieval::fragments::Fragment {
        faces: (0..mesh.faces.len() as u32)
            .filter(|&f| x(f as usize) < median)
            .collect(),
        area_share: 0.5,
    };
    let out = dir.join(name);
    write_mesh(&out, &half.mesh(&mesh), &WriteOptions::default()).unwrap();
    out
}

#[test]
fn views_bring_fragments_nearer_and_leave_whole_objects_alone() {
    let dir = tempfile::tempdir().unwrap();
    let paths = meshes(dir.path());
    let build = |name: &str, views: &str| {
        let index = dir.path().join(name);
        let mut args = vec!["-q", "index", "build", "-o", s(&index), "--views", views];
        args.extend(paths.iter().map(|p| s(p)));
        succeeded(&morphoseg(&args));
        index
    };
    let plain = build("plain.idx", "0");
    let viewed = build("viewed.idx", "6");
    let info = |index: &Path| -> serde_json::Value {
        let out = morphoseg(&["index", "info", s(index), "--json"]);
        succeeded(&out);
        serde_json::from_slice(&out.stdout).unwrap()
    };
    assert_eq!(info(&plain)["views"], 0);
    let viewed_info = info(&viewed);
    assert_eq!(viewed_info["view_directions"], 6);
    // Every direction sees some of a closed mesh: one view per direction.
    assert_eq!(viewed_info["views"], 6 * paths.len());
    // The views are stored beside the blocks, which they leave as they were.
    assert_eq!(viewed_info["region_bytes"], info(&plain)["region_bytes"]);
    assert_eq!(info(&plain)["view_bytes"], 0);
    assert!(
        viewed_info["view_bytes"].as_u64().unwrap()
            > 3 * viewed_info["region_bytes"].as_u64().unwrap()
    );
    let query = |index: &Path, mesh: &Path| -> Vec<(String, f64)> {
        let out = morphoseg(&["query", s(index), s(mesh), "--json", "-k", "4"]);
        succeeded(&out);
        let results: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        results[0]["results"]
            .as_array()
            .unwrap()
            .iter()
            .map(|h| {
                (
                    h["path"].as_str().unwrap().to_owned(),
                    h["distance"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    // Whole objects do not look at views: the same results to the bit.
    for path in &paths {
        assert_eq!(query(&plain, path), query(&viewed, path));
    }
    // A fragment's distance to an object is the least of the object's and its views': never
    // more than without views, and less for some object.
    let half = half_of(&paths[2], dir.path(), "egg-half.ply");
    let (without, with) = (query(&plain, &half), query(&viewed, &half));
    let mut nearer = false;
    for (path, distance) in &with {
        let before = without.iter().find(|(p, _)| p == path).unwrap().1;
        assert!(*distance <= before, "{path}: {distance} > {before}");
        nearer |= *distance < before;
    }
    assert!(nearer, "{with:?} against {without:?}");
    assert_eq!(with[0].0, s(&paths[2]));

    // Extending keeps the index's views: three meshes and then the fourth are the index of
    // all four. Shards of other views do not merge.
    let grown = dir.path().join("grown.idx");
    let mut args = vec!["-q", "index", "build", "-o", s(&grown), "--views", "6"];
    args.extend(paths[..3].iter().map(|p| s(p)));
    succeeded(&morphoseg(&args));
    succeeded(&morphoseg(&["-q", "index", "add", s(&grown), s(&paths[3])]));
    assert_eq!(
        std::fs::read(&grown).unwrap(),
        std::fs::read(&viewed).unwrap()
    );
    let shard = build("none.idx", "0");
    let merged = dir.path().join("merged.idx");
    let out = morphoseg(&["index", "merge", s(&grown), s(&shard), "-o", s(&merged)]);
    one_line_error(&out, "0 views per object there, 6 in the first");
    assert!(!merged.exists());
}

/// [`meshes`] and `shapes.idx`, their index, in `dir`.
fn indexed_meshes(dir: &Path) -> (Vec<PathBuf>, PathBuf) {
    let paths = meshes(dir);
    let index = dir.join("shapes.idx");
    let mut args = vec!["-q", "index", "build", "-o", s(&index)];
    args.extend(paths.iter().map(|p| s(p)));
    succeeded(&morphoseg(&args));
    (paths, index)
}

#[test]
fn a_query_page_shows_the_query_beside_its_results() {
    let dir = tempfile::tempdir().unwrap();
    let (paths, index) = indexed_meshes(dir.path());
    let page = dir.path().join("query.html");
    let out = morphoseg(&[
        "query",
        s(&index),
        s(&paths[1]),
        "-k",
        "3",
        "--json",
        "--html",
        s(&page),
    ]);
    succeeded(&out);
    // Standard output stays the JSON; the page's summary goes to standard error.
    let results: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with(&format!("{}: 4 meshes with ", page.display())),
        "{stderr}"
    );
    let html = std::fs::read_to_string(&page).unwrap();
    let titles: Vec<String> = super::view::panels(&html)
        .iter()
        .map(|p| p["title"].as_str().unwrap().to_owned())
        .collect();
    let hits = results[0]["results"].as_array().unwrap();
    let mut expected = vec!["query: thin_torus.off".to_owned()];
    for h in hits {
        let name = Path::new(h["path"].as_str().unwrap()).file_name().unwrap();
        expected.push(format!(
            "{}. {} · {:.4}",
            h["rank"],
            name.to_str().unwrap(),
            h["distance"].as_f64().unwrap()
        ));
    }
    assert_eq!(titles, expected);
    assert_eq!(titles[1], "1. thin_torus.off · 0.0000");

    let two = morphoseg(&[
        "query",
        s(&index),
        s(&paths[0]),
        s(&paths[1]),
        "--html",
        s(&page),
    ]);
    assert_eq!(two.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&two.stderr).contains("2 queries were given"));
}

#[test]
fn a_query_picture_shows_the_query_beside_its_results() {
    let dir = tempfile::tempdir().unwrap();
    let (paths, index) = indexed_meshes(dir.path());
    let picture = dir.path().join("query.png");
    let out = morphoseg(&[
        "query",
        s(&index),
        s(&paths[1]),
        "-k",
        "3",
        "--png",
        s(&picture),
    ]);
    succeeded(&out);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains(&format!(
            "wrote {} (the query and 3 results)",
            picture.display()
        )),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&picture).unwrap(),
    ));
    let mut reader = decoder.read_info().unwrap();
    let mut rgb = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut rgb).unwrap();
    // Four square tiles: the query, then its results.
    assert_eq!((info.width, info.height), (4 * 320, 320));
    let tile = |t: usize| -> Vec<u8> {
        rgb.chunks_exact(3 * 4 * 320)
            .flat_map(|row| row[3 * 320 * t..3 * 320 * (t + 1)].to_vec())
            .collect()
    };
    // The first result is the query's own mesh (distance 0), drawn the same.
    assert_eq!(tile(0), tile(1));
    assert!(tile(0).iter().any(|&b| b != 255), "an empty tile");
    assert_ne!(tile(1), tile(2));

    let wrong = dir.path().join("query.jpg");
    let out = morphoseg(&["query", s(&index), s(&paths[1]), "--png", s(&wrong)]);
    one_line_error(&out, "--png writes a PNG file");
    let two = morphoseg(&[
        "query",
        s(&index),
        s(&paths[0]),
        s(&paths[1]),
        "--png",
        s(&picture),
    ]);
    one_line_error(
        &two,
        "--png shows one query and its results, and 2 queries were given",
    );
}
