//! Dual graph and edge map on the 1,310,720-face icosphere (1,966,080 dual edges).
//!
//! `cargo bench -p morphoseg-graph`.

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use morphoseg_curvature::{CurvatureParams, compute_curvature};
use morphoseg_graph::{GraphParams, dual_graph};
use morphoseg_test_support::shapes;

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn dual_graph_and_map_icosphere_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    let mesh = shapes::icosphere(8);
    let field = compute_curvature(&mesh, &CurvatureParams::default()).unwrap();
    let params = GraphParams::default();
    bencher.bench(|| dual_graph(divan::black_box(&mesh), &field, &params).unwrap());
}
