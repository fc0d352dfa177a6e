//! The M-border algorithm: the readable reference for the watershed cut.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use morphoseg_mesh::graph::{EdgeWeightedGraph, sortable_bits};

use crate::minima::Minima;

/// Region (minimum id) of every vertex.
///
/// M is the union of the minima. An M-border edge has exactly one endpoint in M; taking the
/// lowest one (ties by edge id), its outside endpoint joins the minimum of the other and the
/// edge is lowered to that minimum's level (the W-thinning step); the new vertex's edges may
/// become border edges. When no border edge is left every vertex is in M, and the edges
/// between different minima are the watershed cut.
pub fn m_border(graph: &EdgeWeightedGraph, weights: &[f64], minima: &Minima) -> Vec<u32> {
    let mut label = minima.label.clone();
    let mut lowered = weights.to_vec();
    let mut level = vec![f64::INFINITY; minima.count as usize];
    for (&[a, b], &w) in graph.edges.iter().zip(weights) {
        let (la, lb) = (label[a as usize], label[b as usize]);
        if la != Minima::NONE && la == lb {
            level[la as usize] = w;
        }
    }
    let mut border: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    let is_border = |label: &[u32], e: usize| {
        let [a, b] = graph.edges[e];
        (label[a as usize] == Minima::NONE) != (label[b as usize] == Minima::NONE)
    };
    for e in 0..graph.edges.len() {
        if is_border(&label, e) {
            border.push(Reverse((sortable_bits(lowered[e]), e as u32)));
        }
    }
    while let Some(Reverse((_, e))) = border.pop() {
        let e = e as usize;
        if !is_border(&label, e) {
            continue;
        }
        let [a, b] = graph.edges[e];
        let (inside, outside) = if label[a as usize] == Minima::NONE {
            (b, a)
        } else {
            (a, b)
        };
        let minimum = label[inside as usize];
        label[outside as usize] = minimum;
        lowered[e] = level[minimum as usize];
        for &[_, f] in graph.neighbours(outside) {
            if is_border(&label, f as usize) {
                border.push(Reverse((sortable_bits(lowered[f as usize]), f)));
            }
        }
    }
    label
}
