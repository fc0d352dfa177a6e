//! Mesh readers and writers: OBJ, PLY (ASCII, binary little and big endian), OFF, STL, and the
//! Princeton benchmark's `.seg` label files.
//!
//! Readers keep the file's vertex and face order exactly; polygons are split into triangle fans
//! in place. Every failure is a [`MeshIoError`] naming the file and the offending element or
//! line; nothing here panics on bad bytes, and no allocation is sized by a header count that the
//! file size cannot back. Writers go through [`write_atomically`], so a crash never leaves a
//! half-written output behind.
//!
//! Also the file-system policy of every output: [`Outputs`] claims a command's files before any
//! work and puts them in place together; [`write_atomically`] for one file.
//!
//! With `morphoseg-artifact`, the only crate below the pipeline that touches the file system; it
//! knows no stage and prints nothing.

mod builder;
pub mod edge_list;
mod error;
mod gltf;
mod obj;
mod off;
pub mod outputs;
mod ply;
mod polygons;
mod seg;
mod stl;
pub mod stream;
mod text;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

pub use edge_list::{EdgeListError, EdgeListErrorKind, parse_edge_list, read_edge_list};
pub use error::{FormatError, FormatResult, Location, MeshIoError};
pub use outputs::{Inputs, OutputError, Outputs, remove_stale_temporaries};
pub use seg::{parse_seg, read_seg, write_seg, write_seg_to};

use morphoseg_mesh::Mesh;
use morphoseg_mesh::provenance::FaceProvenance;
use polygons::Polygons;

/// The mesh file formats morphoseg reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MeshFormat {
    /// Wavefront OBJ.
    Obj,
    /// Stanford PLY.
    Ply,
    /// Object File Format.
    Off,
    /// Stereolithography.
    Stl,
    /// Binary glTF 2.0 (written, not read).
    Glb,
}

impl MeshFormat {
    /// The format a file extension names (case-insensitive), if any.
    #[must_use]
    pub fn from_extension(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Self::Obj),
            "ply" => Some(Self::Ply),
            "off" => Some(Self::Off),
            "stl" => Some(Self::Stl),
            "glb" => Some(Self::Glb),
            _ => None,
        }
    }

    /// The format a file's signature names, when it has one: the PLY magic line, an OFF
    /// header keyword, a binary STL whose size matches its triangle count, or an ASCII STL's
    /// `solid … facet`. OBJ has no signature.
    #[must_use]
    pub fn signature(bytes: &[u8]) -> Option<Self> {
        let head = &bytes[..bytes.len().min(1024)];
        let trimmed = head.trim_ascii_start();
        if head.starts_with(b"ply\n") || head.starts_with(b"ply\r") {
            Some(Self::Ply)
        } else if gltf::looks_like_glb(bytes) {
            Some(Self::Glb)
        } else if stl::looks_like_binary(bytes)
            || (trimmed.starts_with(b"solid")
                && head.windows(5).any(|w| w == b"facet")
                && !head.contains(&0))
        {
            Some(Self::Stl)
        } else if off::looks_like_off(trimmed) {
            Some(Self::Off)
        } else {
            None
        }
    }

    /// Guesses the format from the first bytes of a file.
    #[must_use]
    pub fn sniff(bytes: &[u8]) -> Option<Self> {
        let head = &bytes[..bytes.len().min(512)];
        let trimmed = head.trim_ascii_start();
        if head.starts_with(b"ply") {
            Some(Self::Ply)
        } else if gltf::looks_like_glb(bytes) {
            Some(Self::Glb)
        } else if stl::looks_like_binary(bytes) || trimmed.starts_with(b"solid") {
            Some(Self::Stl)
        } else if off::looks_like_off(trimmed) {
            Some(Self::Off)
        } else if trimmed.split(|&b| b == b'\n').any(|l| l.starts_with(b"v ")) {
            Some(Self::Obj)
        } else {
            None
        }
    }

    /// Lowercase name, also the usual extension.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Obj => "obj",
            Self::Ply => "ply",
            Self::Off => "off",
            Self::Stl => "stl",
            Self::Glb => "glb",
        }
    }
}

