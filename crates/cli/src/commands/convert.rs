//! `morphoseg convert`: between mesh formats, or into a mesh artifact.

use std::path::PathBuf;

use anyhow::{Result, bail};
use morphoseg_artifact::Bundle;
use morphoseg_io::{MeshFormat, WriteOptions};

use crate::Global;
use crate::outputs::check_vertex_colours;
use crate::staged::Staged;
use morphoseg_pipeline::{PipelineParams, Run, stage};

/// Arguments of `morphoseg convert`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Output format follows OUT's extension: .obj, .ply, .off, .stl, or .art (mesh artifact).
Vertex and face order are kept. PLY is written binary little endian (float coordinates when
exact, else double), OBJ and OFF with shortest round-trip decimals; STL stores float and no
shared vertices (they are welded again on load).

With --seg (one label per face of the input file; a polygon's triangles share its label),
faces are coloured by region: PLY gets `uchar red green blue`, `float quality`
and `int label` per face (MeshLab shows colours and quality), OBJ a `g`/`usemtl` per region
run plus a .mtl beside it, OFF an RGB colour per face line.")]
pub struct Args {
    /// Input mesh or mesh artifact.
    input: PathBuf,
    /// Output file.
    output: PathBuf,
    /// Per-face labels to attach (benchmark `.seg`: one label per face per line).
    #[arg(long, value_name = "FILE")]
    seg: Option<PathBuf>,
    /// Write ASCII PLY instead of binary.
    #[arg(long)]
    ascii: bool,
    /// With --seg and a .ply output: split vertices along region boundaries and colour them
    /// too (Blender's PLY importer reads vertex colours only).
    #[arg(long, requires = "seg")]
    vertex_colours: bool,
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let is_artifact = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("art"));
    if is_artifact && args.seg.is_some() {
        bail!("--seg cannot be stored in a mesh artifact");
    }
    let format = MeshFormat::from_extension(&args.output);
    if !is_artifact && format.is_none() {
        bail!(
            "{}: unknown output extension (use .obj, .ply, .off, .stl or .art)",
            args.output.display()
        );
    }
    if args.vertex_colours {
        check_vertex_colours(&args.output)?;
    }
    let mut inputs = vec![args.input.as_path()];
    inputs.extend(args.seg.as_deref());
    let mut staged = Staged::new(&inputs);
    staged.mesh(Some(&args.output), args.seg.is_some())?;
    let params = PipelineParams::default();
    let warn = |w: &str| global.warn(w);
    let mut run = Run::open(&args.input, &params, None, &warn)?;
    // Without a mesh format the output is an artifact (checked above).
    let Some(format) = format.filter(|_| !is_artifact) else {
        let mut bundle = Bundle::new();
        run.add_to::<stage::Load>(&mut bundle)?;
        staged.bytes(&args.output, &bundle.encode())?;
        return staged.finish();
    };
    let input = run.output::<stage::Load>()?;
    // Labels are per face of the input file; each triangle takes its face's.
    let labels = args
        .seg
        .as_deref()
        .map(|seg| morphoseg_io::read_seg(seg, Some(input.provenance.input_faces as usize)))
        .transpose()?
        .map(|per_face| input.provenance.per_working_face(&per_face, u32::MAX));
    if args.ascii && format != MeshFormat::Ply {
        global.warn("--ascii only changes PLY output");
    }
    if format == MeshFormat::Stl {
        if labels.is_some() {
            global.warn("STL has no per-face colours here: --seg ignored");
        }
        if input
            .mesh
            .positions
            .iter()
            .flatten()
            .any(|&c| f64::from(c as f32) != c)
        {
            global.warn("STL stores 32-bit floats: coordinates are rounded");
        }
    }
    let options = WriteOptions {
        face_labels: labels
            .as_deref()
            .filter(|_| format != MeshFormat::Stl)
            .map(|labels| morphoseg_io::FaceLabels {
                labels,
                colour: &morphoseg_render::palette::label_colour,
            }),
        ascii: args.ascii,
        vertex_colours: args.vertex_colours,
        polygon_of_face: crate::outputs::input_polygons(&input),
    };
    let mesh = input.in_file_order();
    morphoseg_io::write_mesh_to(staged.outputs(), &args.output, &mesh, &options)?;
    staged.finish()
}
