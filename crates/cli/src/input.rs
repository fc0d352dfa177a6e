//! Loading what a command was given: a mesh file in any supported format, or a mesh artifact.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use morphoseg_core::Mesh;
use morphoseg_core::artifact::{self, MeshArtifact};
use morphoseg_core::io::{self, Encoding, MeshFormat};

/// A mesh and where it came from.
pub struct Input {
    pub mesh: Mesh,
    /// Format and encoding of the source file; `None` for an artifact.
    pub source: Option<(MeshFormat, Encoding)>,
    pub polygon_count: usize,
    pub polygon_of_face: Vec<u32>,
    pub welded_vertices: usize,
    /// Wall-clock time of reading the file into memory.
    pub read_time: Duration,
    /// Wall-clock time of parsing (or decoding) it.
    pub parse_time: Duration,
}

/// Reads a mesh or mesh artifact; reader warnings go to `warn`.
pub fn load_mesh(path: &Path, warn: impl Fn(&str)) -> Result<Input> {
    Ok(load_mesh_with_bytes(path, warn)?.0)
}

/// [`load_mesh`], also returning the file's bytes (for callers that digest them).
pub fn load_mesh_with_bytes(path: &Path, warn: impl Fn(&str)) -> Result<(Input, Vec<u8>)> {
    let started = Instant::now();
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let read_time = started.elapsed();
    let input = parse_input(path, &bytes, read_time, warn)?;
    Ok((input, bytes))
}

pub fn parse_input(
    path: &Path,
    bytes: &[u8],
    read_time: Duration,
    warn: impl Fn(&str),
) -> Result<Input> {
    let started = Instant::now();
    if artifact::is_artifact(bytes) {
        let (_, art) = artifact::decode::<MeshArtifact>(bytes)
            .with_context(|| format!("{}: not a usable mesh artifact", path.display()))?;
        let polygon_count = if art.polygon_of_face.is_empty() {
            art.mesh.faces.len()
        } else {
            art.polygon_of_face.last().map_or(0, |&p| p as usize + 1)
        };
        return Ok(Input {
            polygon_count,
            polygon_of_face: art.polygon_of_face,
            welded_vertices: art.welded_vertices as usize,
            mesh: art.mesh,
            source: None,
            read_time,
            parse_time: started.elapsed(),
        });
    }
    let loaded = io::parse_mesh_file(path, bytes)?;
    let parse_time = started.elapsed();
    for warning in &loaded.warnings {
        warn(&format!("{}: {warning}", path.display()));
    }
    Ok(Input {
        mesh: loaded.mesh,
        source: Some((loaded.format, loaded.encoding)),
        polygon_count: loaded.polygon_count,
        polygon_of_face: loaded.polygon_of_face,
        welded_vertices: loaded.welded_vertices,
        read_time,
        parse_time,
    })
}
