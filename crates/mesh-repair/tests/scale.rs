//! Issue 18: lengths given as fractions of the diagonal are resolved on the mesh the repair
//! computes on, so the result is the same at every scale a double can hold.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use morphoseg_mesh::Mesh;
use morphoseg_mesh_repair::{RepairMode, RepairParams, local};
use morphoseg_test_support::shapes;

/// Two triangles meant to share the edge (1,0,0)–(0,1,0), the second one's copy of it moved by
/// 0.01 along x: diagonal √2 ≈ 1.414, so a weld fraction of 0.005 (0.0071) leaves the gap and
/// 0.02 (0.028) closes it.
fn gapped_pair() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.01, 0.0, 0.0],
            [0.01, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ],
        faces: vec![[0, 1, 2], [4, 3, 5]],
    }
}

fn local_with(weld: f64, fill_holes: f64) -> RepairParams {
    RepairParams {
        weld: weld.try_into().unwrap(),
        fill_holes: fill_holes.try_into().unwrap(),
        ..RepairParams::mode(RepairMode::Local)
    }
}

fn scales() -> impl Iterator<Item = f64> {
    (-4..=4).map(|e| 10f64.powi(20 * e))
}

#[test]
fn the_weld_fraction_means_the_same_at_every_scale() {
    let mesh = gapped_pair();
    for (weld, vertices) in [(0.005, 6), (0.02, 4)] {
        for scale in scales().chain([100.0]) {
            let repaired = local(&mesh.scaled(scale), &local_with(weld, 0.0)).unwrap();
            assert_eq!(
                repaired.mesh.positions.len(),
                vertices,
                "weld {weld} at scale {scale:e}"
            );
        }
    }
}

#[test]
fn the_hole_fraction_means_the_same_at_every_scale() {
    // An icosphere without one face: a hole as wide as that face's bounding box.
    let mut mesh = shapes::icosphere(2);
    let removed = mesh.faces.remove(0);
    let corners = removed.map(|v| mesh.positions[v as usize]);
    let lo: [f64; 3] =
        std::array::from_fn(|i| corners.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min));
    let hi: [f64; 3] = std::array::from_fn(|i| {
        corners
            .iter()
            .map(|p| p[i])
            .fold(f64::NEG_INFINITY, f64::max)
    });
    let width = morphoseg_mesh::mesh::norm(morphoseg_mesh::mesh::sub(hi, lo));
    let fraction = width / mesh.diagonal();
    for (fill, filled) in [(0.9 * fraction, 0), (1.1 * fraction, 1)] {
        for scale in scales() {
            let repaired = local(&mesh.scaled(scale), &local_with(0.0, fill)).unwrap();
            assert_eq!(
                repaired.report.filled_holes, filled,
                "fill_holes {fill} at scale {scale:e}"
            );
        }
    }
}
