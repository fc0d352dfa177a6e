//! Mutation fuzzing of every reader (proptest over real and fixture files): whatever the bytes,
//! a reader returns `Ok` with a valid mesh or a typed error; it never panics.
//!
//! Stable Rust has no cargo-fuzz; this runs on every `cargo test`. Raise `PROPTEST_CASES` for a
//! longer run.

use std::sync::OnceLock;

use morphoseg_io::{MeshFormat, WriteOptions};
use morphoseg_test_support::shapes;
use proptest::prelude::*;

use morphoseg_test_support::repo_testdata as testdata;

/// Seed files: the valid fixtures plus a small sphere in every format and encoding.
fn seeds() -> &'static Vec<Vec<u8>> {
    static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut seeds: Vec<Vec<u8>> = std::fs::read_dir(testdata("meshes"))
            .unwrap()
            .map(|e| std::fs::read(e.unwrap().path()).unwrap())
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let mesh = shapes::icosphere(1);
        let labels: Vec<u32> = (0..mesh.faces.len() as u32).map(|f| f % 4).collect();
        for (name, ascii) in [
            ("a.ply", false),
            ("b.ply", true),
            ("c.obj", false),
            ("d.off", false),
            ("e.stl", false),
        ] {
            let path = dir.path().join(name);
            morphoseg_io::write_mesh(
                &path,
                &mesh,
                &WriteOptions {
                    face_labels: Some(morphoseg_io::FaceLabels {
                        labels: &labels,
                        colour: &test_colour,
                    }),
                    ascii,
                    vertex_colours: false,
                    polygon_of_face: None,
                },
            )
            .unwrap();
            seeds.push(std::fs::read(&path).unwrap());
        }
        seeds
    })
}

#[derive(Clone, Debug)]
enum Mutation {
    Flip { at: usize, byte: u8 },
    Truncate { at: usize },
    Insert { at: usize, bytes: Vec<u8> },
    Digit { at: usize, digit: u8 },
    Repeat { at: usize, len: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Flip { at, byte }),
        any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        (any::<usize>(), b'0'..=b'9').prop_map(|(at, digit)| Mutation::Digit { at, digit }),
        (any::<usize>(), 1usize..64).prop_map(|(at, len)| Mutation::Repeat { at, len }),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    if bytes.is_empty() {
        return;
    }
    let n = bytes.len();
    match m {
        Mutation::Flip { at, byte } => bytes[at % n] ^= byte | 1,
        Mutation::Truncate { at } => bytes.truncate(at % n),
        Mutation::Insert { at, bytes: b } => {
            let at = at % n;
            bytes.splice(at..at, b.iter().copied());
        }
        Mutation::Digit { at, digit } => {
            // Change a digit, preferably one in a header count.
            if let Some(i) = (0..n)
                .map(|k| (at + k) % n)
                .find(|&i| bytes[i].is_ascii_digit())
            {
                bytes[i] = *digit;
            }
        }
        Mutation::Repeat { at, len } => {
            let at = at % n;
            let end = (at + len).min(n);
            let copy = bytes[at..end].to_vec();
            bytes.splice(at..at, copy);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn readers_never_panic_on_mutated_files(
        seed in any::<prop::sample::Index>(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let seeds = seeds();
        let mut bytes = seeds[seed.index(seeds.len())].clone();
        for m in &mutations {
            apply(&mut bytes, m);
        }
        for format in [MeshFormat::Ply, MeshFormat::Obj, MeshFormat::Off, MeshFormat::Stl] {
            if let Ok(loaded) = morphoseg_io::parse_mesh(&bytes, format) {
                prop_assert!(loaded.mesh.validate().is_ok());
            }
        }
        if let Ok(loaded) = morphoseg_io::parse_ply_generic(&bytes) {
            prop_assert!(loaded.mesh.validate().is_ok());
        }
    }

    #[test]
    fn readers_never_panic_on_random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        for format in [MeshFormat::Ply, MeshFormat::Obj, MeshFormat::Off, MeshFormat::Stl] {
            if let Ok(loaded) = morphoseg_io::parse_mesh(&bytes, format) {
                prop_assert!(loaded.mesh.validate().is_ok());
            }
        }
        if let Some(format) = MeshFormat::sniff(&bytes) {
            prop_assert!(!bytes.is_empty(), "sniffed {:?} from nothing", format);
        }
    }
}

/// A palette for the writers (the real one is the renderer's): distinct per label.
fn test_colour(label: u32) -> [u8; 3] {
    let [a, b, c, _] = label.wrapping_mul(2_654_435_761).to_le_bytes();
    [a, b, c]
}
