//! Stage artifacts: one versioned container for everything a stage writes and the next reads.
//!
//! Layout (all integers little endian), fixed 160-byte header then the payload:
//!
//! | bytes     | field                                                         |
//! |-----------|---------------------------------------------------------------|
//! | 0..8      | magic `MORPHART`                                              |
//! | 8..12     | container format version ([`FORMAT_VERSION`])                 |
//! | 12..16    | artifact kind ([`ArtifactKind`])                              |
//! | 16..48    | producing crate and version, UTF-8, NUL padded                |
//! | 48..80    | BLAKE3 digest of the stage's inputs (the cache key, part 1)   |
//! | 80..112   | BLAKE3 digest of the stage's parameters (the cache key, part 2) |
//! | 112..120  | payload length in bytes                                       |
//! | 120..152  | BLAKE3 checksum of the payload                                |
//! | 152..160  | reserved, zero                                                |
//!
//! The payload is the artifact value in the bincode wire format (fixed-width little-endian
//! integers, `u64` lengths), written and read by `wincode`, which produces bincode-compatible
//! bytes about ten times faster than `bincode` 2.0.1 on large arrays (measured by the
//! `artifact_codec` benchmark). Decoding is bounded twice: by the payload length, which the
//! file must actually contain, and by a preallocation cap for any one sequence.
//!
//! The container is not self-describing: a kind or version mismatch is a typed error, never a
//! best-effort decode. Only the types in this module are serialised; stage crates keep their
//! working structures private.

use std::path::{Path, PathBuf};

use crate::{InvariantError, Mesh};

/// Magic bytes that open every artifact.
pub const MAGIC: [u8; 8] = *b"MORPHART";
/// Version of the container layout and of the payload encodings; bumped on any change.
pub const FORMAT_VERSION: u32 = 1;
/// Size of the fixed header.
pub const HEADER_LEN: usize = 160;
/// Largest single sequence a payload may ask to preallocate (2 GiB): far above any per-mesh
/// array, far below what would take a cluster node down.
pub const PREALLOCATION_LIMIT: usize = 1 << 31;

/// The wincode configuration of every payload: bincode's fixed-int layout with a bounded
/// preallocation.
pub type Codec = wincode::config::Configuration<true, PREALLOCATION_LIMIT>;

/// What an artifact holds. Values are stable: they are written into files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ArtifactKind {
    /// A loaded mesh ([`MeshArtifact`]).
    Mesh = 1,
    /// Per-vertex curvature.
    Curvature = 2,
    /// An edge-weighted graph.
    Graph = 3,
    /// A component tree and its filtering.
    ComponentTree = 4,
    /// Per-face region labels.
    Segmentation = 5,
    /// Per-region descriptors.
    Descriptors = 6,
    /// A component tree with its ranked minima and spanning forest, before any selection
    /// ([`HierarchyArtifact`]).
    Hierarchy = 7,
}

