//! What `info` reports about its input beyond the mesh: the file's format and encoding, and
//! how long reading and parsing took.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use morphoseg_artifact::MeshArtifact;
use morphoseg_io::{Encoding, MeshFormat};

/// A mesh and where it came from.
pub struct Input {
    /// The mesh as the stages see it, with its face provenance.
    pub mesh: MeshArtifact,
    /// Format and encoding of the source file; `None` for an artifact.
    pub source: Option<(MeshFormat, Encoding)>,
    /// Wall-clock time of reading the file into memory.
    pub read_time: Duration,
    /// Wall-clock time of parsing (or decoding) it.
    pub parse_time: Duration,
}

/// Reads a mesh file or an artifact holding a mesh; reader warnings go to `warn`.
pub fn load_mesh(path: &Path, warn: impl Fn(&str)) -> Result<Input> {
    let started = Instant::now();
    let bytes = morphoseg_io::read_input(path, &morphoseg_artifact::is_artifact)?;
    let read_time = started.elapsed();
    let started = Instant::now();
    morphoseg_pipeline::refuse_misnamed_artifact(path, &bytes)?;
    if morphoseg_artifact::is_artifact(&bytes) {
        let (_, mesh) = morphoseg_artifact::decode::<MeshArtifact>(&bytes)
            .with_context(|| format!("{}: not a usable mesh artifact", path.display()))?;
        return Ok(Input {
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
    let mesh = MeshArtifact::from(loaded);
    Ok(Input {
        mesh,
        source,
        read_time,
        parse_time: started.elapsed(),
    })
}
