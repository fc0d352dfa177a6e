//! Regional minima of an edge map.
//!
//! A minimum is a connected set of edges at one level k, with their vertices, such that every
//! other edge touching it is higher than k (an isolated vertex is a minimum on its own). Every
//! vertex of a minimum has k as its lowest incident weight, so the candidate edges are those
//! at the lowest level of both endpoints; a connected set of candidates is a minimum unless
//! one of its vertices has a level-k edge down to a vertex whose lowest edge is lower.

use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_mesh::union_find::UnionFind;
use rayon::prelude::*;

/// Minimum of each vertex.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Minima {
    /// #V: the minimum (`0..count`, numbered by first vertex) each vertex belongs to, or
    /// [`Minima::NONE`].
    pub label: Vec<u32>,
    /// Number of minima.
    pub count: u32,
}

impl Minima {
    /// A vertex in no minimum.
    pub const NONE: u32 = u32::MAX;
}

/// The minima of `weights` on `graph` (weights checked by the caller: no NaN).
#[must_use]
pub fn minima(graph: &EdgeWeightedGraph, weights: &[f64]) -> Minima {
    let v = graph.vertex_count as usize;
    // Per vertex, from its adjacency (in parallel): its lowest incident weight.
    let lowest: Vec<f64> = (0..graph.vertex_count)
        .into_par_iter()
        .with_min_len(1 << 12)
        .map(|x| {
            graph
                .neighbours(x)
                .iter()
                .map(|&[_, e]| weights[e as usize])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    // Per vertex: whether it has a candidate edge (at the lowest level of both ends), and
    // whether one of its lowest edges leads down to a vertex with a lower edge (a leak).
    let flags: Vec<(bool, bool)> = (0..graph.vertex_count)
        .into_par_iter()
        .with_min_len(1 << 12)
        .map(|x| {
            let own = lowest[x as usize];
            let (mut candidate, mut leak) = (false, false);
            for &[y, e] in graph.neighbours(x) {
                if weights[e as usize] == own {
                    let other = lowest[y as usize];
                    candidate |= other == own;
                    leak |= other < own;
                }
            }
            (candidate, leak)
        })
        .collect();
    let mut sets = UnionFind::new(v);
    for (&[a, b], &w) in graph.edges.iter().zip(weights) {
        if flags[a as usize].0 && w == lowest[a as usize] && w == lowest[b as usize] {
            sets.union(a, b);
        }
    }
    let mut leaks = vec![false; v];
    for x in 0..v {
        if flags[x].1 {
            let root = sets.find(x as u32) as usize;
            leaks[root] = true;
        }
    }
    let mut id_of_root = vec![Minima::NONE; v];
    let mut label = vec![Minima::NONE; v];
    let mut count = 0u32;
    for x in 0..v {
        let isolated = graph.neighbours(x as u32).is_empty();
        if !isolated && !flags[x].0 {
            continue;
        }
        let root = sets.find(x as u32) as usize;
        if leaks[root] {
            continue;
        }
        if id_of_root[root] == Minima::NONE {
            id_of_root[root] = count;
            count += 1;
        }
        label[x] = id_of_root[root];
    }
    Minima { label, count }
}
