//! What `info` reports about a mesh: its file's format and encoding, counts, topology and
//! defects (`morphoseg info --json`, Python's `info`), and the loading that keeps the format.

use std::path::Path;
use std::time::{Duration, Instant};

use morphoseg_artifact::MeshArtifact;
use morphoseg_io::{Encoding, MeshFormat};
use morphoseg_mesh::topology::{self, TopologyReport};
use serde::Serialize;

use crate::error::{Error, Result};

/// A mesh and where it came from.
pub struct LoadedMesh {
    /// The mesh as the stages see it, with its face provenance.
    pub mesh: MeshArtifact,
    /// Format and encoding of the source file; `None` for an artifact or a mesh in memory.
    pub source: Option<(MeshFormat, Encoding)>,
    /// Wall-clock time of reading the file into memory.
    pub read_time: Duration,
    /// Wall-clock time of parsing (or decoding) it.
    pub parse_time: Duration,
}

/// Reads a mesh file or an artifact holding a mesh; reader warnings go to `warn`.
pub fn load_mesh(path: &Path, warn: &dyn Fn(&str)) -> Result<LoadedMesh> {
    let started = Instant::now();
    let bytes = morphoseg_io::read_input(path, &morphoseg_artifact::is_artifact)?;
    let read_time = started.elapsed();
    let started = Instant::now();
    crate::run::refuse_misnamed_artifact(path, &bytes)?;
    if morphoseg_artifact::is_artifact(&bytes) {
        let (_, mesh) = morphoseg_artifact::decode::<MeshArtifact>(&bytes).map_err(|e| {
            Error::input(format!(
                "{}: not a usable mesh artifact: {e}",
                path.display()
            ))
        })?;
        return Ok(LoadedMesh {
            mesh,
            source: None,
            read_time,
            parse_time: started.elapsed(),
        });
    }
    let mut loaded = morphoseg_io::parse_mesh_file(path, &bytes)?;
    for warning in std::mem::take(&mut loaded.warnings) {
        warn(&format!("{}: {warning}", path.display()));
    }
    let source = Some((loaded.format, loaded.encoding));
    Ok(LoadedMesh {
        mesh: MeshArtifact::from(loaded),
        source,
        read_time,
        parse_time: started.elapsed(),
    })
}

/// Wall-clock times of `info --timings`, in milliseconds.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct InfoTimings {
    /// Reading the file.
    pub read: f64,
    /// Parsing it.
    pub parse: f64,
    /// The topology analysis.
    pub analyze: f64,
}

/// The `info` report of a mesh.
#[derive(Clone, Debug, Serialize)]
pub struct MeshInfo {
    /// The file, as given (the mesh's name for one in memory).
    pub file: String,
    /// Its format (`None` for an artifact or a mesh in memory).
    pub format: Option<&'static str>,
    /// Its encoding.
    pub encoding: Option<Encoding>,
    /// Polygons in the file (faces of a mesh in memory).
    pub polygons: usize,
    /// Vertices merged on load (STL's welding).
    pub welded_vertices: usize,
    /// Counts, defects and shape of the triangles.
    #[serde(flatten)]
    pub topology: TopologyReport,
    /// With `--timings`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timings_ms: Option<InfoTimings>,
}

impl MeshInfo {
    /// The report of `mesh` (read from a file of `source`'s format, or not), named `file`;
    /// with `read_parse`, the times of reading and parsing it, and of the analysis.
    #[must_use]
    pub fn of(
        file: String,
        mesh: &MeshArtifact,
        source: Option<(MeshFormat, Encoding)>,
        read_parse: Option<(Duration, Duration)>,
    ) -> Self {
        let started = Instant::now();
        let topology = topology::analyze(&mesh.mesh);
        let analyze = started.elapsed();
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        Self {
            file,
            format: source.map(|(f, _)| f.name()),
            encoding: source.map(|(_, e)| e),
            polygons: mesh.provenance.input_faces as usize,
            welded_vertices: mesh.welded_vertices as usize,
            topology,
            timings_ms: read_parse.map(|(read, parse)| InfoTimings {
                read: ms(read),
                parse: ms(parse),
                analyze: ms(analyze),
            }),
        }
    }
}
