//! Retrieval index files and the meshes that go into them: reading an index section by
//! section (region blocks by byte range), writing one atomically, and describing a mesh with
//! the pipeline an index was built with.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use morphoseg_core::artifact::index::{INDEX_VERSION, IndexCatalog, IndexObjects, IndexRegions};
use morphoseg_core::artifact::{
    ArtifactError, ArtifactFile, ArtifactKind, Bundle, CacheKey, DescriptorArtifact,
};
use morphoseg_retrieval::IndexBuilder;

use crate::params::SegmentParams;
use crate::pipeline::{Run, stage};
use crate::staged::Staged;

/// An open index: catalogue and object table read and checked; region blocks on demand.
pub struct IndexReader {
    /// Where the region blocks are read from.
    pub blocks: Blocks,
    /// The catalogue.
    pub catalog: IndexCatalog,
    /// The object table.
    pub objects: IndexObjects,
}

/// The one-line reason an index cannot be used, with its path.
fn index_error(path: &Path, error: &morphoseg_core::artifact::ArtifactFileError) -> anyhow::Error {
    match &error.kind {
        ArtifactError::VersionMismatch { found, expected } => anyhow!(
            "{}: an index of artifact format version {found}, this build reads version {expected}: \
             rebuild it with `morphoseg index build`",
            path.display()
        ),
        ArtifactError::MissingSection { found, .. } => anyhow!(
            "{}: not a morphoseg index (the artifact holds {found})",
            path.display()
        ),
        _ => anyhow!("{error}"),
    }
}

impl IndexReader {
    /// Opens `path` and reads its catalogue and object table.
    pub fn open(path: &Path) -> Result<Self> {
        let mut file = ArtifactFile::open(path).map_err(|e| index_error(path, &e))?;
        // The catalogue starts with its content version: refuse another one before decoding.
        let version = file
            .read_range(ArtifactKind::IndexCatalog, 0, 4)
            .map_err(|e| index_error(path, &e))?;
        let version = u32::from_le_bytes([version[0], version[1], version[2], version[3]]);
        if version != INDEX_VERSION {
            bail!(
                "{}: an index of format version {version}, this build reads version {INDEX_VERSION}: \
                 rebuild it with `morphoseg index build`",
                path.display()
            );
        }
        let (_, catalog) = file
            .read::<IndexCatalog>()
            .map_err(|e| index_error(path, &e))?;
        let (_, objects) = file
            .read::<IndexObjects>()
            .map_err(|e| index_error(path, &e))?;
        morphoseg_retrieval::index::check_sections(&catalog, &objects)
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        let blocks: u64 = catalog.entries.iter().map(|e| u64::from(e.block_len)).sum();
        let region_section = file
            .header
            .section(ArtifactKind::IndexRegions)
            .map(|s| s.len)
            .ok_or_else(|| anyhow!("{}: damaged index: no region table", path.display()))?;
        if region_section != IndexRegions::PAYLOAD_PREFIX + blocks {
            bail!(
                "{}: damaged index: the catalogue's region blocks take {blocks} bytes, the region \
                 table {}",
                path.display(),
                region_section.saturating_sub(IndexRegions::PAYLOAD_PREFIX)
            );
        }
        Ok(Self {
            blocks: Blocks { file },
            catalog,
            objects,
        })
    }

    /// The parameters its objects were processed with.
    pub fn params(&self) -> Result<SegmentParams> {
        SegmentParams::from_toml(&self.catalog.pipeline).map_err(|e| {
            anyhow!(
                "{}: the index's pipeline parameters do not read back ({e}): rebuild it",
                self.blocks.file.path().display()
            )
        })
    }

    /// Reads the region table too, for an index that is going to be extended.
    pub fn into_builder(mut self) -> Result<IndexBuilder> {
        let path = self.blocks.file.path().to_path_buf();
        let (_, regions) = self
            .blocks
            .file
            .read::<IndexRegions>()
            .map_err(|e| index_error(&path, &e))?;
        IndexBuilder::from_sections(self.catalog, self.objects, regions)
            .map_err(|e| anyhow!("{}: {e}", path.display()))
    }
}

/// The region table of an open index, read block by block.
pub struct Blocks {
    file: ArtifactFile,
}

impl Blocks {
    /// Entry `entry`'s region block bytes (checked by the search against their digest).
    pub fn read(
        &mut self,
        catalog: &IndexCatalog,
        entry: usize,
    ) -> std::result::Result<Vec<u8>, String> {
        let info = &catalog.entries[entry];
        self.file
            .read_range(
                ArtifactKind::IndexRegions,
                IndexRegions::PAYLOAD_PREFIX + info.block_offset,
                u64::from(info.block_len),
            )
            .map_err(|e| e.kind.to_string())
    }
}

/// Stages an index into a command's claimed outputs; returns its size in bytes.
pub fn write_index(staged: &mut Staged, path: &Path, builder: IndexBuilder) -> Result<u64> {
    let (catalog, objects, regions) = builder.finish();
    let mut bundle = Bundle::new();
    let key = CacheKey::default();
    bundle.add(&catalog, key)?;
    bundle.add(&objects, key)?;
    bundle.add(&regions, key)?;
    let bytes = bundle.encode();
    staged.bytes(path, &bytes)?;
    Ok(bytes.len() as u64)
}

/// Writes a mesh a command makes for itself and reads back (a fragment to describe), not a
/// user output: it needs no claim, only an atomic write.
pub fn write_scratch_mesh(path: &Path, mesh: &morphoseg_core::Mesh) -> Result<()> {
    morphoseg_core::io::write_mesh(path, mesh, &morphoseg_core::io::WriteOptions::default())?;
    Ok(())
}

/// A mesh described with `params` (cached in `work` when given), and its file's digest.
pub fn describe_mesh(
    path: &Path,
    params: &SegmentParams,
    work: Option<&Path>,
    warn: &dyn Fn(&str),
) -> Result<(DescriptorArtifact, [u8; 32])> {
    let mut run = Run::new(path, params, work, warn)?;
    let source = run.key::<stage::Load>()?.input.0;
    let descriptors = run.output::<stage::Describe>()?;
    Ok(((*descriptors).clone(), source))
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
