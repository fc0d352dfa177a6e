//! Shape descriptors of a segmented mesh, for the whole object and for each region.
//!
//! Every descriptor is a set of area-weighted histograms, each summing to 1 (the parts of
//! [`DescriptorLayout`]), measured in the surface's own frame ([`Frame`]: area-weighted
//! centroid, continuous-PCA axes, mean cord as the unit of length), so it does not change
//! when the surface moves, turns or is scaled:
//!
//! - **cords** (Paquet & Rioux): for each face, the vector from the centroid to the face
//!   centre; histograms of |cos| of its angle to the first and to the second axis (folded, so
//!   axis signs do not matter) and of its length over the mean cord;
//! - **EGI** (Horn): area per normal direction on the cells of a subdivided icosahedron, in the
//!   frame's axes (comparisons take the best of the four proper axis flips, which permute the
//!   cells: [`morphoseg_mesh::sphere`]);
//! - **shape index** (Koenderink & van Doorn) `S = (2/π)·atan2(k1 + k2, k1 − k2)` from the
//!   curvature stage's field, +1 on a convex cap; points whose curvedness times the mean
//!   cord is below [`DescribeParams::flat_curvedness`] go to a separate flat bin;
//! - **D2** (Osada et al.): distances between all pairs of a fixed, stratified set of surface
//!   samples, over the mean cord.
//!
//! Region descriptors use each region's own frame, so a region matches the same part cut
//! from another object or scanned alone (fragment queries); the artifact also keeps each
//! region's share of the area and the adjacency of regions.
//!
//! This crate depends on `morphoseg-core` only; it reads no files and prints nothing.

mod frame;
mod histograms;

use morphoseg_mesh::Mesh;
use morphoseg_mesh::curvature::CurvatureField;
use morphoseg_mesh::descriptors::{DescriptorLayout, Descriptors, RegionDescriptor};
use morphoseg_mesh::params::StageParams;
use morphoseg_mesh::sphere::SphereCells;
use morphoseg_mesh::topology::EdgeTable;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use frame::surface_frame;

/// Bins of the whole-object descriptor.
pub const OBJECT_LAYOUT: DescriptorLayout = DescriptorLayout {
    alpha: 16,
    beta: 16,
    rho: 32,
    egi_level: 2,
    shape_index: 32,
    d2: 32,
};

/// Bins of a region descriptor: coarser, since regions have fewer faces and an index holds
/// ten or more of them per object.
pub const REGION_LAYOUT: DescriptorLayout = DescriptorLayout {
    alpha: 8,
    beta: 8,
    rho: 16,
    egi_level: 1,
    shape_index: 16,
    d2: 16,
};

/// Parameters of the descriptor stage ([`describe`]): what to measure. None of it is a user
/// option yet: the layouts are part of the index format and the retrieval weights were fitted
/// on these values, so the fields stay out of every table, command line and cache-key text
/// (a change here changes the crate, whose digest is part of every descriptor's key).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DescribeParams {
    /// Layout of the whole-object descriptor.
    #[serde(skip)]
    pub object: DescriptorLayout,
    /// Layout of each region's descriptor.
    #[serde(skip)]
    pub region: DescriptorLayout,
    /// Below this curvedness (times the surface's mean cord) a point is flat.
    #[serde(skip)]
    pub flat_curvedness: f64,
    /// Surface samples of the object's D2 (pairs: n(n − 1)/2).
    #[serde(skip)]
    pub object_samples: usize,
    /// Surface samples of each region's D2.
    #[serde(skip)]
    pub region_samples: usize,
}

impl StageParams for DescribeParams {}

/// No command-line options: every field is fixed (see [`DescribeParams`]).
#[cfg(feature = "clap")]
impl clap::FromArgMatches for DescribeParams {
    fn from_arg_matches(_: &clap::ArgMatches) -> Result<Self, clap::Error> {
        Ok(Self::default())
    }

    fn update_from_arg_matches(&mut self, _: &clap::ArgMatches) -> Result<(), clap::Error> {
        Ok(())
    }
}

