//! Retrieval index files and the meshes that go into them: reading an index section by
//! section (region blocks by byte range), writing one atomically, and describing a mesh with
//! the pipeline an index was built with.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use morphoseg_artifact::{ArtifactError, ArtifactFile, ArtifactKind, Bundle, CacheKey, NO_STAGE};
use morphoseg_mesh::descriptors::Descriptors;
use morphoseg_retrieval::IndexBuilder;
use morphoseg_retrieval::sections::{INDEX_VERSION, IndexCatalog, IndexObjects, IndexRegions};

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
fn index_error(path: &Path, error: &morphoseg_artifact::ArtifactFileError) -> anyhow::Error {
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
        let catalog: IndexCatalog = read_section(&mut file, ArtifactKind::IndexCatalog, path)?;
        catalog
            .validate()
            .map_err(|e| anyhow!("{}: invalid index catalogue: {e}", path.display()))?;
        let objects: IndexObjects = read_section(&mut file, ArtifactKind::IndexObjects, path)?;
        objects
            .validate()
            .map_err(|e| anyhow!("{}: invalid index object table: {e}", path.display()))?;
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
        let regions: IndexRegions =
            read_section(&mut self.blocks.file, ArtifactKind::IndexRegions, &path)?;
        IndexBuilder::from_sections(self.catalog, self.objects, regions)
            .map_err(|e| anyhow!("{}: {e}", path.display()))
    }
}

/// One whole section of an index, checked against its checksum and decoded.
fn read_section<T: morphoseg_artifact::Payload>(
    file: &mut ArtifactFile,
    kind: ArtifactKind,
    path: &Path,
) -> Result<T> {
    file.read_payload(kind).map_err(|e| index_error(path, &e))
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
    bundle.add_payload(ArtifactKind::IndexCatalog, NO_STAGE, &catalog, key)?;
    bundle.add_payload(ArtifactKind::IndexObjects, NO_STAGE, &objects, key)?;
    bundle.add_payload(ArtifactKind::IndexRegions, NO_STAGE, &regions, key)?;
    let bytes = bundle.encode();
    staged.bytes(path, &bytes)?;
    Ok(bytes.len() as u64)
}

/// Writes a mesh a command makes for itself and reads back (a fragment to describe), not a
/// user output: it needs no claim, only an atomic write.
pub fn write_scratch_mesh(path: &Path, mesh: &morphoseg_mesh::Mesh) -> Result<()> {
    morphoseg_io::write_mesh(path, mesh, &morphoseg_io::WriteOptions::default())?;
    Ok(())
}

/// A mesh described with `params` (cached in `work` when given), and its file's digest.
pub fn describe_mesh(
    path: &Path,
    params: &SegmentParams,
    work: Option<&Path>,
    warn: &dyn Fn(&str),
) -> Result<(Descriptors, [u8; 32])> {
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
