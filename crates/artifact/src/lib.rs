//! Stage artifacts: one versioned container for everything a stage writes and the next reads.
//!
//! A file holds one or more **sections**, each the output of one stage with its own cache key
//! and checksum, so a stage command can hand on what later stages need (the mesh and its face
//! provenance travel with every per-face artifact) and a reader can take one section without
//! reading the others. Layout, all integers little endian:
//!
//! | bytes          | field                                                     |
//! |----------------|-----------------------------------------------------------|
//! | 0..8           | magic `MORPHART`                                          |
//! | 8..12          | container format version ([`FORMAT_VERSION`])             |
//! | 12..16         | number of sections n (1..=[`MAX_SECTIONS`])               |
//! | 16..48         | producing crate and version, UTF-8, NUL padded            |
//! | 48..64         | reserved, zero                                            |
//! | 64..64+128·n   | section table, 128 bytes per section (below)              |
//! | …              | payloads, each at its offset, 8-byte aligned, zero padded |
//!
//! A section entry: kind (u32), stage (u32), payload offset (u64), payload length (u64),
//! reserved (u64), then three BLAKE3 digests: the stage's inputs and its parameters (together
//! the cache key, [`CacheKey`]) and the payload's checksum. The file ends where the last payload
//! ends. The kind says what type the payload is; the stage says which row of the pipeline's
//! table wrote it (its code; 0 for sections no stage writes, such as an index's), so two stages
//! may write sections of one kind into one file. A (kind, stage) pair appears at most once.
//!
//! A payload is the artifact value in the bincode wire format (fixed-width little-endian
//! integers, `u64` lengths), written and read by `wincode`, which produces bincode-compatible
//! bytes about ten times faster than `bincode` 2.0.1 on large arrays (the `artifact_codec`
//! benchmark). Decoding is bounded twice: by the payload length, which the file must contain,
//! and by a preallocation cap for any one sequence.
//!
//! The container is not self-describing: a kind or version mismatch is a typed error, never a
//! best-effort decode. Only the model's stage outputs (`morphoseg-mesh`, encoded through its
//! `wincode` feature), this crate's own records and the retrieval index's sections are
//! serialised; stage crates keep their working structures private.
//!
//! It knows no stage: the pipeline names stages by their codes. It prints nothing; its only
//! file-system calls are reading artifacts and writing them through `morphoseg-io`.

mod curvature;
mod mesh;
mod payloads;
mod repair;
mod segmentation;

use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

pub use curvature::CurvatureArtifact;
pub use mesh::MeshArtifact;
pub use repair::RepairArtifact;
pub use segmentation::SegmentationArtifact;

use morphoseg_mesh::InvariantError;

/// Magic bytes that open every artifact.
pub const MAGIC: [u8; 8] = *b"MORPHART";
/// Version of the container layout and of the payload encodings; bumped on any change
/// (3: sections name the stage that wrote them).
pub const FORMAT_VERSION: u32 = 3;
/// Size of the fixed file header, before the section table.
pub const HEADER_LEN: usize = 64;
/// Size of one entry of the section table.
pub const SECTION_ENTRY_LEN: usize = 128;
/// Most sections one file may hold.
pub const MAX_SECTIONS: usize = 64;
/// Largest single sequence a payload may ask to preallocate (2 GiB): far above any per-mesh
/// array, far below what would take a cluster node down.
pub const PREALLOCATION_LIMIT: usize = 1 << 31;

/// The wincode configuration of every payload: bincode's fixed-int layout with a bounded
/// preallocation.
pub type Codec = wincode::config::Configuration<true, PREALLOCATION_LIMIT>;

