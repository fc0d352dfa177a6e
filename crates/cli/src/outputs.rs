//! Per-face results as a user reads them, resolved per input face through the mesh's face
//! provenance on every path: the benchmark `.seg`, the coloured input mesh, its picture and the
//! region statistics of the report.

use std::path::Path;
use std::rc::Rc;

use anyhow::{Result, bail};
use morphoseg_artifact::{MeshArtifact, RepairArtifact, SegmentationArtifact};
use morphoseg_io::WriteOptions;
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::mesh::{norm, sub};
use morphoseg_mesh::topology::EdgeTable;
use serde::Serialize;

use crate::pipeline::{Run, stage};
use crate::staged::Staged;

/// A segmentation with the meshes it refers to.
pub struct Segmented {
    /// The mesh as loaded from the input file (what outputs show).
    pub input: Rc<MeshArtifact>,
    /// What the repair stage did, and the mesh the stages ran on when it differs from `input`.
    pub repair: Rc<RepairArtifact>,
    /// Labels per working face.
    pub segmentation: Rc<SegmentationArtifact>,
}

impl Segmented {
    /// Runs `run` up to the cut and takes the meshes the labels refer to.
    pub fn of(run: &mut Run<'_>) -> Result<Self> {
        match Self::try_of(run) {
            Err(error) if run.used_cache() => {
                run.recompute_without_cache(&format!("{error:#}"));
                Self::try_of(run)
            }
            result => result,
        }
    }

    fn try_of(run: &mut Run<'_>) -> Result<Self> {
        let segmentation = run.output::<stage::Cut>()?;
        let input = run.output::<stage::Load>()?;
        let repair = run.output::<stage::Repair>()?;
        let faces = repair.working(&input).mesh.faces.len();
        let labels = segmentation.segmentation.labels.len();
        if labels != faces {
            bail!(
                "{}: {labels} labels for a mesh of {faces} faces (the segmentation is not of this mesh)",
                run.source().path.display(),
            );
        }
        Ok(Self {
            input,
            repair,
            segmentation,
        })
    }

    /// The mesh the stages ran on, with the map back to the input's faces.
    pub fn working(&self) -> &MeshArtifact {
        self.repair.working(&self.input)
    }

    /// Number of regions.
    pub fn regions(&self) -> u32 {
        self.segmentation.segmentation.region_count
    }

    /// One label per face of the input file (what `.seg` holds).
    pub fn per_input_face(&self) -> Vec<u32> {
        self.working()
            .provenance
            .labels_per_input_face(&self.segmentation.segmentation.labels)
    }

    /// One label per triangle of the loaded input mesh: each triangle takes its input face's.
    pub fn per_input_triangle(&self) -> Vec<u32> {
        self.input
            .provenance
            .per_working_face(&self.per_input_face(), u32::MAX)
    }
}

/// Writes `mesh` with one label per triangle (`.ply`, `.obj` or `.off`).
pub fn write_coloured(
    staged: &mut Staged,
    path: &Path,
    mesh: &morphoseg_mesh::Mesh,
    labels: &[u32],
) -> Result<()> {
    let options = WriteOptions {
        face_labels: Some(morphoseg_io::FaceLabels {
            labels,
            colour: &morphoseg_render::palette::label_colour,
        }),
        ascii: false,
    };
    morphoseg_io::write_mesh_to(staged.outputs(), path, mesh, &options)?;
    Ok(())
}

/// One region of the report.
#[derive(Serialize)]
pub struct RegionStats {
    label: u32,
    /// Faces of the input file.
    faces: usize,
    area: f64,
    /// Area-weighted centroid (null for a region without area).
    centroid: Option<[f64; 3]>,
    boundary_length: f64,
    /// Mean edge-map value over the dual edges inside the region (null without any).
    mean_map_value: Option<f64>,
}

/// Statistics of every region on the input mesh; the map values come from the working mesh's
/// graph.
pub fn region_stats(result: &Segmented, graph: &DualGraph) -> Vec<RegionStats> {
    let k = result.regions() as usize;
    let mesh = &result.input.mesh;
    let triangle_labels = result.per_input_triangle();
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
    for &label in &result.per_input_face() {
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
    // Boundary: every mesh edge whose faces carry more than one label counts for each label.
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
    let labels = &result.segmentation.segmentation.labels;
    let (mut sums, mut counts) = (vec![0.0; k], vec![0usize; k]);
    for (e, &[f, g]) in graph.graph.edges.iter().enumerate() {
        let (lf, lg) = (labels[f as usize], labels[g as usize]);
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
