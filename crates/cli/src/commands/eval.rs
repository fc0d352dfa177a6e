//! `morphoseg eval`: a segmentation against one or more human ones, with the Princeton
//! benchmark's metrics.

use std::path::PathBuf;

use anyhow::{Context, Result};
use morphoseg_eval::{Evaluator, mean_metrics};
use serde::Serialize;

use crate::Global;
use crate::commands::input_mesh;

/// Arguments of `morphoseg eval`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Both sides are first split into face-connected components (the benchmark's preprocessing).
Rand Index error counts face pairs; Hamming (Rm: missing rate, Rf: false-alarm rate) and the
consistency errors use face areas as the benchmark code does (GCE and LCE are 0 when either
side has 1 or N segments); Cut Discrepancy is the graph-geodesic distance between the two
cuts over the mesh's average radius (undefined, shown as –, when a side has no cut). With
several truths every metric is the mean over them. All are errors: 0 = identical.")]
pub struct Args {
    /// The mesh both segmentations label.
    #[arg(long, value_name = "MESH")]
    mesh: PathBuf,
    /// The segmentation to evaluate (.seg: one label per face).
    #[arg(long, value_name = "OURS.seg")]
    seg: PathBuf,
    /// Reference segmentations.
    #[arg(long, value_name = "T.seg", num_args = 1.., required = true)]
    truth: Vec<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Report {
    mesh: String,
    segmentation: String,
    segments: u32,
    truths: Vec<TruthReport>,
    mean: morphoseg_eval::Metrics,
}

#[derive(Serialize)]
struct TruthReport {
    file: String,
    segments: u32,
    metrics: morphoseg_eval::Metrics,
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let input = input_mesh(&args.mesh, &|w| global.warn(w))?;
    // Both sides label the input file's faces; a polygon's triangles share its label.
    let faces = input.provenance.input_faces as usize;
    let per_triangle = |labels: Vec<u32>| input.provenance.per_working_face(&labels, u32::MAX);
    let ours = per_triangle(morphoseg_io::read_seg(&args.seg, Some(faces))?);
    let evaluator =
        Evaluator::new(&input.mesh).with_context(|| format!("{}", args.mesh.display()))?;
    let mut truths = Vec::new();
    let mut segments = 0;
    for path in &args.truth {
        let truth = per_triangle(morphoseg_io::read_seg(path, Some(faces))?);
        let c = evaluator
            .compare(&ours, &truth)
            .with_context(|| format!("{}", path.display()))?;
        segments = c.segments;
        truths.push(TruthReport {
            file: path.display().to_string(),
            segments: c.reference_segments,
            metrics: c.metrics,
        });
    }
    let mean = mean_metrics(&truths.iter().map(|t| t.metrics).collect::<Vec<_>>());
    let report = Report {
        mesh: args.mesh.display().to_string(),
        segmentation: args.seg.display().to_string(),
        segments,
        truths,
        mean,
    };
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&report)?)?;
        return Ok(());
    }
    crate::outln!(
        "{}: {} segments against {} truth(s)",
        report.segmentation,
        report.segments,
        report.truths.len()
    )?;
    let row = |name: &str, segments: String, m: &morphoseg_eval::Metrics| {
        let cd = m
            .cut_discrepancy
            .map_or_else(|| "–".to_owned(), |c| format!("{c:.4}"));
        crate::outln!(
            "| {name} | {segments} | {:.4} | {:.4} ({:.4} / {:.4}) | {cd} | {:.4} | {:.4} |",
            m.rand_index,
            m.hamming,
            m.hamming_rm,
            m.hamming_rf,
            m.gce,
            m.lce
        )
    };
    crate::outln!(
        "| truth | segments | Rand Index error | Hamming (Rm / Rf) | Cut Discrepancy | GCE | LCE |"
    )?;
    crate::outln!("|---|---|---|---|---|---|---|")?;
    for t in &report.truths {
        row(&t.file, t.segments.to_string(), &t.metrics)?;
    }
    row("**mean**", String::new(), &report.mean)
}
