//! A segmentation as a user reads it: labels resolved per input face through the mesh's face
//! provenance on every path (the benchmark `.seg`, the coloured input mesh, its picture, the
//! report's region statistics), whoever computed or cached them.

use std::sync::Arc;

use morphoseg_artifact::{MeshArtifact, RepairArtifact, SegmentationArtifact};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{norm, sub, triangle_area};
use morphoseg_mesh::topology::{sides_by_edge, sides_where_labels_meet};
use morphoseg_mesh::tree::Hierarchy;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::report::Report;
use crate::run::Run;
use crate::table::{Segmentation, StageId, stage};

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

    /// The report of this segmentation by `command` (the schema of [`Report`]): counts, the
    /// repair, and the region statistics when `hierarchy` is given.
    #[must_use]
    pub fn report(
        &self,
        command: &'static str,
        run: &Run<'_>,
        hierarchy: Option<&Hierarchy>,
    ) -> Report {
        let mut report = Report::of_run(command, run, StageId::ALL);
        report.count("faces", self.input.provenance.input_faces);
        report.count("working_faces", self.working().mesh.faces.len());
        report.count(
            "minima_before_filtering",
            self.segmentation.minima_before_filtering,
        );
        report.count("regions", self.regions());
        report.detail(
            "repair",
            serde_json::json!({
                "method": self.repair.method,
                "reason": self.repair.reason,
            }),
        );
        if let Some(hierarchy) = hierarchy {
            report.detail("region_stats", self.region_stats(hierarchy));
        }
        report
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
        self.triangles_of(&self.per_input_face())
    }

    /// One label per triangle of the loaded input mesh, from one per input face.
    fn triangles_of(&self, per_input_face: &[u32]) -> Vec<u32> {
        self.input
            .provenance
            .per_working_face(per_input_face, u32::MAX)
    }

    /// Statistics of every region on the input mesh; the map values are those of the
    /// minimum spanning forest that `hierarchy` keeps (so a re-cut reads no graph).
    #[must_use]
    pub fn region_stats(&self, hierarchy: &Hierarchy) -> Vec<RegionStats> {
        let k = self.regions() as usize;
        let mesh = &self.input.mesh;
        let per_input_face = self.per_input_face();
        let triangle_labels = self.triangles_of(&per_input_face);
        let mut stats: Vec<RegionStats> = (0..k as u32)
            .map(|label| RegionStats {
                label,
                faces: 0,
                area: 0.0,
                centroid: None,
                boundary_length: 0.0,
                mean_forest_map_value: None,
            })
            .collect();
        for &label in &per_input_face {
            if let Some(s) = stats.get_mut(label as usize) {
                s.faces += 1;
            }
        }
        let mut moments = vec![[0.0f64; 3]; k];
        for (&face, &label) in mesh.faces.iter().zip(&triangle_labels) {
            let Some(s) = stats.get_mut(label as usize) else {
                continue;
            };
            let t = face.map(|v| mesh.positions[v as usize]);
            let a = triangle_area(t);
            s.area += a;
            for i in 0..3 {
                moments[label as usize][i] += a * (t[0][i] + t[1][i] + t[2][i]) / 3.0;
            }
        }
        for (s, length) in stats
            .iter_mut()
            .zip(boundary_lengths(mesh, &triangle_labels, k))
        {
            s.boundary_length = length;
        }
        let labels = &self.segmentation.segmentation.labels;
        let (mut sums, mut counts) = (vec![0.0; k], vec![0usize; k]);
        let altitudes = &hierarchy.tree.altitudes;
        for (&[f, g], &node) in hierarchy.forest_edges.iter().zip(&hierarchy.forest_nodes) {
            let (Some(&lf), Some(&lg)) = (labels.get(f as usize), labels.get(g as usize)) else {
                continue;
            };
            if let (true, Some(&weight)) =
                (lf == lg && (lf as usize) < k, altitudes.get(node as usize))
            {
                sums[lf as usize] += weight;
                counts[lf as usize] += 1;
            }
        }
        for (i, s) in stats.iter_mut().enumerate() {
            if s.area > 0.0 {
                s.centroid = Some(moments[i].map(|c| c / s.area));
            }
            s.mean_forest_map_value = (counts[i] > 0).then(|| sums[i] / counts[i] as f64);
        }
        stats
    }
}

/// The length of each label's boundary with other labels (`0..k`; other labels, such as
/// `u32::MAX` for an unlabelled face, count as neighbours but get no length): every mesh edge
/// whose faces carry more than one label counts for each of them, edges taken in (lower,
/// higher) vertex order as an edge table lists them. Only edges between two vertices where
/// faces of two labels meet are looked at, so the cost is one pass over the faces plus a sort
/// of the few sides there.
#[must_use]
pub fn boundary_lengths(mesh: &Mesh, triangle_labels: &[u32], k: usize) -> Vec<f64> {
    let sides = sides_where_labels_meet(mesh, triangle_labels);
    let mut lengths = vec![0.0; k];
    let mut labels = Vec::new();
    for group in sides_by_edge(&sides) {
        labels.clear();
        labels.extend(
            group
                .iter()
                .map(|side| triangle_labels[side[2] as usize / 3]),
        );
        labels.sort_unstable();
        labels.dedup();
        if labels.len() > 1 {
            let (a, b) = (group[0][0] as usize, group[0][1] as usize);
            let length = norm(sub(mesh.positions[a], mesh.positions[b]));
            for &label in &labels {
                if let Some(total) = lengths.get_mut(label as usize) {
                    *total += length;
                }
            }
        }
    }
    lengths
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
    /// Mean edge-map value over the minimum spanning forest's edges inside the region (null
    /// without any).
    pub mean_forest_map_value: Option<f64>,
}

#[cfg(test)]
mod tests {
    use morphoseg_mesh::Mesh;
    use morphoseg_mesh::mesh::{norm, sub};
    use morphoseg_mesh::topology::EdgeTable;
    use morphoseg_test_support::shapes;
    use proptest::prelude::*;

    use super::boundary_lengths;

    /// The plain definition, over every edge of an edge table.
    fn plain(mesh: &Mesh, labels: &[u32], k: usize) -> Vec<f64> {
        let table = EdgeTable::new(mesh);
        let mut lengths = vec![0.0; k];
        for e in 0..table.len() {
            let mut seen: Vec<u32> = table
                .sides(e)
                .iter()
                .map(|&s| labels[s as usize / 3])
                .collect();
            seen.sort_unstable();
            seen.dedup();
            if seen.len() > 1 {
                let [a, b] = table.edges[e];
                let length = norm(sub(mesh.positions[a as usize], mesh.positions[b as usize]));
                for &l in &seen {
                    if let Some(total) = lengths.get_mut(l as usize) {
                        *total += length;
                    }
                }
            }
        }
        lengths
    }

    proptest! {
        /// Bit for bit the edge table's sums, with unlabelled faces, repeated faces and
        /// non-manifold edges among them.
        #[test]
        fn boundaries_match_the_edge_table(
            labels in proptest::collection::vec(prop_oneof![0u32..5, Just(u32::MAX)], 84),
            repeated in proptest::collection::vec(0usize..80, 0..4),
        ) {
            let mut mesh = shapes::icosphere(1);
            for &f in &repeated {
                mesh.faces.push(mesh.faces[f]);
            }
            let labels = &labels[..mesh.faces.len()];
            let fast = boundary_lengths(&mesh, labels, 5);
            let plain = plain(&mesh, labels, 5);
            prop_assert_eq!(fast.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                plain.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        }
    }
}
