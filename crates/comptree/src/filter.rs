//! Keeping the most significant minima and the filtered map F′.
//!
//! Split in two so that a driver can cache the expensive, selection-independent part:
//! [`Hierarchy`] (the tree, its ranked minima and the minimum spanning forest) depends on the
//! graph and the attribute only; [`Hierarchy::select`] applies a [`Selection`] and gives F′ on
//! the forest in a few linear passes.

use morphoseg_core::graph::{EdgeWeightedGraph, sortable_bits};
use morphoseg_core::tree::ComponentTree;

use crate::attributes::extinction_values;
use crate::bpt::{BinaryPartitionTree, NO_EDGE};
use crate::{Attribute, Selection, TreeParams};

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

/// Everything about the minima that does not depend on how many are kept.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Hierarchy {
    /// The canonical component tree.
    pub tree: ComponentTree,
    /// Every minimum (a tree node), most significant first.
    pub minima: Vec<u32>,
    /// Extinction value of each minimum, same order (non-increasing).
    pub extinction: Vec<f64>,
    /// Connected components of the graph.
    pub components: u32,
    /// Ids of the graph edges in the minimum spanning forest, ascending.
    pub forest_edges: Vec<u32>,
    /// For each forest edge, the tree node it belongs to.
    pub forest_nodes: Vec<u32>,
}

/// The kept minima and F′ on the spanning forest.
#[derive(Clone, Debug, PartialEq)]
pub struct Selected {
    /// How many of `minima` (a prefix) are kept.
    pub kept: u32,
    /// F′ on each forest edge (in [`Hierarchy::forest_edges`] order).
    pub forest_weights: Vec<f64>,
}

impl Hierarchy {
    /// Ranks the minima of `tree` (built from `bpt`, with `node_of_bpt` from
    /// [`crate::canonical_tree`]) by `attribute`.
    ///
    /// Ranking: extinction value, largest first; equal values go to the minimum with the lower
    /// node index (the one that formed first in edge order).
    #[must_use]
    pub fn new(
        bpt: &BinaryPartitionTree,
        tree: ComponentTree,
        node_of_bpt: &[u32],
        vertex_areas: Option<&[f64]>,
        attribute: Attribute,
    ) -> Self {
        let (minima, extinction) = extinction_values(&tree, vertex_areas, attribute);
        // Sort packed (descending extinction, node) keys: unique, so the order is total.
        let mut ranked: Vec<(u64, u32, u32)> = minima
            .iter()
            .zip(&extinction)
            .enumerate()
            .map(|(i, (&m, &e))| (!sortable_bits(e), m, i as u32))
            .collect();
        ranked.sort_unstable();
        let leaves = bpt.leaf_count as usize;
        let mut forest: Vec<(u32, u32)> = bpt
            .building_edge
            .iter()
            .enumerate()
            .filter(|&(_, &e)| e != NO_EDGE)
            .map(|(i, &e)| (e, node_of_bpt[leaves + i]))
            .collect();
        forest.sort_unstable();
        Self {
            minima: ranked.iter().map(|&(_, m, _)| m).collect(),
            extinction: ranked
                .iter()
                .map(|&(_, _, i)| extinction[i as usize])
                .collect(),
            tree,
            components: bpt.components,
            forest_edges: forest.iter().map(|&(e, _)| e).collect(),
            forest_nodes: forest.iter().map(|&(_, n)| n).collect(),
        }
    }

    /// How many minima `selection` keeps (at least one per connected component).
    #[must_use]
    pub fn kept(&self, selection: Selection) -> usize {
        let extinction = &self.extinction;
        let never_extinct = extinction.iter().filter(|e| **e == f64::INFINITY).count();
        match selection {
            Selection::All => extinction.len(),
            Selection::Regions(n) => (n as usize).clamp(never_extinct, extinction.len()),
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
        }
    }

    /// Keeps the minima `selection` asks for and computes F′ on the forest: a node survives
    /// when a kept minimum lies below it, and a removed node takes the level of its nearest
    /// surviving ancestor.
    #[must_use]
    pub fn select(&self, selection: Selection) -> Selected {
        let kept = self.kept(selection);
        let tree = &self.tree;
        let n = tree.len();
        let mut surviving = vec![false; n];
        for &m in &self.minima[..kept] {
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
        Selected {
            kept: kept as u32,
            forest_weights: self
                .forest_nodes
                .iter()
                .map(|&node| level[node as usize])
                .collect(),
        }
    }

    /// The forest as a graph (forest edges in id order), for a watershed of F′ that never
    /// looks at the +∞ edges.
    pub fn forest_graph(
        &self,
        graph: &EdgeWeightedGraph,
        forest_weights: Vec<f64>,
    ) -> Result<EdgeWeightedGraph, morphoseg_core::graph::GraphError> {
        let edges = self
            .forest_edges
            .iter()
            .map(|&e| graph.edges[e as usize])
            .collect();
        EdgeWeightedGraph::from_edges(graph.vertex_count, edges, forest_weights)
    }
}

/// Ranks the minima of `tree`, keeps those `params.selection` asks for and computes F′ on every
/// edge of `graph`.
#[must_use]
pub fn filter_minima(
    graph: &EdgeWeightedGraph,
    bpt: &BinaryPartitionTree,
    tree: ComponentTree,
    node_of_bpt: &[u32],
    vertex_areas: Option<&[f64]>,
    params: &TreeParams,
) -> FilteredTree {
    let hierarchy = Hierarchy::new(bpt, tree, node_of_bpt, vertex_areas, params.attribute);
    let selected = hierarchy.select(params.selection);
    let mut filtered_weights = vec![f64::INFINITY; graph.edges.len()];
    for (&e, &w) in hierarchy.forest_edges.iter().zip(&selected.forest_weights) {
        filtered_weights[e as usize] = w;
    }
    FilteredTree {
        tree: hierarchy.tree,
        minima: hierarchy.minima,
        extinction: hierarchy.extinction,
        kept: selected.kept,
        components: hierarchy.components,
        filtered_weights,
    }
}
