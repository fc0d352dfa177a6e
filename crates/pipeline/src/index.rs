//! Retrieval index files and the meshes that go into them: reading an index section by
//! section (region blocks by byte range), its bytes for writing, and describing a mesh with the
//! pipeline an index was built with.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use rayon::prelude::*;

use morphoseg_artifact::{
    ArtifactError, ArtifactFile, ArtifactFileError, ArtifactKind, Bundle, CacheKey, MeshArtifact,
    NO_STAGE, Payload,
};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::descriptors::Descriptors;
use morphoseg_mesh::provenance::{FaceProvenance, VertexOrder};
use morphoseg_retrieval::fragments;
use morphoseg_retrieval::index::{SearchParams, resolve_mode};
use morphoseg_retrieval::sections::{
    INDEX_VERSION, IndexCatalog, IndexEntry, IndexObjects, IndexRegions,
};
use morphoseg_retrieval::{IndexBuilder, Mode, Query, RowBounds, search_bounded};

use crate::error::{Error, ErrorKind, Result};
use crate::run::{Run, Warn};
use crate::table::{PipelineParams, stage};

/// An exclusive hold on an index file while it is read, extended and replaced, so that
/// concurrent `index add`s each see the others' additions (held until dropped). The lock is on
/// the file itself (no lock file is left behind); since a replaced index is a new file, a hold
/// on a file that is no longer at the path is let go and taken again on the new one.
pub struct IndexLock {
    _file: std::fs::File,
}

impl IndexLock {
    /// Waits for and takes the hold on the index at `path`.
    pub fn acquire(path: &Path) -> Result<Self> {
        let failed = |e: &std::io::Error| Error::io(format!("cannot lock {}", path.display()), e);
        loop {
            let file = std::fs::File::open(path).map_err(|e| failed(&e))?;
            file.lock().map_err(|e| failed(&e))?;
            let held = file.metadata().map_err(|e| failed(&e))?;
            let now = std::fs::metadata(path).map_err(|e| failed(&e))?;
            if same_file(&held, &now) {
                return Ok(Self { _file: file });
            }
        }
    }
}

#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    (a.dev(), a.ino()) == (b.dev(), b.ino())
}

#[cfg(not(unix))]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    (a.len(), a.modified().ok()) == (b.len(), b.modified().ok())
}

/// An open index: catalogue and object table read and checked; region blocks on demand.
pub struct IndexReader {
    /// Where the region blocks are read from.
    pub blocks: Blocks,
    /// The catalogue.
    pub catalog: IndexCatalog,
    /// The object table.
    pub objects: IndexObjects,
    /// The object rows' lower bounds, made from `objects` by the first query (open a new
    /// reader for other sections): every query of this reader then scores only the rows that
    /// can be candidates (a one-off query costs about what the full scan would).
    bounds: Option<RowBounds>,
}

/// The one-line reason an index cannot be used, with its path.
fn index_error(path: &Path, error: &ArtifactFileError) -> Error {
    match &error.kind {
        ArtifactError::VersionMismatch { found, expected } => Error::input(format!(
            "{}: an index of artifact format version {found}, this build reads version {expected}: \
             rebuild it with `morphoseg index build`",
            path.display()
        )),
        ArtifactError::MissingSection { found, .. } => Error::input(format!(
            "{}: not a morphoseg index (the artifact holds {found})",
            path.display()
        )),
        _ => Error::from(error.clone()),
    }
}

