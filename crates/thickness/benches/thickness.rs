//! The shape diameter with the default parameters (2,000 sampled faces, 16 rays): on a
//! 20,480-face icosphere (rays cast against the mesh itself) and on the 1,310,720-face one
//! (against its 50,000-face proxy).
//!
//! `cargo bench -p morphoseg-thickness`.

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use morphoseg_test_support::shapes;
use morphoseg_thickness::{ThicknessParams, shape_diameter};

fn main() {
    divan::main();
}

#[divan::bench(args = [5, 8], sample_count = 10)]
fn icosphere(bencher: divan::Bencher, subdivisions: u32) {
    let mesh = shapes::benchmark_icosphere(subdivisions);
    let params = ThicknessParams::default();
    bencher.bench(|| shape_diameter(divan::black_box(&mesh), &params).unwrap());
}
