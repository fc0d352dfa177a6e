//! The component tree against a plain definition on random graphs: every internal node is a
//! connected component of the edges at or below its level, strictly below its parent's level,
//! and every such component (that is not a single vertex) is a node.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;

use morphoseg_comptree::{binary_partition_tree, canonical_tree};
use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_mesh::union_find::UnionFind;
use proptest::prelude::*;

/// Leaf sets of every internal node (the +∞ root of a disconnected graph excluded).
fn node_sets(g: &EdgeWeightedGraph) -> BTreeSet<(Vec<u32>, u64)> {
    let (tree, _) = canonical_tree(&binary_partition_tree(g));
    tree.validate().unwrap();
    let leaves = tree.leaf_count as usize;
    let mut sets: Vec<Vec<u32>> = vec![Vec::new(); tree.len()];
    for leaf in 0..leaves {
        let mut node = leaf;
        loop {
            sets[node].push(leaf as u32);
            if node + 1 == tree.len() {
                break;
            }
            node = tree.parents[node] as usize;
        }
    }
    for node in leaves..tree.len() - 1 {
        assert!(tree.altitudes[tree.parents[node] as usize] > tree.altitudes[node]);
    }
    (leaves..tree.len())
        .filter(|&n| tree.altitudes[n].is_finite())
        .map(|n| (sets[n].clone(), tree.altitudes[n].to_bits()))
        .collect()
}

/// The same sets by definition: for every distinct level, the components of the subgraph of
/// edges at or below it that have an edge at that level and did not exist at a lower level.
fn reference_sets(g: &EdgeWeightedGraph) -> BTreeSet<(Vec<u32>, u64)> {
    let mut levels: Vec<f64> = g.weights.clone();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let mut result = BTreeSet::new();
    let mut seen = BTreeSet::new();
    for &level in &levels {
        let mut sets = UnionFind::new(g.vertex_count as usize);
        for (&[a, b], &w) in g.edges.iter().zip(&g.weights) {
            if w <= level {
                sets.union(a, b);
            }
        }
        let mut at_level = BTreeSet::new();
        for (&[a, _], &w) in g.edges.iter().zip(&g.weights) {
            if w == level {
                at_level.insert(sets.find(a));
            }
        }
        for root in at_level {
            let members: Vec<u32> = (0..g.vertex_count)
                .filter(|&x| sets.find(x) == root)
                .collect();
            if seen.insert(members.clone()) {
                result.insert((members, level.to_bits()));
            }
        }
    }
    result
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn canonical_tree_is_the_quasi_flat_zone_hierarchy(
        vertices in 1u32..14,
        raw_edges in proptest::collection::vec((0u32..14, 0u32..14, 0u8..4), 0..30),
    ) {
        let (edges, weights): (Vec<[u32; 2]>, Vec<f64>) = raw_edges
            .into_iter()
            .filter(|&(a, b, _)| a < vertices && b < vertices && a != b)
            .map(|(a, b, w)| ([a, b], f64::from(w)))
            .unzip();
        let g = EdgeWeightedGraph::from_edges(vertices, edges, weights).unwrap();
        prop_assert_eq!(node_sets(&g), reference_sets(&g));
    }
}
