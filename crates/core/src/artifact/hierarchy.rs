//! What the component-tree stage writes: everything a cut needs except the number of regions.

use super::{Artifact, ArtifactKind, check_len};
use crate::InvariantError;
use crate::graph::{EdgeWeightedGraph, GraphError};

/// The selection-independent half of a segmentation: the component tree, its minima ranked by
/// an attribute, and the minimum spanning forest with the tree node of each forest edge. A new
/// region count needs only this (the graph's other edges are +∞ in every filtered map).
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct HierarchyArtifact {
    /// The component tree (min-tree) of the edge map.
    pub tree: crate::tree::ComponentTree,
    /// The attribute the minima are ranked by.
    pub attribute: String,
    /// Every minimum (a tree node), most significant first.
    pub minima: Vec<u32>,
    /// Extinction value of each minimum, same order (non-increasing).
    pub extinction: Vec<f64>,
    /// Connected components of the graph.
    pub components: u32,
    /// Endpoints of the spanning-forest edges, in graph edge-id order.
    pub forest_edges: Vec<[u32; 2]>,
    /// For each forest edge, its tree node.
    pub forest_nodes: Vec<u32>,
}

impl HierarchyArtifact {
    /// The spanning forest with the weights `forest_weights` (one per forest edge), as a graph
    /// over the tree's leaves: where the watershed of a filtered map is cut.
    pub fn forest_graph(&self, forest_weights: Vec<f64>) -> Result<EdgeWeightedGraph, GraphError> {
        EdgeWeightedGraph::from_edges(
            self.tree.leaf_count,
            self.forest_edges.clone(),
            forest_weights,
        )
    }
}

impl Artifact for HierarchyArtifact {
    const KIND: ArtifactKind = ArtifactKind::Hierarchy;

    fn validate(&self) -> Result<(), InvariantError> {
        self.tree.validate()?;
        let nodes = self.tree.len();
        let leaves = self.tree.leaf_count;
        check_len("extinction", self.minima.len(), self.extinction.len())?;
        check_len(
            "forest_nodes",
            self.forest_edges.len(),
            self.forest_nodes.len(),
        )?;
        if self
            .minima
            .iter()
            .chain(&self.forest_nodes)
            .any(|&n| n as usize >= nodes)
            || self.forest_edges.iter().flatten().any(|&v| v >= leaves)
        {
            return Err(InvariantError::Other(
                "hierarchy refers to a node or vertex that does not exist".into(),
            ));
        }
        if self.extinction.iter().any(|e| e.is_nan())
            || self.extinction.windows(2).any(|w| w[0] < w[1])
        {
            return Err(InvariantError::Other(
                "extinction values must be numbers, most significant first".into(),
            ));
        }
        if self.components as usize > self.minima.len() || (nodes > 0 && self.components == 0) {
            return Err(InvariantError::Other(format!(
                "{} components for {} minima",
                self.components,
                self.minima.len()
            )));
        }
        Ok(())
    }
}
