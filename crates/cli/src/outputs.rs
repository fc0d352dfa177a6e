//! The coloured mesh outputs: a mesh written with one label per triangle, in the renderer's
//! palette, so files and pictures agree.

use std::path::Path;

use anyhow::{Result, bail};
use morphoseg_io::{FaceLabels, MeshFormat, WriteOptions};

use crate::staged::Staged;

/// Writes `mesh` with one label per triangle (`.ply`, `.obj`, `.off` or `.glb`).
pub fn write_coloured(
    staged: &mut Staged,
    path: &Path,
    mesh: &morphoseg_mesh::Mesh,
    labels: &[u32],
    polygon_of_face: Option<&[u32]>,
    vertex_colours: bool,
) -> Result<()> {
    let options = WriteOptions {
        face_labels: Some(FaceLabels {
            labels,
            colour: &morphoseg_render::palette::label_colour,
        }),
        ascii: false,
        vertex_colours,
        polygon_of_face,
    };
    morphoseg_io::write_mesh_to(staged.outputs(), path, mesh, &options)?;
    Ok(())
}

/// The input polygon of each triangle of a loaded mesh, when some polygon had more than three
/// corners: the writers put the polygons back together.
#[must_use]
pub fn input_polygons(input: &morphoseg_artifact::MeshArtifact) -> Option<&[u32]> {
    let provenance = &input.provenance;
    (!provenance.is_identity()).then_some(provenance.input_of_face.as_slice())
}

/// Refuses `--vertex-colours` for an output that is not PLY (the others carry regions their
/// own way: face colours, materials), before any work.
pub fn check_vertex_colours(path: &Path) -> Result<()> {
    if MeshFormat::from_extension(path) != Some(MeshFormat::Ply) {
        bail!(
            "{}: --vertex-colours is for PLY output (OBJ, OFF and glTF carry regions as materials or face colours)",
            path.display()
        );
    }
    Ok(())
}

/// Refuses a coloured-mesh output whose extension is not .ply, .obj, .off or .glb (STL has no
/// colours).
pub fn check_coloured_extension(path: &Path) -> Result<()> {
    if MeshFormat::from_extension(path).is_none_or(|f| f == MeshFormat::Stl) {
        bail!(
            "{}: unknown output extension (use .ply, .obj, .off or .glb)",
            path.display()
        );
    }
    Ok(())
}
