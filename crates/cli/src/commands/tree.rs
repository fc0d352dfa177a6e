//! `morphoseg tree`: the component tree of a mesh's dual graph, with its minima ranked by an
//! attribute: everything a cut needs but the number of regions.

use std::path::PathBuf;

use anyhow::Result;
use serde::Serialize;

use crate::Global;
use crate::commands::{refuse_options_of_given_stages, write_stage_artifact};
use crate::params::{
    CurvatureParams, GraphParams, HierarchyParams, RepairParams, SegmentParams, ThicknessParams,
};
use crate::pipeline::{Run, StageId, stage};
use crate::staged::Staged;

/// Arguments of `morphoseg tree`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
The component tree (min-tree) of the graph's edge map is built by Kruskal and union-find:
each node is a connected component of the edges at or below its level. Every minimum of the
map gets an extinction value for the attribute (its area, depth or volume when it meets a more
significant basin; areas are the mesh's face areas), and the minima are ranked by it (ties:
the minimum formed first in edge order wins).

The artifact holds the tree, the ranked minima and the minimum spanning forest: `morphoseg
watershed tree.art --regions N` cuts it into exactly N regions without the graph, and a new
N costs only the cut.")]
pub struct Args {
    /// Mesh file or artifact (a graph or curvature artifact is used as it is).
    input: PathBuf,
    #[command(flatten)]
    repair: RepairParams,
    #[command(flatten)]
    curvature: CurvatureParams,
    #[command(flatten)]
    graph: GraphParams,
    #[command(flatten)]
    thickness: ThicknessParams,
    #[command(flatten)]
    hierarchy: HierarchyParams,
    /// Write the tree artifact (with its mesh) here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Summary {
    file: String,
    attribute: String,
    vertices: u32,
    tree_nodes: usize,
    components: u32,
    minima: usize,
    /// The largest extinction values, most significant first (+∞ is written as null).
    top_extinctions: Vec<Option<f64>>,
    timings_ms: serde_json::Map<String, serde_json::Value>,
}

pub fn run(args: &Args, global: Global, matches: &clap::ArgMatches) -> Result<()> {
    let params = SegmentParams {
        repair: args.repair.clone(),
        curvature: args.curvature.clone(),
        graph: args.graph.clone(),
        thickness: args.thickness.clone(),
        hierarchy: args.hierarchy.clone(),
        ..SegmentParams::default()
    };
    let warn = |w: &str| global.warn(w);
    let mut staged = Staged::new(&[&args.input]);
    staged.file(args.output.as_deref())?;
    let mut run = Run::new(&args.input, &params, None, &warn)?;
    refuse_options_of_given_stages(&run, matches)?;
    let hierarchy = run.output::<stage::Hierarchy>()?;
    if let Some(path) = &args.output {
        write_stage_artifact::<stage::Hierarchy>(&mut staged, &mut run, path)?;
    }
    staged.finish()?;
    let mut timings_ms = run.timings();
    timings_ms.retain(|stage, _| stage != StageId::Cut.name());
    let summary = Summary {
        file: args.input.display().to_string(),
        attribute: hierarchy.attribute.clone(),
        vertices: hierarchy.tree.leaf_count,
        tree_nodes: hierarchy.tree.len(),
        components: hierarchy.components,
        minima: hierarchy.minima.len(),
        top_extinctions: hierarchy
            .extinction
            .iter()
            .take(12)
            .map(|&e| e.is_finite().then_some(e))
            .collect(),
        timings_ms,
    };
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else {
        crate::outln!(
            "{}: {} minima ranked by {} ({} tree nodes, {} components), {:.0} ms",
            summary.file,
            summary.minima,
            summary.attribute,
            summary.tree_nodes,
            summary.components,
            run.records[StageId::Hierarchy.index()].ms
        )?;
    }
    Ok(())
}