/// What a section holds. Values are stable: they are written into files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u32)]
pub enum ArtifactKind {
    // 1 was a loaded mesh without its vertex order; retired (see `RETIRED_KINDS`).
    /// A loaded mesh with its face provenance and vertex order ([`MeshArtifact`]).
    Mesh = 14,
    /// Per-vertex curvature ([`CurvatureArtifact`]).
    Curvature = 2,
    // 3 was the dual graph with its adjacency stored; retired (see `RETIRED_KINDS`).
    // 4 was the component tree with its filtered map (format version 1); retired.
    /// Per-face region labels ([`SegmentationArtifact`]).
    Segmentation = 5,
    /// Shape descriptors of the object and its regions ([`Descriptors`]).
    Descriptors = 6,
    /// A component tree with its ranked minima and spanning forest ([`Hierarchy`]).
    Hierarchy = 7,
    // 8 was a repair whose mesh had no vertex order; retired.
    /// The repaired mesh and what was done ([`RepairArtifact`]).
    Repair = 15,
    /// A retrieval index's table of contents ([`index::IndexCatalog`]).
    IndexCatalog = 9,
    /// A retrieval index's object rows ([`index::IndexObjects`]).
    IndexObjects = 10,
    /// A retrieval index's region blocks ([`index::IndexRegions`]).
    IndexRegions = 11,
    /// Local thickness per face ([`Thickness`]).
    Thickness = 12,
    /// The weighted dual graph of a mesh, its edge list alone ([`DualGraph`]).
    Graph = 13,
}

/// Kinds older builds wrote, with what they held: a file with one is named as out of date
/// ([`ArtifactError::RetiredKind`]), not as damaged.
const RETIRED_KINDS: [(u32, &str); 4] = [
    (1, "a mesh without its vertex order"),
    (3, "a dual graph with its adjacency stored"),
    (4, "a component tree with its filtered map"),
    (8, "a repair whose mesh has no vertex order"),
];

impl ArtifactKind {
    const ALL: [Self; 11] = [
        Self::Mesh,
        Self::Curvature,
        Self::Graph,
        Self::Segmentation,
        Self::Descriptors,
        Self::Hierarchy,
        Self::Repair,
        Self::IndexCatalog,
        Self::IndexObjects,
        Self::IndexRegions,
        Self::Thickness,
    ];

    fn from_u32(value: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|k| *k as u32 == value)
    }

    /// A lowercase name for messages.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Mesh => "mesh",
            Self::Curvature => "curvature",
            Self::Graph => "dual graph",
            Self::Segmentation => "segmentation",
            Self::Descriptors => "descriptors",
            Self::Hierarchy => "component tree",
            Self::Repair => "repair",
            Self::IndexCatalog => "index catalogue",
            Self::IndexObjects => "index object table",
            Self::IndexRegions => "index region table",
            Self::Thickness => "thickness",
        }
    }
}

/// A 32-byte BLAKE3 digest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Digest(pub [u8; 32]);

impl Digest {
    /// Digest of some bytes.
    #[must_use]
    pub fn of_bytes(bytes: &[u8]) -> Self {
        // Large inputs (mesh files, payloads of 10⁸ bytes) hash on every core; the digest is
        // the same either way.
        if bytes.len() >= 1 << 20 {
            let mut hasher = blake3::Hasher::new();
            hasher.update_rayon(bytes);
            return Self(*hasher.finalize().as_bytes());
        }
        Self(*blake3::hash(bytes).as_bytes())
    }

    /// Digest of several digests in order (e.g. all inputs of a stage).
    #[must_use]
    pub fn combine(parts: &[Self]) -> Self {
        let mut hasher = blake3::Hasher::new();
        for part in parts {
            hasher.update(&part.0);
        }
        Self(*hasher.finalize().as_bytes())
    }

    /// Lowercase hexadecimal.
    #[must_use]
    pub fn to_hex(&self) -> String {
        use std::fmt::Write;
        self.0.iter().fold(String::with_capacity(64), |mut s, b| {
            let _infallible = write!(s, "{b:02x}");
            s
        })
    }
}

