//! The geometry kernel the stages share, each rule in one place: the key that welds vertices at
//! bit-identical positions, signed volumes (whole and per component), and the fold between two
//! adjacent faces.
//!
//! Vector arithmetic on `[f64; 3]` is in [`crate::mesh`] (`sub`, `cross`, `dot`, …), the
//! bounding-box diagonal is [`Mesh::diagonal`], face components are
//! [`crate::topology::EdgeTable::face_components`], small linear solves use nalgebra.

use rayon::prelude::*;

use crate::Mesh;
use crate::mesh::{cross, dot, normalize, sub};

/// The key two vertices share exactly when their positions are bit-identical, with `-0.0` and
/// `+0.0` alike: what "the same position" means for STL loading and the exact weld.
#[must_use]
pub fn weld_key(p: [f64; 3]) -> [u64; 3] {
    p.map(|c| (c + 0.0).to_bits())
}

/// The fold between adjacent faces `f` and `g`: `1 − cos θ` for the angle θ between their
/// normals (0 flat, 1 at a right angle), positive where they form a valley (the centroid of `g`
/// lies above the plane of `f`, along its normal), negative at a ridge, 0 when degenerate.
#[must_use]
pub fn dihedral_fold(mesh: &Mesh, f: u32, g: u32) -> f64 {
    let normal = |face: u32| {
        let t = mesh.triangle(face as usize);
        normalize(cross(sub(t[1], t[0]), sub(t[2], t[0])))
    };
    let centroid = |face: u32| {
        let t = mesh.triangle(face as usize);
        std::array::from_fn::<f64, 3, _>(|i| (t[0][i] + t[1][i] + t[2][i]) / 3.0)
    };
    let (nf, ng) = (normal(f), normal(g));
    let fold = (1.0 - dot(nf, ng)).max(0.0);
    if dot(sub(centroid(g), centroid(f)), nf) > 0.0 {
        fold
    } else {
        -fold
    }
}

/// The signed volume the faces enclose (positive when they face outwards; a closed surface's
/// volume), by the divergence theorem about the first vertex, which keeps the sums well
/// conditioned far from the origin. Summed in face order: the same at any thread count.
#[must_use]
pub fn signed_volume(mesh: &Mesh) -> f64 {
    let origin = volume_origin(mesh);
    (0..mesh.faces.len())
        .map(|f| tetrahedron_volume(mesh, f, origin))
        .sum()
}

/// The signed volume of each component: `labels` gives each face's component (of `count`).
#[must_use]
pub fn component_volumes(mesh: &Mesh, labels: &[u32], count: usize) -> Vec<f64> {
    let origin = volume_origin(mesh);
    let per_face = (0..labels.len()).map(|f| tetrahedron_volume(mesh, f, origin));
    sum_by_component(labels, per_face, count)
}

/// Each face's area and its share of [`component_volumes`], in one parallel pass over the faces.
#[must_use]
pub fn face_areas_and_volumes(mesh: &Mesh) -> (Vec<f64>, Vec<f64>) {
    let origin = volume_origin(mesh);
    (0..mesh.faces.len())
        .into_par_iter()
        .map(|f| (mesh.face_area(f), tetrahedron_volume(mesh, f, origin)))
        .unzip()
}

/// Per-face values summed by component (`labels`, of `count`) in face order, so the sums do
/// not depend on the thread count.
#[must_use]
pub fn sum_by_component(
    labels: &[u32],
    values: impl IntoIterator<Item = f64>,
    count: usize,
) -> Vec<f64> {
    let mut sums = vec![0.0; count];
    for (&label, value) in labels.iter().zip(values) {
        sums[label as usize] += value;
    }
    sums
}

/// The point volumes are taken about: the first vertex, which keeps the sums well conditioned
/// far from the origin.
fn volume_origin(mesh: &Mesh) -> [f64; 3] {
    mesh.positions.first().copied().unwrap_or([0.0; 3])
}

/// The signed volume of the tetrahedron of face `f` and `origin`.
fn tetrahedron_volume(mesh: &Mesh, f: usize, origin: [f64; 3]) -> f64 {
    let [a, b, c] = mesh.triangle(f).map(|p| sub(p, origin));
    dot(a, cross(b, c)) / 6.0
}
