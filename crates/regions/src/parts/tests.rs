//! Concavity on hand-checked solids, hand-checked merges on a strip, and properties on random
//! over-segmentations.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::graph::{DualGraph, EdgeWeightedGraph};
use morphoseg_mesh::topology::EdgeTable;
use morphoseg_mesh::tree::Segmentation;
use morphoseg_test_support::shapes::{axis_cube, octahedron};
use proptest::prelude::*;

use super::*;

/// The dual graph of `mesh` (zero weights: the merge does not read them).
fn dual_graph(mesh: &Mesh) -> DualGraph {
    let table = EdgeTable::new(mesh);
    let (mut edges, mut mesh_edges) = (Vec::new(), Vec::new());
    for e in 0..table.len() {
        if let &[a, b] = table.sides(e) {
            let (f, g) = (a / 3, b / 3);
            edges.push([f.min(g), f.max(g)]);
            mesh_edges.push(table.edges[e]);
        }
    }
    let m = edges.len();
    DualGraph {
        graph: EdgeWeightedGraph::from_edges(mesh.faces.len() as u32, edges, vec![0.0; m]).unwrap(),
        mesh_edges,
        face_areas: (0..mesh.faces.len()).map(|f| mesh.face_area(f)).collect(),
    }
}

fn flipped(mesh: &Mesh) -> Mesh {
    let mut mesh = mesh.clone();
    for face in &mut mesh.faces {
        face.swap(1, 2);
    }
    mesh
}

/// An L-shaped polygon (counter-clockwise, its one reflex corner at vertex 3) extruded by 1:
/// bottom vertices 0–5, top 6–11, caps fanned from the reflex corner.
fn l_prism() -> Mesh {
    let outline = [
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ];
    let mut mesh = Mesh::default();
    for z in [0.0, 1.0] {
        mesh.positions
            .extend(outline.iter().map(|&[x, y]| [x, y, z]));
    }
    for [a, b] in [[4, 5], [5, 0], [0, 1], [1, 2]] {
        mesh.faces.push([3 + 6, a + 6, b + 6]);
        mesh.faces.push([3, b, a]);
    }
    for i in 0..6 {
        let j = (i + 1) % 6;
        mesh.faces.push([i, j, j + 6]);
        mesh.faces.push([i, j + 6, i + 6]);
    }
    mesh
}

#[test]
fn a_convex_solid_has_no_concave_edge_either_way_round() {
    for mesh in [axis_cube([0.0; 3], 2.0), octahedron()] {
        for mesh in [mesh.clone(), flipped(&mesh)] {
            let graph = dual_graph(&mesh);
            let cues = EdgeCues::new(&mesh, &graph);
            assert_eq!(cues.concavity.len(), graph.graph.edges.len());
            assert!(
                cues.concavity.iter().all(|&c| c == 0.0),
                "{:?}",
                cues.concavity
            );
        }
    }
    // The cube's 12 sides are 2 long, its 6 face diagonals 2√2.
    let cube = axis_cube([0.0; 3], 2.0);
    let mut lengths = EdgeCues::new(&cube, &dual_graph(&cube)).length;
    lengths.sort_by(f64::total_cmp);
    assert_eq!(lengths.len(), 18);
    assert!(lengths[..12].iter().all(|&l| (l - 2.0).abs() < 1e-12));
    assert!(
        lengths[12..]
            .iter()
            .all(|&l| (l - 8f64.sqrt()).abs() < 1e-12)
    );
}

#[test]
fn the_reflex_corner_of_an_l_prism_is_its_only_concave_edge() {
    for mesh in [l_prism(), flipped(&l_prism())] {
        let graph = dual_graph(&mesh);
        assert_eq!(graph.graph.edges.len(), 3 * mesh.faces.len() / 2, "closed");
        let cues = EdgeCues::new(&mesh, &graph);
        for (e, &c) in cues.concavity.iter().enumerate() {
            // A right angle: 1 − cos 90°.
            let expected = if graph.mesh_edges[e] == [3, 9] {
                1.0
            } else {
                0.0
            };
            assert!(
                (c - expected).abs() < 1e-12,
                "edge {:?}: {c}",
                graph.mesh_edges[e]
            );
        }
    }
}