#[cfg(feature = "clap")]
impl clap::Args for DescribeParams {
    fn augment_args(command: clap::Command) -> clap::Command {
        command
    }

    fn augment_args_for_update(command: clap::Command) -> clap::Command {
        command
    }
}

impl Default for DescribeParams {
    fn default() -> Self {
        Self {
            object: OBJECT_LAYOUT,
            region: REGION_LAYOUT,
            flat_curvedness: 0.02,
            object_samples: 512,
            region_samples: 128,
        }
    }
}

/// Why a mesh could not be described.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DescribeError {
    /// The labels or the curvature field do not match the mesh.
    #[error("{what}: {found} values for a mesh with {expected}")]
    Mismatch {
        /// Which input.
        what: &'static str,
        /// Values the mesh needs.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A label is not below the region count.
    #[error("face {face} has region label {label}, but there are {regions} regions")]
    Label {
        /// The face.
        face: usize,
        /// Its label.
        label: u32,
        /// Region count.
        regions: u32,
    },
    /// The surface has no area to weigh anything by.
    #[error("the surface has no area")]
    NoArea,
    /// A layout is not usable.
    #[error("{0}")]
    Layout(String),
}

/// Per-face quantities every descriptor reads.
pub(crate) struct Faces<'a> {
    pub mesh: &'a Mesh,
    pub area: Vec<f64>,
    pub centre: Vec<[f64; 3]>,
    pub normal: Vec<[f64; 3]>,
}

impl<'a> Faces<'a> {
    fn new(mesh: &'a Mesh) -> Self {
        use morphoseg_mesh::mesh::{cross, norm, sub};
        let n = mesh.faces.len();
        let (mut area, mut centre, mut normal) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for f in 0..n {
            let [a, b, c] = mesh.triangle(f);
            let twice = cross(sub(b, a), sub(c, a));
            let length = norm(twice);
            area.push(0.5 * length);
            centre.push(std::array::from_fn(|k| (a[k] + b[k] + c[k]) / 3.0));
            normal.push(if length > 0.0 {
                twice.map(|x| x / length)
            } else {
                [0.0; 3]
            });
        }
        Self {
            mesh,
            area,
            centre,
            normal,
        }
    }
}

/// Describes a mesh segmented into `region_count` regions (`labels`: one per face), with the
/// curvature field of the same mesh.
pub fn describe(
    mesh: &Mesh,
    curvature: &CurvatureField,
    labels: &[u32],
    region_count: u32,
    params: &DescribeParams,
) -> Result<Descriptors, DescribeError> {
    check_inputs(mesh, curvature, labels, region_count, params)?;
    let faces = Faces::new(mesh);
    let total_area: f64 = faces.area.iter().sum();
    if !(total_area > 0.0 && total_area.is_finite()) {
        return Err(DescribeError::NoArea);
    }
    let shape = histograms::PointShape::new(curvature);
    let object_cells = SphereCells::shared(u32::from(params.object.egi_level));
    let region_cells = SphereCells::shared(u32::from(params.region.egi_level));
    let (starts, grouped) = group_by_region(labels, region_count as usize);
    let all: Vec<u32> = (0..mesh.faces.len() as u32).collect();

    let object_job = || {
        let frame = surface_frame(&faces, &all);
        let values = histograms::describe(
            &faces,
            &all,
            &frame,
            &shape,
            &params.object,
            object_cells,
            params.object_samples,
            params.flat_curvedness,
        );
        (frame, values)
    };
    let region_jobs = || {
        (0..region_count as usize)
            .into_par_iter()
            .filter_map(|r| {
                let members = &grouped[starts[r]..starts[r + 1]];
                let area: f64 = members.iter().map(|&f| faces.area[f as usize]).sum();
                (area > 0.0).then(|| {
                    let frame = surface_frame(&faces, members);
                    RegionDescriptor {
                        label: r as u32,
                        boundary_edges: 0,
                        area_fraction: area / total_area,
                        shape: histograms::describe(
                            &faces,
                            members,
                            &frame,
                            &shape,
                            &params.region,
                            region_cells,
                            params.region_samples,
                            params.flat_curvedness,
                        ),
                        frame,
                    }
                })
            })
            .collect::<Vec<_>>()
    };
    let ((frame, object), mut regions) = rayon::join(object_job, region_jobs);
    // Area fractions sum to 1 exactly enough for the artifact's check.
    let described_area: f64 = regions.iter().map(|r| r.area_fraction).sum();
    for region in &mut regions {
        region.area_fraction /= described_area;
    }
    let (adjacency, boundary_fraction) = adjacency_and_boundary(mesh, labels, &mut regions);
    Ok(Descriptors {
        object_layout: params.object,
        region_layout: params.region,
        frame,
        object,
        area: total_area,
        boundary_fraction,
        regions,
        adjacency,
    })
}

