//! `morphoseg segment`: mesh → curvature → edge map → component tree + filter → watershed →
//! per-face regions, with outputs people open (coloured PLY, OBJ groups, benchmark .seg, JSON).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, bail};
use morphoseg_pipeline::{PipelineParams, Segmented, ms, stage};

use crate::Global;
use crate::commands::plural;
use crate::outputs::{
    check_coloured_extension, check_vertex_colours, input_polygons, write_coloured,
};
use crate::staged::Staged;

/// Arguments of `morphoseg segment`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Curvature is estimated per vertex, averaged over the two ends of every mesh edge (after
--smooth passes of one-ring averaging), made scale-free by the mesh's characteristic length
sqrt(area / 4π), and mapped to an edge weight (plus --dihedral × (1 − cos θ) on concave
edges). The component tree of that edge map ranks its minima by --attribute (face areas for
area and volume); the N most significant are kept and the watershed cut gives one region per
kept minimum. Plateaus and equal weights are broken by edge order (mesh edges sorted by
their vertex ids), so results are deterministic.

--regions auto (the default) keeps the minima whose extinction value is at least
--auto-fraction of the largest one below the survivor.

The mesh is first repaired as --repair says (auto: the local repair, the identity on a clean
mesh, else the voxel repair when the local one leaves a non-manifold, fragmented or soup-like
mesh; see `morphoseg repair --help`). Open boundaries are fine; every connected component
gets at least one region. Outputs, one label per face of the input
file (a polygon takes the label of its first triangle): -o OUT.ply (face colours, `quality`
and `label`), .obj (a group and material per region), .off (face colours) or .glb (glTF 2.0:
one primitive and material per region, region ids in `extras`, per-vertex normals; what
Blender, three.js and web viewers read); --seg OUT.seg
(the benchmark's format); --report R.json. With --work DIR every stage's artifact is cached
there; re-running recomputes only the stages whose inputs or parameters changed.")]
pub struct Args {
    /// Mesh file (.obj, .ply, .off, .stl) or artifact.
    mesh: PathBuf,
    #[command(flatten)]
    params: PipelineParams,
    /// Write the mesh with its regions (.ply, .obj, .off, or .glb for Blender and web viewers).
    #[arg(short, long, value_name = "OUT")]
    output: Option<PathBuf>,
    /// With -o OUT.ply: split vertices along region boundaries and colour them too (Blender's
    /// PLY importer reads vertex colours only).
    #[arg(long, requires = "output")]
    vertex_colours: bool,
    /// Write the labels as a benchmark .seg file.
    #[arg(long, value_name = "FILE")]
    seg: Option<PathBuf>,
    /// Write a JSON report.
    #[arg(long, value_name = "R")]
    report: Option<PathBuf>,
    /// Write a picture of the regions (PNG; see `morphoseg render` for --views and --size).
    #[arg(long, value_name = "OUT.png")]
    png: Option<PathBuf>,
    #[command(flatten)]
    picture: crate::commands::render::PictureOptions,
    /// Keep every stage's artifact here and reuse it when nothing it depends on changed.
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    if args.output.is_none() && args.seg.is_none() && args.report.is_none() && args.png.is_none() {
        bail!(
            "nothing to write: give -o OUT.ply|.obj|.off, --seg OUT.seg, --png OUT.png and/or --report R.json"
        );
    }
    if let Some(o) = &args.output {
        check_coloured_extension(o)?;
        if args.vertex_colours {
            check_vertex_colours(o)?;
        }
    }
    args.params.check()?;
    super::warn_ignored(&args.params, global);
    if args.png.is_some() {
        args.picture.check()?;
    }
    let mut staged = Staged::new(&[&args.mesh]);
    staged.work_folder(args.work.as_deref());
    staged.mesh(args.output.as_deref(), true)?;
    staged.text(args.seg.as_deref())?;
    staged.file(args.png.as_deref())?;
    staged.text(args.report.as_deref())?;
    let stages = crate::progress::Stages::new(&args.mesh, global);
    let mut run = stages.open(&args.mesh, &args.params, args.work.as_deref())?;
    let result =
        morphoseg_mesh_repair::observing_steps(stages.repair_steps(), || Segmented::of(&mut run))?;
    let hierarchy = match &args.report {
        Some(_) => Some(run.output::<stage::Hierarchy>()?),
        None => None,
    };
    for note in &run.notes {
        stages.warn(note);
    }
    stages.doing("writing");
    let written = Instant::now();
    let per_input_face = result.per_input_face();
    if let Some(path) = &args.seg {
        morphoseg_io::write_seg_to(staged.outputs(), path, &per_input_face)?;
    }
    if args.output.is_some() || args.png.is_some() {
        let labels = result.per_input_triangle();
        if let Some(path) = &args.output {
            write_coloured(
                &mut staged,
                path,
                &result.input.in_file_order(),
                &labels,
                input_polygons(&result.input),
                args.vertex_colours,
            )?;
        }
        if let Some(path) = &args.png {
            crate::commands::render::write_picture(
                &mut staged,
                path,
                &result.input.mesh,
                Some(&labels),
                args.picture,
            )?;
        }
    }
    if let Some(path) = &args.report {
        let write_ms = ms(written.elapsed());
        let mut report = result.report("segment", &run, hierarchy.as_deref());
        report.time("write", write_ms);
        report.finish(started);
        staged.line(path, &report.to_json())?;
    }
    staged.finish()?;
    stages.done();
    if !global.quiet {
        let written: Vec<String> = [&args.output, &args.seg, &args.png, &args.report]
            .into_iter()
            .flatten()
            .map(|p| p.display().to_string())
            .collect();
        let line = format!(
            "{}: {} ({}) → {} in {:.2} s",
            args.mesh.display(),
            plural(result.regions() as usize, "region", "regions"),
            plural(per_input_face.len(), "face", "faces"),
            written.join(", "),
            started.elapsed().as_secs_f64()
        );
        // Standard output may be carrying an output itself (`--seg -`).
        if written.iter().any(|p| p == "-" || p.starts_with("/dev/")) {
            crate::staged::eprint_line(&line);
        } else {
            crate::outln!("{line}")?;
        }
    }
    Ok(())
}
