//! What the watershed stage writes: one region label per face of its mesh.

use crate::{Artifact, ArtifactKind};
use morphoseg_mesh::InvariantError;

/// One region per vertex of the graph (face of the working mesh).
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct SegmentationArtifact {
    /// The regions, per working face (resolve per input face through the mesh's
    /// [`FaceProvenance`](morphoseg_mesh::provenance::FaceProvenance)).
    pub segmentation: morphoseg_mesh::tree::Segmentation,
    /// Minima of the map the watershed was computed on (before any filtering, when known).
    pub minima_before_filtering: u32,
}

impl Artifact for SegmentationArtifact {
    const KIND: ArtifactKind = ArtifactKind::Segmentation;

    fn validate(&self) -> Result<(), InvariantError> {
        self.segmentation.validate()?;
        if self.minima_before_filtering < self.segmentation.region_count {
            return Err(InvariantError::Other(format!(
                "{} regions from {} minima",
                self.segmentation.region_count, self.minima_before_filtering
            )));
        }
        Ok(())
    }
}
