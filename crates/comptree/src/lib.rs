//! Component trees of edge-weighted graphs: the min-tree of the edge map built by Kruskal and
//! union-find, node attributes, extinction values of the minima, and filtering that keeps the
//! N most significant minima (or those above a threshold).
//!
//! The tree is the canonical (quasi-flat-zone) hierarchy of Najman–Couprie / "Playing with
//! Kruskal": [`binary_partition_tree`] merges components along the edges in increasing weight
//! order (ties by edge id, as Higra's stable sort), recording one node per minimum-spanning-tree
//! edge; [`canonical_tree`] then removes every node at the same level as its parent, so a node
//! is a connected component of a level set of the edge map. Filtering returns the filtered map
//! F′ whose watershed has exactly the kept minima.
//!
//! Works on any `core` [`EdgeWeightedGraph`], not only dual graphs of meshes. A pure function:
//! no IO, no printing, no other stage crate.

mod attributes;
mod bpt;
mod filter;
mod params;

pub use attributes::{Ranking, area, extinction_values, height, ranked_extinction_values, volume};
pub use bpt::{BinaryPartitionTree, binary_partition_tree, canonical_tree};
pub use filter::{FilteredTree, Selected, cut, filter_minima, kept, select};
pub use params::{
    AutoFraction, CutParams, HierarchyParams, MergeThickness, Regions, Threshold,
    region_count_warning,
};

use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_mesh::tree::Hierarchy;
use serde::{Deserialize, Serialize};

/// What ranks the minima (`attribute`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Attribute {
    /// Basin area (face areas for a mesh, 1 per vertex for a plain graph).
    Area,
    /// Basin depth (dynamics): the level where it meets a deeper basin minus its own minimum.
    Depth,
    /// Volume of the lake the basin holds (area × depth, summed over nested components; Higra's
    /// `attribute_volume`).
    #[default]
    Volume,
}

impl Attribute {
    /// Every attribute, in a fixed order.
    pub const ALL: [Self; 3] = [Self::Area, Self::Depth, Self::Volume];

    /// The attribute's name on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Area => "area",
            Self::Depth => "depth",
            Self::Volume => "volume",
        }
    }
}

impl std::fmt::Display for Attribute {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Which minima survive the filter.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Selection {
    /// Every minimum.
    #[default]
    All,
    /// The `n` most significant minima (at least one per connected component of the graph).
    Regions(u32),
    /// The minima whose extinction value is at least this (at least one per component).
    Threshold(f64),
    /// The minima whose extinction value is at least this fraction of the largest finite one
    /// (the second most significant minimum's): a scale-free automatic choice.
    Relative(f64),
}

/// Parameters of [`component_tree`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TreeParams {
    /// What ranks the minima.
    pub attribute: Attribute,
    /// Which minima survive.
    pub selection: Selection,
}

/// Why a tree cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TreeError {
    /// The graph breaks an invariant.
    #[error("invalid graph: {0}")]
    InvalidGraph(#[from] morphoseg_mesh::InvariantError),
    /// Vertex areas do not match the graph.
    #[error("{found} vertex areas for {expected} vertices")]
    AreaMismatch {
        /// Graph vertices.
        expected: usize,
        /// Areas given.
        found: usize,
    },
    /// A vertex area is negative, NaN or infinite.
    #[error("vertex {vertex}: area {area} must be finite and non-negative")]
    InvalidArea {
        /// Offending vertex.
        vertex: usize,
        /// Its area.
        area: f64,
    },
    /// A ranking refinement is out of range.
    #[error("{0}")]
    InvalidRanking(String),
    /// A threshold is NaN.
    #[error("the attribute threshold must be a number")]
    InvalidThreshold,
}

/// Builds the component tree of `graph`, ranks its minima by `params.attribute` (vertex
/// weights `vertex_areas`, or 1 per vertex) and applies `params.selection`.
pub fn component_tree(
    graph: &EdgeWeightedGraph,
    vertex_areas: Option<&[f64]>,
    params: &TreeParams,
) -> Result<FilteredTree, TreeError> {
    check_areas(graph, vertex_areas)?;
    if let Selection::Threshold(t) | Selection::Relative(t) = params.selection
        && t.is_nan()
    {
        return Err(TreeError::InvalidThreshold);
    }
    let bpt = binary_partition_tree(graph);
    let (tree, node_of_bpt) = canonical_tree(&bpt);
    Ok(filter_minima(
        graph,
        &bpt,
        tree,
        &node_of_bpt,
        vertex_areas,
        params,
    ))
}

/// The selection-independent part of [`component_tree`]: the tree, its minima ranked by
/// `ranking` and the spanning forest, as the `core` artifact type, ready for [`select`].
pub fn hierarchy(
    graph: &EdgeWeightedGraph,
    vertex_areas: Option<&[f64]>,
    ranking: &Ranking<'_>,
) -> Result<Hierarchy, TreeError> {
    check_areas(graph, vertex_areas)?;
    if let Some((values, weight)) = ranking.contrast {
        if values.len() != graph.vertex_count as usize {
            return Err(TreeError::InvalidRanking(format!(
                "{} contrast values for {} vertices",
                values.len(),
                graph.vertex_count
            )));
        }
        if !(weight.is_finite() && weight >= 0.0) || values.iter().any(|v| v.is_infinite()) {
            return Err(TreeError::InvalidRanking(
                "contrast values must be finite or NaN (unknown), the weight finite and ≥ 0".into(),
            ));
        }
    }
    let bpt = binary_partition_tree(graph);
    let (tree, node_of_bpt) = canonical_tree(&bpt);
    let (hierarchy, _) =
        filter::rank_minima(graph, &bpt, tree, &node_of_bpt, vertex_areas, ranking);
    debug_assert!(hierarchy.validate().is_ok());
    Ok(hierarchy)
}

fn check_areas(graph: &EdgeWeightedGraph, vertex_areas: Option<&[f64]>) -> Result<(), TreeError> {
    if let Some(areas) = vertex_areas {
        if areas.len() != graph.vertex_count as usize {
            return Err(TreeError::AreaMismatch {
                expected: graph.vertex_count as usize,
                found: areas.len(),
            });
        }
        if let Some(vertex) = areas.iter().position(|a| !(a.is_finite() && *a >= 0.0)) {
            return Err(TreeError::InvalidArea {
                vertex,
                area: areas[vertex],
            });
        }
    }
    Ok(())
}

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();
