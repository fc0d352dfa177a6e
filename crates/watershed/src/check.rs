//! Checking that a partition is a watershed cut (the drop-of-water principle).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use morphoseg_mesh::graph::{EdgeWeightedGraph, sortable_bits};

use crate::minima::{Minima, minima};

/// Why a partition is not a watershed cut of a map.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CutViolation {
    /// Labels do not match the graph.
    #[error("{found} labels for {expected} vertices")]
    LabelCount {
        /// Graph vertices.
        expected: usize,
        /// Labels given.
        found: usize,
    },
    /// A region holds no minimum, or several.
    #[error("region {region} holds {minima} minima (exactly one expected)")]
    MinimaPerRegion {
        /// The region.
        region: u32,
        /// Minima inside it.
        minima: usize,
    },
    /// A minimum is split between regions.
    #[error("minimum {minimum} is split between regions")]
    SplitMinimum {
        /// The minimum.
        minimum: u32,
    },
    /// A region is not connected.
    #[error("region {region} is not connected (vertex {vertex} cannot reach its minimum)")]
    Disconnected {
        /// The region.
        region: u32,
        /// A vertex cut off from the region's minimum.
        vertex: u32,
    },
    /// A cut edge whose drop of water does not run down into both regions' minima.
    #[error(
        "cut edge {edge} at {weight}: a drop of water from it cannot run down into the minimum of region {region}"
    )]
    NotDropOfWater {
        /// The edge.
        edge: u32,
        /// Its weight.
        weight: f64,
        /// The region it cannot drain into.
        region: u32,
    },
}

/// Verifies that `labels` is a watershed cut of `weights` (Cousty et al. 2009, definition by
/// the drop of water): every region is connected and holds exactly one minimum, and from each
/// cut edge `{x, y}` a descending path (non-increasing weights, all at most the edge's)
/// leads from `x` into the minimum of `x`'s region, and likewise from `y`.
///
/// Computes, per vertex, the lowest possible first step of a descending path to its region's
/// minimum (Dijkstra-like, in increasing order of that step), then checks every cut edge.
pub fn check_watershed_cut(
    graph: &EdgeWeightedGraph,
    weights: &[f64],
    labels: &[u32],
) -> Result<(), CutViolation> {
    let v = graph.vertex_count as usize;
    if labels.len() != v {
        return Err(CutViolation::LabelCount {
            expected: v,
            found: labels.len(),
        });
    }
    let m = minima(graph, weights);
    let regions = labels.iter().copied().max().map_or(0, |l| l as usize + 1);
    let mut minimum_of_region = vec![Minima::NONE; regions];
    let mut region_of_minimum = vec![u32::MAX; m.count as usize];
    let mut minima_in_region = vec![0usize; regions];
    for x in 0..v {
        let minimum = m.label[x];
        if minimum == Minima::NONE {
            continue;
        }
        let region = labels[x];
        match region_of_minimum[minimum as usize] {
            u32::MAX => {
                region_of_minimum[minimum as usize] = region;
                minima_in_region[region as usize] += 1;
                minimum_of_region[region as usize] = minimum;
            }
            r if r != region => return Err(CutViolation::SplitMinimum { minimum }),
            _ => {}
        }
    }
    if let Some(region) = (0..regions).find(|&r| minima_in_region[r] != 1) {
        return Err(CutViolation::MinimaPerRegion {
            region: region as u32,
            minima: minima_in_region[region],
        });
    }
    // first_step[x]: the lowest first edge of a descending path from x to its region's minimum
    // inside the region (−∞ in the minimum itself).
    let mut first_step = vec![f64::INFINITY; v];
    let mut done = vec![false; v];
    let mut queue: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::new();
    for x in 0..v {
        if m.label[x] != Minima::NONE {
            first_step[x] = f64::NEG_INFINITY;
            queue.push(Reverse((sortable_bits(f64::NEG_INFINITY), x as u32)));
        }
    }
    while let Some(Reverse((_, x))) = queue.pop() {
        if done[x as usize] {
            continue;
        }
        done[x as usize] = true;
        let step = first_step[x as usize];
        for &[y, e] in graph.neighbours(x) {
            let w = weights[e as usize];
            // From y, the edge to x then x's path: descending when w ≥ x's first step.
            if labels[y as usize] == labels[x as usize]
                && !done[y as usize]
                && w >= step
                && w < first_step[y as usize]
            {
                first_step[y as usize] = w;
                queue.push(Reverse((sortable_bits(w), y)));
            }
        }
    }
    if let Some(x) = (0..v).find(|&x| first_step[x] == f64::INFINITY && !done[x]) {
        // Either cut off from the minimum, or only reachable by climbing.
        return Err(CutViolation::Disconnected {
            region: labels[x],
            vertex: x as u32,
        });
    }
    for (e, (&[a, b], &w)) in graph.edges.iter().zip(weights).enumerate() {
        if labels[a as usize] == labels[b as usize] {
            continue;
        }
        for x in [a, b] {
            if first_step[x as usize] > w {
                return Err(CutViolation::NotDropOfWater {
                    edge: e as u32,
                    weight: w,
                    region: labels[x as usize],
                });
            }
        }
    }
    Ok(())
}
