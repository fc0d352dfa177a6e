//! `morphoseg repair`: a defective mesh made a 2-manifold, with a map back to its faces.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, bail};
use morphoseg_artifact::{Bundle, MeshArtifact, RepairArtifact};
use morphoseg_io::{MeshFormat, WriteOptions};
use morphoseg_mesh::provenance::NO_FACE;
use morphoseg_mesh::topology;
use morphoseg_mesh_repair::{check_manifold, surface_distances};
use serde::Serialize;

use morphoseg_pipeline::cli::StageOptions;
use morphoseg_pipeline::{Reason, Record, Report, Run, StageId, Status, ms, repair_mesh, stage};

use crate::Global;
use crate::commands::plural;
use crate::staged::Staged;

/// Arguments of `morphoseg repair`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("repair", |a| a.long("method").value_name("auto|local|voxel|none")),
    mut_arg("taubin", |a| a.visible_alias("smooth")),
    after_long_help = "\
local keeps the input's faces: it welds coincident vertices (--weld: also those closer than a
fraction of the diagonal), mends zero-area faces (so that closed stays closed), drops degenerate
and duplicate faces, cuts non-manifold edges and vertices into manifold sheets (one copy of a
vertex per fan of faces; faces around an edge paired with their neighbour on the inner side),
makes the winding consistent per component (outward on closed ones) and fills holes up to
--fill-holes wide (a fraction of the diagonal; 1: every hole). Every output face is one input
face, in order (a face split to mend a zero-area needle twice).

