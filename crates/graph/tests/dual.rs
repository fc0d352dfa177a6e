//! The dual graph on hand-checked meshes, its error on non-manifold input, and invariance of
//! the weights under scaling and rigid motion.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use morphoseg_curvature::{CurvatureParams, compute_curvature};
use morphoseg_graph::maps::CurvatureMap;
use morphoseg_graph::{DualGraphError, GraphParams, dual_graph};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::curvature::CurvatureField;
use morphoseg_test_support::shapes;

fn field(mesh: &Mesh) -> CurvatureField {
    compute_curvature(mesh, &CurvatureParams::default()).unwrap()
}

#[test]
fn tetrahedron_dual_is_complete_graph_k4() {
    let mesh = shapes::tetrahedron();
    let dual = dual_graph(&mesh, &field(&mesh), &GraphParams::default()).unwrap();
    // Mesh edges in sorted order, each with the two faces on its sides.
    assert_eq!(
        dual.mesh_edges,
        vec![[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
    );
    assert_eq!(
        dual.graph.edges,
        vec![[0, 1], [0, 2], [1, 2], [0, 3], [1, 3], [2, 3]]
    );
    assert!(dual.graph.weights.iter().all(|w| w.is_finite()));
}

#[test]
fn boundary_edges_give_no_dual_edge() {
    // Two triangles sharing edge (1, 2): one dual edge.
    let mesh = Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ],
        faces: vec![[0, 1, 2], [2, 1, 3]],
    };
    let dual = dual_graph(
        &mesh,
        &field(&mesh),
        &GraphParams::plain(CurvatureMap::Mean),
    )
    .unwrap();
    assert_eq!(dual.graph.edges, vec![[0, 1]]);
    assert_eq!(dual.mesh_edges, vec![[1, 2]]);
    assert_eq!(
        dual.graph.weights,
        vec![0.0],
        "a flat sheet has zero mean curvature"
    );
}

#[test]
fn nonmanifold_edge_is_a_typed_error_naming_it() {
    let mesh = shapes::three_faces_on_one_edge();
    let error = dual_graph(&mesh, &field(&mesh), &GraphParams::default()).unwrap_err();
    assert_eq!(
        error,
        DualGraphError::NonManifoldEdges {
            count: 1,
            first: [0, 1],
            faces: 3
        }
    );
    assert!(error.to_string().contains("repair"));
}

#[test]
fn weights_ignore_scale_and_rigid_motion() {
    let mesh = shapes::torus(2.0, 0.6, 48, 24);
    let moved = Mesh {
        positions: mesh
            .positions
            .iter()
            .map(|p| [1000.0 * p[1] + 3.0, -1000.0 * p[0], 1000.0 * p[2] - 7.0])
            .collect(),
        faces: mesh.faces.clone(),
    };
    for map in CurvatureMap::ALL {
        let params = GraphParams {
            map,
            ..GraphParams::default()
        };
        let a = dual_graph(&mesh, &field(&mesh), &params).unwrap();
        let b = dual_graph(&moved, &field(&moved), &params).unwrap();
        assert_eq!(a.graph.edges, b.graph.edges);
        for (x, y) in a.graph.weights.iter().zip(&b.graph.weights) {
            assert!(
                (x - y).abs() < 1e-6 * (1.0 + x.abs()),
                "{map:?}: {x} vs {y}"
            );
        }
    }
}

