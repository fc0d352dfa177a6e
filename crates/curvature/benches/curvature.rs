//! Curvature estimation time on the 1,310,720-face unit icosphere and a 100k-face torus.
//!
//! `cargo bench -p morphoseg-curvature`.

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use morphoseg_curvature::{CurvatureParams, compute_curvature};
use morphoseg_test_support::shapes;

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn rusinkiewicz_icosphere_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    let mesh = shapes::icosphere(8);
    let params = CurvatureParams::default();
    bencher.bench(|| compute_curvature(divan::black_box(&mesh), &params).unwrap());
}

#[divan::bench(sample_count = 10)]
fn rusinkiewicz_torus_faces_100352(bencher: divan::Bencher<'_, '_>) {
    let mesh = shapes::jittered_torus(1.0, 0.4, 316, 158, 0.2, 7);
    let params = CurvatureParams::default();
    bencher.bench(|| compute_curvature(divan::black_box(&mesh), &params).unwrap());
}

#[divan::bench(sample_count = 5, args = [2, 5, 6])]
fn quadric_icosphere_faces_1310720(bencher: divan::Bencher<'_, '_>, rings: u32) {
    let mesh = shapes::icosphere(8);
    let params = CurvatureParams {
        method: morphoseg_curvature::Method::Quadric,
        rings: i64::from(rings).try_into().unwrap(),
    };
    bencher.bench(|| compute_curvature(divan::black_box(&mesh), &params).unwrap());
}
