//! The artifact container: round trip, and a typed error for every way a file can be wrong.

use morphoseg_core::artifact::{
    self, ArtifactError, ArtifactKind, Digest, HEADER_LEN, MeshArtifact,
};
use morphoseg_core::{InvariantError, shapes};

fn sample() -> MeshArtifact {
    let mesh = shapes::icosphere(2);
    MeshArtifact {
        polygon_of_face: vec![],
        welded_vertices: 7,
        mesh,
    }
}

fn encoded() -> Vec<u8> {
    artifact::encode(
        &sample(),
        Digest::of_bytes(b"input"),
        Digest::of_bytes(b"params"),
    )
    .unwrap()
}

/// Rewrites the payload checksum after a deliberate edit, so that the edit itself is detected.
fn reseal(bytes: &mut [u8]) {
    let checksum = Digest::of_bytes(&bytes[HEADER_LEN..]);
    bytes[120..152].copy_from_slice(&checksum.0);
}

#[test]
fn round_trip_keeps_value_and_digests() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mesh.art");
    artifact::write(
        &path,
        &sample(),
        Digest::of_bytes(b"input"),
        Digest::of_bytes(b"params"),
    )
    .unwrap();
    let (header, value) = artifact::read::<MeshArtifact>(&path).unwrap();
    assert_eq!(value, sample());
    assert_eq!(header.kind, ArtifactKind::Mesh);
    assert_eq!(header.input_digest, Digest::of_bytes(b"input"));
    assert_eq!(header.params_digest, Digest::of_bytes(b"params"));
    assert!(header.producer.starts_with("morphoseg-core "));
    assert_eq!(artifact::read_header(&path).unwrap(), header);
    // Same value, same bytes.
    assert_eq!(std::fs::read(&path).unwrap(), encoded());
}

/// The payload bytes are exactly what bincode 2.0.1 writes with its legacy (fixed-int)
/// configuration for the same fields.
#[test]
fn payload_is_byte_identical_to_bincode() {
    #[derive(bincode::Encode)]
    struct Same {
        positions: Vec<[f64; 3]>,
        faces: Vec<[u32; 3]>,
        polygon_of_face: Vec<u32>,
        welded_vertices: u64,
    }
    let s = sample();
    let same = Same {
        positions: s.mesh.positions.clone(),
        faces: s.mesh.faces.clone(),
        polygon_of_face: s.polygon_of_face.clone(),
        welded_vertices: s.welded_vertices,
    };
    let reference = bincode::encode_to_vec(&same, bincode::config::legacy()).unwrap();
    assert_eq!(&encoded()[HEADER_LEN..], &reference[..]);
}

#[test]
fn payload_is_bincode_layout() {
    // Fixed-int bincode: u64 length prefix, then the little-endian f64 coordinates.
    let bytes = encoded();
    let n = u64::from_le_bytes(bytes[HEADER_LEN..HEADER_LEN + 8].try_into().unwrap());
    assert_eq!(n as usize, sample().mesh.positions.len());
    let x0 = f64::from_le_bytes(bytes[HEADER_LEN + 8..HEADER_LEN + 16].try_into().unwrap());
    assert_eq!(x0, sample().mesh.positions[0][0]);
}

#[test]
fn bumped_format_version_is_a_version_mismatch() {
    let mut bytes = encoded();
    bytes[8..12].copy_from_slice(&2u32.to_le_bytes());
    assert_eq!(
        artifact::decode::<MeshArtifact>(&bytes).unwrap_err(),
        ArtifactError::VersionMismatch {
            found: 2,
            expected: 1
        }
    );
}

#[test]
fn wrong_kind_and_bad_magic() {
    let mut bytes = encoded();
    bytes[12..16].copy_from_slice(&(ArtifactKind::Graph as u32).to_le_bytes());
    assert!(matches!(
        artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::WrongKind { .. })
    ));
    assert_eq!(
        artifact::decode::<MeshArtifact>(b"ply\nformat").unwrap_err(),
        ArtifactError::NotAnArtifact
    );
    assert_eq!(
        artifact::decode::<MeshArtifact>(b"").unwrap_err(),
        ArtifactError::NotAnArtifact
    );
}

#[test]
fn truncation_and_corruption_are_detected() {
    let bytes = encoded();
    assert!(matches!(
        artifact::decode::<MeshArtifact>(&bytes[..bytes.len() - 1]),
        Err(ArtifactError::Truncated { .. })
    ));
    assert!(matches!(
        artifact::decode::<MeshArtifact>(&bytes[..100]),
        Err(ArtifactError::Truncated { .. })
    ));
    let mut appended = bytes.clone();
    appended.extend_from_slice(b"junk");
    assert!(matches!(
        artifact::decode::<MeshArtifact>(&appended),
        Err(ArtifactError::TrailingBytes { .. })
    ));
    let mut flipped = bytes.clone();
    let last = flipped.len() - 20;
    flipped[last] ^= 0x40;
    assert_eq!(
        artifact::decode::<MeshArtifact>(&flipped).unwrap_err(),
        ArtifactError::ChecksumMismatch
    );
}

#[test]
fn hostile_length_prefix_is_refused_without_allocating() {
    // A sealed payload whose first vector claims 2^40 elements.
    let mut bytes = encoded();
    bytes[HEADER_LEN..HEADER_LEN + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    reseal(&mut bytes);
    assert!(matches!(
        artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::Decode(_))
    ));
}

#[test]
fn decoded_values_are_validated() {
    let mut bytes = encoded();
    let vertices = sample().mesh.positions.len();
    let first_index = HEADER_LEN + 8 + 24 * vertices + 8;
    bytes[first_index..first_index + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    reseal(&mut bytes);
    assert!(matches!(
        artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::Invalid(
            InvariantError::FaceIndexOutOfRange { face: 0, .. }
        ))
    ));
}

#[test]
fn file_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("junk.art");
    std::fs::write(&path, b"MORPHART-too-short").unwrap();
    let error = artifact::read::<MeshArtifact>(&path).unwrap_err();
    assert!(error.to_string().contains("junk.art"), "{error}");
    assert!(matches!(error.kind, ArtifactError::Truncated { .. }));
}

#[test]
fn dual_graph_lengths_are_validated() {
    use morphoseg_core::artifact::{Artifact, DualGraph};
    use morphoseg_core::graph::EdgeWeightedGraph;
    let graph = EdgeWeightedGraph::from_edges(2, vec![[0, 1]], vec![0.5]).unwrap();
    let good = DualGraph {
        graph,
        mesh_edges: vec![[3, 4]],
        face_areas: vec![1.0, 2.0],
        polygon_of_face: vec![0, 0],
    };
    good.validate().unwrap();
    for bad in [
        DualGraph {
            polygon_of_face: vec![0],
            ..good.clone()
        },
        DualGraph {
            face_areas: vec![1.0],
            ..good.clone()
        },
        DualGraph {
            mesh_edges: Vec::new(),
            ..good.clone()
        },
        DualGraph {
            face_areas: vec![1.0, f64::NAN],
            ..good.clone()
        },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
}
