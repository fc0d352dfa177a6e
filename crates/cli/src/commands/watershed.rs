//! `morphoseg watershed`: the watershed cut of a mesh's component tree into regions.

use std::path::PathBuf;

use anyhow::{Result, bail};
use serde::Serialize;

use crate::Global;
use crate::commands::{refuse_options_of_given_stages, write_stage_artifact};
use crate::outputs::Segmented;
use crate::params::{
    CurvatureParams, CutParams, GraphParams, HierarchyParams, RepairParams, SegmentParams,
    ThicknessParams,
};
use crate::pipeline::{Run, StageId, stage};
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
    repair: RepairParams,
    #[command(flatten)]
    curvature: CurvatureParams,
    #[command(flatten)]
    graph: GraphParams,
    #[command(flatten)]
    thickness: ThicknessParams,
    #[command(flatten)]
    hierarchy: HierarchyParams,
    #[command(flatten)]
    cut: CutParams,
    /// Write the segmentation artifact (with its mesh) here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write the labels as a .seg file here (one per face of the input file).
    #[arg(long, value_name = "FILE")]
    export_seg: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Summary {
    file: String,
    /// Faces of the input file.
    faces: usize,
    minima_before_filtering: u32,
    regions: u32,
    timings_ms: serde_json::Map<String, serde_json::Value>,
}

pub fn run(args: &Args, global: Global, matches: &clap::ArgMatches) -> Result<()> {
    if args.output.is_none() && args.export_seg.is_none() {
        bail!("nothing to write: give -o seg.art and/or --export-seg FILE");
    }
    let params = SegmentParams {
        repair: args.repair.clone(),
        curvature: args.curvature.clone(),
        graph: args.graph.clone(),
        thickness: args.thickness.clone(),
        hierarchy: args.hierarchy.clone(),
        cut: args.cut.clone(),
        ..SegmentParams::default()
    };
    params.check().map_err(anyhow::Error::msg)?;
    let warn = |w: &str| global.warn(w);
    let mut staged = Staged::new(&[&args.input]);
    staged.file(args.output.as_deref())?;
    staged.text(args.export_seg.as_deref())?;
    let mut run = Run::new(&args.input, &params, None, &warn)?;
    refuse_options_of_given_stages(&run, matches)?;
    let result = Segmented::of(&mut run)?;
    if let Some(path) = &args.output {
        write_stage_artifact::<stage::Cut>(&mut staged, &mut run, path)?;
    }
    let per_input_face = result.per_input_face();
    if let Some(path) = &args.export_seg {
        morphoseg_io::write_seg_to(staged.outputs(), path, &per_input_face)?;
    }
    staged.finish()?;
    let summary = Summary {
        file: args.input.display().to_string(),
        faces: per_input_face.len(),
        minima_before_filtering: result.segmentation.minima_before_filtering,
        regions: result.regions(),
        timings_ms: run.timings(),
    };
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else {
        crate::outln!(
            "{}: {} regions ({} minima before filtering), {:.0} ms",
            summary.file,
            summary.regions,
            summary.minima_before_filtering,
            run.records[StageId::Cut.index()].ms
        )?;
    }
    Ok(())
}