#[test]
fn sphere_weights_are_the_map_of_unit_curvature() {
    // Unit sphere: characteristic length 1 up to discretisation, kmax = kmin = 1.
    let mesh = shapes::icosphere(4);
    let dual = dual_graph(
        &mesh,
        &field(&mesh),
        &GraphParams::plain(CurvatureMap::InverseMean),
    )
    .unwrap();
    let length = morphoseg_graph::maps::characteristic_length(&mesh);
    let expected = CurvatureMap::InverseMean.apply(length, length);
    assert!(
        dual.graph
            .weights
            .iter()
            .all(|w| (w - expected).abs() < 1e-9)
    );
    assert_eq!(dual.graph.edges.len(), mesh.faces.len() * 3 / 2);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// Any rotation, translation and uniform scale leaves every map's weights unchanged, for
    /// both curvature methods.
    #[test]
    fn maps_are_invariant_under_similarity_transforms(
        axis in proptest::array::uniform3(-1.0f64..1.0),
        angle in 0.0f64..std::f64::consts::TAU,
        shift in proptest::array::uniform3(-100.0f64..100.0),
        log_scale in -3.0f64..3.0,
        map_index in 0usize..CurvatureMap::ALL.len(),
        quadric in proptest::bool::ANY,
    ) {
        let length = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
        proptest::prop_assume!(length > 1e-3);
        let [x, y, z] = axis.map(|a| a / length);
        let (s, c) = angle.sin_cos();
        let t = 1.0 - c;
        // Rodrigues' rotation matrix.
        let r = [
            [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
            [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
            [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
        ];
        let scale = 10f64.powf(log_scale);
        let mesh = shapes::jittered_torus(1.0, 0.35, 30, 14, 0.2, 11);
        let moved = Mesh {
            positions: mesh
                .positions
                .iter()
                .map(|p| std::array::from_fn(|i| {
                    scale * (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2]) + shift[i]
                }))
                .collect(),
            faces: mesh.faces.clone(),
        };
        let params = if quadric {
            CurvatureParams::quadric(2.try_into().unwrap())
        } else {
            CurvatureParams::default()
        };
        let map = CurvatureMap::ALL[map_index];
        let weights = |m: &Mesh| {
            let field = compute_curvature(m, &params).unwrap();
            dual_graph(m, &field, &GraphParams { map, ..GraphParams::default() }).unwrap().graph.weights
        };
        for (a, b) in weights(&mesh).iter().zip(&weights(&moved)) {
            proptest::prop_assert!((a - b).abs() < 1e-6 * (1.0 + a.abs()), "{map:?}: {a} vs {b}");
        }
    }
}

/// Two triangles folded along the edge 1–2: a valley when the far corners are raised by
/// `height`, a ridge when they are lowered.
fn fold(height: f64) -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, height],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, height],
        ],
        faces: vec![[0, 1, 2], [2, 1, 3]],
    }
}

/// A curvature field of zeros on [`fold`]'s four vertices: only the fold terms weigh.
fn zero_field() -> CurvatureField {
    CurvatureField {
        kmax: vec![0.0; 4],
        kmin: vec![0.0; 4],
        dir_max: vec![[0.0; 3]; 4],
        dir_min: vec![[0.0; 3]; 4],
        normals: vec![[0.0; 3]; 4],
    }
}

#[test]
fn concave_dihedral_term_marks_valleys_only() {
    let zero = zero_field();
    let params = GraphParams {
        dihedral: 2.0.try_into().unwrap(),
        ..GraphParams::plain(CurvatureMap::Mean)
    };
    let valley = dual_graph(&fold(0.5), &zero, &params)
        .unwrap()
        .graph
        .weights[0];
    let ridge = dual_graph(&fold(-0.5), &zero, &params)
        .unwrap()
        .graph
        .weights[0];
    let flat = dual_graph(&fold(0.0), &zero, &params)
        .unwrap()
        .graph
        .weights[0];
    assert!(valley > 0.1, "{valley}");
    assert_eq!((ridge, flat), (0.0, 0.0));
}

#[test]
fn sharp_term_marks_creases_past_30_degrees_either_way() {
    // cos θ = (1 − 2h²)/(1 + 2h²) for the pair folded by h: θ ≈ 70.5° at h = 0.5
    // (1 − cos θ = 2/3) and ≈ 16° at h = 0.1.
    let zero = zero_field();
    let params = GraphParams {
        sharp: 2.0.try_into().unwrap(),
        ..GraphParams::plain(CurvatureMap::Mean)
    };
    let weight = |h: f64| dual_graph(&fold(h), &zero, &params).unwrap().graph.weights[0];
    for h in [0.5, -0.5] {
        assert!((weight(h) - 4.0 / 3.0).abs() < 1e-12, "{h}: {}", weight(h));
    }
    for h in [0.1, -0.1, 0.0] {
        assert_eq!(weight(h), 0.0, "{h}");
    }
}

#[test]
fn smoothing_keeps_constant_fields_and_shrinks_noise() {
    let mesh = shapes::jittered_torus(1.0, 0.4, 60, 30, 0.2, 3);
    let params = |passes: i64| GraphParams {
        smooth: passes.try_into().unwrap(),
        ..GraphParams::plain(CurvatureMap::Mean)
    };
    let field = field(&mesh);
    let spread = |w: &[f64]| {
        let mean = w.iter().sum::<f64>() / w.len() as f64;
        w.iter().map(|x| (x - mean).powi(2)).sum::<f64>()
    };
    let raw = dual_graph(&mesh, &field, &params(0)).unwrap().graph.weights;
    let smooth = dual_graph(&mesh, &field, &params(3)).unwrap().graph.weights;
    assert!(spread(&smooth) < spread(&raw));
    let sphere = shapes::icosphere(3);
    let sphere_field = self::field(&sphere);
    let a = dual_graph(&sphere, &sphere_field, &params(0))
        .unwrap()
        .graph
        .weights;
    let b = dual_graph(&sphere, &sphere_field, &params(2))
        .unwrap()
        .graph
        .weights;
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-9);
    }
}
