//! The first artifact: a mesh as the later stages use it, with the map back to the input file.

use crate::{Artifact, ArtifactKind};
use std::borrow::Cow;

use morphoseg_mesh::locality::{is_scattered, renumber_by_first_use};
use morphoseg_mesh::provenance::{FaceProvenance, VertexOrder};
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
    /// Where the vertices are in the input file (the load renumbers a scattered mesh's): every
    /// output that shows vertices is put back in the file's order through it.
    pub vertex_order: VertexOrder,
}

impl MeshArtifact {
    /// The mesh with its vertices in the input file's order (itself unless the load renumbered
    /// them): what a written mesh and every per-vertex output show.
    #[must_use]
    pub fn in_file_order(&self) -> Cow<'_, Mesh> {
        self.vertex_order.file_mesh(&self.mesh)
    }

    /// This artifact with its vertices back in the file's order (itself when they are).
    #[must_use]
    pub fn with_file_order(&self) -> Cow<'_, Self> {
        match self.in_file_order() {
            Cow::Borrowed(_) => Cow::Borrowed(self),
            Cow::Owned(mesh) => Cow::Owned(Self {
                mesh,
                provenance: self.provenance.clone(),
                welded_vertices: self.welded_vertices,
                vertex_order: VertexOrder::default(),
            }),
        }
    }

    /// Whether the load renumbers this mesh's vertices: a scattered mesh
    /// ([`is_scattered`]) still in its file's order.
    #[must_use]
    pub fn is_worth_renumbering(&self) -> bool {
        self.vertex_order.is_identity() && is_scattered(&self.mesh)
    }

    /// The load's renumbering: when [`MeshArtifact::is_worth_renumbering`], the vertices in
    /// the order the faces first use them ([`renumber_by_first_use`]) with the map back; else
    /// the artifact as it is. At 1.31M faces it costs about 15 ms and saves the repair check,
    /// the dual graph and the part merge about 200 ms together.
    #[must_use]
    pub fn renumbered_for_locality(mut self) -> Self {
        if self.is_worth_renumbering() {
            self.vertex_order = VertexOrder {
                in_mesh: renumber_by_first_use(&mut self.mesh),
            };
        }
        self
    }
}

impl Artifact for MeshArtifact {
    const KIND: ArtifactKind = ArtifactKind::Mesh;

    fn validate(&self) -> Result<(), InvariantError> {
        self.mesh.validate()?;
        self.vertex_order.validate(self.mesh.positions.len())?;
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
            vertex_order: VertexOrder::default(),
        }
    }
}