/// The cache key of a stage's output: what went in and with which parameters.
///
/// A stage's input digest covers every parent's whole key, so a key changes when anything
/// upstream changes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct CacheKey {
    /// Digest of the stage's inputs.
    pub input: Digest,
    /// Digest of the stage's parameter text.
    pub params: Digest,
}

impl CacheKey {
    /// The key of a first stage, which reads the source file's bytes.
    #[must_use]
    pub fn of_source(source: &[u8], params: &str) -> Self {
        Self {
            input: Digest::of_bytes(source),
            params: Digest::of_bytes(params.as_bytes()),
        }
    }

    /// The key of a stage whose parents have the keys `parents` (in the stage's parent order).
    #[must_use]
    pub fn derive(parents: &[Self], params: &str) -> Self {
        let digests: Vec<Digest> = parents.iter().flat_map(|k| [k.input, k.params]).collect();
        Self {
            input: Digest::combine(&digests),
            params: Digest::of_bytes(params.as_bytes()),
        }
    }
}

/// The stage code of sections that no pipeline stage writes.
pub const NO_STAGE: u32 = 0;

/// One entry of the section table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SectionHeader {
    /// What the payload holds.
    pub kind: ArtifactKind,
    /// The code of the stage that wrote it ([`NO_STAGE`] for none).
    pub stage: u32,
    /// The cache key of the stage that wrote it.
    pub key: CacheKey,
    /// Payload offset from the start of the file.
    pub offset: u64,
    /// Payload length in bytes.
    pub len: u64,
    /// BLAKE3 checksum of the payload.
    pub checksum: Digest,
}

/// The fixed header and section table of an artifact file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArtifactHeader {
    /// Container format version.
    pub format_version: u32,
    /// Crate and version that wrote it, e.g. `morphoseg-core 0.1.0`.
    pub producer: String,
    /// The sections, in file order.
    pub sections: Vec<SectionHeader>,
}

impl ArtifactHeader {
    /// The first section of `kind`, if the file has one.
    #[must_use]
    pub fn section(&self, kind: ArtifactKind) -> Option<&SectionHeader> {
        self.sections.iter().find(|s| s.kind == kind)
    }

    /// The section that stage `stage` wrote, if the file has one (of any kind).
    #[must_use]
    pub fn section_of_stage(&self, stage: u32) -> Option<&SectionHeader> {
        self.sections.iter().find(|s| s.stage == stage)
    }

    /// The kinds of the sections, in file order.
    #[must_use]
    pub fn kinds(&self) -> Vec<ArtifactKind> {
        self.sections.iter().map(|s| s.kind).collect()
    }

    /// Where the file must end.
    fn end(&self) -> u64 {
        self.sections
            .iter()
            .map(|s| s.offset + s.len)
            .max()
            .unwrap_or(table_end(self.sections.len()))
    }
}

/// Why an artifact could not be written or read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ArtifactError {
    /// The operating system refused.
    #[error("{0}")]
    Io(String),
    /// The file does not start with the artifact magic.
    #[error("not a morphoseg artifact (bad magic bytes)")]
    NotAnArtifact,
    /// Written by a different container version.
    #[error(
        "artifact format version {found}, this build reads version {expected}; re-run the stage that wrote it"
    )]
    VersionMismatch {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        expected: u32,
    },
    /// The file holds no section of the kind asked for.
    #[error("the artifact holds {found}, not {}", expected.name())]
    MissingSection {
        /// Kinds in the file, in words.
        found: String,
        /// Kind asked for.
        expected: ArtifactKind,
    },
    /// The section table is inconsistent (unknown kind, overlap, duplicate, bad count).
    #[error("damaged artifact: {0}")]
    BadTable(String),
    /// A section of a kind older builds wrote and this one reads no more: out of date, not
    /// damaged.
    #[error(
        "artifact from an older build: section kind {kind} ({held}); re-run the stage that wrote it"
    )]
    RetiredKind {
        /// The kind's number in the file.
        kind: u32,
        /// What it held, in words.
        held: &'static str,
    },
    /// Shorter than its header says.
    #[error("truncated artifact: {expected} bytes expected, {found} present")]
    Truncated {
        /// Bytes the header promises.
        expected: u64,
        /// Bytes present.
        found: u64,
    },
    /// Longer than its header says: something was appended or two writes were mixed.
    #[error("damaged artifact: {expected} bytes expected, {found} present")]
    TrailingBytes {
        /// Bytes the header promises.
        expected: u64,
        /// Bytes present.
        found: u64,
    },
    /// A payload checksum does not match: the file was damaged.
    #[error("corrupt artifact: {} payload checksum mismatch", kind.name())]
    ChecksumMismatch {
        /// The damaged section.
        kind: ArtifactKind,
    },
    /// The payload does not decode as the expected type.
    #[error("corrupt artifact payload: {0}")]
    Decode(String),
    /// The decoded value breaks an invariant of its type.
    #[error("invalid artifact content: {0}")]
    Invalid(#[from] InvariantError),
    /// The value could not be encoded.
    #[error("cannot encode artifact: {0}")]
    Encode(String),
}

