//! Part-level merging: regions of an over-segmentation merged bottom-up by how much two of them
//! together stop being one part — the blocked lines of sight between them ([`crate::sight`]),
//! the concavity and sharp creases of their shared boundary — until the asked number stands.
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
use morphoseg_mesh::geometry::{FaceAreas, SHARP_FOLD, dihedral_fold};
use morphoseg_mesh::mesh::{norm, sub};
use morphoseg_mesh::params::StageParams;
use morphoseg_mesh::topology::{EdgeTable, sides_by_edge, sides_where_labels_meet};
use morphoseg_mesh::tree::Segmentation;
use rayon::prelude::*;
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};

use crate::sight::Sight;
use crate::{MergeError, Ordered, relabel};

checked_number! {
    /// How many more regions than asked the over-segmentation has (0: off).
    OverSegmentation(f64, wide f64) = 2.0;
    |v| v == 0.0 || (1.0..=64.0).contains(&v), "0 (off) or a factor from 1 to 64"
}

impl OverSegmentation {
    /// No over-segmentation: the merge is off.
    pub const OFF: Self = Self(0.0);
}

checked_number! {
    /// The weight of the blocked lines of sight in a merge's cost (0: off).
    SightWeight(f64, wide f64) = 1.0;
    |v| v.is_finite() && (0.0..=1000.0).contains(&v), "a weight from 0 to 1000"
}

checked_number! {
    /// The weight of the sharp creases along a boundary in a merge's cost (0: off).
    CreaseWeight(f64, wide f64) = 0.05;
    |v| v.is_finite() && (0.0..=1000.0).contains(&v), "a weight from 0 to 1000"
}

checked_number! {
    /// Sample points per region for the lines of sight.
    SightSamples(u32, wide u64) = 8;
    |v| (1..=64).contains(&v), "from 1 to 64"
}

checked_number! {
    /// The power of the smaller region's area share in a merge's cost.
    SizeExponent(f64, wide f64) = 0.25;
    |v| v.is_finite() && (0.0..=4.0).contains(&v), "a power from 0 to 4"
}

/// Parameters of the part-level merge ([`merge_parts`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct PartParams {
    /// Over-segment the watershed to this many times the asked regions, then merge regions
    /// back by how much two together stop being one part: blocked lines of sight between
    /// them, the concavity and sharp creases of their shared boundary (0: off).
    #[cfg_attr(feature = "clap", arg(long, value_name = "F", default_value_t))]
    pub part_merge: OverSegmentation,
    /// With --part-merge: the power of the smaller region's area share in a merge's cost
    /// (0: concavity alone).
    #[cfg_attr(feature = "clap", arg(long, value_name = "P", default_value_t))]
    pub part_size: SizeExponent,
    /// With --part-merge: the weight of the blocked lines of sight between two regions (the
    /// share of sample pairs whose segment leaves the solid) in a merge's cost (0: off).
    #[cfg_attr(feature = "clap", arg(long, value_name = "W", default_value_t))]
    pub part_sight: SightWeight,
    /// With --part-merge: the weight of the sharp creases (faces meeting at more than 30°,
    /// convex or concave: the edges of machined parts) along the shared boundary, as the
    /// length-weighted mean of their `1 − cos θ`, in a merge's cost (0: off).
    #[cfg_attr(feature = "clap", arg(long, value_name = "W", default_value_t))]
    pub part_crease: CreaseWeight,
    /// With --part-sight: sample points per region.
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t))]
    pub part_samples: SightSamples,
}

impl PartParams {
    /// The key of the option that turns the merge on.
    pub const SWITCH: &'static str = "part_merge";

    /// The merge turned off, its other options at their defaults: what an off merge's key and
    /// report say.
    #[must_use]
    pub fn off() -> Self {
        Self {
            part_merge: OverSegmentation::OFF,
            ..Self::default()
        }
    }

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
        if !self.is_on() {
            return Self::off();
        }
        let mut effective = self.clone();
        if effective.part_sight.get() == 0.0 {
            effective.part_samples = SightSamples::default();
        }
        effective
    }

    fn ignored(&self) -> Vec<&'static str> {
        let effective = self.effective();
        let mut ignored = Vec::new();
        if self.part_size != effective.part_size {
            ignored.push("part_size");
        }
        if self.part_sight != effective.part_sight {
            ignored.push("part_sight");
        }
        if self.part_crease != effective.part_crease {
            ignored.push("part_crease");
        }
        if self.part_samples != effective.part_samples {
            ignored.push("part_samples");
        }
        ignored
    }
}

/// The faces of a mesh and how they touch: what the merge needs of the dual graph, without its
/// weights, so that the row reads the mesh and not the graph stage (a new region count then
/// re-reads no full-size intermediate).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaceAdjacency {
    /// Each face's area, their sum and the volume they enclose (whose sign says which side is
    /// out).
    pub areas: FaceAreas,
    /// #E: the two faces of each interior mesh edge (the dual graph's edges, in its order;
    /// only those between regions from [`FaceAdjacency::between_regions`]).
    pub faces: Vec<[u32; 2]>,
    /// #E: the mesh edge `[a, b]`, `a < b`.
    pub mesh_edges: Vec<[u32; 2]>,
}

