//! Part-level merging: regions of an over-segmentation merged bottom-up by how concave their
//! shared boundary is, until the asked number of regions stands.
//!
//! People cut a shape where one part stops being convex; the watershed ranks a boundary by its
//! weakest point (the pass between two basins), so one gap in a concave crease joins two parts
//! while a faint groove inside a part can survive. Here each dual edge carries the concavity of
//! its mesh edge (`1 − cos θ` for a concave dihedral angle θ between the face normals, 0 for
//! a convex or flat one), each pair of adjacent regions the length-weighted mean of it
//! along their whole boundary, and the pair whose boundary is least concave merges first
//! (weighted by the smaller region's share of the area to a power, so specks go first), as in a
//! binary partition tree with an updatable (mean) linkage.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

#[cfg(test)]
mod tests;

use morphoseg_mesh::Mesh;
use morphoseg_mesh::checked_number;
use morphoseg_mesh::geometry::{dihedral_fold, signed_volume};
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::mesh::{norm, sub};
use morphoseg_mesh::params::StageParams;
use morphoseg_mesh::tree::Segmentation;
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

use crate::{MergeError, Ordered, relabel};

checked_number! {
    /// How many more regions than asked the over-segmentation has (0: off).
    OverSegmentation(f64, wide f64) = 0.0;
    |v| v == 0.0 || (1.0..=64.0).contains(&v), "0 (off) or a factor from 1 to 64"
}

checked_number! {
    /// The power of the smaller region's area share in a merge's cost.
    SizeExponent(f64, wide f64) = 0.5;
    |v| v.is_finite() && (0.0..=4.0).contains(&v), "a power from 0 to 4"
}

/// Parameters of the part-level merge ([`merge_parts`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct PartParams {
    /// Over-segment the watershed to this many times the asked regions, then merge regions
    /// back by the concavity of their shared boundary (0: off).
    #[cfg_attr(feature = "clap", arg(long, value_name = "F", default_value_t))]
    pub part_merge: OverSegmentation,
    /// With --part-merge: the power of the smaller region's area share in a merge's cost
    /// (0: concavity alone).
    #[cfg_attr(feature = "clap", arg(long, value_name = "P", default_value_t))]
    pub part_size: SizeExponent,
}

impl PartParams {
    /// The key of the option that turns the merge on.
    pub const SWITCH: &'static str = "part_merge";

    /// Whether the merge does anything: the one place that says 0 means off.
    #[must_use]
    pub fn is_on(&self) -> bool {
        self.part_merge.get() > 0.0
    }

    /// The regions the over-segmentation is cut to, for `asked` regions.
    #[must_use]
    pub fn over_segmentation(&self, asked: u32) -> u32 {
        (f64::from(asked) * self.part_merge.get())
            .ceil()
            .min(f64::from(u32::MAX)) as u32
    }
}

impl StageParams for PartParams {
    fn effective(&self) -> Self {
        if self.is_on() {
            self.clone()
        } else {
            Self::default()
        }
    }

    fn ignored(&self) -> Vec<&'static str> {
        if self.part_size == self.effective().part_size {
            Vec::new()
        } else {
            vec!["part_size"]
        }
    }
}

/// What the merge reads of each dual edge's mesh edge: its length, and its concavity
/// `1 − cos θ` where the two faces meet at a concave dihedral angle θ
/// ([`dihedral_fold`]; 0 where they meet convex or flat, outward being the side the mesh's
/// signed volume says).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EdgeCues {
    /// #E: the mesh edge's length.
    pub length: Vec<f64>,
    /// #E: its concavity, in [0, 2].
    pub concavity: Vec<f64>,
}

impl EdgeCues {
    /// The cues of `graph`'s edges on `mesh` (the mesh the graph was built on).
    #[must_use]
    pub fn new(mesh: &Mesh, graph: &DualGraph) -> Self {
        let outward = if signed_volume(mesh) < 0.0 { -1.0 } else { 1.0 };
        let position = |v: u32| mesh.positions[v as usize];
        let (length, concavity) = graph
            .graph
            .edges
            .iter()
            .zip(&graph.mesh_edges)
            .map(|(&[f, g], &[a, b])| {
                let length = norm(sub(position(a), position(b)));
                (length, (outward * dihedral_fold(mesh, f, g)).max(0.0))
            })
            .unzip();
        Self { length, concavity }
    }
}

/// A pending merge, cheapest first: its cost (and the smaller area), the two regions (lower
/// first) and their versions when it was queued.
type Entry = Reverse<((Ordered, Ordered), u32, u32, u32, u32)>;