impl ArtifactKind {
    fn from_u32(value: u32) -> Option<Self> {
        Some(match value {
            1 => Self::Mesh,
            2 => Self::Curvature,
            3 => Self::Graph,
            4 => Self::ComponentTree,
            5 => Self::Segmentation,
            6 => Self::Descriptors,
            7 => Self::Hierarchy,
            _ => return None,
        })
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

/// The fixed header of an artifact file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArtifactHeader {
    /// Container format version.
    pub format_version: u32,
    /// What the payload holds.
    pub kind: ArtifactKind,
    /// Crate and version that wrote it, e.g. `morphoseg-core 0.1.0`.
    pub producer: String,
    /// Digest of the inputs of the stage that wrote it.
    pub input_digest: Digest,
    /// Digest of that stage's parameters.
    pub params_digest: Digest,
    /// Payload length in bytes.
    pub payload_len: u64,
    /// BLAKE3 checksum of the payload.
    pub payload_checksum: Digest,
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
    /// Holds another kind of artifact than the caller asked for.
    #[error("artifact holds {found}, expected {expected:?}")]
    WrongKind {
        /// Kind in the file (raw number when unknown).
        found: String,
        /// Kind asked for.
        expected: ArtifactKind,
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
    /// The payload checksum does not match: the file was damaged.
    #[error("corrupt artifact: payload checksum mismatch")]
    ChecksumMismatch,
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

/// A type stored as an artifact.
pub trait Artifact:
    Sized
    + wincode::SchemaWrite<Codec, Src = Self>
    + for<'de> wincode::SchemaRead<'de, Codec, Dst = Self>
{
    /// The kind written into the header.
    const KIND: ArtifactKind;

    /// Checks the invariants of a decoded value before anyone uses it.
    fn validate(&self) -> Result<(), InvariantError>;
}

/// The first artifact: a mesh as loaded, with what is needed to map results back to the file.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct MeshArtifact {
    /// The triangles in file order.
    pub mesh: Mesh,
    /// Triangle → polygon of the source file; empty when every polygon was a triangle.
    pub polygon_of_face: Vec<u32>,
    /// STL corners welded on load.
    pub welded_vertices: u64,
}

impl Artifact for MeshArtifact {
    const KIND: ArtifactKind = ArtifactKind::Mesh;

    fn validate(&self) -> Result<(), InvariantError> {
        self.mesh.validate()?;
        let faces = self.mesh.faces.len();
        if !self.polygon_of_face.is_empty() {
            check_len("polygon_of_face", faces, self.polygon_of_face.len())?;
        }
        Ok(())
    }
}

/// Per-vertex principal curvatures, written by the curvature stage.
///
/// Signed, `kmax[v] ≥ kmin[v]`, positive on convex surfaces with outward faces (unit sphere:
/// both +1), in inverse file units.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct CurvatureField {
    /// #V maximal principal curvature.
    pub kmax: Vec<f64>,
    /// #V minimal principal curvature.
    pub kmin: Vec<f64>,
    /// #V unit direction of `kmax` (zero where undefined).
    pub dir_max: Vec<[f64; 3]>,
    /// #V unit direction of `kmin`, `normal × dir_max` (zero where undefined).
    pub dir_min: Vec<[f64; 3]>,
    /// #V unit vertex normal used by the estimator (zero where undefined).
    pub normals: Vec<[f64; 3]>,
}

impl CurvatureField {
    /// Checks lengths and that every value is finite with `kmax ≥ kmin`.
    pub fn validate(&self) -> Result<(), InvariantError> {
        let n = self.kmax.len();
        for (what, len) in [
            ("kmin", self.kmin.len()),
            ("dir_max", self.dir_max.len()),
            ("dir_min", self.dir_min.len()),
            ("normals", self.normals.len()),
        ] {
            check_len(what, n, len)?;
        }
        for v in 0..n {
            let (hi, lo) = (self.kmax[v], self.kmin[v]);
            if !(hi.is_finite() && lo.is_finite()) || hi < lo {
                return Err(InvariantError::Other(format!(
                    "vertex {v}: curvatures ({hi}, {lo}) must be finite with kmax ≥ kmin"
                )));
            }
        }
        Ok(())
    }
}

/// What the curvature stage writes: the mesh it measured and its curvature field, so that the
/// graph stage needs this one file.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct CurvatureArtifact {
    /// The mesh, as loaded.
    pub mesh: Mesh,
    /// One entry per mesh vertex.
    pub field: CurvatureField,
    /// The estimator and its parameters, for reports (`quadric rings=5`).
    pub method: String,
    /// Triangle → polygon of the source file; empty when every polygon was a triangle.
    pub polygon_of_face: Vec<u32>,
}

impl Artifact for CurvatureArtifact {
    const KIND: ArtifactKind = ArtifactKind::Curvature;

    fn validate(&self) -> Result<(), InvariantError> {
        self.mesh.validate()?;
        check_len(
            "curvature field",
            self.mesh.positions.len(),
            self.field.kmax.len(),
        )?;
        self.field.validate()
    }
}

/// The dual graph of a mesh with its edge weights, written by the graph stage.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct DualGraph {
    /// Vertex `i` is face `i` of the mesh; one edge per mesh edge shared by exactly two faces.
    pub graph: crate::graph::EdgeWeightedGraph,
    /// #E: the mesh edge `[a, b]` (`a < b`) each graph edge crosses.
    pub mesh_edges: Vec<[u32; 2]>,
    /// #V: the area of each face (the weight of each graph vertex for area and volume
    /// attributes).
    pub face_areas: Vec<f64>,
    /// #V: the polygon of the source file each face (triangle) comes from; empty when every
    /// polygon was a triangle. Carried along so labels can be written per input face.
    pub polygon_of_face: Vec<u32>,
}