/// One whole section of an index, checked against its checksum and decoded.
fn read_section<T: Payload>(file: &mut ArtifactFile, kind: ArtifactKind, path: &Path) -> Result<T> {
    file.read_payload(kind).map_err(|e| index_error(path, &e))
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
            return Err(Error::input(format!(
                "{}: an index of format version {version}, this build reads version {INDEX_VERSION}: \
                 rebuild it with `morphoseg index build`",
                path.display()
            )));
        }
        let catalog: IndexCatalog = read_section(&mut file, ArtifactKind::IndexCatalog, path)?;
        catalog.validate().map_err(|e| {
            Error::input(format!("{}: invalid index catalogue: {e}", path.display()))
        })?;
        let objects: IndexObjects = read_section(&mut file, ArtifactKind::IndexObjects, path)?;
        objects.validate().map_err(|e| {
            Error::input(format!(
                "{}: invalid index object table: {e}",
                path.display()
            ))
        })?;
        morphoseg_retrieval::index::check_sections(&catalog, &objects)
            .map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
        let blocks: u64 = catalog.entries.iter().map(IndexEntry::stored_len).sum();
        let region_section = file
            .header
            .section(ArtifactKind::IndexRegions)
            .map(|s| s.len)
            .ok_or_else(|| {
                Error::input(format!(
                    "{}: damaged index: no region table",
                    path.display()
                ))
            })?;
        if region_section != IndexRegions::PAYLOAD_PREFIX + blocks {
            return Err(Error::input(format!(
                "{}: damaged index: the catalogue's region blocks take {blocks} bytes, the region \
                 table {}",
                path.display(),
                region_section.saturating_sub(IndexRegions::PAYLOAD_PREFIX)
            )));
        }
        Ok(Self {
            blocks: Blocks { file },
            catalog,
            objects,
            bounds: None,
        })
    }

    /// The parameters its objects were processed with.
    pub fn params(&self) -> Result<PipelineParams> {
        stored_params(&self.catalog.pipeline).map_err(|e| {
            Error::input(format!(
                "{}: the index's pipeline parameters do not read back ({e}): rebuild it",
                self.blocks.file.path().display()
            ))
        })
    }

    /// The `k` indexed objects nearest to `query` (best first, ties in index order), with the
    /// mode it resolved to (`Regions` or `Object`); `what` names the query in errors.
    pub fn query(
        &mut self,
        query: &Query<'_>,
        k: usize,
        what: &Path,
    ) -> Result<(Mode, Vec<(String, f32)>)> {
        let params = SearchParams {
            k,
            ..SearchParams::default()
        };
        self.query_with(query, &params, what)
    }

    /// [`IndexReader::query`] with every search setting given.
    pub fn query_with(
        &mut self,
        query: &Query<'_>,
        params: &SearchParams,
        what: &Path,
    ) -> Result<(Mode, Vec<(String, f32)>)> {
        let Self {
            blocks,
            catalog,
            objects,
            bounds,
        } = self;
        let bounds = bounds.get_or_insert_with(|| RowBounds::new(objects, &catalog.object_layout));
        let hits = search_bounded(catalog, objects, bounds, query, params, |entry, views| {
            blocks.read(catalog, entry, views)
        })
        .map_err(|e| Error::input(format!("{}: {e}", what.display())))?;
        let found = hits
            .iter()
            .map(|hit| (catalog.entries[hit.entry].path.clone(), hit.distance))
            .collect();
        Ok((resolve_mode(query, params), found))
    }

    /// Reads the region table too, for an index that is going to be extended.
    pub fn into_builder(mut self) -> Result<IndexBuilder> {
        let path = self.blocks.file.path().to_path_buf();
        let regions: IndexRegions =
            read_section(&mut self.blocks.file, ArtifactKind::IndexRegions, &path)?;
        IndexBuilder::from_sections(self.catalog, self.objects, regions)
            .map_err(|e| Error::input(format!("{}: {e}", path.display())))
    }
}

/// The region table of an open index, read block by block.
pub struct Blocks {
    file: ArtifactFile,
}

impl Blocks {
    /// Entry `entry`'s region block bytes, then its views' when `with_views` (checked by the
    /// search against their digests).
    pub fn read(
        &mut self,
        catalog: &IndexCatalog,
        entry: usize,
        with_views: bool,
    ) -> std::result::Result<Vec<u8>, String> {
        let info = &catalog.entries[entry];
        self.file
            .read_range(
                ArtifactKind::IndexRegions,
                IndexRegions::PAYLOAD_PREFIX + info.block_offset,
                info.read_len(with_views),
            )
            .map_err(|e| e.kind.to_string())
    }
}

/// The bytes of the index file `builder` holds.
pub fn index_bytes(builder: IndexBuilder) -> Result<Vec<u8>> {
    let (catalog, objects, regions) = builder.finish();
    let mut bundle = Bundle::new();
    let key = CacheKey::default();
    bundle.add_payload(ArtifactKind::IndexCatalog, NO_STAGE, &catalog, key)?;
    bundle.add_payload(ArtifactKind::IndexObjects, NO_STAGE, &objects, key)?;
    bundle.add_payload(ArtifactKind::IndexRegions, NO_STAGE, &regions, key)?;
    Ok(bundle.encode())
}

/// Writes the index `builder` holds to `path`, put in place only when complete and never over
/// one of `inputs`; returns its size in bytes.
pub fn write_index_file(path: &Path, inputs: &[&Path], builder: IndexBuilder) -> Result<u64> {
    let bytes = index_bytes(builder)?;
    let failed = |e: morphoseg_io::OutputError| Error::new(ErrorKind::Io, e.to_string());
    let mut outputs = morphoseg_io::Outputs::new(inputs);
    outputs.claim(path, false).map_err(failed)?;
    outputs
        .write(path, |w| w.write_all(&bytes))
        .map_err(failed)?;
    outputs.commit().map_err(failed)?;
    Ok(bytes.len() as u64)
}

