//! The first artifact: a mesh as the later stages use it, with the map back to the input file.

use super::{Artifact, ArtifactKind};
use crate::provenance::FaceProvenance;
use crate::{InvariantError, Mesh};

/// A mesh ready for the stages, and where its faces come from in the input file.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct MeshArtifact {
    /// The triangles, in file order (a repair may have changed them).
    pub mesh: Mesh,
    /// The one map between these faces and the input file's faces: every per-face output is
    /// resolved through it.
    pub provenance: FaceProvenance,
    /// STL corners welded on load.
    pub welded_vertices: u64,
}

impl Artifact for MeshArtifact {
    const KIND: ArtifactKind = ArtifactKind::Mesh;

    fn validate(&self) -> Result<(), InvariantError> {
        self.mesh.validate()?;
        self.provenance.validate(self.mesh.faces.len())
    }
}
