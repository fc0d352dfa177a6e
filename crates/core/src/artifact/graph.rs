//! What the dual-graph stage writes: the weighted graph whose vertices are the mesh's faces.

use super::{Artifact, ArtifactKind, check_len};
use crate::InvariantError;

/// The dual graph of a mesh with its edge weights, written by the graph stage.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct DualGraph {
    /// Vertex `i` is face `i` of the mesh; one edge per mesh edge shared by exactly two faces.
    pub graph: crate::graph::EdgeWeightedGraph,
    /// #E: the mesh edge `[a, b]` (`a < b`) each graph edge crosses.
    pub mesh_edges: Vec<[u32; 2]>,
    /// #V: the area of each face (the weight of each graph vertex for area and volume
    /// attributes).
    pub face_areas: Vec<f64>,
}

impl Artifact for DualGraph {
    const KIND: ArtifactKind = ArtifactKind::Graph;

    fn validate(&self) -> Result<(), InvariantError> {
        self.graph.validate()?;
        let faces = self.graph.vertex_count as usize;
        check_len("mesh_edges", self.graph.edges.len(), self.mesh_edges.len())?;
        check_len("face_areas", faces, self.face_areas.len())?;
        if let Some(f) = self
            .face_areas
            .iter()
            .position(|a| !(a.is_finite() && *a >= 0.0))
        {
            return Err(InvariantError::Other(format!(
                "face {f}: area {} must be finite and non-negative",
                self.face_areas[f]
            )));
        }
        if let Some(e) = self.mesh_edges.iter().position(|&[a, b]| a >= b) {
            return Err(InvariantError::Other(format!(
                "graph edge {e}: mesh edge {:?} is not ordered",
                self.mesh_edges[e]
            )));
        }
        Ok(())
    }
}