/// How a file stored its data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// Text.
    Ascii,
    /// Binary, little endian.
    BinaryLittleEndian,
    /// Binary, big endian.
    BinaryBigEndian,
}

impl Encoding {
    /// The name PLY headers use (`ascii`, `binary_little_endian`, `binary_big_endian`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Ascii => "ascii",
            Self::BinaryLittleEndian => "binary_little_endian",
            Self::BinaryBigEndian => "binary_big_endian",
        }
    }
}

/// Parameters of the load stage: none yet; the struct is where they will go (every reader
/// keeps the file's order and needs no option).
#[derive(Clone, Debug, Default, PartialEq, Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct LoadParams {}

impl morphoseg_mesh::params::StageParams for LoadParams {}

/// A mesh as read from a file, with what the reader had to do to it.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedMesh {
    /// The triangles, in file order.
    pub mesh: Mesh,
    /// The file's format.
    pub format: MeshFormat,
    /// The file's encoding.
    pub encoding: Encoding,
    /// Number of polygons in the file (equals the face count when all are triangles).
    pub polygon_count: usize,
    /// For each triangle, the polygon of the file it came from; empty when every polygon was a
    /// triangle (then triangle `i` is polygon `i`).
    pub polygon_of_face: Vec<u32>,
    /// STL only: corners merged because their positions were exactly equal.
    pub welded_vertices: usize,
    /// Things a user should know that did not stop the read.
    pub warnings: Vec<String>,
}

impl LoadedMesh {
    /// The face provenance of this file's triangles: the fan split of its polygons.
    #[must_use]
    pub fn provenance(&self) -> FaceProvenance {
        FaceProvenance::fan_split(
            self.polygon_of_face.clone(),
            self.polygon_count,
            self.mesh.faces.len(),
        )
    }
}

/// Reads a mesh, choosing the format by extension, else by content.
pub fn read_mesh(path: &Path) -> Result<LoadedMesh, MeshIoError> {
    let bytes = read_input(path, &|_| false)?;
    parse_mesh_file(path, &bytes)
}

/// The bytes of an input file: a regular file whole (its length backs them), anything else
/// (a pipe, a device, `/dev/stdin`) through [`stream::read_bounded`], which stops as soon as
/// the bytes cannot be a mesh of reasonable size. `known_binary` tells a binary container the
/// caller reads itself (a mesh artifact), which is not bounded as a binary STL.
pub fn read_input(
    path: &Path,
    known_binary: &dyn Fn(&[u8]) -> bool,
) -> Result<Vec<u8>, MeshIoError> {
    let failed = |e: FormatError| e.at_path(path);
    let mut file = fs::File::open(path).map_err(|e| failed(e.into()))?;
    match file.metadata() {
        Ok(metadata) if metadata.is_file() => {
            use std::io::Read;
            let mut bytes = Vec::with_capacity(usize::try_from(metadata.len()).unwrap_or(0));
            file.read_to_end(&mut bytes).map_err(|e| failed(e.into()))?;
            Ok(bytes)
        }
        _ => stream::read_bounded(file, known_binary).map_err(failed),
    }
}

/// The most bytes a gzip-compressed mesh may decompress to (a compression bomb stops here, or
/// earlier at [`stream::read_bounded`]'s bounds).
pub const MAX_DECOMPRESSED: u64 = 1 << 32;

/// The bytes of a gzip-compressed file (any number of members), read as a stream: a bomb of
/// comments or zeros stops at [`stream::read_bounded`]'s bounds.
fn gunzip(bytes: &[u8]) -> FormatResult<Vec<u8>> {
    stream::read_bounded(flate2::read::MultiGzDecoder::new(bytes), &|_| false).map_err(
        |e| match e {
            FormatError::Io(message) => FormatError::Gzip(message),
            other => other,
        },
    )
}

/// True for the gzip magic bytes.
/// Whether `bytes` are an uncompressed binary PLY, which parses about as fast as a mesh
/// artifact reads back (so a work directory need not keep a copy of its load).
#[must_use]
pub fn is_binary_ply(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(512)];
    head.starts_with(b"ply")
        && head
            .split(|&b| b == b'\n')
            .take_while(|line| !line.starts_with(b"element"))
            .any(|line| line.trim_ascii().starts_with(b"format binary_"))
}

fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x1f, 0x8b])
}

/// The bytes themselves, or what they decompress to when they are gzip-compressed.
pub(crate) fn decompressed(bytes: &[u8]) -> FormatResult<std::borrow::Cow<'_, [u8]>> {
    if is_gzip(bytes) {
        Ok(std::borrow::Cow::Owned(gunzip(bytes)?))
    } else {
        Ok(std::borrow::Cow::Borrowed(bytes))
    }
}

/// Parses the bytes of the file at `path` (already read by the caller, e.g. to digest them),
/// choosing the format by extension, else by content. A gzip-compressed file (`bunny.off.gz`)
/// is decompressed first and its format told by the extension before `.gz`, else by content.
pub fn parse_mesh_file(path: &Path, bytes: &[u8]) -> Result<LoadedMesh, MeshIoError> {
    if is_gzip(bytes) {
        let inner = gunzip(bytes).map_err(|e| e.at_path(path))?;
        let stem = if extension_of(path).eq_ignore_ascii_case("gz") {
            path.with_extension("")
        } else {
            path.to_path_buf()
        };
        return parse_named(&stem, &inner).map_err(|e| e.at_path(path));
    }
    parse_named(path, bytes).map_err(|e| e.at_path(path))
}

/// Parses `bytes` as the format `name`'s extension says, unless their content has another
/// format's signature (a PLY renamed `.obj`, compressed or not): then as what they are, with a
/// warning. Without a known extension, as the content looks.
fn parse_named(name: &Path, bytes: &[u8]) -> FormatResult<LoadedMesh> {
    let by_extension = MeshFormat::from_extension(name);
    let misnamed = by_extension
        .zip(MeshFormat::signature(bytes))
        .filter(|(named, found)| named != found);
    if let Some((named, found)) = misnamed {
        let mut loaded = parse_mesh(bytes, found)?;
        loaded.warnings.insert(
            0,
            format!(
                "the content is {} although the extension says {}: read as {}",
                found.name().to_uppercase(),
                named.name().to_uppercase(),
                found.name().to_uppercase()
            ),
        );
        return Ok(loaded);
    }
    let format = by_extension
        .or_else(|| MeshFormat::sniff(bytes))
        .ok_or_else(|| {
            let reason = if bytes.is_empty() {
                "empty file without a known extension".to_string()
            } else {
                format!(
                    "extension {:?} and content not recognised",
                    extension_of(name)
                )
            };
            FormatError::UnknownFormat(reason)
        })?;
    parse_mesh(bytes, format)
}

/// Parses a whole file's bytes in a known format.
pub fn parse_mesh(bytes: &[u8], format: MeshFormat) -> FormatResult<LoadedMesh> {
    if bytes.is_empty() {
        return Err(FormatError::Empty);
    }
    let loaded = match format {
        MeshFormat::Obj => obj::parse(bytes),
        MeshFormat::Ply => ply::parse(bytes),
        MeshFormat::Off => off::parse(bytes),
        MeshFormat::Stl => stl::parse(bytes),
        MeshFormat::Glb => Err(FormatError::Unsupported(
            "glTF is written here, not read: convert it to PLY, OBJ, OFF or STL (Blender, trimesh)"
                .into(),
        )),
    }?;
    if loaded.mesh.positions.is_empty() && loaded.mesh.faces.is_empty() {
        return Err(FormatError::NoMesh {
            format: format.name(),
            found: describe_content(bytes),
        });
    }
    debug_assert!(loaded.mesh.validate().is_ok());
    Ok(loaded)
}

