//! `morphoseg graph`: the dual graph of a mesh weighted by a curvature map.

use std::path::PathBuf;

use anyhow::Result;
use morphoseg_mesh::graph::DualGraph;
use serde::Serialize;

use crate::Global;
use crate::commands::{refuse_options_of_given_stages, write_stage_artifact};
use crate::params::{CurvatureParams, GraphParams, RepairParams, SegmentParams, StageParams};
use crate::pipeline::{Run, StageId, stage};
use crate::staged::Staged;

/// Arguments of `morphoseg graph`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Node i of the graph is face i of the mesh; each mesh edge shared by exactly two faces is one
edge, weighted by the map of the curvatures averaged over the mesh edge's two endpoints
(after --smooth passes of one-ring averaging), plus --dihedral × (1 − cos θ) on concave
edges. Curvatures are first multiplied by the mesh's characteristic length sqrt(area / 4π),
so the weights do not change when the mesh is scaled. Boundary edges have no dual edge; a
non-manifold edge (three or more faces) is an error. The defaults are those of `segment`.

Maps: h = (k1+k2)/2, k = k1·k2, d = sqrt(k1²+k2²), hinv = π/2 − arctan(H) (high on concave
creases), m = max(k1², k2²), si = shape index, c = curvedness, and on the minimal curvature
k2 (the minima rule): k2inv = π/2 − arctan(k2), negk2 = −k2, negk2c = max(0, −k2).

The TSV (--export-tsv) starts with a `#` comment line giving the vertex count, then one
`u v w` row per edge (tab separated): the input format of `morphoseg graph-watershed`.")]
pub struct Args {
    /// Mesh file or artifact (a curvature artifact's field is used as it is).
    input: PathBuf,
    #[command(flatten)]
    repair: RepairParams,
    #[command(flatten)]
    curvature: CurvatureParams,
    #[command(flatten)]
    graph: GraphParams,
    /// Write the graph artifact (with its mesh) here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write one `u v w` row per edge here.
    #[arg(long, value_name = "FILE")]
    export_tsv: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Summary {
    file: String,
    map: String,
    vertices: u32,
    edges: usize,
    /// Smallest and largest weight (null without edges).
    weight_range: Option<[f64; 2]>,
    timings_ms: serde_json::Map<String, serde_json::Value>,
}

pub fn run(args: &Args, global: Global, matches: &clap::ArgMatches) -> Result<()> {
    let params = SegmentParams {
        repair: args.repair.clone(),
        curvature: args.curvature.clone(),
        graph: args.graph.clone(),
        ..SegmentParams::default()
    };
    let warn = |w: &str| global.warn(w);
    let mut staged = Staged::new(&[&args.input]);
    staged.file(args.output.as_deref())?;
    staged.text(args.export_tsv.as_deref())?;
    let mut run = Run::new(&args.input, &params, None, &warn)?;
    refuse_options_of_given_stages(&run, matches)?;
    let dual = run.output::<stage::Graph>()?;
    if let Some(path) = &args.output {
        write_stage_artifact::<stage::Graph>(&mut staged, &mut run, path)?;
    }
    if let Some(path) = &args.export_tsv {
        staged.write(path, |w| write_tsv(w, &dual))?;
    }
    staged.finish()?;
    let weights = &dual.graph.weights;
    let weight_range = (!weights.is_empty()).then(|| {
        [
            weights.iter().copied().fold(f64::INFINITY, f64::min),
            weights.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ]
    });
    let mut timings_ms = run.timings();
    timings_ms.retain(|stage, _| {
        [StageId::Load, StageId::Curvature, StageId::Graph]
            .iter()
            .any(|id| id.name() == stage)
    });
    let summary = Summary {
        file: args.input.display().to_string(),
        map: format!(
            "{} on {} curvature",
            args.graph.describe(),
            run.peek::<stage::Curvature>()
                .map_or_else(|| "given".to_owned(), |c| c.method.clone())
        ),
        vertices: dual.graph.vertex_count,
        edges: weights.len(),
        weight_range,
        timings_ms,
    };
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else {
        let weights = summary.weight_range.map_or_else(
            || "no edges".to_owned(),
            |[lo, hi]| format!("weights in [{lo:.6e}, {hi:.6e}]"),
        );
        crate::outln!(
            "{}: {} nodes, {} edges, {}, {weights}, {:.0} ms",
            summary.file,
            summary.vertices,
            summary.edges,
            summary.map,
            run.records[StageId::Graph.index()].ms
        )?;
    }
    Ok(())
}

fn write_tsv(w: &mut dyn std::io::Write, dual: &DualGraph) -> std::io::Result<()> {
    let graph = &dual.graph;
    writeln!(w, "# u\tv\tw ({} vertices)", graph.vertex_count)?;
    for (&[u, v], weight) in graph.edges.iter().zip(&graph.weights) {
        writeln!(w, "{u}\t{v}\t{weight}")?;
    }
    Ok(())
}
