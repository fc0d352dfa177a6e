//! Hand-checked merges on a strip of faces, and properties on random labelings.

use morphoseg_mesh::graph::{DualGraph, EdgeWeightedGraph};
use morphoseg_mesh::tree::Segmentation;
use proptest::prelude::*;

use super::*;

/// A strip of `n` unit-area faces, face `i` joined to `i + 1` (and `extra` more edges).
fn strip(n: u32, extra: &[[u32; 2]]) -> DualGraph {
    let mut edges: Vec<[u32; 2]> = (0..n - 1).map(|i| [i, i + 1]).collect();
    edges.extend_from_slice(extra);
    let m = edges.len();
    DualGraph {
        graph: EdgeWeightedGraph::from_edges(n, edges, vec![1.0; m]).unwrap(),
        mesh_edges: (0..m as u32).map(|e| [e, e + 1]).collect(),
        face_areas: vec![1.0; n as usize],
    }
}

fn merged(graph: &DualGraph, labels: &[u32], fraction: f64) -> Vec<u32> {
    let params = MergeParams {
        min_region: fraction.try_into().unwrap(),
    };
    merge_small_regions(graph, &Segmentation::from_labels(labels), &params)
        .unwrap()
        .labels
}

#[test]
fn a_small_region_joins_the_neighbour_it_shares_most_with() {
    // 0 0 0 | 1 | 2 2 2: region 1 (1 of 7 faces) touches both once; ties go to the lower label.
    let graph = strip(7, &[]);
    assert_eq!(
        merged(&graph, &[0, 0, 0, 1, 2, 2, 2], 0.2),
        [0, 0, 0, 0, 1, 1, 1]
    );
    // An extra edge between faces 3 and 5 makes region 2 the longer boundary.
    let graph = strip(7, &[[3, 5]]);
    assert_eq!(
        merged(&graph, &[0, 0, 0, 1, 2, 2, 2], 0.2),
        [0, 0, 0, 1, 1, 1, 1]
    );
}

#[test]
fn merged_regions_grow_until_none_is_small() {
    // Two specks between two parts (threshold 2.5 faces): speck 1 shares two edges with
    // speck 2 and joins it; their union (2 faces) is still small and joins the lower part.
    let graph = strip(10, &[[4, 5]]);
    let labels = [0, 0, 0, 0, 1, 2, 3, 3, 3, 3];
    assert_eq!(
        merged(&graph, &labels, 0.25),
        [0, 0, 0, 0, 0, 0, 1, 1, 1, 1]
    );
}

#[test]
fn off_or_below_every_region_changes_nothing() {
    let graph = strip(6, &[]);
    let labels = [0, 0, 1, 1, 2, 2];
    assert_eq!(merged(&graph, &labels, 0.0), labels);
    assert_eq!(merged(&graph, &labels, 0.1), labels);
    assert!(AreaFraction::try_from(1.0).is_err());
    assert!(AreaFraction::try_from(-0.1).is_err());
}

#[test]
fn a_small_separate_component_stays() {
    // Faces 0–4 joined; face 5 alone (no dual edge): its region has no neighbour.
    let mut graph = strip(5, &[]);
    graph.graph =
        EdgeWeightedGraph::from_edges(6, graph.graph.edges.clone(), vec![1.0; 4]).unwrap();
    graph.face_areas.push(1.0);
    assert_eq!(merged(&graph, &[0, 0, 0, 0, 0, 1], 0.5), [0, 0, 0, 0, 0, 1]);
}

#[test]
fn labels_of_another_graph_are_an_error() {
    let graph = strip(4, &[]);
    let labels = Segmentation::from_labels(&[0, 1]);
    assert!(matches!(
        merge_small_regions(&graph, &labels, &MergeParams::default()),
        Err(MergeError::LengthMismatch { .. })
    ));
}

proptest! {
    /// Every region left is at least the threshold, or has no neighbour; merging only joins
    /// regions (each old region lies inside one new region).
    #[test]
    fn merging_coarsens_and_leaves_no_small_connected_region(
        raw in proptest::collection::vec(0u32..6, 2..40),
        fraction in 0.0f64..0.9,
    ) {
        let graph = strip(raw.len() as u32, &[]);
        let before = Segmentation::from_labels(&raw);
        let params = MergeParams { min_region: fraction.try_into().unwrap() };
        let after = merge_small_regions(&graph, &before, &params).unwrap();
        after.validate().unwrap();
        prop_assert!(after.region_count <= before.region_count);
        let mut image = vec![u32::MAX; before.region_count as usize];
        for (old, new) in before.labels.iter().zip(&after.labels) {
            let slot = &mut image[*old as usize];
            prop_assert!(*slot == u32::MAX || *slot == *new);
            *slot = *new;
        }
        if after.region_count > 1 {
            let mut area = vec![0.0; after.region_count as usize];
            for &l in &after.labels {
                area[l as usize] += 1.0;
            }
            let threshold = fraction * raw.len() as f64;
            prop_assert!(area.iter().all(|&a| a >= threshold), "{area:?} < {threshold}");
        }
    }
}
