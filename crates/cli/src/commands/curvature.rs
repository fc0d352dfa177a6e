//! `morphoseg curvature`: per-vertex principal curvatures of a mesh.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use morphoseg_core::artifact::{self, CurvatureArtifact};
use morphoseg_core::io::write_atomically;
use serde::Serialize;

use crate::Global;
use crate::stages::{CurvatureOptions, load_curvature};

/// Arguments of `morphoseg curvature`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Curvatures are signed, kmax ≥ kmin, positive on convex parts of a mesh whose faces are
counter-clockwise seen from outside, in inverse file units (a unit sphere gives 1, 1).

The artifact (-o) holds the mesh and its field, and is what `morphoseg graph` reads.
The TSV (--export-tsv) has a header line and one row per input vertex, in input order:
kmax, kmin, the kmax direction (x y z), the kmin direction (x y z) and the unit normal
(x y z). Vertices without a usable face have zeros.")]
pub struct Args {
    /// Mesh file (.obj, .ply, .off, .stl) or mesh artifact (.art).
    mesh: PathBuf,
    #[command(flatten)]
    curvature: CurvatureOptions,
    /// Write the curvature artifact here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write one tab-separated row per vertex here.
    #[arg(long, value_name = "FILE")]
    export_tsv: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Summary {
    file: String,
    method: String,
    vertices: usize,
    kmax: Range,
    kmin: Range,
    timings_ms: Timings,
}

#[derive(Serialize)]
struct Range {
    min: f64,
    median: f64,
    max: f64,
}

#[derive(Serialize)]
struct Timings {
    load: f64,
    curvature: f64,
    write: f64,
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
    // A curvature artifact as input is re-exported as it is.
    let curvature = load_curvature(
        &args.mesh,
        args.curvature,
        crate::stages::curvature_options_given(matches),
        |w| global.warn(w),
    )?;
    let started = std::time::Instant::now();
    if let Some(path) = &args.output {
        artifact::write(
            path,
            &curvature.artifact,
            curvature.key.input,
            curvature.key.params,
        )?;
    }
    if let Some(path) = &args.export_tsv {
        write_tsv(path, &curvature.artifact)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let field = &curvature.artifact.field;
    let summary = Summary {
        file: args.mesh.display().to_string(),
        method: curvature.artifact.method.clone(),
        vertices: field.kmax.len(),
        kmax: range(&field.kmax),
        kmin: range(&field.kmin),
        timings_ms: Timings {
            load: ms(curvature.load_time),
            curvature: ms(curvature.compute_time),
            write: ms(started.elapsed()),
        },
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: {} vertices, {} in {:.0} ms",
            summary.file, summary.vertices, summary.method, summary.timings_ms.curvature
        );
        for (name, r) in [("kmax", &summary.kmax), ("kmin", &summary.kmin)] {
            println!(
                "  {name}: min {:.6e}  median {:.6e}  max {:.6e}",
                r.min, r.median, r.max
            );
        }
    }
    Ok(())
}

fn write_tsv(path: &std::path::Path, art: &CurvatureArtifact) -> std::io::Result<()> {
    let field = &art.field;
    write_atomically(path, |w| {
        writeln!(
            w,
            "kmax\tkmin\tdir_max_x\tdir_max_y\tdir_max_z\tdir_min_x\tdir_min_y\tdir_min_z\tnormal_x\tnormal_y\tnormal_z"
        )?;
        for v in 0..field.kmax.len() {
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
    })
}