/// An artifact error with the file it concerns.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct ArtifactFileError {
    /// The artifact file.
    pub path: PathBuf,
    /// What went wrong.
    pub kind: ArtifactError,
}

/// A type the container can encode: anything with wincode schemas (the model's types and the
/// index sections get theirs through their crates' `wincode` features).
pub trait Payload:
    Sized
    + wincode::SchemaWrite<Codec, Src = Self>
    + for<'de> wincode::SchemaRead<'de, Codec, Dst = Self>
{
}

impl<T> Payload for T where
    T: Sized
        + wincode::SchemaWrite<Codec, Src = T>
        + for<'de> wincode::SchemaRead<'de, Codec, Dst = T>
{
}

/// A payload with its own kind and check: what typed reads ([`ArtifactFile::read`]) decode and
/// validate in one step.
pub trait Artifact: Payload {
    /// The kind written into the section table.
    const KIND: ArtifactKind;

    /// Checks the invariants of a decoded value before anyone uses it.
    fn validate(&self) -> Result<(), InvariantError>;
}

fn producer() -> [u8; 32] {
    let text = concat!("morphoseg-core ", env!("CARGO_PKG_VERSION"));
    let mut field = [0u8; 32];
    let len = text.len().min(32);
    field[..len].copy_from_slice(&text.as_bytes()[..len]);
    field
}

fn table_end(sections: usize) -> u64 {
    (HEADER_LEN + SECTION_ENTRY_LEN * sections) as u64
}

fn align8(n: u64) -> u64 {
    n.div_ceil(8) * 8
}

/// One encoded section of a bundle.
#[derive(Debug)]
struct EncodedSection {
    kind: ArtifactKind,
    stage: u32,
    key: CacheKey,
    payload: Vec<u8>,
}

/// An artifact file being put together: encoded sections in order, one per (kind, stage).
#[derive(Debug, Default)]
pub struct Bundle {
    sections: Vec<EncodedSection>,
}

impl Bundle {
    /// A file with no section yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends `value` as a section that no stage wrote, with its key (replacing a section of
    /// the same kind and no stage).
    pub fn add<A: Artifact>(&mut self, value: &A, key: CacheKey) -> Result<(), ArtifactError> {
        self.add_of_stage(NO_STAGE, value, key)
    }

    /// Appends `value` as the section stage `stage` wrote (replacing one of the same kind and
    /// stage).
    pub fn add_of_stage<A: Artifact>(
        &mut self,
        stage: u32,
        value: &A,
        key: CacheKey,
    ) -> Result<(), ArtifactError> {
        debug_assert!(value.validate().is_ok());
        self.add_payload(A::KIND, stage, value, key)
    }

