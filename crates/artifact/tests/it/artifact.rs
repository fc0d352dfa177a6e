//! The artifact container: round trips of one and several sections, reading one section alone,
//! and a typed error for every way a file can be wrong.

use morphoseg_artifact::{
    Artifact, ArtifactError, ArtifactFile, ArtifactKind, Bundle, CacheKey, Digest, HEADER_LEN,
    MeshArtifact, SECTION_ENTRY_LEN, SegmentationArtifact,
};

use morphoseg_mesh::InvariantError;
use morphoseg_mesh::graph::DualGraph;
use morphoseg_mesh::provenance::{FaceProvenance, VertexOrder};
use morphoseg_mesh::tree::Segmentation;
use morphoseg_test_support::shapes;

fn sample() -> MeshArtifact {
    let mesh = shapes::icosphere(2);
    MeshArtifact {
        provenance: FaceProvenance::identity(mesh.faces.len()),
        welded_vertices: 7,
        vertex_order: VertexOrder::default(),
        mesh,
    }
}

fn key(name: &str) -> CacheKey {
    CacheKey::of_source(name.as_bytes(), "params")
}

fn encoded() -> Vec<u8> {
    morphoseg_artifact::encode(&sample(), key("input")).unwrap()
}

/// Where the one section's payload starts in [`encoded`].
const PAYLOAD: usize = HEADER_LEN + SECTION_ENTRY_LEN;

/// Rewrites the first section's checksum after a deliberate edit, so that the edit itself is
/// detected.
fn reseal(bytes: &mut [u8]) {
    let checksum = Digest::of_bytes(&bytes[PAYLOAD..]);
    bytes[HEADER_LEN + 96..HEADER_LEN + 128].copy_from_slice(&checksum.0);
}

#[test]
fn round_trip_keeps_value_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mesh.art");
    morphoseg_artifact::write(&path, &sample(), key("input")).unwrap();
    let (section, value) = morphoseg_artifact::read::<MeshArtifact>(&path).unwrap();
    assert_eq!(value, sample());
    assert_eq!(section.kind, ArtifactKind::Mesh);
    assert_eq!(section.key, key("input"));
    let header = morphoseg_artifact::read_header(&path).unwrap();
    assert!(header.producer.starts_with("morphoseg-core "));
    assert_eq!(header.sections, vec![section]);
    // Same value, same bytes.
    assert_eq!(std::fs::read(&path).unwrap(), encoded());
}

#[test]
fn a_bundle_holds_several_sections_read_one_at_a_time() {
    let segmentation = SegmentationArtifact {
        segmentation: Segmentation::from_labels(&vec![3; sample().mesh.faces.len()]),
        minima_before_filtering: 4,
    };
    let mut bundle = Bundle::new();
    bundle.add(&sample(), key("mesh")).unwrap();
    bundle.add(&segmentation, key("seg")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("both.art");
    bundle
        .write(&path, morphoseg_io::Durability::Unsynced)
        .unwrap();
    let mut file = ArtifactFile::open(&path).unwrap();
    assert_eq!(
        file.header.kinds(),
        vec![ArtifactKind::Mesh, ArtifactKind::Segmentation]
    );
    let (section, read) = file.read::<SegmentationArtifact>().unwrap();
    assert_eq!((section.key, read), (key("seg"), segmentation));
    assert_eq!(file.read::<MeshArtifact>().unwrap().1, sample());
    // Payloads start 8-byte aligned.
    assert!(file.header.sections.iter().all(|s| s.offset % 8 == 0));
    // A kind the file lacks names what it holds.
    let missing = file.read::<DualGraph>().unwrap_err();
    assert!(
        missing
            .to_string()
            .contains("holds a mesh and a segmentation, not dual graph"),
        "{missing}"
    );
    // Damage in one section leaves the other readable.
    let mut bytes = std::fs::read(&path).unwrap();
    let last = bytes.len() - 1;
    bytes[last] ^= 1;
    assert_eq!(
        morphoseg_artifact::decode::<SegmentationArtifact>(&bytes).unwrap_err(),
        ArtifactError::ChecksumMismatch {
            kind: ArtifactKind::Segmentation
        }
    );
    assert_eq!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes)
            .unwrap()
            .1,
        sample()
    );
}

