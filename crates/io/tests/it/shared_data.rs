//! Acceptance on the real meshes of `../shared/testdata` (skipped when absent): counts equal
//! to the files' own and to a plain count, and defect counts equal to the independently
//! measured values of `guides/testdata.md` (pymeshlab and numpy).
use morphoseg_mesh::topology::analyze;

use morphoseg_test_support::{plain_edge_uses, shared_testdata as shared};

/// file, V, F, boundary edges, non-manifold edges, non-manifold vertices, components,
/// degenerate faces, duplicate faces, unreferenced vertices, genus.
type Expected = (
    &'static str,
    usize,
    usize,
    usize,
    usize,
    usize,
    usize,
    usize,
    usize,
    usize,
    Option<i64>,
);

const MEASURED: &[Expected] = &[
    (
        "models/decimated-knight.off",
        502,
        1000,
        0,
        0,
        0,
        1,
        0,
        0,
        0,
        Some(0),
    ),
    (
        "models/plate_holes.stl",
        618,
        1252,
        0,
        0,
        0,
        1,
        0,
        0,
        0,
        Some(5),
    ),
    (
        "models/fixed_top.ply",
        2374,
        4772,
        0,
        0,
        0,
        1,
        0,
        0,
        0,
        Some(7),
    ),
    ("models/spot.obj", 2930, 5856, 0, 0, 0, 1, 0, 0, 0, Some(0)),
    (
        "models/3holes.off",
        3596,
        7200,
        0,
        0,
        0,
        1,
        0,
        0,
        0,
        Some(3),
    ),
    ("models/torus.stl", 4350, 8700, 0, 0, 0, 1, 0, 0, 0, Some(1)),
    (
        "models/fertility.off",
        4494,
        9000,
        0,
        0,
        0,
        1,
        0,
        0,
        0,
        Some(4),
    ),
    (
        "models/rocker-arm.obj",
        10044,
        20088,
        0,
        0,
        0,
        1,
        0,
        0,
        0,
        Some(1),
    ),
    (
        "models/igea.ply",
        134_345,
        268_686,
        0,
        0,
        0,
        1,
        0,
        0,
        0,
        Some(0),
    ),
    (
        "broken/joined_tetrahedra.obj",
        5,
        8,
        0,
        3,
        0,
        1,
        0,
        1,
        0,
        None,
    ),
    ("broken/soup.stl", 300, 100, 300, 0, 0, 100, 0, 0, 0, None),
    (
        "broken/angle_block.stl",
        398,
        704,
        166,
        0,
        33,
        1,
        0,
        0,
        0,
        None,
    ),
    (
        "broken/chair-shapenet.off",
        2564,
        1804,
        2584,
        0,
        24,
        399,
        226,
        0,
        4,
        None,
    ),
    (
        "broken/beetle.obj",
        1148,
        2053,
        296,
        47,
        0,
        2,
        0,
        0,
        0,
        None,
    ),
    (
        "broken/planar_mesh.ply",
        1403,
        2553,
        290,
        1,
        3,
        1,
        0,
        0,
        0,
        None,
    ),
    (
        "broken/bathtub.obj",
        2124,
        4375,
        137,
        266,
        1,
        6,
        20,
        0,
        0,
        None,
    ),
    (
        "broken/truck.obj",
        2956,
        4770,
        1388,
        54,
        53,
        59,
        0,
        0,
        0,
        None,
    ),
    (
        "broken/teapot.obj",
        3644,
        6320,
        1036,
        0,
        38,
        19,
        0,
        0,
        0,
        None,
    ),
    (
        "broken/capsule.obj",
        5252,
        10200,
        302,
        0,
        0,
        1,
        200,
        0,
        0,
        None,
    ),
    (
        "broken/chair_model.obj",
        3186,
        12756,
        0,
        9545,
        0,
        4,
        0,
        6382,
        0,
        None,
    ),
    (
        "broken/bed.obj",
        8964,
        14042,
        3594,
        0,
        8,
        163,
        43,
        0,
        26,
        None,
    ),
    (
        "broken/bunny-trimesh.ply",
        8171,
        16301,
        123,
        150,
        0,
        1,
        0,
        87,
        25,
        None,
    ),
    (
        "broken/cycloidal.ply",
        21384,
        43368,
        0,
        242,
        26,
        112,
        0,
        0,
        0,
        None,
    ),
    (
        "broken/StanfordBunny.ply",
        50000,
        99785,
        353,
        132,
        0,
        1,
        0,
        0,
        0,
        None,
    ),
];