    /// Appends any payload as a section of `kind` (the caller answers for its check).
    pub fn add_payload<T: Payload>(
        &mut self,
        kind: ArtifactKind,
        stage: u32,
        value: &T,
        key: CacheKey,
    ) -> Result<(), ArtifactError> {
        let payload = wincode::config::serialize(value, Codec::new())
            .map_err(|e| ArtifactError::Encode(e.to_string()))?;
        self.sections.retain(|s| (s.kind, s.stage) != (kind, stage));
        self.sections.push(EncodedSection {
            kind,
            stage,
            key,
            payload,
        });
        Ok(())
    }

    /// The file's bytes.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let n = self.sections.len();
        let mut offset = align8(table_end(n));
        let mut entries = Vec::with_capacity(n);
        for section in &self.sections {
            entries.push(SectionHeader {
                kind: section.kind,
                stage: section.stage,
                key: section.key,
                offset,
                len: section.payload.len() as u64,
                checksum: Digest::of_bytes(&section.payload),
            });
            offset = align8(offset + section.payload.len() as u64);
        }
        let end = entries.last().map_or(table_end(0), |s| s.offset + s.len);
        let mut bytes = Vec::with_capacity(end as usize);
        bytes.extend_from_slice(&MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(n as u32).to_le_bytes());
        bytes.extend_from_slice(&producer());
        bytes.extend_from_slice(&[0u8; 16]);
        for s in &entries {
            bytes.extend_from_slice(&(s.kind as u32).to_le_bytes());
            bytes.extend_from_slice(&s.stage.to_le_bytes());
            bytes.extend_from_slice(&s.offset.to_le_bytes());
            bytes.extend_from_slice(&s.len.to_le_bytes());
            bytes.extend_from_slice(&[0u8; 8]);
            bytes.extend_from_slice(&s.key.input.0);
            bytes.extend_from_slice(&s.key.params.0);
            bytes.extend_from_slice(&s.checksum.0);
        }
        for (s, section) in entries.iter().zip(&self.sections) {
            bytes.resize(s.offset as usize, 0);
            bytes.extend_from_slice(&section.payload);
        }
        debug_assert_eq!(bytes.len() as u64, end);
        bytes
    }

    /// Writes the file atomically; `Synced` also waits for the disk (user outputs), `Unsynced`
    /// does not (cache artifacts, whose checksums catch what a crash could damage).
    pub fn write(
        &self,
        path: &Path,
        durability: morphoseg_io::Durability,
    ) -> Result<(), ArtifactFileError> {
        morphoseg_io::write_file_atomically(path, &self.encode(), durability).map_err(|e| {
            ArtifactFileError {
                path: path.to_path_buf(),
                kind: ArtifactError::Io(e.to_string()),
            }
        })
    }
}

/// Encodes one value as a one-section artifact.
pub fn encode<A: Artifact>(value: &A, key: CacheKey) -> Result<Vec<u8>, ArtifactError> {
    let mut bundle = Bundle::new();
    bundle.add(value, key)?;
    Ok(bundle.encode())
}

