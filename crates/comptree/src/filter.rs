//! Keeping the most significant minima and the filtered map F′.
//!
//! Split in two so that a driver can cache the expensive, selection-independent part: the
//! `core` [`Hierarchy`] (the tree, its ranked minima and the minimum spanning forest)
//! depends on the graph and the attribute only; [`select`] applies a [`Selection`] and gives F′
//! on the forest in a few linear passes.

use morphoseg_mesh::graph::{EdgeWeightedGraph, sortable_bits};
use morphoseg_mesh::tree::ComponentTree;
use morphoseg_mesh::tree::Hierarchy;
use rayon::prelude::*;

use crate::attributes::{Ranking, ranked_extinction_values};
use crate::bpt::{BinaryPartitionTree, NO_EDGE, find};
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
    // Edge ids are unique: any sort gives this one order.
    forest.par_sort_unstable();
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
    // Per node `[nearest surviving node, kept minimum it lies in]`, side by side so that the
    // top-down pass reads its parent's pair with one cache miss. Minima first, then whether
    // each node survives (a kept minimum lies below it).
    let mut node: Vec<[u32; 2]> = (0..n as u32).map(|x| [x, NONE]).collect();
    for (id, &m) in hierarchy.minima[..kept].iter().enumerate() {
        node[m as usize][1] = id as u32;
    }
    let mut surviving: Vec<bool> = node.iter().map(|&[_, m]| m != NONE).collect();
    for x in 0..n.saturating_sub(1) {
        if surviving[x] {
            surviving[tree.parents[x] as usize] = true;
        }
    }
    for x in (0..n.saturating_sub(1)).rev() {
        let [lifted, minimum] = node[tree.parents[x] as usize];
        let own = &mut node[x];
        if !surviving[x] {
            own[0] = lifted;
        }
        if own[1] == NONE {
            own[1] = minimum;
        }
    }
    drop(surviving);
    // Forest edges bucketed by the node of their level (a counting sort: each bucket stays in
    // edge id order), their endpoints copied in that order so the flood reads them in turn.
    let mut start = vec![0u32; n + 1];
    for &x in &hierarchy.forest_nodes {
        start[node[x as usize][0] as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut ordered = vec![[0u32; 2]; hierarchy.forest_nodes.len()];
    for (&x, &ends) in hierarchy.forest_nodes.iter().zip(&hierarchy.forest_edges) {
        let slot = &mut start[node[x as usize][0] as usize];
        ordered[*slot as usize] = ends;
        *slot += 1;
    }
    drop(start);
    // Union-find over the leaves, each entry `[parent, label of the set when a root]`: one
    // cache line per lookup. The lower root survives a union (which one does not change the
    // labels), and path halving keeps the trees flat.
    let mut sets: Vec<[u32; 2]> = node[..leaves]
        .iter()
        .enumerate()
        .map(|(x, &[_, minimum])| [x as u32, minimum])
        .collect();
    drop(node);
    for &[a, b] in &ordered {
        let (ra, rb) = (find(&mut sets, a), find(&mut sets, b));
        if ra == rb {
            continue;
        }
        let (la, lb) = (sets[ra as usize][1], sets[rb as usize][1]);
        if la != NONE && lb != NONE && la != lb {
            continue; // a cut edge: both sides already drain to different minima
        }
        let (root, child) = if ra < rb { (ra, rb) } else { (rb, ra) };
        sets[child as usize][0] = root;
        sets[root as usize][1] = if la == NONE { lb } else { la };
    }
    drop(ordered);
    // A parent always has the lower index, so one pass in index order points every leaf at
    // its root; the labels are then read in parallel.
    for x in 0..leaves {
        let parent = sets[x][0] as usize;
        sets[x][0] = sets[parent][0];
    }
    let labels: Vec<u32> = (0..leaves as u32)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|x| match sets[sets[x as usize][0] as usize][1] {
            NONE => kept as u32 + x,
            region => region,
        })
        .collect();
    (
        morphoseg_mesh::tree::Segmentation::from_labels(&labels),
        kept as u32,
    )
}