/// A strip of `n` unit faces, face `i` joined to `i + 1` by an edge of length 1 and the given
/// concavity.
fn strip(concavity: &[f64]) -> (DualGraph, EdgeCues) {
    let n = concavity.len() as u32 + 1;
    let edges: Vec<[u32; 2]> = (0..n - 1).map(|i| [i, i + 1]).collect();
    let m = edges.len();
    let graph = DualGraph {
        graph: EdgeWeightedGraph::from_edges(n, edges, vec![0.0; m]).unwrap(),
        mesh_edges: (0..m as u32).map(|e| [e, e + 1]).collect(),
        face_areas: vec![1.0; n as usize],
    };
    let cues = EdgeCues {
        length: vec![1.0; m],
        concavity: concavity.to_vec(),
    };
    (graph, cues)
}

fn params(size: f64) -> PartParams {
    PartParams {
        part_merge: 4.0.try_into().unwrap(),
        part_size: size.try_into().unwrap(),
    }
}

fn merged(concavity: &[f64], over: &[u32], regions: u32, size: f64) -> Vec<u32> {
    let (graph, cues) = strip(concavity);
    merge_parts(
        &graph,
        &cues,
        &Segmentation::from_labels(over),
        regions,
        &params(size),
    )
    .unwrap()
    .labels
}

#[test]
fn the_most_concave_boundary_is_the_one_left() {
    // Regions 0 | 1 | 2 | 3 (two faces each); only the boundary between 1 and 2 is concave.
    let concavity = [0.0, 0.1, 0.0, 0.5, 0.0, 0.1, 0.0];
    let over = [0, 0, 1, 1, 2, 2, 3, 3];
    assert_eq!(merged(&concavity, &over, 2, 0.0), [0, 0, 0, 0, 1, 1, 1, 1]);
    assert_eq!(merged(&concavity, &over, 2, 1.0), [0, 0, 0, 0, 1, 1, 1, 1]);
    // Three regions: boundaries 0|1 and 2|3 are as concave; the lower labels merge first.
    assert_eq!(merged(&concavity, &over, 3, 0.0), [0, 0, 0, 0, 1, 1, 2, 2]);
    // Nothing to merge when as many regions are asked as there are.
    assert_eq!(merged(&concavity, &over, 4, 0.0), over);
}

#[test]
fn the_size_term_merges_a_speck_across_a_deeper_crease_first() {
    // A one-face speck (region 0) behind a crease of 0.3, and two six-face regions behind 0.2.
    let mut concavity = vec![0.0; 12];
    concavity[0] = 0.3;
    concavity[6] = 0.2;
    let over: Vec<u32> = [0].into_iter().chain([1; 6]).chain([2; 6]).collect();
    let by_concavity = merged(&concavity, &over, 2, 0.0);
    assert_eq!(&by_concavity[..8], &[0, 1, 1, 1, 1, 1, 1, 1]);
    let by_cost = merged(&concavity, &over, 2, 1.0);
    assert_eq!(&by_cost[..7], &[0; 7]);
    assert_eq!(&by_cost[7..], &[1; 6]);
}

#[test]
fn separate_components_stay_apart_and_lengths_are_checked() {
    let (mut graph, cues) = strip(&[0.0]);
    graph.graph = EdgeWeightedGraph::from_edges(3, vec![[0, 1]], vec![0.0]).unwrap();
    graph.face_areas = vec![1.0; 3];
    let over = Segmentation::from_labels(&[0, 1, 2]);
    let out = merge_parts(&graph, &cues, &over, 1, &params(0.5)).unwrap();
    assert_eq!(out.labels, [0, 0, 1]);
    let short = EdgeCues {
        length: Vec::new(),
        concavity: Vec::new(),
    };
    assert!(matches!(
        merge_parts(&graph, &short, &over, 1, &params(0.5)),
        Err(MergeError::CueMismatch { cues: 0, edges: 1 })
    ));
}

proptest! {
    /// On a strip (one component), the result coarsens the over-segmentation into exactly
    /// min(asked, its regions) regions, whatever the cues.
    #[test]
    fn merges_coarsen_to_the_asked_count(
        over in prop::collection::vec(0u32..12, 2..60),
        seed in prop::collection::vec(0.0f64..1.0, 60),
        regions in 1u32..12,
        size in 0.0f64..2.0,
    ) {
        let over = Segmentation::from_labels(&over);
        let concavity = &seed[..over.labels.len() - 1];
        let (graph, cues) = strip(concavity);
        let out = merge_parts(&graph, &cues, &over, regions, &params(size)).unwrap();
        prop_assert_eq!(out.region_count, regions.min(over.region_count));
        let mut image = vec![u32::MAX; over.region_count as usize];
        for (&o, &m) in over.labels.iter().zip(&out.labels) {
            let slot = &mut image[o as usize];
            prop_assert!(*slot == u32::MAX || *slot == m, "region {} split", o);
            *slot = m;
        }
    }
}