/// Parses and checks the fixed header and the section table; reads no payload. `bytes` may be
/// just the start of the file (at least the header and table).
pub fn decode_header(bytes: &[u8]) -> Result<ArtifactHeader, ArtifactError> {
    if bytes.len() < MAGIC.len() || bytes[..8] != MAGIC {
        return Err(ArtifactError::NotAnArtifact);
    }
    let truncated = |expected: usize| ArtifactError::Truncated {
        expected: expected as u64,
        found: bytes.len() as u64,
    };
    if bytes.len() < HEADER_LEN {
        return Err(truncated(HEADER_LEN));
    }
    let u32_at = |o: usize| u32::from_le_bytes(std::array::from_fn(|i| bytes[o + i]));
    let u64_at = |o: usize| u64::from_le_bytes(std::array::from_fn(|i| bytes[o + i]));
    let digest_at = |o: usize| Digest(std::array::from_fn(|i| bytes[o + i]));
    let format_version = u32_at(8);
    if format_version != FORMAT_VERSION {
        return Err(ArtifactError::VersionMismatch {
            found: format_version,
            expected: FORMAT_VERSION,
        });
    }
    let count = u32_at(12) as usize;
    if count == 0 || count > MAX_SECTIONS {
        return Err(ArtifactError::BadTable(format!(
            "{count} sections (1 to {MAX_SECTIONS} expected)"
        )));
    }
    let table = table_end(count) as usize;
    if bytes.len() < table {
        return Err(truncated(table));
    }
    let producer_field = &bytes[16..48];
    let producer_len = producer_field.iter().position(|&b| b == 0).unwrap_or(32);
    let mut sections: Vec<SectionHeader> = Vec::with_capacity(count);
    let mut next_free = table as u64;
    for i in 0..count {
        let o = HEADER_LEN + i * SECTION_ENTRY_LEN;
        let raw_kind = u32_at(o);
        let kind = ArtifactKind::from_u32(raw_kind).ok_or_else(|| {
            match RETIRED_KINDS.iter().find(|r| r.0 == raw_kind) {
                Some(&(kind, held)) => ArtifactError::RetiredKind { kind, held },
                None => ArtifactError::BadTable(format!("unknown section kind {raw_kind}")),
            }
        })?;
        let stage = u32_at(o + 4);
        if sections.iter().any(|s| (s.kind, s.stage) == (kind, stage)) {
            return Err(ArtifactError::BadTable(format!(
                "two {} sections of stage {stage}",
                kind.name()
            )));
        }
        let (offset, len) = (u64_at(o + 8), u64_at(o + 16));
        if offset < next_free || offset.checked_add(len).is_none() {
            return Err(ArtifactError::BadTable(format!(
                "{} section at {offset} overlaps what precedes it",
                kind.name()
            )));
        }
        next_free = offset + len;
        sections.push(SectionHeader {
            kind,
            stage,
            key: CacheKey {
                input: digest_at(o + 32),
                params: digest_at(o + 64),
            },
            offset,
            len,
            checksum: digest_at(o + 96),
        });
    }
    Ok(ArtifactHeader {
        format_version,
        producer: String::from_utf8_lossy(&producer_field[..producer_len]).into_owned(),
        sections,
    })
}

/// Checks that a file of `len` bytes is exactly as long as `header` says.
fn check_length(header: &ArtifactHeader, len: u64) -> Result<(), ArtifactError> {
    let expected = header.end();
    match len.cmp(&expected) {
        std::cmp::Ordering::Less => Err(ArtifactError::Truncated {
            expected,
            found: len,
        }),
        std::cmp::Ordering::Greater => Err(ArtifactError::TrailingBytes {
            expected,
            found: len,
        }),
        std::cmp::Ordering::Equal => Ok(()),
    }
}

/// Which section a read asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Wanted {
    /// The first of its kind.
    Kind(ArtifactKind),
    /// The one this stage wrote, which must be of this kind.
    Stage(ArtifactKind, u32),
}

/// The section asked for, or the error naming what the file holds instead.
fn find_section(header: &ArtifactHeader, wanted: Wanted) -> Result<SectionHeader, ArtifactError> {
    let (kind, found) = match wanted {
        Wanted::Kind(kind) => (kind, header.section(kind)),
        Wanted::Stage(kind, stage) => (kind, header.section_of_stage(stage)),
    };
    match found {
        Some(section) if section.kind == kind => Ok(*section),
        _ => Err(ArtifactError::MissingSection {
            found: describe_kinds(&header.kinds()),
            expected: kind,
        }),
    }
}

/// "a mesh and a dual graph".
#[must_use]
pub fn describe_kinds(kinds: &[ArtifactKind]) -> String {
    let names: Vec<&str> = kinds.iter().map(|k| k.name()).collect();
    match names.as_slice() {
        [] => "nothing".into(),
        [one] => format!("a {one}"),
        [init @ .., last] => format!("a {} and a {last}", init.join(", a ")),
    }
}