impl Artifact for DualGraph {
    const KIND: ArtifactKind = ArtifactKind::Graph;

    fn validate(&self) -> Result<(), InvariantError> {
        self.graph.validate()?;
        let faces = self.graph.vertex_count as usize;
        check_len("mesh_edges", self.graph.edges.len(), self.mesh_edges.len())?;
        check_len("face_areas", faces, self.face_areas.len())?;
        if !self.polygon_of_face.is_empty() {
            check_len("polygon_of_face", faces, self.polygon_of_face.len())?;
        }
        if let Some(f) = self
            .face_areas
            .iter()
            .position(|a| !(a.is_finite() && *a >= 0.0))
        {
            return Err(InvariantError::Other(format!(
                "face {f}: area {} must be finite and non-negative",
                self.face_areas[f]
            )));
        }
        Ok(())
    }
}

/// What the component-tree stage writes: the graph, its tree, and the filtered map F′ whose
/// watershed has exactly the kept minima.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct TreeArtifact {
    /// The graph the tree was built on (weights F).
    pub graph: crate::graph::EdgeWeightedGraph,
    /// #V weight of each graph vertex in area and volume attributes (face areas for a mesh).
    pub vertex_areas: Vec<f64>,
    /// The component tree (min-tree) of F.
    pub tree: crate::tree::ComponentTree,
    /// The attribute minima were ranked by (`area`, `depth`, `volume`).
    pub attribute: String,
    /// Minima of F.
    pub minima: u32,
    /// Minima kept by the filter (the regions of the watershed of F′).
    pub kept_minima: u32,
    /// #E filtered map F′: unchanged inside kept branches, raised to the parent's level in
    /// removed branches, +∞ off the minimum spanning forest.
    pub filtered_weights: Vec<f64>,
}

impl Artifact for TreeArtifact {
    const KIND: ArtifactKind = ArtifactKind::ComponentTree;

    fn validate(&self) -> Result<(), InvariantError> {
        self.graph.validate()?;
        self.tree.validate()?;
        let (v, e) = (self.graph.vertex_count as usize, self.graph.edges.len());
        for (what, expected, found) in [
            ("vertex_areas", v, self.vertex_areas.len()),
            ("filtered_weights", e, self.filtered_weights.len()),
            ("tree leaves", v, self.tree.leaf_count as usize),
        ] {
            check_len(what, expected, found)?;
        }
        if self.filtered_weights.iter().any(|w| w.is_nan()) {
            return Err(InvariantError::Other("filtered map has a NaN".into()));
        }
        Ok(())
    }
}

/// The selection-independent half of the tree stage, as the `segment` pipeline caches it: the
/// component tree, its minima ranked by an attribute, and the minimum spanning forest with the
/// tree node of each forest edge — all a new region count needs, without the graph.
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct HierarchyArtifact {
    /// The component tree (min-tree) of the edge map.
    pub tree: crate::tree::ComponentTree,
    /// The attribute the minima are ranked by.
    pub attribute: String,
    /// Every minimum (a tree node), most significant first.
    pub minima: Vec<u32>,
    /// Extinction value of each minimum, same order.
    pub extinction: Vec<f64>,
    /// Connected components of the graph.
    pub components: u32,
    /// Endpoints of the spanning-forest edges, in graph edge-id order.
    pub forest_edges: Vec<[u32; 2]>,
    /// For each forest edge, its tree node.
    pub forest_nodes: Vec<u32>,
    /// Triangle → polygon of the source file (empty when all were triangles).
    pub polygon_of_face: Vec<u32>,
}

impl Artifact for HierarchyArtifact {
    const KIND: ArtifactKind = ArtifactKind::Hierarchy;

    fn validate(&self) -> Result<(), InvariantError> {
        self.tree.validate()?;
        let nodes = self.tree.len();
        let leaves = self.tree.leaf_count;
        for (what, expected, found) in [
            ("extinction", self.minima.len(), self.extinction.len()),
            (
                "forest_nodes",
                self.forest_edges.len(),
                self.forest_nodes.len(),
            ),
        ] {
            check_len(what, expected, found)?;
        }
        if self
            .minima
            .iter()
            .chain(&self.forest_nodes)
            .any(|&n| n as usize >= nodes)
            || self.forest_edges.iter().flatten().any(|&v| v >= leaves)
        {
            return Err(InvariantError::Other(
                "hierarchy refers to a node or vertex that does not exist".into(),
            ));
        }
        Ok(())
    }
}

