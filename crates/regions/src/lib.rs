//! Region-level operations on a segmentation of a mesh's dual graph: region adjacency,
//! merging regions too small to be parts, and part-level merging of an over-segmentation by
//! the lines of sight between regions ([`sight`]) and the concavity and creases of their
//! boundaries ([`parts`]).
//!
//! [`merge_small_regions`] folds every region whose area is below a fraction of the surface's
//! into the neighbour it shares the most dual edges with, smallest first, until none is left
//! (a region with no neighbour, a small separate component, stays). A watershed cut at many
//! regions leaves specks where the edge map has shallow minima; this is the region-level
//! cleanup, and the region adjacency graph it builds is where part-level merging starts.
//!
//! Pure functions of the dual graph (its edges and face areas), labels and, for the part-level
//! cues, the mesh (its adjacency, dihedral angles and ray casts through `mesh::spatial`): no
//! IO, no other stage crate.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use morphoseg_mesh::checked_number;
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::params::StageParams;
use morphoseg_mesh::tree::Segmentation;
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

pub mod parts;
pub mod sight;
pub use parts::{EdgeCues, FaceAdjacency, PartParams, merge_parts};
pub use sight::{Sight, SightSurface};

checked_number! {
    /// An area as a fraction of the surface's.
    AreaFraction(f64, wide f64) = 0.0;
    |v| v.is_finite() && (0.0..1.0).contains(&v), "a fraction of the surface's area, at least 0 and below 1"
}

/// Parameters of the region merge ([`merge_small_regions`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct MergeParams {
    /// Merge every region smaller than this fraction of the surface's area into the neighbour
    /// it shares the longest boundary with (0: off).
    #[cfg_attr(feature = "clap", arg(long, value_name = "F", default_value_t))]
    pub min_region: AreaFraction,
}

impl MergeParams {
    /// The key of the option that turns the merge on.
    pub const SWITCH: &'static str = "min_region";

    /// Whether the merge does anything: the one place that says 0 means off.
    #[must_use]
    pub fn is_on(&self) -> bool {
        self.min_region.get() > 0.0
    }
}

impl StageParams for MergeParams {}

/// Why regions cannot be merged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MergeError {
    /// The labels are not one per vertex of the graph.
    #[error("{labels} labels for a graph of {vertices} vertices")]
    LengthMismatch {
        /// Labels given.
        labels: usize,
        /// Vertices (faces) of the graph.
        vertices: usize,
    },
    /// The edge cues are not one per edge of the graph.
    #[error("{cues} edge cues for a graph of {edges} edges")]
    CueMismatch {
        /// Cues given.
        cues: usize,
        /// Edges of the graph.
        edges: usize,
    },
    /// The graph or the labels break an invariant.
    #[error("invalid input: {0}")]
    Invalid(#[from] morphoseg_mesh::InvariantError),
    /// The mesh has edges with more than two faces, where regions need a dual graph.
    #[error("{count} non-manifold edges (the first: vertices {} and {})", first[0], first[1])]
    NonManifold {
        /// Number of non-manifold edges.
        count: usize,
        /// The first one, `[a, b]` with `a < b`.
        first: [u32; 2],
    },
}

/// `segmentation` with every region below `params.min_region` of the total area merged into
/// the neighbour (through dual edges) it shares the most edges with (ties: the lower label),
/// smallest region first (ties: the lower label). Labels are renumbered by first face.
pub fn merge_small_regions(
    graph: &DualGraph,
    segmentation: &Segmentation,
    params: &MergeParams,
) -> Result<Segmentation, MergeError> {
    let labels = &segmentation.labels;
    let faces = graph.graph.vertex_count as usize;
    if labels.len() != faces || graph.face_areas.len() != faces {
        return Err(MergeError::LengthMismatch {
            labels: labels.len(),
            vertices: faces,
        });
    }
    segmentation.validate()?;
    if !params.is_on() {
        return Ok(segmentation.clone());
    }
    let k = segmentation.region_count as usize;
    let mut area = vec![0.0; k];
    for (&label, &a) in labels.iter().zip(&graph.face_areas) {
        area[label as usize] += a;
    }
    let threshold = params.min_region.get() * area.iter().sum::<f64>();
    // Shared dual edges between each pair of regions, one map per region (both directions).
    let mut shared: Vec<FxHashMap<u32, u32>> = vec![FxHashMap::default(); k];
    for &[f, g] in &graph.graph.edges {
        let (a, b) = (labels[f as usize], labels[g as usize]);
        if a != b {
            *shared[a as usize].entry(b).or_insert(0) += 1;
            *shared[b as usize].entry(a).or_insert(0) += 1;
        }
    }
    // Each region's current representative (itself while it stands): merges always fold a
    // region into a standing neighbour, so the maps above only name standing regions.
    let mut merged_into: Vec<u32> = (0..k as u32).collect();
    // Smallest first; an entry is stale when its region was merged or has grown since.
    let mut queue: BinaryHeap<Reverse<(Ordered, u32)>> = (0..k as u32)
        .filter(|&r| area[r as usize] < threshold)
        .map(|r| Reverse((Ordered(area[r as usize]), r)))
        .collect();
    while let Some(Reverse((Ordered(a), r))) = queue.pop() {
        if merged_into[r as usize] != r || a != area[r as usize] {
            continue;
        }
        let Some(target) = shared[r as usize]
            .iter()
            .map(|(&n, &count)| (count, Reverse(n)))
            .max()
            .map(|(_, Reverse(n))| n)
        else {
            continue; // no neighbour: a small separate component stays
        };
        // Fold r into target: its area, and its boundary counts into target's.
        for (n, count) in std::mem::take(&mut shared[r as usize]) {
            shared[n as usize].remove(&r);
            if n != target {
                *shared[target as usize].entry(n).or_insert(0) += count;
                *shared[n as usize].entry(target).or_insert(0) += count;
            }
        }
        merged_into[r as usize] = target;
        area[target as usize] += area[r as usize];
        if area[target as usize] < threshold {
            queue.push(Reverse((Ordered(area[target as usize]), target)));
        }
    }
    Ok(relabel(labels, &merged_into))
}

/// `labels` with every region replaced by the standing region it was merged into (following
/// `merged_into` to a region that maps to itself), renumbered by first face.
pub(crate) fn relabel(labels: &[u32], merged_into: &[u32]) -> Segmentation {
    let standing = |mut r: u32| {
        while merged_into[r as usize] != r {
            r = merged_into[r as usize];
        }
        r
    };
    let merged: Vec<u32> = labels.iter().map(|&l| standing(l)).collect();
    Segmentation::from_labels(&merged)
}

/// A finite value ordered by `total_cmp` (areas, merge costs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Ordered(pub(crate) f64);

impl Eq for Ordered {}

impl PartialOrd for Ordered {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ordered {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();

#[cfg(test)]
mod tests;
