//! A segmentation as a user reads it: labels resolved per input face through the mesh's face
//! provenance on every path (the benchmark `.seg`, the coloured input mesh, its picture, the
//! report's region statistics), whoever computed or cached them.

use std::sync::Arc;

use morphoseg_artifact::{MeshArtifact, RepairArtifact, SegmentationArtifact};
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::mesh::{norm, sub};
use morphoseg_mesh::topology::EdgeTable;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::run::Run;
use crate::table::{Segmentation, stage};

/// A segmentation with the meshes it refers to.
pub struct Segmented {
    /// The mesh as loaded from the input (what outputs show).
    pub input: Arc<MeshArtifact>,
    /// What the repair stage did, and the mesh the stages ran on when it differs from `input`.
    pub repair: Arc<RepairArtifact>,
    /// Labels per working face.
    pub segmentation: Arc<SegmentationArtifact>,
}

impl Segmented {
    /// Runs `run` up to the cut and takes the meshes the labels refer to. Cached artifacts that
    /// each validated but do not fit together are recomputed once, without the cache.
    pub fn of(run: &mut Run<'_>) -> Result<Self> {
        match Self::try_of(run) {
            Err(error) if run.used_cache() => {
                run.recompute_without_cache(&error.message);
                Self::try_of(run)
            }
            result => result,
        }
    }

    fn try_of(run: &mut Run<'_>) -> Result<Self> {
        let segmentation = run.output::<Segmentation>()?;
        let input = run.output::<stage::Load>()?;
        let repair = run.output::<stage::Repair>()?;
        let faces = repair.working(&input).mesh.faces.len();
        let labels = segmentation.segmentation.labels.len();
        if labels != faces {
            return Err(Error::input(format!(
                "{}: {labels} labels for a mesh of {faces} faces (the segmentation is not of this mesh)",
                run.source().path.display(),
            )));
        }
        Ok(Self {
            input,
            repair,
            segmentation,
        })
    }

    /// The mesh the stages ran on, with the map back to the input's faces.
    #[must_use]
    pub fn working(&self) -> &MeshArtifact {
        self.repair.working(&self.input)
    }

    /// Number of regions.
    #[must_use]
    pub fn regions(&self) -> u32 {
        self.segmentation.segmentation.region_count
    }

    /// One label per face of the input (what `.seg` holds).
    #[must_use]
    pub fn per_input_face(&self) -> Vec<u32> {
        self.working()
            .provenance
            .labels_per_input_face(&self.segmentation.segmentation.labels)
    }

    /// One label per triangle of the loaded input mesh: each triangle takes its input face's.
    #[must_use]
    pub fn per_input_triangle(&self) -> Vec<u32> {
        self.input
            .provenance
            .per_working_face(&self.per_input_face(), u32::MAX)
    }

    /// Statistics of every region on the input mesh; the map values come from the working
    /// mesh's `graph`.
    #[must_use]
    pub fn region_stats(&self, graph: &DualGraph) -> Vec<RegionStats> {
        let k = self.regions() as usize;
        let mesh = &self.input.mesh;
        let triangle_labels = self.per_input_triangle();
        let mut stats: Vec<RegionStats> = (0..k as u32)
            .map(|label| RegionStats {
                label,
                faces: 0,
                area: 0.0,
                centroid: None,
                boundary_length: 0.0,
                mean_map_value: None,
            })
            .collect();
        for &label in &self.per_input_face() {
            if let Some(s) = stats.get_mut(label as usize) {
                s.faces += 1;
            }
        }
        let mut moments = vec![[0.0f64; 3]; k];
        for (f, &label) in triangle_labels.iter().enumerate() {
            let Some(s) = stats.get_mut(label as usize) else {
                continue;
            };
            let a = mesh.face_area(f);
            let t = mesh.triangle(f);
            s.area += a;
            for i in 0..3 {
                moments[label as usize][i] += a * (t[0][i] + t[1][i] + t[2][i]) / 3.0;
            }
        }
        // Boundary: every mesh edge whose faces carry more than one label counts for each.
        let table = EdgeTable::new(mesh);
        let mut seen = Vec::new();
        for e in 0..table.len() {
            seen.clear();
            seen.extend(
                table
                    .sides(e)
                    .iter()
                    .map(|&side| triangle_labels[(side / 3) as usize]),
            );
            seen.sort_unstable();
            seen.dedup();
            if seen.len() > 1 {
                let [a, b] = table.edges[e];
                let length = norm(sub(mesh.positions[a as usize], mesh.positions[b as usize]));
                for &label in &seen {
                    if let Some(s) = stats.get_mut(label as usize) {
                        s.boundary_length += length;
                    }
                }
            }
        }
        let labels = &self.segmentation.segmentation.labels;
        let (mut sums, mut counts) = (vec![0.0; k], vec![0usize; k]);
        for (e, &[f, g]) in graph.graph.edges.iter().enumerate() {
            let (Some(&lf), Some(&lg)) = (labels.get(f as usize), labels.get(g as usize)) else {
                continue;
            };
            if lf == lg && (lf as usize) < k {
                sums[lf as usize] += graph.graph.weights[e];
                counts[lf as usize] += 1;
            }
        }
        for (i, s) in stats.iter_mut().enumerate() {
            if s.area > 0.0 {
                s.centroid = Some(moments[i].map(|c| c / s.area));
            }
            s.mean_map_value = (counts[i] > 0).then(|| sums[i] / counts[i] as f64);
        }
        stats
    }
}

/// One region of a segmentation report.
#[derive(Clone, Debug, Serialize)]
pub struct RegionStats {
    /// The label.
    pub label: u32,
    /// Faces of the input.
    pub faces: usize,
    /// Area, in squared input units.
    pub area: f64,
    /// Area-weighted centroid (null for a region without area).
    pub centroid: Option<[f64; 3]>,
    /// Length of its boundary with other regions.
    pub boundary_length: f64,
    /// Mean edge-map value over the dual edges inside the region (null without any).
    pub mean_map_value: Option<f64>,
}
