//! Load and analysis throughput of the mesh readers on a 1.31M-face icosphere written in each
//! format (generated once into a temporary folder), and on the shared test models.
//!
//! `cargo bench -p morphoseg-core --bench io`. Throughput is reported in bytes per second.

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::sync::OnceLock;

use divan::counter::BytesCount;
use morphoseg_io::{MeshFormat, WriteOptions};
use morphoseg_mesh::topology;
use morphoseg_test_support::shapes;

fn main() {
    divan::main();
}

struct Files {
    _dir: tempfile::TempDir,
    ply: PathBuf,
    ply_ascii: PathBuf,
    off: PathBuf,
    obj: PathBuf,
    stl: PathBuf,
}

fn files() -> &'static Files {
    static FILES: OnceLock<Files> = OnceLock::new();
    FILES.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let mut mesh = shapes::icosphere(8);
        // Single precision, like most real PLY files: 12-byte vertices, 13-byte faces.
        for p in &mut mesh.positions {
            *p = p.map(|c| f64::from(c as f32));
        }
        let path = |name: &str| dir.path().join(name);
        let write = |name: &str, ascii| {
            let options = WriteOptions {
                face_labels: None,
                ascii,
                vertex_colours: false,
                polygon_of_face: None,
            };
            morphoseg_io::write_mesh(&path(name), &mesh, &options).unwrap();
            path(name)
        };
        Files {
            ply: write("sphere.ply", false),
            ply_ascii: write("sphere_ascii.ply", true),
            off: write("sphere.off", false),
            obj: write("sphere.obj", false),
            stl: write("sphere.stl", false),
            _dir: dir,
        }
    })
}

fn bench_parse(bencher: divan::Bencher<'_, '_>, path: &PathBuf, format: MeshFormat) {
    let bytes = std::fs::read(path).unwrap();
    bencher
        .counter(BytesCount::new(bytes.len()))
        .bench(|| morphoseg_io::parse_mesh(divan::black_box(&bytes), format).unwrap());
}

#[divan::bench(sample_count = 10)]
fn ply_binary_fast_path_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    bench_parse(bencher, &files().ply, MeshFormat::Ply);
}

#[divan::bench(sample_count = 3)]
fn ply_binary_ply_rs_bw_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    let bytes = std::fs::read(&files().ply).unwrap();
    bencher
        .counter(BytesCount::new(bytes.len()))
        .bench(|| morphoseg_io::parse_ply_generic(divan::black_box(&bytes)).unwrap());
}

#[divan::bench(sample_count = 3)]
fn ply_ascii_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    bench_parse(bencher, &files().ply_ascii, MeshFormat::Ply);
}

#[divan::bench(sample_count = 5)]
fn off_ascii_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    bench_parse(bencher, &files().off, MeshFormat::Off);
}

#[divan::bench(sample_count = 5)]
fn obj_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    bench_parse(bencher, &files().obj, MeshFormat::Obj);
}

#[divan::bench(sample_count = 5)]
fn stl_binary_with_weld_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    bench_parse(bencher, &files().stl, MeshFormat::Stl);
}

#[divan::bench(sample_count = 10)]
fn info_analysis_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    let mesh = morphoseg_io::read_mesh(&files().ply).unwrap().mesh;
    bencher.bench(|| topology::analyze(divan::black_box(&mesh)));
}

#[divan::bench(sample_count = 10)]
fn read_plus_info_ply_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    bencher.bench(|| topology::analyze(&morphoseg_io::read_mesh(&files().ply).unwrap().mesh));
}

/// Shared models, when `../shared/testdata` is present (skipped otherwise).
#[divan::bench(args = ["models/igea.ply", "models/nefertiti.obj", "broken/StanfordBunny.ply", "models/fertility.off", "models/torus.stl"], sample_count = 5)]
fn shared_model(bencher: divan::Bencher<'_, '_>, name: &str) {
    let path = morphoseg_test_support::data::shared_root().join(name);
    let Ok(bytes) = std::fs::read(&path) else {
        eprintln!("skipping {name}: {} not found", path.display());
        return;
    };
    let format = MeshFormat::from_extension(&path).unwrap();
    bencher
        .counter(BytesCount::new(bytes.len()))
        .bench(|| morphoseg_io::parse_mesh(divan::black_box(&bytes), format).unwrap());
}

#[divan::bench(sample_count = 10)]
fn edge_table_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    let mesh = morphoseg_io::read_mesh(&files().ply).unwrap().mesh;
    bencher.bench(|| topology::EdgeTable::new(divan::black_box(&mesh)));
}
