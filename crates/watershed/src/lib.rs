//! Watershed cuts of edge-weighted graphs (Cousty, Bertrand, Najman, Couprie, "Watershed cuts:
//! minimum spanning forests and the drop of water principle", PAMI 2009).
//!
//! The minima of the edge map are found first ([`minima`]); every region of the cut is the
//! catchment basin of one minimum. Two algorithms give the cut:
//!
//! - [`Algorithm::SpanningForest`] (production): Kruskal relative to the minima — edges in
//!   increasing weight (ties by id), merging two components unless both already hold a
//!   minimum. The result is a minimum spanning forest rooted in the minima, i.e. a watershed cut.
//! - [`Algorithm::MBorder`] (readable reference): grow the minima through their border edges,
//!   lowest border edge first, lowering each edge it crosses to its minimum's level, until no
//!   vertex is outside a minimum.
//!
//! Both give the same partition whenever the cut is unique (for instance with distinct
//! weights). [`check_watershed_cut`] verifies the drop-of-water principle for any partition.
//! Labels are `0..k`, numbered by first vertex. Weights may be +∞ (the filtered map of the
//! component tree uses it off the spanning forest); NaN is an error.
//!
//! A pure function of a graph and weights: no IO, no printing, no other stage crate.

mod check;
mod mborder;
mod minima;
mod msf;

pub use check::{CutViolation, check_watershed_cut};
pub use minima::{Minima, minima};

use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_mesh::tree::Segmentation;

/// How the cut is computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Algorithm {
    /// Kruskal relative to the minima: O(E log E), the fast path.
    #[default]
    SpanningForest,
    /// Border growth from the minima with a priority queue: the textbook reference.
    MBorder,
}

/// Why a watershed cannot be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WatershedError {
    /// Weights do not match the graph.
    #[error("{found} weights for {expected} edges")]
    WeightCount {
        /// Graph edges.
        expected: usize,
        /// Weights given.
        found: usize,
    },
    /// A weight is NaN.
    #[error("edge {edge}: weight is NaN")]
    NanWeight {
        /// Offending edge.
        edge: usize,
    },
}

/// A watershed cut and the number of minima it was grown from.
#[derive(Clone, Debug, PartialEq)]
pub struct Watershed {
    /// One region per minimum, labels `0..k` by first vertex.
    pub segmentation: Segmentation,
    /// Minima of the map (= regions).
    pub minima: u32,
}

/// The watershed cut of `graph` for the edge map `weights` (one per edge; `graph.weights` for
/// the graph's own map).
pub fn watershed_cut(
    graph: &EdgeWeightedGraph,
    weights: &[f64],
    algorithm: Algorithm,
) -> Result<Watershed, WatershedError> {
    if weights.len() != graph.edges.len() {
        return Err(WatershedError::WeightCount {
            expected: graph.edges.len(),
            found: weights.len(),
        });
    }
    if let Some(edge) = weights.iter().position(|w| w.is_nan()) {
        return Err(WatershedError::NanWeight { edge });
    }
    let minima = minima(graph, weights);
    let labels = match algorithm {
        Algorithm::SpanningForest => msf::spanning_forest(graph, weights, &minima),
        Algorithm::MBorder => mborder::m_border(graph, weights, &minima),
    };
    let segmentation = Segmentation::from_labels(&labels);
    debug_assert_eq!(segmentation.region_count, minima.count);
    Ok(Watershed {
        minima: minima.count,
        segmentation,
    })
}

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();