impl FaceAdjacency {
    /// The adjacency of `mesh`'s faces through its interior edges, in the dual graph's order.
    pub fn new(mesh: &Mesh) -> Result<Self, MergeError> {
        mesh.validate()?;
        let table = EdgeTable::new(mesh);
        let interior = table
            .interior_edges()
            .map_err(|e| MergeError::NonManifold {
                count: e.count,
                first: e.first,
            })?;
        let (faces, mesh_edges) = interior
            .par_iter()
            .with_min_len(1 << 12)
            .map(|&e| {
                let sides = table.sides(e as usize);
                ([sides[0] / 3, sides[1] / 3], table.edges[e as usize])
            })
            .unzip();
        Ok(Self {
            areas: FaceAreas::new(mesh),
            faces,
            mesh_edges,
        })
    }

    /// The edges of [`FaceAdjacency::new`] whose two faces have different `labels` (one per
    /// face), in the same order: all the merge reads, since an edge inside a region joins
    /// nothing. Found from the few sides near a boundary ([`sides_where_labels_meet`]), without
    /// a table of every edge; so only the edges there are checked: one of more than two sides
    /// among them is an error (counted among them only), one elsewhere is not seen. The
    /// pipeline reaches this on meshes the dual graph already accepted as edge-manifold.
    /// `areas` are the mesh's ([`FaceAreas::new`]; taken, not computed, so that a caller can
    /// have them made while it cuts the labels).
    pub fn between_regions(
        mesh: &Mesh,
        labels: &[u32],
        areas: FaceAreas,
    ) -> Result<Self, MergeError> {
        mesh.validate()?;
        if labels.len() != mesh.faces.len() {
            return Err(MergeError::LengthMismatch {
                labels: labels.len(),
                vertices: mesh.faces.len(),
            });
        }
        if areas.per_face.len() != mesh.faces.len() {
            return Err(MergeError::Invalid(morphoseg_mesh::InvariantError::Other(
                format!(
                    "{} face areas for {} faces",
                    areas.per_face.len(),
                    mesh.faces.len()
                ),
            )));
        }
        let sides = sides_where_labels_meet(mesh, labels);
        let (mut faces, mut mesh_edges) = (Vec::new(), Vec::new());
        let (mut nonmanifold, mut first) = (0, None);
        for group in sides_by_edge(&sides) {
            match *group {
                [[a, b, s], [_, _, t]] => {
                    let (f, g) = (s / 3, t / 3);
                    if f != g && labels[f as usize] != labels[g as usize] {
                        faces.push([f, g]);
                        mesh_edges.push([a, b]);
                    }
                }
                [_] => {}
                _ => {
                    nonmanifold += 1;
                    first.get_or_insert([group[0][0], group[0][1]]);
                }
            }
        }
        if let Some(first) = first {
            return Err(MergeError::NonManifold {
                count: nonmanifold,
                first,
            });
        }
        Ok(Self {
            areas,
            faces,
            mesh_edges,
        })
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
    /// #E: its fold `1 − cos θ` where it is a sharp crease (past [`SHARP_FOLD`], convex or
    /// concave), else 0.
    pub crease: Vec<f64>,
}

impl EdgeCues {
    /// The cues of `adjacency`'s edges on `mesh` (the mesh it was built on).
    #[must_use]
    pub fn new(mesh: &Mesh, adjacency: &FaceAdjacency) -> Self {
        let outward = if adjacency.areas.volume < 0.0 {
            -1.0
        } else {
            1.0
        };
        let position = |v: u32| mesh.positions[v as usize];
        let (length, folds): (Vec<f64>, Vec<(f64, f64)>) = adjacency
            .faces
            .par_iter()
            .zip(&adjacency.mesh_edges)
            .with_min_len(1 << 12)
            .map(|(&[f, g], &[a, b])| {
                let length = norm(sub(position(a), position(b)));
                let fold = outward * dihedral_fold(mesh, f, g);
                let crease = if fold.abs() > SHARP_FOLD {
                    fold.abs()
                } else {
                    0.0
                };
                (length, (fold.max(0.0), crease))
            })
            .unzip();
        let (concavity, crease) = folds.into_iter().unzip();
        Self {
            length,
            concavity,
            crease,
        }
    }
}

/// A pending merge, cheapest first: its cost (and the smaller area), the two regions (lower
/// first) and their versions when it was queued.
type Entry = Reverse<((Ordered, Ordered), u32, u32, u32, u32)>;

/// The boundary each region shares with each neighbour, stored both ways round.
fn boundaries(
    adjacency: &FaceAdjacency,
    cues: &EdgeCues,
    labels: &[u32],
    regions: usize,
) -> Vec<FxHashMap<u32, Boundary>> {
    let mut shared: Vec<FxHashMap<u32, Boundary>> = vec![FxHashMap::default(); regions];
    for (e, &[f, g]) in adjacency.faces.iter().enumerate() {
        let (r, s) = (labels[f as usize], labels[g as usize]);
        if r != s {
            let length = cues.length[e];
            for (x, y) in [(r, s), (s, r)] {
                let boundary = shared[x as usize].entry(y).or_default();
                boundary.length += length;
                boundary.concavity += length * cues.concavity[e];
                boundary.crease += length * cues.crease[e];
            }
        }
    }
    shared
}

/// A shared boundary: its length, its length-weighted concavity and sharp creases.
#[derive(Clone, Copy, Debug, Default)]
struct Boundary {
    length: f64,
    concavity: f64,
    crease: f64,
}

/// That `adjacency`, `cues` and `labels` are of one mesh: as many labels as faces, edges within
/// the faces, one cue of each kind per edge.
fn check_inputs(
    adjacency: &FaceAdjacency,
    cues: &EdgeCues,
    labels: &[u32],
) -> Result<(), MergeError> {
    let faces = adjacency.areas.per_face.len();
    if labels.len() != faces {
        return Err(MergeError::LengthMismatch {
            labels: labels.len(),
            vertices: faces,
        });
    }
    if let Some(&[f, g]) = adjacency
        .faces
        .iter()
        .find(|e| e[0].max(e[1]) as usize >= faces)
    {
        return Err(MergeError::Invalid(morphoseg_mesh::InvariantError::Other(
            format!("dual edge [{f}, {g}] names a face beyond the {faces} faces"),
        )));
    }
    if adjacency.mesh_edges.len() != adjacency.faces.len() {
        return Err(MergeError::CueMismatch {
            cues: adjacency.mesh_edges.len(),
            edges: adjacency.faces.len(),
        });
    }
    let edges = adjacency.faces.len();
    let cue_lengths = [cues.length.len(), cues.concavity.len(), cues.crease.len()];
    if cue_lengths.iter().any(|&n| n != edges) {
        return Err(MergeError::CueMismatch {
            cues: cue_lengths.into_iter().min().unwrap_or(0),
            edges,
        });
    }
    Ok(())
}

/// `over` (an over-segmentation of `adjacency`'s faces) with adjacent regions merged, cheapest
/// first, until `regions` stand or no two adjacent regions are left. `cues` are
/// [`EdgeCues::new`]'s, one per edge of `adjacency`; `sight`, when given, the lines of sight
/// between `over`'s regions (folded as they merge). Labels are renumbered by first face.
pub fn merge_parts(
    adjacency: &FaceAdjacency,
    cues: &EdgeCues,
    mut sight: Option<&mut Sight>,
    over: &Segmentation,
    regions: u32,
    params: &PartParams,
) -> Result<Segmentation, MergeError> {
    let labels = &over.labels;
    check_inputs(adjacency, cues, labels)?;
    over.validate()?;
    let k = over.region_count as usize;
    let mut area = vec![0.0; k];
    for (&label, &a) in labels.iter().zip(&adjacency.areas.per_face) {
        area[label as usize] += a;
    }
    let total: f64 = area.iter().sum();
    let mut shared = boundaries(adjacency, cues, labels, k);
    let exponent = params.part_size.get();
    let sight_weight = params.part_sight.get();
    let crease_weight = params.part_crease.get();
    if sight.as_ref().is_some_and(|sight| sight.regions() != k) {
        sight = None;
    }
    let cost = |sight: Option<&Sight>, area: &[f64], r: u32, s: u32, boundary: Boundary| {
        let mut mean = if boundary.length > 0.0 {
            (boundary.concavity + crease_weight * boundary.crease) / boundary.length
        } else {
            0.0
        };
        if let Some(sight) = sight {
            mean += sight_weight * sight.blocked_share(r, s);
        }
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
                queue.push(Reverse((
                    cost(sight.as_deref(), &area, r, s, boundary),
                    r,
                    s,
                    0,
                    0,
                )));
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
                    b.crease += boundary.crease;
                }
            }
        }
        if let Some(sight) = sight.as_deref_mut() {
            sight.fold(r, s);
        }
        merged_into[s as usize] = r;
        area[r as usize] += area[s as usize];
        version[r as usize] += 1;
        version[s as usize] += 1;
        standing -= 1;
        for (&n, &boundary) in &shared[r as usize] {
            let (lo, hi) = (r.min(n), r.max(n));
            queue.push(Reverse((
                cost(sight.as_deref(), &area, lo, hi, boundary),
                lo,
                hi,
                version[lo as usize],
                version[hi as usize],
            )));
        }
    }
    Ok(relabel(labels, &merged_into))
}
