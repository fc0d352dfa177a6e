//! Keeping the most significant minima and the filtered map F′.
//!
//! Split in two so that a driver can cache the expensive, selection-independent part: the
//! `core` [`Hierarchy`] (the tree, its ranked minima and the minimum spanning forest)
//! depends on the graph and the attribute only; [`select`] applies a [`Selection`] and gives F′
//! on the forest in a few linear passes.

use morphoseg_mesh::graph::{EdgeWeightedGraph, sortable_bits};
use morphoseg_mesh::tree::ComponentTree;
use morphoseg_mesh::tree::Hierarchy;

use crate::attributes::{Ranking, ranked_extinction_values};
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

/// The kept minima and F′ on the spanning forest.
#[derive(Clone, Debug, PartialEq)]
pub struct Selected {
    /// How many of `minima` (a prefix) are kept.
    pub kept: u32,
    /// F′ on each forest edge (in [`Hierarchy::forest_edges`] order).
    pub forest_weights: Vec<f64>,
}

/// Ranks the minima of `tree` (built from `bpt`, with `node_of_bpt` from
/// [`crate::canonical_tree`]) by `attribute`, and returns the hierarchy with the graph edge id of
/// every forest edge (ascending).
///
/// Ranking: extinction value, largest first; equal values go to the minimum with the lower node
/// index (the one that formed first in edge order).
pub(crate) fn rank_minima(
    graph: &EdgeWeightedGraph,
    bpt: &BinaryPartitionTree,
    tree: ComponentTree,
    node_of_bpt: &[u32],
    vertex_areas: Option<&[f64]>,
    ranking: &Ranking<'_>,
) -> (Hierarchy, Vec<u32>) {
    let (minima, extinction) = ranked_extinction_values(&tree, vertex_areas, ranking);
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
    let hierarchy = Hierarchy {
        minima: ranked.iter().map(|&(_, m, _)| m).collect(),
        extinction: ranked
            .iter()
            .map(|&(_, _, i)| extinction[i as usize])
            .collect(),
        tree,
        attribute: ranking.attribute.name().to_owned(),
        components: bpt.components,
        forest_edges: forest
            .iter()
            .map(|&(e, _)| graph.edges[e as usize])
            .collect(),
        forest_nodes: forest.iter().map(|&(_, n)| n).collect(),
    };
    (hierarchy, forest.iter().map(|&(e, _)| e).collect())
}

/// How many minima `selection` keeps (at least one per connected component).
#[must_use]
pub fn kept(hierarchy: &Hierarchy, selection: Selection) -> usize {
    let extinction = &hierarchy.extinction;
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

/// Keeps the minima `selection` asks for and computes F′ on the forest: a node survives when a
/// kept minimum lies below it, and a removed node takes the level of its nearest surviving
/// ancestor.
#[must_use]
pub fn select(hierarchy: &Hierarchy, selection: Selection) -> Selected {
    let kept = kept(hierarchy, selection);
    let tree = &hierarchy.tree;
    let n = tree.len();
    let mut surviving = vec![false; n];
    for &m in &hierarchy.minima[..kept] {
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
        forest_weights: hierarchy
            .forest_nodes
            .iter()
            .map(|&node| level[node as usize])
            .collect(),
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
    let (hierarchy, forest_edge_ids) = rank_minima(
        graph,
        bpt,
        tree,
        node_of_bpt,
        vertex_areas,
        &Ranking::by(params.attribute),
    );
    let selected = select(&hierarchy, params.selection);
    let mut filtered_weights = vec![f64::INFINITY; graph.edges.len()];
    for (&e, &w) in forest_edge_ids.iter().zip(&selected.forest_weights) {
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

/// The watershed cut of F′ (see [`select`]) on the spanning forest, straight from the
/// hierarchy, and how many minima it kept. The same partition as Kruskal relative to the minima
/// over the forest edges in (F′, edge id) order, without sorting them: the kept minima are the
/// minima of F′, every forest edge is at the level of its nearest surviving node, and the edges
/// of one surviving node touch its subtree only, so taking the nodes in index order (altitude
/// order along every path to the root) and each node's edges in id order floods each subtree in
/// the same order. A vertex with no forest edge is a region of its own.
#[must_use]
pub fn cut(
    hierarchy: &Hierarchy,
    selection: Selection,
) -> (morphoseg_mesh::tree::Segmentation, u32) {
    const NONE: u32 = u32::MAX;
    let kept = kept(hierarchy, selection);
    let tree = &hierarchy.tree;
    let n = tree.len();
    let leaves = tree.leaf_count as usize;
    // Minimum id of each kept-minimum node, then of every node below one.
    let mut minimum = vec![NONE; n];
    for (id, &m) in hierarchy.minima[..kept].iter().enumerate() {
        minimum[m as usize] = id as u32;
    }
    let mut surviving: Vec<bool> = minimum.iter().map(|&m| m != NONE).collect();
    for node in 0..n.saturating_sub(1) {
        if surviving[node] {
            surviving[tree.parents[node] as usize] = true;
        }
    }
    // The nearest surviving node of each node (itself when it survives), and the minimum a
    // node below a kept minimum belongs to: both top-down.
    let mut lifted: Vec<u32> = (0..n as u32).collect();
    for node in (0..n.saturating_sub(1)).rev() {
        let parent = tree.parents[node] as usize;
        if !surviving[node] {
            lifted[node] = lifted[parent];
        }
        if minimum[node] == NONE {
            minimum[node] = minimum[parent];
        }
    }
    // Forest edges bucketed by the node of their level (a counting sort: each bucket stays in
    // edge id order).
    let mut start = vec![0u32; n + 1];
    for &node in &hierarchy.forest_nodes {
        start[lifted[node as usize] as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut order = vec![0u32; hierarchy.forest_nodes.len()];
    for (e, &node) in hierarchy.forest_nodes.iter().enumerate() {
        let slot = &mut start[lifted[node as usize] as usize];
        order[*slot as usize] = e as u32;
        *slot += 1;
    }
    drop(start);
    let mut sets = morphoseg_mesh::union_find::UnionFind::new(leaves);
    let mut label: Vec<u32> = minimum[..leaves].to_vec();
    for &e in &order {
        let [a, b] = hierarchy.forest_edges[e as usize];
        let (ra, rb) = (sets.find(a), sets.find(b));
        if ra == rb {
            continue;
        }
        let (la, lb) = (label[ra as usize], label[rb as usize]);
        if la != NONE && lb != NONE && la != lb {
            continue; // a cut edge: both sides already drain to different minima
        }
        let root = sets.link(ra, rb);
        label[root as usize] = if la == NONE { lb } else { la };
    }
    let labels: Vec<u32> = (0..leaves as u32)
        .map(|x| match label[sets.find(x) as usize] {
            NONE => kept as u32 + x,
            region => region,
        })
        .collect();
    (
        morphoseg_mesh::tree::Segmentation::from_labels(&labels),
        kept as u32,
    )
}