/// What a file that is not a mesh holds, in words: binary data, or text and its first line.
fn describe_content(bytes: &[u8]) -> String {
    let head = &bytes[..bytes.len().min(1024)];
    let is_text = !head.contains(&0)
        && match std::str::from_utf8(head) {
            Ok(_) => true,
            // A multi-byte character cut at the end of the sample is still text.
            Err(e) => e.error_len().is_none(),
        };
    if !is_text {
        return format!("{} bytes of binary data", bytes.len());
    }
    let first = String::from_utf8_lossy(head)
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .map(|l| l.chars().take(48).collect::<String>())
        .unwrap_or_default();
    if first.is_empty() {
        "only blank lines".to_string()
    } else {
        format!("text starting with {first:?}")
    }
}

/// PLY only: parse with the general `ply-rs-bw` reader instead of the binary fast path
/// (the reference the fast path is tested and benchmarked against).
pub fn parse_ply_generic(bytes: &[u8]) -> FormatResult<LoadedMesh> {
    ply::parse_generic(bytes)
}

fn extension_of(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Per-face data a writer can attach.
#[derive(Clone, Copy, Debug, Default)]
pub struct WriteOptions<'a> {
    /// One region label per face, with the colour of each label: face colours in every format
    /// that has them, `quality` and `label` in PLY, groups and materials in OBJ.
    pub face_labels: Option<FaceLabels<'a>>,
    /// PLY only: write ASCII instead of binary little endian.
    pub ascii: bool,
    /// PLY with labels only: split vertices along region boundaries and give each its
    /// region's colour, for viewers that read vertex colours only (Blender).
    pub vertex_colours: bool,
    /// The input polygon of each face (the load's fan split): OBJ, OFF and PLY write each
    /// polygon's fan of consecutive triangles back as the polygon, taking its first
    /// triangle's label. glTF and STL stay triangles.
    pub polygon_of_face: Option<&'a [u32]>,
}

/// Region labels to write with a mesh, and how to colour them (the palette is the caller's:
/// the renderer's, so pictures and files agree).
#[derive(Clone, Copy)]
pub struct FaceLabels<'a> {
    /// #F labels (`u32::MAX` = unassigned, written as -1).
    pub labels: &'a [u32],
    /// The colour of a label (called with `u32::MAX` too).
    pub colour: &'a (dyn Fn(u32) -> [u8; 3] + Sync),
}

impl std::fmt::Debug for FaceLabels<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FaceLabels")
            .field("labels", &self.labels.len())
            .finish_non_exhaustive()
    }
}

/// The files a mesh output at `path` writes: the mesh, and for a labelled OBJ its `.mtl`.
#[must_use]
pub fn mesh_output_paths(path: &Path, labelled: bool) -> Vec<PathBuf> {
    let mut paths = vec![path.to_path_buf()];
    if labelled && MeshFormat::from_extension(path) == Some(MeshFormat::Obj) {
        paths.push(path.with_extension("mtl"));
    }
    paths
}

/// Writes a mesh in the format its extension names, atomically.
///
/// OBJ with labels also writes a `.mtl` beside it (same stem).
pub fn write_mesh(path: &Path, mesh: &Mesh, options: &WriteOptions<'_>) -> Result<(), MeshIoError> {
    write_alone(
        &mesh_output_paths(path, options.face_labels.is_some()),
        |outputs| write_mesh_to(outputs, path, mesh, options),
    )
}

/// An output error as a mesh error of `path` (named once: the output error names its path).
pub(crate) fn output_failed(path: &Path, error: &OutputError) -> MeshIoError {
    let text = error.to_string();
    let prefix = format!("{}: ", path.display());
    let reason = text.strip_prefix(&prefix).unwrap_or(&text).to_owned();
    FormatError::Io(reason).at_path(path)
}

/// Claims `paths` as the only outputs, stages them with `write` and puts them in place.
pub(crate) fn write_alone(
    paths: &[PathBuf],
    write: impl FnOnce(&mut Outputs) -> Result<(), MeshIoError>,
) -> Result<(), MeshIoError> {
    let failed = |p: &Path, e: OutputError| output_failed(p, &e);
    let mut outputs = Outputs::new(&[]);
    for p in paths {
        outputs.claim(p, false).map_err(|e| failed(p, e))?;
    }
    write(&mut outputs)?;
    let first = paths.first().map_or(Path::new(""), PathBuf::as_path);
    outputs.commit().map(drop).map_err(|e| failed(first, e))
}

