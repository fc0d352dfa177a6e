//! Hand-checked topology of tiny meshes, and the edge table against a plain count.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::topology::{EdgeTable, NO_EDGE, analyze};
use morphoseg_test_support::shapes;
use proptest::prelude::*;

use morphoseg_test_support::plain_edge_uses;
use morphoseg_test_support::shapes::tetrahedron;

#[test]
fn tetrahedron_is_a_closed_oriented_sphere() {
    let r = analyze(&tetrahedron());
    assert_eq!((r.vertices, r.faces, r.edges), (4, 4, 6));
    assert_eq!(
        (
            r.boundary_edges,
            r.nonmanifold_edges,
            r.nonmanifold_vertices
        ),
        (0, 0, 0)
    );
    assert!(r.closed && r.manifold && r.oriented);
    assert_eq!((r.euler, r.genus, r.components), (2, Some(0), 1));
    assert!((r.area - (1.5 + 3f64.sqrt() / 2.0)).abs() < 1e-12);
    assert_eq!(r.bbox_min, Some([0.0; 3]));
    assert_eq!(r.bbox_max, Some([1.0; 3]));
}

#[test]
fn edge_table_of_two_triangles() {
    // 0-1-2 and 2-1-3 share edge (1, 2).
    let mesh = Mesh {
        positions: vec![[0.0; 3]; 4],
        faces: vec![[0, 1, 2], [2, 1, 3]],
    };
    let table = EdgeTable::new(&mesh);
    assert_eq!(table.edges, vec![[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]);
    assert_eq!(table.sides(2), &[1, 3]); // side 1 of face 0 and side 0 of face 1
    assert_eq!(table.face_edges(), [[0, 2, 1], [2, 3, 4]]);
}

#[test]
fn flipped_face_is_inconsistent() {
    let mut mesh = tetrahedron();
    mesh.faces[0] = [0, 1, 2];
    let r = analyze(&mesh);
    assert_eq!(r.inconsistent_edges, 3);
    assert!(!r.oriented);
    assert_eq!(r.genus, Some(0), "orientation does not change the topology");
}

#[test]
fn bowtie_vertex_is_nonmanifold() {
    // Two triangles touching only at vertex 0.
    let mesh = Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
        ],
        faces: vec![[0, 1, 2], [0, 3, 4]],
    };
    let r = analyze(&mesh);
    assert_eq!(
        (r.nonmanifold_vertices, r.boundary_edges, r.components),
        (1, 6, 2)
    );
    assert!(!r.manifold && !r.closed);
    assert_eq!(r.genus, None);
}

#[test]
fn degenerate_duplicate_and_unreferenced() {
    let mesh = Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [5.0; 3],
        ],
        // A repeated index, a collinear (zero-area) triangle, and a face repeated in another order.
        faces: vec![[0, 1, 2], [0, 0, 1], [0, 1, 3], [2, 0, 1]],
    };
    let r = analyze(&mesh);
    assert_eq!(r.degenerate_faces, 2);
    assert_eq!(r.duplicate_faces, 1);
    assert_eq!(r.unreferenced_vertices, 1);
    let table = EdgeTable::new(&mesh);
    assert_eq!(table.face_edges()[1][0], NO_EDGE, "side 0-0 has no edge");
}

#[test]
fn icosphere_and_torus_genus() {
    let r = analyze(&shapes::icosphere(3));
    assert_eq!((r.faces, r.genus, r.oriented), (1280, Some(0), true));
    let r = analyze(&shapes::torus(2.0, 0.5, 24, 12));
    assert_eq!(
        (r.faces, r.euler, r.genus, r.oriented),
        (576, 0, Some(1), true)
    );
}

#[test]
fn empty_mesh() {
    let r = analyze(&Mesh::default());
    assert_eq!((r.vertices, r.faces, r.edges, r.components), (0, 0, 0, 0));
    assert!(!r.closed);
    assert_eq!(r.bbox_min, None);
}