voxel rebuilds a closed 2-manifold: an exact parity count along rays through every cell centre
(3 axes, or 13 directions with the diagonals), closed components each by themselves and
united, open ones each voted on over the directions (a ray through a hole does not vote), the
cells an open surface passes through kept as a thin shell so no sheet is lost; an optional
closing (--closing K); marching cubes that are 2-manifold by construction; Taubin smoothing
(--smooth N, λ 0.5, μ −0.53); decimation by quadric error that keeps it a manifold
(--target-faces, default: the input's face count, at least 5000). Every output face maps to
the nearest input face.

auto (the default) runs local, and voxel when local leaves a non-manifold mesh, cuts it into
more pieces than it had, or leaves a soup of more than 64 loose pieces.

OUT may be .ply, .obj, .off, .stl or .art (a mesh artifact that `segment` reads with its map
back to IN's faces). --face-map writes one line per output face: the input face it comes from
(0-based, -1 for a face that fills a hole). The report (--report, or --json on stdout) has the
counts of `info` before and after, the volume, the distances input→output and output→input
(mean and max, in % of the bounding-box diagonal), components and timings per step.")]
pub struct Args {
    /// Mesh file (.obj, .ply, .off, .stl) or mesh artifact.
    input: PathBuf,
    #[command(flatten)]
    options: StageOptions<stage::Repair>,
    /// Write the repaired mesh here (.ply, .obj, .off, .stl, .art).
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
    /// Write the input face of every output face here, one per line.
    #[arg(long, value_name = "FILE")]
    face_map: Option<PathBuf>,
    /// Write a JSON report here.
    #[arg(long, value_name = "R.json")]
    report: Option<PathBuf>,
    /// Print the report as JSON on stdout instead of one line.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Distances {
    input_to_output: MeanMax,
    output_to_input: MeanMax,
}

#[derive(Serialize)]
struct MeanMax {
    mean: f64,
    max: f64,
}

/// One line per face of `mesh`: the input face it comes from, `-1` for none.
fn write_face_map(w: &mut dyn std::io::Write, mesh: &MeshArtifact) -> std::io::Result<()> {
    for f in 0..mesh.mesh.faces.len() {
        match mesh.provenance.input_of(f) {
            NO_FACE => writeln!(w, "-1")?,
            p => writeln!(w, "{p}")?,
        }
    }
    Ok(())
}

/// Distances between input and output both ways, in % of the input's diagonal.
fn distances(input: &morphoseg_mesh::Mesh, output: &morphoseg_mesh::Mesh) -> Distances {
    let diagonal = match input.diagonal() {
        d if d > 0.0 => d,
        _ => 1.0,
    };
    let d = surface_distances(input, output);
    let percent = |x: f64| 100.0 * x / diagonal;
    Distances {
        input_to_output: MeanMax {
            mean: percent(d.a_to_b.0),
            max: percent(d.a_to_b.1),
        },
        output_to_input: MeanMax {
            mean: percent(d.b_to_a.0),
            max: percent(d.b_to_a.1),
        },
    }
}

/// `IN → OUT: local (why), 1234 faces, a closed 2-manifold`.
fn summary_line(args: &Args, repair: &RepairArtifact, faces: usize, closed: bool) -> String {
    format!(
        "{} → {}: {} ({}), {}{}",
        args.input.display(),
        args.output.display(),
        repair.method,
        repair.reason,
        plural(faces, "face", "faces"),
        if closed { ", a closed 2-manifold" } else { "" }
    )
}

/// Stages the repaired mesh (a file or a mesh artifact) and the face map.
fn stage_outputs(
    staged: &mut Staged,
    args: &Args,
    is_artifact: bool,
    run: &mut Run<'_>,
    working: &MeshArtifact,
) -> Result<()> {
    if is_artifact {
        let mut bundle = Bundle::new();
        bundle.add_of_stage(StageId::Load.code(), working, run.key::<stage::Repair>()?)?;
        staged.bytes(&args.output, &bundle.encode())?;
    } else {
        morphoseg_io::write_mesh_to(
            staged.outputs(),
            &args.output,
            &working.mesh,
            &WriteOptions::default(),
        )?;
    }
    if let Some(path) = &args.face_map {
        staged.write(path, |w| write_face_map(w, working))?;
    }
    Ok(())
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    let is_artifact = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("art"));
    if !is_artifact && MeshFormat::from_extension(&args.output).is_none() {
        bail!(
            "{}: unknown output extension (use .ply, .obj, .off, .stl or .art)",
            args.output.display()
        );
    }
    let params = &args.options.params;
    super::warn_ignored(params, global);
    let mut staged = Staged::new(&[&args.input]);
    staged.mesh(Some(&args.output), false)?;
    staged.text(args.face_map.as_deref())?;
    staged.text(args.report.as_deref())?;
    let stages = crate::progress::Stages::new(&args.input, global);
    let mut run = stages.open(&args.input, params, None)?;
    let load = run.output::<stage::Load>()?;
    // The repair asked for here runs on the file's vertex order, so that the mesh it writes
    // keeps that order.
    let load = load.with_file_order();
    stages.show(StageId::Repair);
    let repaired_at = Instant::now();
    // The repair's own report (counts, step times) is not part of its artifact: call it here.
    let (repair, steps) = morphoseg_mesh_repair::observing_steps(stages.repair_steps(), || {
        repair_mesh(&args.input, &load, &params.repair)
    })?;
    let repair_ms = ms(repaired_at.elapsed());
    let working = repair.working(&load);
    stages.doing("writing");
    let written = Instant::now();
    stage_outputs(&mut staged, args, is_artifact, &mut run, working)?;
    let write_ms = ms(written.elapsed());
    stages.doing("checking the output");
    let check = check_manifold(&working.mesh);
    let summary = summary_line(
        args,
        &repair,
        working.mesh.faces.len(),
        check.is_closed_manifold(),
    );
    if args.report.is_none() && !args.json {
        staged.finish()?;
        stages.done();
        if !global.quiet {
            crate::outln!("{summary}")?;
        }
        return Ok(());
    }
    let mut report = Report::of_run("repair", &run, &StageOptions::<stage::Repair>::stages());
    report.record(
        StageId::Repair,
        &Record {
            status: Status::Computed(Reason::NoCache),
            ms: repair_ms,
        },
    );
    report.count("faces", load.provenance.input_faces);
    report.count("output_faces", working.mesh.faces.len());
    report.detail("output", args.output.display().to_string());
    report.detail(
        "repair",
        serde_json::json!({"method": repair.method, "reason": repair.reason}),
    );
    report.detail("closed_manifold", check.is_closed_manifold());
    report.detail("before", topology::analyze(&load.mesh));
    report.detail("after", topology::analyze(&working.mesh));
    // Signed volume of the output (positive: outward faces).
    report.detail("volume", check.volume);
    // In % of the input's bounding-box diagonal.
    report.detail("distances", distances(&load.mesh, &working.mesh));
    let steps_ms: serde_json::Map<String, serde_json::Value> = steps
        .steps
        .iter()
        .map(|(name, ms)| ((*name).to_owned(), (*ms).into()))
        .collect();
    report.detail("steps_ms", steps_ms);
    report.time("write", write_ms);
    report.finish(started);
    let text = report.to_json();
    if let Some(path) = &args.report {
        staged.line(path, &text)?;
    }
    staged.finish()?;
    stages.done();
    if args.json {
        crate::outln!("{text}")?;
    } else if !global.quiet {
        crate::outln!("{summary}")?;
    }
    Ok(())
}