/// Parameters stored with an index (its file or its database tables), read back. A table
/// written before the part merge was on by default leaves it out, off as it then was: without
/// a `part_merge` key it reads as off, so an old index's queries are processed as its objects
/// were.
pub fn stored_params(text: &str) -> Result<PipelineParams> {
    let mut params = PipelineParams::from_toml(text)?;
    let names_it = toml::from_str::<toml::Table>(text)
        .is_ok_and(|table| table.contains_key(morphoseg_regions::PartParams::SWITCH));
    if !names_it {
        params.parts = morphoseg_regions::PartParams::off();
    }
    Ok(params)
}

/// The defaults that differ from `segment`'s where segmentations feed retrieval (`index
/// build`, `retrieval-eval`, Python's `Index.build`), as (parameter key, value in JSON): the
/// sharp-crease term and the part-level merge off, the segmentation the retrieval weights were
/// fitted on.
pub const RETRIEVAL_DEFAULTS: &[(&str, &str)] = &[("sharp", "0"), ("part_merge", "0")];

/// Views per object where an index is built and fragments are scored (`index build`,
/// `retrieval-eval`, Python's `Index.build`): partial scans from 12 directions, whose largest
/// angular gap is 45°. Chosen on the shared labelled subset (docs/retrieval.md, "Views of the
/// models"): fragments of four kinds find their source first 89 % of the time with them, 84 %
/// without, with the default weights (92 % and 84 % held out, with weights refit each way).
pub const DEFAULT_VIEWS: u16 = 12;

/// What an index holds of one mesh.
pub struct DescribedMesh {
    /// The whole mesh's descriptors.
    pub descriptors: Descriptors,
    /// Its views' ([`describe_views`]).
    pub views: Vec<Descriptors>,
    /// The digest of its file's bytes.
    pub source: [u8; 32],
}

impl DescribedMesh {
    /// Appends the mesh to `builder` under `path` (as shown), the error naming it.
    pub fn add_to(&self, builder: &mut IndexBuilder, path: &str) -> Result<()> {
        builder
            .add(path.to_owned(), self.source, &self.descriptors, &self.views)
            .map_err(|e| Error::input(format!("{path}: {e}")))
    }
}

/// Describes every mesh in parallel with its `views` (results in input order), calling
/// `done` after each.
pub fn describe_all(
    paths: &[PathBuf],
    params: &PipelineParams,
    views: u16,
    work: Option<&Path>,
    warn: Warn<'_>,
    done: &(dyn Fn() + Sync),
) -> Vec<Result<DescribedMesh>> {
    paths
        .par_iter()
        .map(|path| {
            let result = describe_mesh(path, params, views, work, warn);
            done();
            result
        })
        .collect()
}

/// A mesh file described with `params` (cached in `work` when given), with its views from
/// `views` directions.
pub fn describe_mesh(
    path: &Path,
    params: &PipelineParams,
    views: u16,
    work: Option<&Path>,
    warn: Warn<'_>,
) -> Result<DescribedMesh> {
    let mut run = Run::open(path, params, work, warn)?;
    let (descriptors, source) = describe_run(&mut run)?;
    let mesh = run.output::<stage::Load>()?;
    let views = describe_views(path, &mesh.mesh, views, params, work, warn, &|| ())?;
    Ok(DescribedMesh {
        descriptors,
        views,
        source,
    })
}

/// `mesh` seen from `count` directions spread over the sphere
/// ([`fragments::spread_directions`]): per direction, the faces a [`fragments::Scanner`]
/// sees, segmented and described with `params` like a query (cached in `work` by content);
/// a direction that sees nothing gives no view. `name` names the mesh in messages; `done` is
/// called after each direction.
pub fn describe_views(
    name: &Path,
    mesh: &Mesh,
    count: u16,
    params: &PipelineParams,
    work: Option<&Path>,
    warn: Warn<'_>,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Descriptors>> {
    let Some(scanner) = fragments::Scanner::new(mesh).filter(|_| count > 0) else {
        return Ok(Vec::new());
    };
    let mut views = Vec::new();
    for (d, &towards) in fragments::spread_directions(usize::from(count))
        .iter()
        .enumerate()
    {
        if let Some(view) = scanner.towards(towards) {
            let shown = PathBuf::from(format!("{} (view {} of {count})", name.display(), d + 1));
            views.push(describe_part(&shown, view.mesh(mesh), params, work, warn)?);
        }
        done();
    }
    Ok(views)
}

