//! What the curvature stage writes: the field of its mesh, with the estimator's name.

use morphoseg_mesh::InvariantError;
use morphoseg_mesh::curvature::CurvatureField;

use crate::{Artifact, ArtifactKind};

/// What the curvature stage writes: the field of its parent mesh (one entry per vertex).
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct CurvatureArtifact {
    /// One entry per mesh vertex.
    pub field: CurvatureField,
    /// The estimator and its parameters, for reports (`quadric rings=5`).
    pub method: String,
}

impl Artifact for CurvatureArtifact {
    const KIND: ArtifactKind = ArtifactKind::Curvature;

    fn validate(&self) -> Result<(), InvariantError> {
        self.field.validate()
    }
}
