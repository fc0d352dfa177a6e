//! Kruskal relative to the minima: the production watershed cut.

use morphoseg_mesh::graph::{EdgeWeightedGraph, sorted_edge_order};
use morphoseg_mesh::union_find::UnionFind;
use rayon::prelude::*;

use crate::minima::Minima;

/// Region (minimum id) of every vertex.
pub fn spanning_forest(graph: &EdgeWeightedGraph, weights: &[f64], minima: &Minima) -> Vec<u32> {
    let v = graph.vertex_count as usize;
    let mut sets = UnionFind::new(v);
    // Label of each union-find root: the minimum its component has reached, if any.
    let mut label = minima.label.clone();
    // The forest ends with one tree per minimum: V − count links, then nothing can change.
    let mut links_left = v.saturating_sub(minima.count as usize);
    // Endpoints in sorted order, gathered in parallel up front rather than one cache miss per
    // edge inside the dependent union-find loop.
    let endpoints: Vec<[u32; 2]> = sorted_edge_order(weights)
        .par_iter()
        .with_min_len(1 << 14)
        .map(|&e| graph.edges[e as usize])
        .collect();
    for &[a, b] in &endpoints {
        if links_left == 0 {
            break;
        }
        let (ra, rb) = (sets.find(a), sets.find(b));
        if ra == rb {
            continue;
        }
        let (la, lb) = (label[ra as usize], label[rb as usize]);
        if la != Minima::NONE && lb != Minima::NONE && la != lb {
            continue; // a cut edge: both sides already drain to different minima
        }
        let root = sets.link(ra, rb);
        label[root as usize] = if la == Minima::NONE { lb } else { la };
        links_left -= 1;
    }
    (0..v as u32)
        .map(|x| label[sets.find(x) as usize])
        .collect()
}