/// What the watershed stage writes: one region per vertex of the graph (face of the mesh).
#[derive(Clone, Debug, Default, PartialEq, wincode::SchemaWrite, wincode::SchemaRead)]
pub struct SegmentationArtifact {
    /// The regions.
    pub segmentation: crate::tree::Segmentation,
    /// Minima of the map the watershed was computed on (before any filtering, when known).
    pub minima_before_filtering: u32,
    /// Triangle → polygon of the source file (empty when all were triangles).
    pub polygon_of_face: Vec<u32>,
}

impl Artifact for SegmentationArtifact {
    const KIND: ArtifactKind = ArtifactKind::Segmentation;

    fn validate(&self) -> Result<(), InvariantError> {
        self.segmentation.validate()
    }
}

/// `Ok` when `found == expected`, else the length mismatch of `what`.
fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), InvariantError> {
    if expected == found {
        Ok(())
    } else {
        Err(InvariantError::LengthMismatch {
            what,
            expected,
            found,
        })
    }
}

fn producer() -> [u8; 32] {
    let text = concat!("morphoseg-core ", env!("CARGO_PKG_VERSION"));
    let mut field = [0u8; 32];
    let len = text.len().min(32);
    field[..len].copy_from_slice(&text.as_bytes()[..len]);
    field
}

/// Encodes an artifact with its header.
pub fn encode<A: Artifact>(
    value: &A,
    input_digest: Digest,
    params_digest: Digest,
) -> Result<Vec<u8>, ArtifactError> {
    debug_assert!(value.validate().is_ok());
    let payload_len = wincode::config::serialized_size(value, Codec::new())
        .map_err(|e| ArtifactError::Encode(e.to_string()))?;
    let mut bytes = Vec::with_capacity(HEADER_LEN + payload_len as usize);
    bytes.extend_from_slice(&MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(A::KIND as u32).to_le_bytes());
    bytes.extend_from_slice(&producer());
    bytes.extend_from_slice(&input_digest.0);
    bytes.extend_from_slice(&params_digest.0);
    bytes.extend_from_slice(&payload_len.to_le_bytes());
    bytes.extend_from_slice(&[0u8; 32]); // checksum, filled below
    bytes.extend_from_slice(&[0u8; 8]);
    debug_assert_eq!(bytes.len(), HEADER_LEN);
    wincode::config::serialize_into(&mut bytes, value, Codec::new())
        .map_err(|e| ArtifactError::Encode(e.to_string()))?;
    let checksum = Digest::of_bytes(&bytes[HEADER_LEN..]);
    bytes[120..152].copy_from_slice(&checksum.0);
    Ok(bytes)
}

/// Parses and checks the fixed header (magic, version, known kind); does not read the payload.
pub fn decode_header(bytes: &[u8]) -> Result<ArtifactHeader, ArtifactError> {
    if bytes.len() < MAGIC.len() || bytes[..8] != MAGIC {
        return Err(ArtifactError::NotAnArtifact);
    }
    if bytes.len() < HEADER_LEN {
        return Err(ArtifactError::Truncated {
            expected: HEADER_LEN as u64,
            found: bytes.len() as u64,
        });
    }
    let u32_at =
        |o: usize| u32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let digest_at = |o: usize| Digest(std::array::from_fn(|i| bytes[o + i]));
    let format_version = u32_at(8);
    if format_version != FORMAT_VERSION {
        return Err(ArtifactError::VersionMismatch {
            found: format_version,
            expected: FORMAT_VERSION,
        });
    }
    let raw_kind = u32_at(12);
    let kind = ArtifactKind::from_u32(raw_kind)
        .ok_or_else(|| ArtifactError::Decode(format!("unknown artifact kind {raw_kind}")))?;
    let producer_field = &bytes[16..48];
    let producer_len = producer_field.iter().position(|&b| b == 0).unwrap_or(32);
    Ok(ArtifactHeader {
        format_version,
        kind,
        producer: String::from_utf8_lossy(&producer_field[..producer_len]).into_owned(),
        input_digest: digest_at(48),
        params_digest: digest_at(80),
        payload_len: u64::from_le_bytes(std::array::from_fn(|i| bytes[112 + i])),
        payload_checksum: digest_at(120),
    })
}

