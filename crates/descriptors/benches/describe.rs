//! Describing a segmented 30,000-face mesh (target: ≤ 20 ms).
//!
//! `cargo bench -p morphoseg-descriptors`. The mesh is a torus with its analytic principal
//! curvatures, cut into 12 regions around its axis.

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use std::f64::consts::TAU;
use std::sync::OnceLock;

use morphoseg_mesh::curvature::CurvatureField;

use morphoseg_descriptors::{DescribeParams, describe};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::descriptors::Descriptors;
use morphoseg_test_support::shapes;

fn main() {
    divan::main();
}

const RINGS: u32 = 150;
const SIDES: u32 = 100;
const REGIONS: u32 = 12;

fn input() -> &'static (Mesh, CurvatureField, Vec<u32>) {
    static INPUT: OnceLock<(Mesh, CurvatureField, Vec<u32>)> = OnceLock::new();
    INPUT.get_or_init(|| {
        let (major, minor) = (3.0, 1.0);
        let mesh = shapes::torus(major, minor, RINGS, SIDES);
        let n = mesh.positions.len();
        let (mut kmax, mut kmin) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for _ in 0..RINGS {
            for j in 0..SIDES {
                let v = TAU * f64::from(j) / f64::from(SIDES);
                let around = v.cos() / (major + minor * v.cos());
                kmax.push(around.max(1.0 / minor));
                kmin.push(around.min(1.0 / minor));
            }
        }
        let field = CurvatureField {
            kmax,
            kmin,
            dir_max: vec![[0.0; 3]; n],
            dir_min: vec![[0.0; 3]; n],
            normals: vec![[0.0; 3]; n],
        };
        // Faces come two per quad, ring by ring.
        let labels = (0..mesh.faces.len() as u32)
            .map(|f| f / (2 * SIDES) * REGIONS / RINGS)
            .collect();
        (mesh, field, labels)
    })
}

/// 30,000 faces, 12 regions.
#[divan::bench(sample_count = 20)]
fn describe_30k_faces_12_regions() -> Descriptors {
    let (mesh, field, labels) = input();
    describe(mesh, field, labels, REGIONS, &DescribeParams::default()).unwrap()
}
