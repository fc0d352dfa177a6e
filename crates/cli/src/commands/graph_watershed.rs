//! `morphoseg graph-watershed`: the whole tree + filter + watershed pipeline on any graph given
//! as an edge list.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use morphoseg_io::read_edge_list;
use morphoseg_watershed::{Algorithm, watershed_cut};
use serde::Serialize;

use crate::Global;
use crate::params::{CutParams, HierarchyParams, Regions, StageParams};
use crate::pipeline::ms;
use crate::pipeline::table::region_count_warning;
use crate::staged::Staged;

/// Arguments of `morphoseg graph-watershed`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
EDGES has one edge per line: `u v w` (0-based vertex ids, a finite weight), separated by
spaces or tabs; `#` starts a comment. Parallel edges are allowed, self-loops are not. Without
--regions or --threshold every minimum of the map is a region (the plain watershed cut); with
them, the component tree keeps the most significant minima by --attribute (vertex area 1) and
the cut has exactly that many regions. Every connected component is at least one region.

OUT gets one label per vertex per line (0..k-1, numbered by first vertex). The report
(--report) is JSON with the counts and `timings_ms` per stage.")]
pub struct Args {
    /// Edge list (`u v w` per line).
    edges: PathBuf,
    /// Number of vertices (default: largest id + 1).
    #[arg(long, value_name = "N")]
    vertices: Option<u32>,
    #[command(flatten)]
    hierarchy: HierarchyParams,
    #[command(flatten)]
    cut: CutParams,
    /// Write one label per vertex here.
    #[arg(long, value_name = "OUT")]
    labels: PathBuf,
    /// Write a JSON report here.
    #[arg(long, value_name = "R")]
    report: Option<PathBuf>,
    /// Write the component tree here: one `parent altitude` line per node (leaves first, root
    /// last and its own parent).
    #[arg(long, value_name = "FILE")]
    export_tree: Option<PathBuf>,
}

#[derive(Serialize)]
struct Report {
    vertices: u32,
    edges: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    components: Option<u32>,
    minima: usize,
    regions: u32,
    attribute: &'static str,
    requested_regions: Option<String>,
    threshold: Option<f64>,
    timings_ms: Timings,
}

#[derive(Serialize)]
struct Timings {
    read: f64,
    tree: f64,
    watershed: f64,
    write: f64,
    total: f64,
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    args.cut.check().map_err(anyhow::Error::msg)?;
    let mut staged = Staged::new(&[&args.edges]);
    staged.text(Some(&args.labels))?;
    staged.text(args.report.as_deref())?;
    staged.text(args.export_tree.as_deref())?;
    let graph = read_edge_list(&args.edges, args.vertices)?;
    let read = started.elapsed();
    // Without a selection every minimum is a region: the plain watershed cut.
    let filtering = args.cut.regions.is_some() || args.cut.threshold.is_some() || args.cut.auto;
    let tree_started = Instant::now();
    let tree = if filtering || args.export_tree.is_some() {
        let params = morphoseg_comptree::TreeParams {
            attribute: args.hierarchy.attribute.attribute(),
            selection: if filtering {
                args.cut.selection()
            } else {
                morphoseg_comptree::Selection::All
            },
        };
        let tree = morphoseg_comptree::component_tree(&graph, None, &params)
            .with_context(|| format!("{}: component tree", args.edges.display()))?;
        if let Some(Regions::Exact(n)) = args.cut.regions
            && let Some(warning) =
                region_count_warning(n, tree.minima.len() as u32, tree.kept, tree.components)
        {
            global.warn(&warning);
        }
        Some(tree)
    } else {
        None
    };
    let tree_time = tree_started.elapsed();
    let cut_started = Instant::now();
    let weights = match (&tree, filtering) {
        (Some(tree), true) => &tree.filtered_weights,
        _ => &graph.weights,
    };
    let cut = watershed_cut(&graph, weights, Algorithm::SpanningForest)
        .with_context(|| format!("{}: watershed", args.edges.display()))?;
    let cut_time = cut_started.elapsed();
    let write_started = Instant::now();
    morphoseg_io::write_seg_to(staged.outputs(), &args.labels, &cut.segmentation.labels)?;
    if let (Some(path), Some(tree)) = (&args.export_tree, &tree) {
        staged.write(path, |w| {
            for (parent, altitude) in tree.tree.parents.iter().zip(&tree.tree.altitudes) {
                writeln!(w, "{parent} {altitude}")?;
            }
            Ok(())
        })?;
    }
    let minima = tree
        .as_ref()
        .map_or(cut.minima as usize, |t| t.minima.len());
    let report = Report {
        vertices: graph.vertex_count,
        edges: graph.edges.len(),
        components: tree.as_ref().map(|t| t.components),
        minima,
        regions: cut.segmentation.region_count,
        attribute: args.hierarchy.attribute.attribute().name(),
        requested_regions: args.cut.regions.map(|r| r.to_string()),
        threshold: args.cut.threshold.map(crate::params::Threshold::get),
        timings_ms: Timings {
            read: ms(read),
            tree: ms(tree_time),
            watershed: ms(cut_time),
            write: ms(write_started.elapsed()),
            total: ms(started.elapsed()),
        },
    };
    if let Some(path) = &args.report {
        staged.line(path, &serde_json::to_string_pretty(&report)?)?;
    }
    staged.finish()
}