/// [`write_mesh`] into a command's outputs, where `path` (and the `.mtl` of a labelled OBJ:
/// [`mesh_output_paths`]) were claimed.
pub fn write_mesh_to(
    outputs: &mut Outputs,
    path: &Path,
    mesh: &Mesh,
    options: &WriteOptions<'_>,
) -> Result<(), MeshIoError> {
    let format = MeshFormat::from_extension(path).ok_or_else(|| {
        FormatError::UnknownFormat(format!("cannot write extension {:?}", extension_of(path)))
            .at_path(path)
    })?;
    if let Some(FaceLabels { labels, .. }) = options.face_labels
        && labels.len() != mesh.faces.len()
    {
        return Err(FormatError::Unsupported(format!(
            "{} labels for {} faces",
            labels.len(),
            mesh.faces.len()
        ))
        .at_path(path));
    }
    let failed = |e: OutputError| output_failed(path, &e);
    match format {
        MeshFormat::Ply => outputs.write(path, |mut w| ply::write(&mut w, mesh, options)),
        MeshFormat::Off => outputs.write(path, |mut w| {
            let polygons = Polygons::new(mesh, options.polygon_of_face);
            off::write(&mut w, mesh, options.face_labels, &polygons)
        }),
        MeshFormat::Stl => {
            stl::check_range(mesh).map_err(|e| e.at_path(path))?;
            outputs.write(path, |mut w| stl::write(&mut w, mesh))
        }
        MeshFormat::Glb => outputs.write(path, |mut w| {
            gltf::write(
                &mut w,
                mesh,
                options.face_labels,
                concat!("morphoseg ", env!("CARGO_PKG_VERSION")),
            )
        }),
        MeshFormat::Obj => {
            let mtl = options
                .face_labels
                .map(|labels| (path.with_extension("mtl"), labels));
            if let Some((mtl_path, labels)) = &mtl {
                outputs
                    .write(mtl_path, |mut w| obj::write_mtl(&mut w, *labels))
                    .map_err(failed)?;
            }
            let mtl_name = mtl
                .as_ref()
                .and_then(|(p, _)| p.file_name())
                .map(|n| n.to_string_lossy().into_owned());
            outputs.write(path, |mut w| {
                let polygons = Polygons::new(mesh, options.polygon_of_face);
                obj::write(
                    &mut w,
                    mesh,
                    options.face_labels.map(|l| l.labels),
                    mtl_name.as_deref(),
                    &polygons,
                )
            })
        }
    }
    .map_err(failed)
}

/// Whether an atomic write waits for the data to reach the disk before the rename.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Durability {
    /// `fsync` before the rename: the new file survives a power loss (user outputs).
    Synced,
    /// No `fsync`: still never a partial file under the final name while the system runs
    /// (cache artifacts, whose checksum catches what a crash could damage).
    Unsynced,
}

/// Writes `bytes` to `path` through a temporary sibling and a rename, in one `write` call.
pub fn write_file_atomically(
    path: &Path,
    bytes: &[u8],
    durability: Durability,
) -> std::io::Result<()> {
    let (temp, mut file) = outputs::create_temporary(path)?;
    let result = file
        .write_all(bytes)
        .and_then(|()| {
            if durability == Durability::Synced {
                file.sync_data()
            } else {
                Ok(())
            }
        })
        .and_then(|()| fs::rename(&temp, path));
    if result.is_err() {
        let _ignored = fs::remove_file(&temp); // best effort: the original error matters more
    }
    drop(file); // the temporary's lock is held until it has its final name
    result
}

/// Writes one file as a command's only output ([`Outputs`]): through a temporary sibling and a
/// rename (a symbolic link's target is replaced, a device or FIFO written in place), so readers
/// see either the old file or the complete new one.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut outputs = Outputs::new(&[]);
    let failed = |e: OutputError| std::io::Error::other(e.to_string());
    outputs.claim(path, false).map_err(failed)?;
    outputs.write(path, write).map_err(failed)?;
    outputs.commit().map(drop).map_err(failed)
}

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();
