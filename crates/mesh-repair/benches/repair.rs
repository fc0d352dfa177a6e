//! Repair speed: the auto policy's check on a large clean mesh, the decimator on a large closed
//! mesh, the voxel repair on a sphere with a hole.
//!
//! `cargo bench -p morphoseg-mesh-repair`.

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use std::sync::OnceLock;

use morphoseg_mesh::Mesh;

use morphoseg_mesh_repair::{RepairMode, RepairParams, decimate, repair, voxel};
use morphoseg_test_support::shapes;

fn main() {
    divan::main();
}

fn sphere() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| shapes::icosphere(7))
}

/// The 1,310,720-face sphere `segment` is timed on, numbered as the benchmark files are.
fn clean_sphere() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| shapes::benchmark_icosphere(8))
}

fn sphere_with_hole() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| {
        let mut m = shapes::icosphere(5);
        m.faces
            .retain(|f| f.iter().any(|&v| m.positions[v as usize][2] <= 0.8));
        m
    })
}

/// `--repair auto` on a clean closed 2-manifold: the check that decides nothing needs doing.
#[divan::bench(sample_count = 10)]
fn auto_on_clean_sphere_1310k() -> &'static str {
    let params = RepairParams::mode(RepairMode::Auto);
    let outcome = repair(divan::black_box(clean_sphere()), &params).unwrap();
    assert_eq!(outcome.method, "none");
    outcome.method
}

/// 327,680 faces down to 30,000.
#[divan::bench(sample_count = 5)]
fn decimate_faces_327k_to_30k() -> Mesh {
    decimate::decimate(divan::black_box(sphere()), 30_000, 0.01)
}

/// 20k faces, 256 cells on the longest side.
#[divan::bench(sample_count = 5)]
fn voxel_sphere_hole_res_256() -> usize {
    let params = RepairParams::mode(RepairMode::Voxel);
    voxel(divan::black_box(sphere_with_hole()), &params)
        .unwrap()
        .mesh
        .faces
        .len()
}