fn random_mesh() -> impl Strategy<Value = Mesh> {
    (1u32..12).prop_flat_map(|n| {
        prop::collection::vec(prop::array::uniform3(0..n), 0..30).prop_map(move |faces| Mesh {
            positions: (0..n)
                .map(|i| [f64::from(i), f64::from(i * i % 7), 0.5])
                .collect(),
            faces,
        })
    })
}

proptest! {
    /// Random face soups (repeated indices, non-manifold fans, duplicates): the edge table and
    /// the counts agree with a plain count.
    #[test]
    fn edge_table_matches_plain_count(mesh in random_mesh()) {
        let uses = plain_edge_uses(&mesh);
        let table = EdgeTable::new(&mesh);
        let ours: Vec<((u32, u32), usize)> =
            (0..table.len()).map(|e| ((table.edges[e][0], table.edges[e][1]), table.sides(e).len())).collect();
        let plain: Vec<((u32, u32), usize)> = uses.iter().map(|(&k, &v)| (k, v)).collect();
        prop_assert_eq!(ours, plain);
        for (f, edges) in table.face_edges().iter().enumerate() {
            for (s, &edge) in edges.iter().enumerate() {
                let (a, b) = (mesh.faces[f][s], mesh.faces[f][(s + 1) % 3]);
                if a == b {
                    prop_assert_eq!(edge, NO_EDGE);
                } else {
                    prop_assert_eq!(table.edges[edge as usize], [a.min(b), a.max(b)]);
                }
            }
        }
        let r = analyze(&mesh);
        prop_assert_eq!(r.boundary_edges, uses.values().filter(|&&u| u == 1).count());
        prop_assert_eq!(r.nonmanifold_edges, uses.values().filter(|&&u| u >= 3).count());
    }
}

/// The parallel build on a mesh large enough for several ranges of faces and chunks of
/// vertices (81,920 faces numbered as by subdivision, with a face repeated in the second range
/// — three sides on each of its edges —, a face with a repeated corner and stray vertices),
/// against a plain map from each edge to its sides, and the same table at one thread and at
/// four.
#[test]
fn edge_table_in_ranges_and_chunks_matches_a_plain_map() {
    let mut mesh = shapes::benchmark_icosphere(6);
    let repeated = mesh.faces[100];
    mesh.faces.insert(60_000, repeated);
    let [a, b, _] = mesh.faces[5];
    mesh.faces.insert(70_000, [a, a, b]);
    let stray = mesh.positions.len();
    mesh.positions.extend([[9.0, 9.0, 9.0]; 10]);
    let mut plain = std::collections::BTreeMap::<[u32; 2], Vec<u32>>::new();
    for (f, face) in mesh.faces.iter().enumerate() {
        for s in 0..3 {
            let (a, b) = (face[s], face[(s + 1) % 3]);
            if a == b {
                continue;
            }
            plain
                .entry([a.min(b), a.max(b)])
                .or_default()
                .push((3 * f + s) as u32);
        }
    }
    let on = |threads| morphoseg_test_support::on_threads(threads, || EdgeTable::new(&mesh));
    let table = on(4);
    assert_eq!(table.edges, plain.keys().copied().collect::<Vec<_>>());
    for (e, sides) in plain.values().enumerate() {
        assert_eq!(table.sides(e), &sides[..], "edge {e}");
    }
    for (f, edges) in table.face_edges().iter().enumerate() {
        for (s, &e) in edges.iter().enumerate() {
            if e == NO_EDGE {
                assert_eq!((f, s), (70_000, 0), "only the repeated corner's side");
            } else {
                assert!(table.sides(e as usize).contains(&((3 * f + s) as u32)));
            }
        }
    }
    assert!(table.edges.iter().all(|e| (e[1] as usize) < stray));
    let single = on(1);
    assert_eq!(single, table);
    assert_eq!(single.offsets, table.offsets);
    assert_eq!(single.edge_sides, table.edge_sides);
}
