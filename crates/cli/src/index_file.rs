//! Index files as commands write them (staged with the command's other outputs), and the
//! `--list` files that name meshes.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use morphoseg_retrieval::IndexBuilder;

use crate::staged::Staged;

/// Stages an index into a command's claimed outputs; returns its size in bytes.
pub fn write_index(staged: &mut Staged, path: &Path, builder: IndexBuilder) -> Result<u64> {
    let bytes = morphoseg_pipeline::index::index_bytes(builder)?;
    staged.bytes(path, &bytes)?;
    Ok(bytes.len() as u64)
}

/// The meshes named on the command line and, one a line, in `list` (blank lines and lines
/// starting with `#` skipped; paths relative to the current directory).
pub fn mesh_paths(meshes: &[PathBuf], list: Option<&Path>) -> Result<Vec<PathBuf>> {
    let mut paths = meshes.to_vec();
    if let Some(list) = list {
        let text = std::fs::read_to_string(list)
            .with_context(|| format!("cannot read the list {}", list.display()))?;
        paths.extend(
            text.lines()
                .map(str::trim)
                .filter(|l| !l.is_empty() && !l.starts_with('#'))
                .map(PathBuf::from),
        );
    }
    if paths.is_empty() {
        bail!("no mesh given: name meshes or a --list file");
    }
    Ok(paths)
}
