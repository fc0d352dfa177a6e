//! Keeping the most significant minima and the filtered map F′.

use morphoseg_core::graph::{EdgeWeightedGraph, sortable_bits};
use morphoseg_core::tree::ComponentTree;

use crate::attributes::extinction_values;
use crate::bpt::{BinaryPartitionTree, NO_EDGE};
use crate::{Selection, TreeParams};

/// A component tree with its ranked minima and the filtered map.
#[derive(Clone, Debug, PartialEq)]
pub struct FilteredTree {
    /// The canonical component tree of the graph's weights.
    pub tree: ComponentTree,
    /// Every minimum (a tree node), most significant first.
    pub minima: Vec<u32>,
    /// Extinction value of each minimum, same order (non-increasing).
    pub extinction: Vec<f64>,
    /// How many of `minima` (a prefix) the filter keeps.
    pub kept: u32,
    /// Connected components of the graph (a lower bound for `kept`).
    pub components: u32,
    /// #E filtered map F′: kept branches unchanged, a removed branch at the level of its
    /// nearest kept ancestor, +∞ on edges outside the minimum spanning forest.
    pub filtered_weights: Vec<f64>,
}

/// Ranks the minima of `tree` (built from `bpt`, with `node_of_bpt` from
/// [`crate::canonical_tree`]), keeps those `params.selection` asks for and computes F′.
///
/// Ranking: extinction value, largest first; equal values go to the minimum with the lower
/// node index (the one that formed first in edge order).
#[must_use]
pub fn filter_minima(
    graph: &EdgeWeightedGraph,
    bpt: &BinaryPartitionTree,
    tree: ComponentTree,
    node_of_bpt: &[u32],
    vertex_areas: Option<&[f64]>,
    params: &TreeParams,
) -> FilteredTree {
    let (minima, extinction) = extinction_values(&tree, vertex_areas, params.attribute);
    // Sort packed (descending extinction, node) keys: unique, so the order is total.
    let mut ranked: Vec<(u64, u32, u32)> = minima
        .iter()
        .zip(&extinction)
        .enumerate()
        .map(|(i, (&m, &e))| (!sortable_bits(e), m, i as u32))
        .collect();
    ranked.sort_unstable();
    let minima: Vec<u32> = ranked.iter().map(|&(_, m, _)| m).collect();
    let extinction: Vec<f64> = ranked
        .iter()
        .map(|&(_, _, i)| extinction[i as usize])
        .collect();
    let never_extinct = extinction.iter().filter(|e| **e == f64::INFINITY).count();
    let kept = match params.selection {
        Selection::All => minima.len(),
        Selection::Regions(n) => (n as usize).clamp(never_extinct, minima.len()),
        Selection::Threshold(t) => extinction
            .iter()
            .filter(|&&e| e >= t)
            .count()
            .max(never_extinct),
        Selection::Relative(fraction) => {
            let largest = extinction.get(never_extinct).copied().unwrap_or(0.0);
            let threshold = fraction * largest;
            extinction
                .iter()
                .filter(|&&e| largest > 0.0 && e >= threshold)
                .count()
                .max(never_extinct)
        }
    };

    // A node survives when a kept minimum lies below it; a removed node takes the level of its
    // nearest surviving ancestor.
    let n = tree.len();
    let mut surviving = vec![false; n];
    for &m in &minima[..kept] {
        surviving[m as usize] = true;
    }
    for node in 0..n.saturating_sub(1) {
        if surviving[node] {
            surviving[tree.parents[node] as usize] = true;
        }
    }
    let mut level = tree.altitudes.clone();
    for node in (0..n.saturating_sub(1)).rev() {
        if !surviving[node] {
            level[node] = level[tree.parents[node] as usize];
        }
    }
    let mut filtered_weights = vec![f64::INFINITY; graph.edges.len()];
    let leaves = bpt.leaf_count as usize;
    for (i, &e) in bpt.building_edge.iter().enumerate() {
        if e != NO_EDGE {
            filtered_weights[e as usize] = level[node_of_bpt[leaves + i] as usize];
        }
    }
    FilteredTree {
        tree,
        minima,
        extinction,
        kept: kept as u32,
        components: bpt.components,
        filtered_weights,
    }
}
