//! `morphoseg tree`: the component tree of a mesh's dual graph, with its minima ranked by an
//! attribute: everything a cut needs but the number of regions.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use morphoseg_pipeline::cli::{StageOptions, refuse_options_of_given_stages};
use morphoseg_pipeline::{Report, ms, stage};

use crate::Global;
use crate::commands::{plural, stage_summary, write_stage_artifact};
use crate::progress::Stages;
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
    options: StageOptions<stage::Hierarchy>,
    /// Write the tree artifact (with its mesh) here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Print the report as one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &Args, global: Global, matches: &clap::ArgMatches) -> Result<()> {
    let started = Instant::now();
    let mut staged = Staged::new(&[&args.input]);
    staged.file(args.output.as_deref())?;
    let stages = Stages::new(&args.input, global);
    let mut run = stages.open(&args.input, &args.options.params, None)?;
    refuse_options_of_given_stages(&run, matches)?;
    let hierarchy = run.output::<stage::Hierarchy>()?;
    let written = Instant::now();
    if let Some(path) = &args.output {
        write_stage_artifact::<stage::Hierarchy>(&mut staged, &mut run, path)?;
    }
    staged.finish()?;
    stages.done();
    let mut report = Report::of_run("tree", &run, &StageOptions::<stage::Hierarchy>::stages());
    report.count("vertices", hierarchy.tree.leaf_count);
    report.count("tree_nodes", hierarchy.tree.len());
    report.count("components", hierarchy.components);
    report.count("minima", hierarchy.minima.len());
    report.detail("attribute", &hierarchy.attribute);
    // The largest extinction values, most significant first (+∞ is written as null).
    let top: Vec<Option<f64>> = hierarchy
        .extinction
        .iter()
        .take(12)
        .map(|&e| e.is_finite().then_some(e))
        .collect();
    report.detail("top_extinctions", top);
    report.time("write", ms(written.elapsed()));
    report.finish(started);
    if args.json {
        crate::outln!("{}", report.to_json())?;
    } else if !global.quiet {
        let what = format!(
            "{} ranked by {} ({} tree nodes, {} components)",
            plural(hierarchy.minima.len(), "minimum", "minima"),
            hierarchy.attribute,
            hierarchy.tree.len(),
            hierarchy.components
        );
        crate::outln!("{}", stage_summary::<stage::Hierarchy>(&report, &what))?;
    }
    Ok(())
}