/// Labels and field match the mesh, labels are below the region count, layouts are usable.
fn check_inputs(
    mesh: &Mesh,
    curvature: &CurvatureField,
    labels: &[u32],
    region_count: u32,
    params: &DescribeParams,
) -> Result<(), DescribeError> {
    for (what, expected, found) in [
        ("region labels", mesh.faces.len(), labels.len()),
        ("curvature field", mesh.positions.len(), curvature.len()),
    ] {
        if expected != found {
            return Err(DescribeError::Mismatch {
                what,
                expected,
                found,
            });
        }
    }
    if let Some((face, &label)) = labels.iter().enumerate().find(|(_, l)| **l >= region_count) {
        return Err(DescribeError::Label {
            face,
            label,
            regions: region_count,
        });
    }
    for layout in [params.object, params.region] {
        layout
            .validate()
            .map_err(|e| DescribeError::Layout(e.to_string()))?;
    }
    Ok(())
}

/// Faces grouped by region: region `r`'s faces are `grouped[starts[r]..starts[r + 1]]`, in
/// mesh order (a counting sort).
fn group_by_region(labels: &[u32], regions: usize) -> (Vec<usize>, Vec<u32>) {
    let mut starts = vec![0usize; regions + 1];
    for &l in labels {
        starts[l as usize + 1] += 1;
    }
    for r in 0..regions {
        starts[r + 1] += starts[r];
    }
    let mut next = starts.clone();
    let mut grouped = vec![0u32; labels.len()];
    for (f, &l) in labels.iter().enumerate() {
        grouped[next[l as usize]] = f as u32;
        next[l as usize] += 1;
    }
    (starts, grouped)
}

/// The sorted pairs of described regions that share an edge, and the share of the mesh's
/// edges on a boundary; counts each region's boundary edges on the way.
fn adjacency_and_boundary(
    mesh: &Mesh,
    labels: &[u32],
    regions: &mut [RegionDescriptor],
) -> (Vec<[u32; 2]>, f64) {
    let table = EdgeTable::new(mesh);
    let count = labels.iter().max().map_or(0, |&m| m as usize + 1);
    let mut index_of_label = vec![u32::MAX; count];
    for (i, region) in regions.iter().enumerate() {
        index_of_label[region.label as usize] = i as u32;
    }
    let region_of_side = |s: u32| index_of_label[labels[s as usize / 3] as usize];
    let mut adjacency = Vec::new();
    let mut boundary_edges = 0usize;
    for e in 0..table.len() {
        let sides = table.sides(e);
        if let [side] = sides {
            boundary_edges += 1;
            let r = region_of_side(*side);
            if r != u32::MAX {
                regions[r as usize].boundary_edges += 1;
            }
        }
        for pair in sides.windows(2) {
            let (a, b) = (region_of_side(pair[0]), region_of_side(pair[1]));
            if a != b && a != u32::MAX && b != u32::MAX {
                adjacency.push([a.min(b), a.max(b)]);
            }
        }
    }
    adjacency.sort_unstable();
    adjacency.dedup();
    let fraction = if table.is_empty() {
        0.0
    } else {
        boundary_edges as f64 / table.len() as f64
    };
    (adjacency, fraction)
}

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();

#[cfg(test)]
mod tests;
