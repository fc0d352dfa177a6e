//! Encode/decode time of the artifact payload codec on a 1.31M-face mesh (655,362 vertices):
//! wincode (what `core::artifact` uses) against bincode 2.0.1 with the same wire layout, and
//! the whole container (checksum included).
//!
//! `cargo bench -p morphoseg-core --bench artifact_codec`.

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use std::sync::OnceLock;

use divan::counter::BytesCount;
use morphoseg_artifact::{CacheKey, Codec, MeshArtifact};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::provenance::{FaceProvenance, VertexOrder};
use morphoseg_test_support::shapes;

fn main() {
    divan::main();
}

/// The same fields as `Mesh`, derived for bincode's own traits.
#[derive(bincode::Encode, bincode::Decode)]
struct BincodeMesh {
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
}

fn mesh() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| shapes::icosphere(8))
}

fn bincode_mesh() -> &'static BincodeMesh {
    static MESH: OnceLock<BincodeMesh> = OnceLock::new();
    MESH.get_or_init(|| BincodeMesh {
        positions: mesh().positions.clone(),
        faces: mesh().faces.clone(),
    })
}

fn payload_bytes() -> usize {
    16 + mesh().positions.len() * 24 + mesh().faces.len() * 12
}

#[divan::bench(sample_count = 20)]
fn wincode_encode(bencher: divan::Bencher<'_, '_>) {
    bencher
        .counter(BytesCount::new(payload_bytes()))
        .bench(|| wincode::config::serialize(divan::black_box(mesh()), Codec::new()).unwrap());
}

#[divan::bench(sample_count = 20)]
fn wincode_decode(bencher: divan::Bencher<'_, '_>) {
    let bytes = wincode::config::serialize(mesh(), Codec::new()).unwrap();
    bencher.counter(BytesCount::new(bytes.len())).bench(|| {
        wincode::config::deserialize::<Mesh, _>(divan::black_box(&bytes), Codec::new()).unwrap()
    });
}

#[divan::bench(sample_count = 20)]
fn bincode_2_encode(bencher: divan::Bencher<'_, '_>) {
    bencher.counter(BytesCount::new(payload_bytes())).bench(|| {
        bincode::encode_to_vec(divan::black_box(bincode_mesh()), bincode::config::legacy()).unwrap()
    });
}

#[divan::bench(sample_count = 20)]
fn bincode_2_decode(bencher: divan::Bencher<'_, '_>) {
    let bytes = bincode::encode_to_vec(bincode_mesh(), bincode::config::legacy()).unwrap();
    bencher.counter(BytesCount::new(bytes.len())).bench(|| {
        bincode::decode_from_slice::<BincodeMesh, _>(
            divan::black_box(&bytes),
            bincode::config::legacy(),
        )
        .unwrap()
    });
}

#[divan::bench(sample_count = 20)]
fn container_encode_with_checksum(bencher: divan::Bencher<'_, '_>) {
    let value = MeshArtifact {
        mesh: mesh().clone(),
        provenance: FaceProvenance::identity(mesh().faces.len()),
        welded_vertices: 0,
        vertex_order: VertexOrder::default(),
    };
    bencher.counter(BytesCount::new(payload_bytes())).bench(|| {
        morphoseg_artifact::encode(divan::black_box(&value), CacheKey::default()).unwrap()
    });
}

#[divan::bench(sample_count = 20)]
fn container_decode_with_checksum_and_validate(bencher: divan::Bencher<'_, '_>) {
    let value = MeshArtifact {
        mesh: mesh().clone(),
        provenance: FaceProvenance::identity(mesh().faces.len()),
        welded_vertices: 0,
        vertex_order: VertexOrder::default(),
    };
    let bytes = morphoseg_artifact::encode(&value, CacheKey::default()).unwrap();
    bencher
        .counter(BytesCount::new(bytes.len()))
        .bench(|| morphoseg_artifact::decode::<MeshArtifact>(divan::black_box(&bytes)).unwrap());
}