/// Checks the checksum of one payload and decodes it (no `validate`).
fn decode_payload<T: Payload>(section: &SectionHeader, payload: &[u8]) -> Result<T, ArtifactError> {
    if Digest::of_bytes(payload) != section.checksum {
        return Err(ArtifactError::ChecksumMismatch { kind: section.kind });
    }
    wincode::config::deserialize_exact(payload, Codec::new())
        .map_err(|e| ArtifactError::Decode(e.to_string()))
}

/// [`decode_payload`], then `validate`.
fn decode_artifact<A: Artifact>(
    section: &SectionHeader,
    payload: &[u8],
) -> Result<A, ArtifactError> {
    let value: A = decode_payload(section, payload)?;
    value.validate()?;
    Ok(value)
}

/// Decodes the section of type `A` from a whole file's bytes: header, length, checksum,
/// payload, then `validate`.
pub fn decode<A: Artifact>(bytes: &[u8]) -> Result<(SectionHeader, A), ArtifactError> {
    let header = decode_header(bytes)?;
    check_length(&header, bytes.len() as u64)?;
    let section = find_section(&header, Wanted::Kind(A::KIND))?;
    let payload = &bytes[section.offset as usize..(section.offset + section.len) as usize];
    Ok((section, decode_artifact(&section, payload)?))
}

/// Writes a one-section artifact file atomically and durably (flushed to disk before the rename).
pub fn write<A: Artifact>(path: &Path, value: &A, key: CacheKey) -> Result<(), ArtifactFileError> {
    let mut bundle = Bundle::new();
    bundle.add(value, key).map_err(|kind| ArtifactFileError {
        path: path.to_path_buf(),
        kind,
    })?;
    bundle.write(path, morphoseg_io::Durability::Synced)
}

/// An open artifact file whose header has been read: sections are read on demand, each by
/// itself (a reader never loads sections it does not ask for).
#[derive(Debug)]
pub struct ArtifactFile {
    path: PathBuf,
    file: std::fs::File,
    /// The header and section table.
    pub header: ArtifactHeader,
}