/// The payload bytes are exactly what bincode 2.0.1 writes with its legacy (fixed-int)
/// configuration for the same fields.
#[test]
fn payload_is_byte_identical_to_bincode() {
    #[derive(bincode::Encode)]
    struct Same {
        positions: Vec<[f64; 3]>,
        faces: Vec<[u32; 3]>,
        input_faces: u32,
        input_of_face: Vec<u32>,
        face_of_input: Vec<u32>,
        welded_vertices: u64,
        in_mesh: Vec<u32>,
    }
    let s = sample();
    let same = Same {
        positions: s.mesh.positions.clone(),
        faces: s.mesh.faces.clone(),
        input_faces: s.provenance.input_faces,
        input_of_face: s.provenance.input_of_face.clone(),
        face_of_input: s.provenance.face_of_input.clone(),
        welded_vertices: s.welded_vertices,
        in_mesh: s.vertex_order.in_mesh.clone(),
    };
    let reference = bincode::encode_to_vec(&same, bincode::config::legacy()).unwrap();
    assert_eq!(&encoded()[PAYLOAD..], &reference[..]);
}

#[test]
fn bumped_format_version_is_a_version_mismatch() {
    let mut bytes = encoded();
    bytes[8..12].copy_from_slice(&2u32.to_le_bytes());
    assert_eq!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes).unwrap_err(),
        ArtifactError::VersionMismatch {
            found: 2,
            expected: morphoseg_artifact::FORMAT_VERSION
        }
    );
}

#[test]
fn wrong_kind_bad_magic_and_bad_tables() {
    let mut bytes = encoded();
    bytes[HEADER_LEN..HEADER_LEN + 4].copy_from_slice(&(ArtifactKind::Graph as u32).to_le_bytes());
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::MissingSection { .. })
    ));
    bytes[HEADER_LEN..HEADER_LEN + 4].copy_from_slice(&99u32.to_le_bytes());
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::BadTable(_))
    ));
    assert_eq!(
        morphoseg_artifact::decode::<MeshArtifact>(b"ply\nformat").unwrap_err(),
        ArtifactError::NotAnArtifact
    );
    assert_eq!(
        morphoseg_artifact::decode::<MeshArtifact>(b"").unwrap_err(),
        ArtifactError::NotAnArtifact
    );
    for count in [0u32, 65, u32::MAX] {
        let mut bytes = encoded();
        bytes[12..16].copy_from_slice(&count.to_le_bytes());
        assert!(
            matches!(
                morphoseg_artifact::decode::<MeshArtifact>(&bytes),
                Err(ArtifactError::BadTable(_))
            ),
            "{count}"
        );
    }
    // A payload offset inside the section table.
    let mut bytes = encoded();
    bytes[HEADER_LEN + 8..HEADER_LEN + 16].copy_from_slice(&16u64.to_le_bytes());
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::BadTable(_))
    ));
    // A length that overflows.
    let mut bytes = encoded();
    bytes[HEADER_LEN + 16..HEADER_LEN + 24].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::BadTable(_))
    ));
}

#[test]
fn truncation_and_corruption_are_detected() {
    let bytes = encoded();
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes[..bytes.len() - 1]),
        Err(ArtifactError::Truncated { .. })
    ));
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes[..100]),
        Err(ArtifactError::Truncated { .. })
    ));
    let mut appended = bytes.clone();
    appended.extend_from_slice(b"junk");
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&appended),
        Err(ArtifactError::TrailingBytes { .. })
    ));
    let mut flipped = bytes.clone();
    let last = flipped.len() - 20;
    flipped[last] ^= 0x40;
    assert_eq!(
        morphoseg_artifact::decode::<MeshArtifact>(&flipped).unwrap_err(),
        ArtifactError::ChecksumMismatch {
            kind: ArtifactKind::Mesh
        }
    );
}

#[test]
fn hostile_length_prefix_is_refused_without_allocating() {
    // A sealed payload whose first vector claims 2^40 elements.
    let mut bytes = encoded();
    bytes[PAYLOAD..PAYLOAD + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    reseal(&mut bytes);
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::Decode(_))
    ));
}

