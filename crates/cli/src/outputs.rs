//! The coloured mesh outputs: a mesh written with one label per triangle, in the renderer's
//! palette, so files and pictures agree.

use std::path::Path;

use anyhow::Result;
use morphoseg_io::{FaceLabels, WriteOptions};

use crate::staged::Staged;

/// Writes `mesh` with one label per triangle (`.ply`, `.obj` or `.off`).
pub fn write_coloured(
    staged: &mut Staged,
    path: &Path,
    mesh: &morphoseg_mesh::Mesh,
    labels: &[u32],
) -> Result<()> {
    let options = WriteOptions {
        face_labels: Some(FaceLabels {
            labels,
            colour: &morphoseg_render::palette::label_colour,
        }),
        ascii: false,
    };
    morphoseg_io::write_mesh_to(staged.outputs(), path, mesh, &options)?;
    Ok(())
}
