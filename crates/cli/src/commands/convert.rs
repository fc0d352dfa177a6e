//! `morphoseg convert`: between mesh formats, or into a mesh artifact.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use morphoseg_core::artifact::{self, Digest, MeshArtifact};
use morphoseg_core::io::{self, MeshFormat, WriteOptions};

use crate::Global;
use crate::input::load_mesh_with_bytes;

/// Arguments of `morphoseg convert`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Output format follows OUT's extension: .obj, .ply, .off, .stl, or .art (mesh artifact).
Vertex and face order are kept. PLY is written binary little endian (float coordinates when
exact, else double), OBJ and OFF with shortest round-trip decimals; STL stores float and no
shared vertices (they are welded again on load).

With --seg, faces are coloured by region: PLY gets `uchar red green blue`, `float quality`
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
}

/// Parameters digest of the load stage: it has none, so the digest names the stage alone.
fn load_params_digest() -> Digest {
    Digest::of_bytes(b"morphoseg load v1")
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let is_artifact = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("art"));
    let (input, source_bytes) = load_mesh_with_bytes(&args.input, |w| global.warn(w))?;
    // Only an artifact records the source digest; the bytes are not kept beyond it.
    let input_digest = is_artifact.then(|| Digest::of_bytes(&source_bytes));
    drop(source_bytes);
    let labels = args
        .seg
        .as_deref()
        .map(|seg| io::read_seg(seg, Some(input.mesh.faces.len())))
        .transpose()?;
    if let Some(input_digest) = input_digest {
        if labels.is_some() {
            bail!("--seg cannot be stored in a mesh artifact");
        }
        let art = MeshArtifact {
            mesh: input.mesh,
            polygon_of_face: input.polygon_of_face,
            welded_vertices: input.welded_vertices as u64,
        };
        artifact::write(&args.output, &art, input_digest, load_params_digest())?;
        return Ok(());
    }
    let format = MeshFormat::from_extension(&args.output).with_context(|| {
        format!(
            "{}: unknown output extension (use .obj, .ply, .off, .stl or .art)",
            args.output.display()
        )
    })?;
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
        face_labels: labels.as_deref().filter(|_| format != MeshFormat::Stl),
        ascii: args.ascii,
    };
    io::write_mesh(&args.output, &input.mesh, &options)?;
    Ok(())
}