#[test]
fn decoded_values_are_validated() {
    let mut bytes = encoded();
    let vertices = sample().mesh.positions.len();
    let first_index = PAYLOAD + 8 + 24 * vertices + 8;
    bytes[first_index..first_index + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    reseal(&mut bytes);
    assert!(matches!(
        morphoseg_artifact::decode::<MeshArtifact>(&bytes),
        Err(ArtifactError::Invalid(
            InvariantError::FaceIndexOutOfRange { face: 0, .. }
        ))
    ));
}

#[test]
fn a_short_face_provenance_is_invalid() {
    // Issue 9/12: a provenance that does not cover every face is caught on load.
    let mut art = sample();
    art.provenance = FaceProvenance::fan_split(vec![0, 0, 1], 2, 3);
    assert!(art.validate().is_err());
    art.provenance = FaceProvenance::identity(art.mesh.faces.len() - 1);
    assert!(art.validate().is_err());
}

#[test]
fn file_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("junk.art");
    std::fs::write(&path, b"MORPHART-too-short").unwrap();
    let error = morphoseg_artifact::read::<MeshArtifact>(&path).unwrap_err();
    assert!(error.to_string().contains("junk.art"), "{error}");
    assert!(matches!(error.kind, ArtifactError::Truncated { .. }));
}

#[test]
fn dual_graph_lengths_are_validated() {
    use morphoseg_mesh::graph::EdgeWeightedGraph;
    let graph = EdgeWeightedGraph::from_edges(2, vec![[0, 1]], vec![0.5]).unwrap();
    let good = DualGraph {
        graph,
        mesh_edges: vec![[3, 4]],
        face_areas: vec![1.0, 2.0],
    };
    good.validate().unwrap();
    for bad in [
        DualGraph {
            face_areas: vec![1.0],
            ..good.clone()
        },
        DualGraph {
            mesh_edges: Vec::new(),
            ..good.clone()
        },
        DualGraph {
            mesh_edges: vec![[4, 3]],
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

#[test]
fn the_load_renumbers_a_scattered_mesh_and_keeps_the_way_back() {
    let mesh = shapes::benchmark_icosphere(6);
    let loaded = MeshArtifact {
        provenance: FaceProvenance::identity(mesh.faces.len()),
        welded_vertices: 0,
        vertex_order: VertexOrder::default(),
        mesh,
    };
    assert!(loaded.is_worth_renumbering());
    let renumbered = loaded.clone().renumbered_for_locality();
    assert_eq!(renumbered.provenance, loaded.provenance, "the faces stay");
    assert_ne!(renumbered.mesh, loaded.mesh);
    assert_eq!(*renumbered.in_file_order(), loaded.mesh);
    assert_eq!(*renumbered.with_file_order(), loaded);
    assert!(!renumbered.is_worth_renumbering(), "once");
    assert_eq!(renumbered.clone().renumbered_for_locality(), renumbered);
    assert!(!sample().is_worth_renumbering(), "small meshes stay");
    assert_eq!(sample().renumbered_for_locality(), sample());
    // The map is stored with the mesh and checked when read back.
    let bytes = morphoseg_artifact::encode(&renumbered, key("load")).unwrap();
    let (_, decoded) = morphoseg_artifact::decode::<MeshArtifact>(&bytes).unwrap();
    assert_eq!(decoded, renumbered);
    let mut broken = renumbered.clone();
    broken.vertex_order.in_mesh[0] = broken.vertex_order.in_mesh[1];
    assert!(broken.validate().is_err());
}

#[test]
fn a_mesh_section_of_an_older_build_is_named_as_such() {
    let mut bytes = encoded();
    bytes[HEADER_LEN..HEADER_LEN + 4].copy_from_slice(&1u32.to_le_bytes());
    let error = morphoseg_artifact::decode::<MeshArtifact>(&bytes).unwrap_err();
    assert_eq!(
        error,
        ArtifactError::RetiredKind {
            kind: 1,
            held: "a mesh without its vertex order"
        }
    );
    assert_eq!(
        error.to_string(),
        "artifact from an older build: section kind 1 (a mesh without its vertex order); \
         re-run the stage that wrote it"
    );
}
