//! The tree + filter + watershed pipeline on any edge-weighted graph (no mesh): what
//! `morphoseg graph-watershed` and the Python package's `graph_watershed` run.

use std::time::Instant;

use morphoseg_comptree::{FilteredTree, Regions, Selection, TreeParams, region_count_warning};
use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_watershed::{Algorithm, watershed_cut};

use crate::error::{Error, Result};
use crate::run::ms;
use crate::table::{PipelineParams, StageId};

/// The stages whose parameters a graph's cut takes (the tree's and the cut's).
pub const GRAPH_STAGES: &[StageId] = &[StageId::Hierarchy, StageId::Cut];

/// A graph's watershed cut, with the tree it was filtered by.
pub struct GraphCut {
    /// One label per vertex, `0..regions` numbered by first vertex.
    pub labels: Vec<u32>,
    /// Number of regions.
    pub regions: u32,
    /// Minima of the map before filtering.
    pub minima: usize,
    /// The component tree (when the cut selects minima, or it was asked for).
    pub tree: Option<FilteredTree>,
    /// Why there are fewer regions than asked, if there are.
    pub warning: Option<String>,
    /// Milliseconds of the component tree.
    pub tree_ms: f64,
    /// Milliseconds of the watershed cut.
    pub cut_ms: f64,
}

/// The watershed cut of `graph` with the hierarchy and cut parameters of `params` (without
/// `regions` or a threshold, every minimum of the map is a region: the plain watershed cut);
/// `keep_tree` builds the component tree even then. `what` names the graph in errors.
pub fn graph_watershed(
    graph: &EdgeWeightedGraph,
    params: &PipelineParams,
    keep_tree: bool,
    what: &str,
) -> Result<GraphCut> {
    params.check()?;
    let (hierarchy, cut) = (&params.hierarchy, &params.cut);
    let filtering = cut.selects();
    let started = Instant::now();
    let mut warning = None;
    let tree = if filtering || keep_tree {
        let tree_params = TreeParams {
            attribute: hierarchy.attribute,
            selection: if filtering {
                cut.selection()
            } else {
                Selection::All
            },
        };
        let tree = morphoseg_comptree::component_tree(graph, None, &tree_params)
            .map_err(|e| Error::input(format!("{what}: component tree: {e}")))?;
        if let Some(Regions::Exact(n)) = cut.regions {
            warning = region_count_warning(n, tree.minima.len() as u32, tree.kept, tree.components);
        }
        Some(tree)
    } else {
        None
    };
    let tree_ms = ms(started.elapsed());
    let started = Instant::now();
    let weights = match (&tree, filtering) {
        (Some(tree), true) => &tree.filtered_weights,
        _ => &graph.weights,
    };
    let watershed = watershed_cut(graph, weights, Algorithm::SpanningForest)
        .map_err(|e| Error::input(format!("{what}: watershed: {e}")))?;
    let minima = tree
        .as_ref()
        .map_or(watershed.minima as usize, |t| t.minima.len());
    Ok(GraphCut {
        labels: watershed.segmentation.labels,
        regions: watershed.segmentation.region_count,
        minima,
        tree,
        warning,
        tree_ms,
        cut_ms: ms(started.elapsed()),
    })
}