#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn defect_counts_match_independent_measurements() {
    for &(
        name,
        v,
        f,
        boundary,
        nm_edges,
        nm_vertices,
        components,
        degenerate,
        duplicate,
        unreferenced,
        genus,
    ) in MEASURED
    {
        let path = shared(name);
        let loaded = morphoseg_io::read_mesh(&path).unwrap();
        let r = analyze(&loaded.mesh);
        let got = (
            r.vertices,
            r.faces,
            r.boundary_edges,
            r.nonmanifold_edges,
            r.nonmanifold_vertices,
            r.components,
            r.degenerate_faces,
            r.duplicate_faces,
            r.unreferenced_vertices,
            r.genus,
        );
        assert_eq!(
            got,
            (
                v,
                f,
                boundary,
                nm_edges,
                nm_vertices,
                components,
                degenerate,
                duplicate,
                unreferenced,
                genus
            ),
            "{name}"
        );
        let uses = plain_edge_uses(&loaded.mesh);
        assert_eq!(r.edges, uses.len(), "{name}");
        assert_eq!(
            r.boundary_edges,
            uses.values().filter(|&&u| u == 1).count(),
            "{name}"
        );
        assert_eq!(
            r.nonmanifold_edges,
            uses.values().filter(|&&u| u >= 3).count(),
            "{name}"
        );
    }
}

/// Orientation as measured by trimesh (`truck`, `bed` are inconsistently wound).
#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn winding_consistency_matches() {
    for (name, oriented) in [
        ("broken/truck.obj", false),
        ("broken/bed.obj", false),
        ("models/fandisk.obj", true),
        ("broken/beetle.obj", true),
    ] {
        let path = shared(name);
        assert_eq!(
            analyze(&morphoseg_io::read_mesh(&path).unwrap().mesh).oriented,
            oriented,
            "{name}"
        );
    }
}

/// Every benchmark mesh: counts equal to its OFF header, one `.seg` line per face.
#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn psb_meshes_match_their_headers_and_segmentations() {
    let dir = shared("psb/data/off");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        let counts: Vec<usize> = text
            .lines()
            .nth(1)
            .unwrap()
            .split_whitespace()
            .take(2)
            .map(|t| t.parse().unwrap())
            .collect();
        let loaded = morphoseg_io::read_mesh(&path).unwrap();
        assert_eq!(
            [loaded.mesh.positions.len(), loaded.mesh.faces.len()],
            [counts[0], counts[1]],
            "{}",
            path.display()
        );
        let r = analyze(&loaded.mesh);
        assert!(r.closed && r.manifold && r.oriented, "{}", path.display());
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        let seg_dir = dir.join("../seg/Benchmark").join(&stem);
        for seg in std::fs::read_dir(&seg_dir).unwrap() {
            morphoseg_io::read_seg(&seg.unwrap().path(), Some(counts[1])).unwrap();
        }
        checked += 1;
    }
    assert_eq!(checked, 38);
}

/// Every shared model loads and survives a binary PLY round trip bit for bit.
#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn shared_models_round_trip_through_binary_ply() {
    let dir = shared("models");
    let out = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "md") {
            continue;
        }
        let mesh = morphoseg_io::read_mesh(&path).unwrap().mesh;
        let copy = out.path().join("copy.ply");
        morphoseg_io::write_mesh(&copy, &mesh, &morphoseg_io::WriteOptions::default()).unwrap();
        assert_eq!(
            morphoseg_io::read_mesh(&copy).unwrap().mesh,
            mesh,
            "{}",
            path.display()
        );
    }
}