/// A part of a mesh (a fragment, a view) described like any query: through the pipeline in
/// memory, cached in `work` by its content when given; `name` names it in messages.
pub fn describe_part(
    name: &Path,
    part: Mesh,
    params: &PipelineParams,
    work: Option<&Path>,
    warn: Warn<'_>,
) -> Result<Descriptors> {
    let mesh = MeshArtifact {
        provenance: FaceProvenance::identity(part.faces.len()),
        mesh: part,
        welded_vertices: 0,
        vertex_order: VertexOrder::default(),
    };
    let mut run = Run::of_mesh(name, Arc::new(mesh), params, work, warn)?;
    Ok((*run.output::<stage::Describe>()?).clone())
}

/// The descriptors of `run`'s input, and the digest of its source (a file's bytes, a mesh's
/// encoding).
pub fn describe_run(run: &mut Run<'_>) -> Result<(Descriptors, [u8; 32])> {
    let source = run.key::<stage::Load>()?.input.0;
    let descriptors = run.output::<stage::Describe>()?;
    Ok(((*descriptors).clone(), source))
}

/// What [`merge_indexes`] joined.
pub struct Merged {
    /// The merged index.
    pub builder: IndexBuilder,
    /// The parameters its objects were processed with (the shards').
    pub params: PipelineParams,
    /// Objects skipped because an earlier shard already holds their path.
    pub duplicates: Vec<String>,
}

/// Joins index shards, in order, into one index: byte for byte the index that one build over
/// their meshes in the same order writes. Shards built with other parameters or descriptor
/// layouts than the first are refused with the difference named; an object whose path an
/// earlier shard already holds is skipped (an index holds a path once, as `index add` keeps
/// it) and listed.
pub fn merge_indexes(shards: &[PathBuf]) -> Result<Merged> {
    let Some((first, rest)) = shards.split_first() else {
        return Err(Error::input("no index to merge: name the shards"));
    };
    let reader = IndexReader::open(first)?;
    let params = reader.params()?;
    let mut builder = reader.into_builder()?;
    let mut known: std::collections::BTreeSet<String> = builder
        .catalog()
        .entries
        .iter()
        .map(|e| e.path.clone())
        .collect();
    let mut duplicates = Vec::new();
    for shard in rest {
        let reader = IndexReader::open(shard)?;
        let theirs = reader.params()?;
        let views = (builder.catalog().views, reader.catalog.views);
        if views.0 != views.1 {
            return Err(Error::input(format!(
                "{}: built with {} views per object there, {} in the first ({}); shards must share them",
                shard.display(),
                views.1,
                views.0,
                first.display()
            )));
        }
        if let Some(difference) = parameter_difference(&params, &theirs) {
            return Err(Error::input(format!(
                "{}: built with other parameters than {} ({difference}); shards must share them",
                shard.display(),
                first.display()
            )));
        }
        let (other, skipped) = reader
            .into_builder()?
            .retain(|path| !known.contains(path))
            .map_err(|e| Error::input(format!("{}: {e}", shard.display())))?;
        duplicates.extend(skipped);
        known.extend(other.catalog().entries.iter().map(|e| e.path.clone()));
        builder
            .append(other)
            .map_err(|e| Error::input(format!("{}: {e}", shard.display())))?;
    }
    Ok(Merged {
        builder,
        params,
        duplicates,
    })
}

/// The first parameter (by name) whose effective value differs between `a` and `b`, in words;
/// `None` when every effective value is the same (what the descriptors depend on).
fn parameter_difference(a: &PipelineParams, b: &PipelineParams) -> Option<String> {
    let (serde_json::Value::Object(a), serde_json::Value::Object(b)) = (a.to_json(), b.to_json())
    else {
        return None;
    };
    let shown =
        |v: Option<&serde_json::Value>| v.map_or_else(|| "off".to_owned(), ToString::to_string);
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter().find(|k| a.get(*k) != b.get(*k)).map(|k| {
        format!(
            "{k} = {} there, {} in the first",
            shown(b.get(k)),
            shown(a.get(k))
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stored_table_without_the_part_merge_means_it_off() {
        // As written before the part merge was on by default: nothing of it.
        let old = stored_params("regions = 4\nsharp = 0.0\n").unwrap();
        assert!(!old.parts.is_on());
        assert_eq!(old.cut, morphoseg_comptree::CutParams::exact(4));
        // As written now, on or off.
        let on = PipelineParams::default();
        let back = stored_params(&on.to_toml()).unwrap();
        assert!(back.parts.is_on());
        assert_eq!(back.to_toml(), on.to_toml());
        let mut off = PipelineParams::default();
        off.parts = morphoseg_regions::PartParams::off();
        let back = stored_params(&off.to_toml()).unwrap();
        assert!(!back.parts.is_on());
        assert_eq!(back.to_toml(), off.to_toml());
    }
}
