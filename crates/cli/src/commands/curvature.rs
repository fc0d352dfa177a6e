//! `morphoseg curvature`: per-vertex principal curvatures of a mesh.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use morphoseg_mesh::curvature::CurvatureField;
use morphoseg_pipeline::cli::{StageOptions, refuse_options_of_given_stages};
use morphoseg_pipeline::{Report, ms, stage};
use serde::Serialize;

use crate::Global;
use crate::commands::{stage_summary, write_stage_artifact};
use crate::progress::Stages;
use crate::staged::Staged;

/// Arguments of `morphoseg curvature`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Curvatures are signed, kmax ≥ kmin, positive on convex parts of a mesh whose faces are
counter-clockwise seen from outside, in inverse file units (a unit sphere gives 1, 1).

The artifact (-o) holds the mesh and its field, and is what `morphoseg graph` reads.
The TSV (--export-tsv) has a header line and one row per vertex of the mesh the stages
work on: the input's vertices in input order, unless the repair changed the mesh (the
report's `repair` says; then its rows follow the repaired mesh, which `repair -o` writes,
and --repair none keeps the input's): kmax, kmin, the kmax direction (x y z), the kmin
direction (x y z) and the unit normal (x y z). Vertices without a usable face have zeros. --json prints the report (see
ARCHITECTURE.md, \"The report\") with the ranges of kmax and kmin.")]
pub struct Args {
    /// Mesh file (.obj, .ply, .off, .stl) or artifact.
    mesh: PathBuf,
    #[command(flatten)]
    options: StageOptions<stage::Curvature>,
    /// Write the curvature artifact (with its mesh) here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write one tab-separated row per vertex here.
    #[arg(long, value_name = "FILE")]
    export_tsv: Option<PathBuf>,
    /// Print the report as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Range {
    min: f64,
    median: f64,
    max: f64,
}

fn range(values: &[f64]) -> Range {
    let mut sorted = values.to_vec();
    sorted.sort_unstable_by(f64::total_cmp);
    let at = |q: f64| {
        sorted
            .get(((sorted.len() as f64 - 1.0) * q) as usize)
            .copied()
    };
    Range {
        min: at(0.0).unwrap_or(0.0),
        median: at(0.5).unwrap_or(0.0),
        max: at(1.0).unwrap_or(0.0),
    }
}

pub fn run(args: &Args, global: Global, matches: &clap::ArgMatches) -> Result<()> {
    let started = Instant::now();
    super::warn_ignored(&args.options.params, global);
    let mut staged = Staged::new(&[&args.mesh]);
    staged.file(args.output.as_deref())?;
    staged.text(args.export_tsv.as_deref())?;
    let stages = Stages::new(&args.mesh, global);
    let mut run = stages.open(&args.mesh, &args.options.params, None)?;
    refuse_options_of_given_stages(&run, matches)?;
    let curvature = run.output::<stage::Curvature>()?;
    let written = Instant::now();
    if let Some(path) = &args.output {
        write_stage_artifact::<stage::Curvature>(&mut staged, &mut run, path)?;
    }
    if let Some(path) = &args.export_tsv {
        let load = run.output::<stage::Load>()?;
        let repair = run.output::<stage::Repair>()?;
        let vertex_order = &repair.working(&load).vertex_order;
        let field = vertex_order.file_curvature(&curvature.field);
        staged.write(path, |w| write_tsv(w, &field))?;
    }
    staged.finish()?;
    stages.done();
    let field = &curvature.field;
    let mut report = Report::of_run(
        "curvature",
        &run,
        &StageOptions::<stage::Curvature>::stages(),
    );
    report.count("vertices", field.len());
    report.detail("method", &curvature.method);
    report.detail("kmax", range(&field.kmax));
    report.detail("kmin", range(&field.kmin));
    report.time("write", ms(written.elapsed()));
    report.finish(started);
    if args.json {
        crate::outln!("{}", report.to_json())?;
    } else if !global.quiet {
        let what = format!("{} vertices, {}", field.len(), curvature.method);
        crate::outln!("{}", stage_summary::<stage::Curvature>(&report, &what))?;
        for (name, r) in [("kmax", range(&field.kmax)), ("kmin", range(&field.kmin))] {
            crate::outln!(
                "  {name}: min {:.6e}  median {:.6e}  max {:.6e}",
                r.min,
                r.median,
                r.max
            )?;
        }
    }
    Ok(())
}

fn write_tsv(w: &mut dyn std::io::Write, field: &CurvatureField) -> std::io::Result<()> {
    writeln!(
        w,
        "kmax\tkmin\tdir_max_x\tdir_max_y\tdir_max_z\tdir_min_x\tdir_min_y\tdir_min_z\tnormal_x\tnormal_y\tnormal_z"
    )?;
    for v in 0..field.len() {
        let [a, b, c] = field.dir_max[v];
        let [d, e, f] = field.dir_min[v];
        let [g, h, i] = field.normals[v];
        writeln!(
            w,
            "{}\t{}\t{a}\t{b}\t{c}\t{d}\t{e}\t{f}\t{g}\t{h}\t{i}",
            field.kmax[v], field.kmin[v]
        )?;
    }
    Ok(())
}
