//! The binary partition tree by altitude ordering (Kruskal) and its canonical form.

use morphoseg_mesh::graph::{EdgeWeightedGraph, sorted_edge_order};
use morphoseg_mesh::tree::ComponentTree;
use rayon::prelude::*;

/// Marks "no edge" in [`BinaryPartitionTree::building_edge`] (the extra root of a
/// disconnected graph).
pub const NO_EDGE: u32 = u32::MAX;

/// Kruskal's merge history: leaves `0..V`, then one node per edge of the minimum spanning
/// forest in merge order (Higra's `bpt_canonical`), then, when the graph is disconnected, one
/// root at +∞ over the component roots.
#[derive(Clone, Debug, PartialEq)]
pub struct BinaryPartitionTree {
    /// Number of leaves.
    pub leaf_count: u32,
    /// Parent of every node; the root is its own parent.
    pub parents: Vec<u32>,
    /// 0 on leaves; the weight of the building edge on internal nodes (+∞ on an extra root).
    pub altitudes: Vec<f64>,
    /// Per internal node `V + i`, the edge that created it (`NO_EDGE` for an extra root).
    pub building_edge: Vec<u32>,
    /// Connected components of the graph.
    pub components: u32,
}

/// Root of `x` in a union-find whose entries hold the parent first (and what the caller keeps
/// beside it), halving the path on the way.
#[inline]
pub(crate) fn find<const N: usize>(link: &mut [[u32; N]], mut x: u32) -> u32 {
    while link[x as usize][0] != x {
        let grandparent = link[link[x as usize][0] as usize][0];
        link[x as usize][0] = grandparent;
        x = grandparent;
    }
    x
}

/// Builds the binary partition tree of `graph` (its edges in increasing weight, ties by id).
#[must_use]
pub fn binary_partition_tree(graph: &EdgeWeightedGraph) -> BinaryPartitionTree {
    let v = graph.vertex_count as usize;
    let order = sorted_edge_order(&graph.weights);
    // Endpoints in sorted order, gathered up front: independent loads that run in parallel,
    // instead of one cache miss per edge inside the dependent union-find loop.
    let endpoints: Vec<[u32; 2]> = order
        .par_iter()
        .with_min_len(1 << 14)
        .map(|&e| graph.edges[e as usize])
        .collect();
    // Union-find links with, beside each root's link, the tree node standing for its set and
    // the set's size: one cache line per lookup and per union. Union by size, path halving.
    let mut link: Vec<[u32; 3]> = (0..v as u32).map(|x| [x, x, 1]).collect();
    let mut parents: Vec<u32> = Vec::with_capacity(2 * v);
    parents.extend(0..v as u32);
    let mut altitudes = vec![0.0; v];
    altitudes.reserve(v);
    let mut building_edge = Vec::with_capacity(v.saturating_sub(1));
    let merges_needed = v.saturating_sub(1);
    for (&e, &[a, b]) in order.iter().zip(&endpoints) {
        if building_edge.len() == merges_needed {
            break;
        }
        let (ra, rb) = (find(&mut link, a), find(&mut link, b));
        if ra == rb {
            continue;
        }
        let node = parents.len() as u32;
        parents[link[ra as usize][1] as usize] = node;
        parents[link[rb as usize][1] as usize] = node;
        parents.push(node);
        altitudes.push(graph.weights[e as usize]);
        building_edge.push(e);
        let (big, small) = if link[ra as usize][2] >= link[rb as usize][2] {
            (ra, rb)
        } else {
            (rb, ra)
        };
        link[small as usize][0] = big;
        link[big as usize][2] += link[small as usize][2];
        link[big as usize][1] = node;
    }
    let components = (v - building_edge.len()) as u32;
    if components > 1 {
        let root = parents.len() as u32;
        for x in 0..v as u32 {
            if link[x as usize][0] == x {
                parents[link[x as usize][1] as usize] = root;
            }
        }
        parents.push(root);
        altitudes.push(f64::INFINITY);
        building_edge.push(NO_EDGE);
    }
    BinaryPartitionTree {
        leaf_count: v as u32,
        parents,
        altitudes,
        building_edge,
        components: components.min(v as u32),
    }
}

/// Removes every internal node at the same altitude as its parent (Higra's
/// `canonize_hierarchy`; the result is its `quasi_flat_zone_hierarchy`). Returns the tree and,
/// for every binary-tree node, the canonical node that contains it (leaves map to themselves).
/// Leaves take the altitude of their canonical parent.
#[must_use]
pub fn canonical_tree(bpt: &BinaryPartitionTree) -> (ComponentTree, Vec<u32>) {
    let n = bpt.parents.len();
    let leaves = bpt.leaf_count as usize;
    if n == 0 {
        return (ComponentTree::default(), Vec::new());
    }
    // Top-down: each internal node is represented by itself, or by its parent's representative
    // when it is at the parent's level.
    let mut representative: Vec<u32> = (0..n as u32).collect();
    for node in (leaves..n.saturating_sub(1)).rev() {
        let parent = bpt.parents[node] as usize;
        if bpt.altitudes[node] == bpt.altitudes[parent] {
            representative[node] = representative[parent];
        }
    }
    // Renumber the surviving internal nodes in increasing order.
    let mut new_index = vec![u32::MAX; n];
    let mut next = leaves as u32;
    for node in 0..n {
        if node < leaves {
            new_index[node] = node as u32;
        } else if representative[node] as usize == node {
            new_index[node] = next;
            next += 1;
        }
    }
    let count = next as usize;
    let mut parents = vec![0u32; count];
    let mut altitudes = vec![0.0; count];
    for node in 0..n {
        if node >= leaves && representative[node] as usize != node {
            continue;
        }
        let me = new_index[node] as usize;
        if node + 1 == n {
            parents[me] = me as u32;
        } else {
            let parent = representative[bpt.parents[node] as usize] as usize;
            parents[me] = new_index[parent];
        }
        if node >= leaves {
            altitudes[me] = bpt.altitudes[node];
        }
    }
    // A single-vertex graph is a lone leaf that is also the root.
    for leaf in 0..leaves.min(count) {
        altitudes[leaf] = altitudes[parents[leaf] as usize];
    }
    let node_of_bpt = (0..n)
        .map(|node| new_index[representative[node] as usize])
        .collect();
    (
        ComponentTree {
            leaf_count: bpt.leaf_count,
            parents,
            altitudes,
        },
        node_of_bpt,
    )
}
