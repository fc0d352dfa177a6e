//! `morphoseg watershed`: the watershed cut of a graph or of a filtered tree.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use morphoseg_core::artifact::{self, ArtifactKind, DualGraph, SegmentationArtifact, TreeArtifact};
use morphoseg_core::io;
use morphoseg_watershed::{Algorithm, watershed_cut};
use serde::Serialize;

use crate::Global;
use crate::commands::tree::ms;
use crate::stages::{StageKey, WATERSHED_PARAMS};

/// Arguments of `morphoseg watershed`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
From a graph artifact: one region per minimum of the edge map. From a tree artifact: one
region per kept minimum (the watershed of the filtered map). The cut is a minimum spanning
forest rooted in the minima (Kruskal, edges by increasing weight, ties by edge id), which is a
watershed cut (Cousty et al. 2009). Labels are 0..k-1 numbered by first face; --export-seg
writes the Princeton benchmark's .seg (one label per face per line).")]
pub struct Args {
    /// Graph artifact (`morphoseg graph`) or tree artifact (`morphoseg tree`).
    input: PathBuf,
    /// Write the segmentation artifact here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write the labels as a .seg file here.
    #[arg(long, value_name = "FILE")]
    export_seg: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Summary {
    file: String,
    vertices: usize,
    minima_before_filtering: u32,
    regions: u32,
    timings_ms: Timings,
}

#[derive(Serialize)]
struct Timings {
    load: f64,
    watershed: f64,
}

pub fn run(args: &Args, _global: Global) -> Result<()> {
    if args.output.is_none() && args.export_seg.is_none() {
        bail!("nothing to write: give -o seg.art and/or --export-seg FILE");
    }
    let started = Instant::now();
    let header = artifact::read_header(&args.input)?;
    let key = StageKey {
        input: header.input_digest,
        params: header.params_digest,
    }
    .then(WATERSHED_PARAMS);
    let (graph, weights, minima_before) = match header.kind {
        ArtifactKind::Graph => {
            let (_, dual) = artifact::read::<DualGraph>(&args.input)?;
            let weights = dual.graph.weights.clone();
            (dual.graph, weights, None)
        }
        ArtifactKind::ComponentTree => {
            let (_, tree) = artifact::read::<TreeArtifact>(&args.input)?;
            (tree.graph, tree.filtered_weights, Some(tree.minima))
        }
        other => bail!(
            "{}: a {other:?} artifact; `morphoseg watershed` reads a graph or tree artifact",
            args.input.display()
        ),
    };
    let load = started.elapsed();
    let computed = Instant::now();
    let cut = watershed_cut(&graph, &weights, Algorithm::SpanningForest)
        .with_context(|| format!("{}: watershed", args.input.display()))?;
    let watershed_time = computed.elapsed();
    let art = SegmentationArtifact {
        minima_before_filtering: minima_before.unwrap_or(cut.minima),
        segmentation: cut.segmentation,
        polygon_of_face: Vec::new(),
    };
    if let Some(path) = &args.output {
        artifact::write(path, &art, key.input, key.params)?;
    }
    if let Some(path) = &args.export_seg {
        io::write_seg(path, &art.segmentation.labels)?;
    }
    let summary = Summary {
        file: args.input.display().to_string(),
        vertices: art.segmentation.labels.len(),
        minima_before_filtering: art.minima_before_filtering,
        regions: art.segmentation.region_count,
        timings_ms: Timings {
            load: ms(load),
            watershed: ms(watershed_time),
        },
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: {} regions ({} minima before filtering), {:.0} ms",
            summary.file,
            summary.regions,
            summary.minima_before_filtering,
            summary.timings_ms.watershed
        );
    }
    Ok(())
}
