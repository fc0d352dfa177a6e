//! `morphoseg watershed`: the watershed cut of a mesh's component tree into regions.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, bail};
use morphoseg_pipeline::cli::{StageOptions, refuse_options_of_given_stages};
use morphoseg_pipeline::{Report, Segmented, ms, stage};

use crate::Global;
use crate::commands::{plural, stage_summary, write_stage_artifact};
use crate::progress::Stages;
use crate::staged::Staged;

/// Arguments of `morphoseg watershed`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Keeps the minima --regions asks for (the most significant by the tree's attribute) and cuts
the watershed of the filtered map: one region per kept minimum. The cut is a minimum spanning
forest rooted in the minima (Kruskal, edges by increasing weight, ties by edge id), which is a
watershed cut (Cousty et al. 2009); only the tree's spanning forest is needed. Labels are
0..k-1 numbered by first face; --export-seg writes the Princeton benchmark's .seg, one label
per face of the input file.")]
pub struct Args {
    /// Mesh file or artifact (a tree, graph or curvature artifact is used as it is).
    input: PathBuf,
    #[command(flatten)]
    options: StageOptions<stage::Cut>,
    /// Write the segmentation artifact (with its mesh) here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write the labels as a .seg file here (one per face of the input file).
    #[arg(long, value_name = "FILE")]
    export_seg: Option<PathBuf>,
    /// Print the report as one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn run(args: &Args, global: Global, matches: &clap::ArgMatches) -> Result<()> {
    let started = Instant::now();
    if args.output.is_none() && args.export_seg.is_none() {
        bail!("nothing to write: give -o seg.art and/or --export-seg FILE");
    }
    let mut staged = Staged::new(&[&args.input]);
    staged.file(args.output.as_deref())?;
    staged.text(args.export_seg.as_deref())?;
    let stages = Stages::new(&args.input, global);
    let mut run = stages.open(&args.input, &args.options.params, None)?;
    refuse_options_of_given_stages(&run, matches)?;
    let result = Segmented::of(&mut run)?;
    let written = Instant::now();
    if let Some(path) = &args.output {
        write_stage_artifact::<stage::Cut>(&mut staged, &mut run, path)?;
    }
    let per_input_face = result.per_input_face();
    if let Some(path) = &args.export_seg {
        morphoseg_io::write_seg_to(staged.outputs(), path, &per_input_face)?;
    }
    staged.finish()?;
    stages.done();
    let mut report = Report::of_run("watershed", &run, &StageOptions::<stage::Cut>::stages());
    report.count("faces", per_input_face.len());
    report.count(
        "minima_before_filtering",
        result.segmentation.minima_before_filtering,
    );
    report.count("regions", result.regions());
    report.time("write", ms(written.elapsed()));
    report.finish(started);
    if args.json {
        crate::outln!("{}", report.to_json())?;
    } else if !global.quiet {
        let minima = result.segmentation.minima_before_filtering as usize;
        let what = format!(
            "{} ({} before filtering)",
            plural(result.regions() as usize, "region", "regions"),
            plural(minima, "minimum", "minima")
        );
        crate::outln!("{}", stage_summary::<stage::Cut>(&report, &what))?;
    }
    Ok(())
}