impl ArtifactFile {
    /// Opens `path` and checks its header, section table and length.
    pub fn open(path: &Path) -> Result<Self, ArtifactFileError> {
        let in_file = |kind| ArtifactFileError {
            path: path.to_path_buf(),
            kind,
        };
        let io = |e: std::io::Error| in_file(ArtifactError::Io(e.to_string()));
        let mut file = std::fs::File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        let mut head = Vec::with_capacity(HEADER_LEN);
        (&mut file)
            .take(HEADER_LEN as u64)
            .read_to_end(&mut head)
            .map_err(io)?;
        if head.len() >= 16 && head[..8] == MAGIC {
            // Read the section table too (its size is bounded by MAX_SECTIONS).
            let count = u32::from_le_bytes(std::array::from_fn(|i| head[12 + i])) as usize;
            if (1..=MAX_SECTIONS).contains(&count) {
                (&mut file)
                    .take((SECTION_ENTRY_LEN * count) as u64)
                    .read_to_end(&mut head)
                    .map_err(io)?;
            }
        }
        let header = decode_header(&head).map_err(in_file)?;
        check_length(&header, len).map_err(in_file)?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            header,
        })
    }

    /// Reads, checks, decodes and validates the (first) section of type `A`.
    pub fn read<A: Artifact>(&mut self) -> Result<(SectionHeader, A), ArtifactFileError> {
        let (section, payload) = self.payload_bytes(Wanted::Kind(A::KIND))?;
        decode_artifact(&section, &payload)
            .map(|value| (section, value))
            .map_err(|kind| self.error(kind))
    }

    /// Reads, checks, decodes and validates the section stage `stage` wrote, which must be of
    /// type `A`.
    pub fn read_of_stage<A: Artifact>(
        &mut self,
        stage: u32,
    ) -> Result<(SectionHeader, A), ArtifactFileError> {
        let (section, payload) = self.payload_bytes(Wanted::Stage(A::KIND, stage))?;
        decode_artifact(&section, &payload)
            .map(|value| (section, value))
            .map_err(|kind| self.error(kind))
    }

    /// Reads, checks and decodes the (first) section of `kind` as a `T`, which the caller
    /// validates.
    pub fn read_payload<T: Payload>(&mut self, kind: ArtifactKind) -> Result<T, ArtifactFileError> {
        let (section, payload) = self.payload_bytes(Wanted::Kind(kind))?;
        decode_payload(&section, &payload).map_err(|kind| self.error(kind))
    }

    fn error(&self, kind: ArtifactError) -> ArtifactFileError {
        ArtifactFileError {
            path: self.path.clone(),
            kind,
        }
    }

    /// The whole payload of the section asked for.
    fn payload_bytes(
        &mut self,
        wanted: Wanted,
    ) -> Result<(SectionHeader, Vec<u8>), ArtifactFileError> {
        let in_file = |kind| ArtifactFileError {
            path: self.path.clone(),
            kind,
        };
        let section = find_section(&self.header, wanted).map_err(in_file)?;
        let mut payload = Vec::new();
        self.file
            .seek(SeekFrom::Start(section.offset))
            .and_then(|_| (&mut self.file).take(section.len).read_to_end(&mut payload))
            .map_err(|e| in_file(ArtifactError::Io(e.to_string())))?;
        if payload.len() as u64 != section.len {
            return Err(in_file(ArtifactError::Truncated {
                expected: section.offset + section.len,
                found: section.offset + payload.len() as u64,
            }));
        }
        Ok((section, payload))
    }

    /// Reads bytes `start..start + len` of the payload of the section of `kind`, unchecked:
    /// the section checksum covers only whole payloads, so whoever reads by range checks what
    /// it reads (the index's region blocks carry their own digests).
    pub fn read_range(
        &mut self,
        kind: ArtifactKind,
        start: u64,
        len: u64,
    ) -> Result<Vec<u8>, ArtifactFileError> {
        let in_file = |kind| ArtifactFileError {
            path: self.path.clone(),
            kind,
        };
        let section = *self.header.section(kind).ok_or_else(|| {
            in_file(ArtifactError::MissingSection {
                found: describe_kinds(&self.header.kinds()),
                expected: kind,
            })
        })?;
        if start.checked_add(len).is_none_or(|end| end > section.len) {
            return Err(in_file(ArtifactError::BadTable(format!(
                "bytes {start}..{} lie outside the {}-byte {} section",
                start.saturating_add(len),
                section.len,
                kind.name()
            ))));
        }
        let mut bytes = Vec::new();
        self.file
            .seek(SeekFrom::Start(section.offset + start))
            .and_then(|_| (&mut self.file).take(len).read_to_end(&mut bytes))
            .map_err(|e| in_file(ArtifactError::Io(e.to_string())))?;
        if bytes.len() as u64 != len {
            return Err(in_file(ArtifactError::Truncated {
                expected: section.offset + start + len,
                found: section.offset + start + bytes.len() as u64,
            }));
        }
        Ok(bytes)
    }

    /// The file's path.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Reads the section of type `A` of an artifact file (and nothing else of it).
pub fn read<A: Artifact>(path: &Path) -> Result<(SectionHeader, A), ArtifactFileError> {
    ArtifactFile::open(path)?.read()
}

/// Reads only the header and section table of an artifact file (what a cache check needs).
pub fn read_header(path: &Path) -> Result<ArtifactHeader, ArtifactFileError> {
    Ok(ArtifactFile::open(path)?.header)
}

/// True when a file starts with the artifact magic (to tell artifacts from meshes).
#[must_use]
pub fn is_artifact(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}
