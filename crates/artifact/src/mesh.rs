//! The first artifact: a mesh as the later stages use it, with the map back to the input file.

use crate::{Artifact, ArtifactKind};
use morphoseg_mesh::provenance::FaceProvenance;
use morphoseg_mesh::{InvariantError, Mesh};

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

impl From<morphoseg_io::LoadedMesh> for MeshArtifact {
    /// A file's triangles with the fan split of its polygons as the face provenance.
    fn from(loaded: morphoseg_io::LoadedMesh) -> Self {
        Self {
            provenance: loaded.provenance(),
            welded_vertices: loaded.welded_vertices as u64,
            mesh: loaded.mesh,
        }
    }
}