/// Decodes an artifact of type `A`: header, length, checksum, payload, then `validate`.
pub fn decode<A: Artifact>(bytes: &[u8]) -> Result<(ArtifactHeader, A), ArtifactError> {
    let header = decode_header(bytes)?;
    if header.kind != A::KIND {
        return Err(ArtifactError::WrongKind {
            found: format!("{:?}", header.kind),
            expected: A::KIND,
        });
    }
    let expected = (HEADER_LEN as u64).saturating_add(header.payload_len);
    if (bytes.len() as u64) < expected {
        return Err(ArtifactError::Truncated {
            expected,
            found: bytes.len() as u64,
        });
    }
    if (bytes.len() as u64) > expected {
        return Err(ArtifactError::TrailingBytes {
            expected,
            found: bytes.len() as u64,
        });
    }
    let payload = &bytes[HEADER_LEN..expected as usize];
    if Digest::of_bytes(payload) != header.payload_checksum {
        return Err(ArtifactError::ChecksumMismatch);
    }
    let value: A = wincode::config::deserialize_exact(payload, Codec::new())
        .map_err(|e| ArtifactError::Decode(e.to_string()))?;
    value.validate()?;
    Ok((header, value))
}

/// Writes an artifact file atomically and durably (flushed to disk before the rename).
pub fn write<A: Artifact>(
    path: &Path,
    value: &A,
    input_digest: Digest,
    params_digest: Digest,
) -> Result<(), ArtifactFileError> {
    write_with(
        path,
        value,
        input_digest,
        params_digest,
        crate::io::Durability::Synced,
    )
}

/// Writes a cache artifact atomically but without waiting for the disk: a crash may lose it,
/// and the next run then finds it missing or failing its checksum and recomputes it. Several
/// times faster than [`write`] for the 10⁸-byte artifacts of a large mesh.
pub fn write_cache<A: Artifact>(
    path: &Path,
    value: &A,
    input_digest: Digest,
    params_digest: Digest,
) -> Result<(), ArtifactFileError> {
    write_with(
        path,
        value,
        input_digest,
        params_digest,
        crate::io::Durability::Unsynced,
    )
}

fn write_with<A: Artifact>(
    path: &Path,
    value: &A,
    input_digest: Digest,
    params_digest: Digest,
    durability: crate::io::Durability,
) -> Result<(), ArtifactFileError> {
    let in_file = |kind| ArtifactFileError {
        path: path.to_path_buf(),
        kind,
    };
    let bytes = encode(value, input_digest, params_digest).map_err(in_file)?;
    crate::io::write_file_atomically(path, &bytes, durability)
        .map_err(|e| in_file(ArtifactError::Io(e.to_string())))
}

/// Reads an artifact file of type `A`.
pub fn read<A: Artifact>(path: &Path) -> Result<(ArtifactHeader, A), ArtifactFileError> {
    let in_file = |kind| ArtifactFileError {
        path: path.to_path_buf(),
        kind,
    };
    let bytes = std::fs::read(path).map_err(|e| in_file(ArtifactError::Io(e.to_string())))?;
    decode(&bytes).map_err(in_file)
}

/// Reads only the header of an artifact file (what a cache check needs).
pub fn read_header(path: &Path) -> Result<ArtifactHeader, ArtifactFileError> {
    use std::io::Read;
    let in_file = |kind| ArtifactFileError {
        path: path.to_path_buf(),
        kind,
    };
    let mut head = Vec::with_capacity(HEADER_LEN);
    std::fs::File::open(path)
        .and_then(|f| f.take(HEADER_LEN as u64).read_to_end(&mut head))
        .map_err(|e| in_file(ArtifactError::Io(e.to_string())))?;
    decode_header(&head).map_err(in_file)
}

/// True when a file starts with the artifact magic (to tell artifacts from meshes).
#[must_use]
pub fn is_artifact(bytes: &[u8]) -> bool {
    bytes.starts_with(&MAGIC)
}
