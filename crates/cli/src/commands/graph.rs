//! `morphoseg graph`: the dual graph of a mesh weighted by a curvature map.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use morphoseg_mesh::graph::DualGraph;
use morphoseg_pipeline::cli::{StageOptions, refuse_options_of_given_stages};
use morphoseg_pipeline::{Report, StageId, ms, stage};

use crate::Global;
use crate::commands::{stage_summary, write_stage_artifact};
use crate::progress::Stages;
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
    options: StageOptions<stage::Graph>,
    /// Write the graph artifact (with its mesh) here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write one `u v w` row per edge here.
    #[arg(long, value_name = "FILE")]
    export_tsv: Option<PathBuf>,
    /// Print the report as one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &Args, global: Global, matches: &clap::ArgMatches) -> Result<()> {
    let started = Instant::now();
    let mut staged = Staged::new(&[&args.input]);
    staged.file(args.output.as_deref())?;
    staged.text(args.export_tsv.as_deref())?;
    let params = &args.options.params;
    let stages = Stages::new(&args.input, global);
    let mut run = stages.open(&args.input, params, None)?;
    refuse_options_of_given_stages(&run, matches)?;
    let dual = run.output::<stage::Graph>()?;
    let written = Instant::now();
    if let Some(path) = &args.output {
        write_stage_artifact::<stage::Graph>(&mut staged, &mut run, path)?;
    }
    if let Some(path) = &args.export_tsv {
        staged.write(path, |w| write_tsv(w, &dual))?;
    }
    staged.finish()?;
    stages.done();
    let weights = &dual.graph.weights;
    let weight_range = (!weights.is_empty()).then(|| {
        [
            weights.iter().copied().fold(f64::INFINITY, f64::min),
            weights.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ]
    });
    let map = format!(
        "{} on {} curvature",
        params.label(StageId::Graph),
        run.peek::<stage::Curvature>()
            .map_or_else(|| "given".to_owned(), |c| c.method.clone())
    );
    let mut report = Report::of_run("graph", &run, &StageOptions::<stage::Graph>::stages());
    report.count("vertices", dual.graph.vertex_count);
    report.count("edges", weights.len());
    report.detail("map", &map);
    report.detail("weight_range", weight_range);
    report.time("write", ms(written.elapsed()));
    report.finish(started);
    if args.json {
        crate::outln!("{}", report.to_json())?;
    } else if !global.quiet {
        let weights = weight_range.map_or_else(
            || "no edges".to_owned(),
            |[lo, hi]| format!("weights in [{lo:.6e}, {hi:.6e}]"),
        );
        let what = format!(
            "{} nodes, {} edges, {map}, {weights}",
            dual.graph.vertex_count,
            dual.graph.edges.len()
        );
        crate::outln!("{}", stage_summary::<stage::Graph>(&report, &what))?;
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
