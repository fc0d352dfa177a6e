//! What the repair stage writes: the mesh the later stages work on, when it differs from the
//! loaded one, and what was done.

use crate::{Artifact, ArtifactKind, MeshArtifact};
use morphoseg_mesh::InvariantError;

/// The repair stage's output.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct RepairArtifact {
    /// The repaired mesh with its provenance composed onto the input file's; `None` when the
    /// loaded mesh is used as it is.
    pub repaired: Option<MeshArtifact>,
    /// `none`, `local` or `voxel`.
    pub method: String,
    /// Why that method, in words.
    pub reason: String,
}

impl RepairArtifact {
    /// The mesh the stages work on: the repaired one, or else `loaded`.
    #[must_use]
    pub fn working<'a>(&'a self, loaded: &'a MeshArtifact) -> &'a MeshArtifact {
        self.repaired.as_ref().unwrap_or(loaded)
    }
}

impl Artifact for RepairArtifact {
    const KIND: ArtifactKind = ArtifactKind::Repair;

    fn validate(&self) -> Result<(), InvariantError> {
        self.repaired.as_ref().map_or(Ok(()), Artifact::validate)
    }
}