/// The boundary each region shares with each neighbour, stored both ways round.
fn boundaries(
    graph: &DualGraph,
    cues: &EdgeCues,
    labels: &[u32],
    regions: usize,
) -> Vec<FxHashMap<u32, Boundary>> {
    let mut shared: Vec<FxHashMap<u32, Boundary>> = vec![FxHashMap::default(); regions];
    for ((&[f, g], &length), &concavity) in graph
        .graph
        .edges
        .iter()
        .zip(&cues.length)
        .zip(&cues.concavity)
    {
        let (r, s) = (labels[f as usize], labels[g as usize]);
        if r != s {
            for (x, y) in [(r, s), (s, r)] {
                let boundary = shared[x as usize].entry(y).or_default();
                boundary.length += length;
                boundary.concavity += length * concavity;
            }
        }
    }
    shared
}

/// A shared boundary: its length and its length-weighted concavity.
#[derive(Clone, Copy, Debug, Default)]
struct Boundary {
    length: f64,
    concavity: f64,
}

/// `over` (an over-segmentation of `graph`'s faces) with adjacent regions merged, least
/// concave shared boundary first, until `regions` stand or no two adjacent regions are left.
/// `cues` are [`EdgeCues::new`]'s, one per graph edge. Labels are renumbered by first face.
pub fn merge_parts(
    graph: &DualGraph,
    cues: &EdgeCues,
    over: &Segmentation,
    regions: u32,
    params: &PartParams,
) -> Result<Segmentation, MergeError> {
    let labels = &over.labels;
    let faces = graph.graph.vertex_count as usize;
    if labels.len() != faces || graph.face_areas.len() != faces {
        return Err(MergeError::LengthMismatch {
            labels: labels.len(),
            vertices: faces,
        });
    }
    let edges = graph.graph.edges.len();
    if cues.length.len() != edges || cues.concavity.len() != edges {
        return Err(MergeError::CueMismatch {
            cues: cues.length.len().min(cues.concavity.len()),
            edges,
        });
    }
    over.validate()?;
    let k = over.region_count as usize;
    let mut area = vec![0.0; k];
    for (&label, &a) in labels.iter().zip(&graph.face_areas) {
        area[label as usize] += a;
    }
    let total: f64 = area.iter().sum();
    let mut shared = boundaries(graph, cues, labels, k);
    let exponent = params.part_size.get();
    let cost = |area: &[f64], r: u32, s: u32, boundary: Boundary| {
        let mean = if boundary.length > 0.0 {
            boundary.concavity / boundary.length
        } else {
            0.0
        };
        let smaller = area[r as usize].min(area[s as usize]);
        let share = if total > 0.0 { smaller / total } else { 0.0 };
        (Ordered(mean * share.powf(exponent)), Ordered(smaller))
    };
    // A merge's entry is stale once either region has merged since (its version moved on).
    let mut version = vec![0u32; k];
    let mut merged_into: Vec<u32> = (0..k as u32).collect();
    let mut queue: BinaryHeap<Entry> = BinaryHeap::new();
    for r in 0..k as u32 {
        for (&s, &boundary) in &shared[r as usize] {
            if r < s {
                queue.push(Reverse((cost(&area, r, s, boundary), r, s, 0, 0)));
            }
        }
    }
    let mut standing = k;
    while standing > regions as usize
        && let Some(Reverse((_, r, s, vr, vs))) = queue.pop()
    {
        if version[r as usize] != vr || version[s as usize] != vs {
            continue;
        }
        // Fold s into r (the lower label): its area, and its boundaries into r's.
        for (n, boundary) in std::mem::take(&mut shared[s as usize]) {
            shared[n as usize].remove(&s);
            if n != r {
                for (x, y) in [(r, n), (n, r)] {
                    let b = shared[x as usize].entry(y).or_default();
                    b.length += boundary.length;
                    b.concavity += boundary.concavity;
                }
            }
        }
        merged_into[s as usize] = r;
        area[r as usize] += area[s as usize];
        version[r as usize] += 1;
        version[s as usize] += 1;
        standing -= 1;
        for (&n, &boundary) in &shared[r as usize] {
            let (lo, hi) = (r.min(n), r.max(n));
            queue.push(Reverse((
                cost(&area, lo, hi, boundary),
                lo,
                hi,
                version[lo as usize],
                version[hi as usize],
            )));
        }
    }
    Ok(relabel(labels, &merged_into))
}
