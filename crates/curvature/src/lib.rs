//! Per-vertex principal curvatures and directions of triangle meshes, with swappable estimation
//! methods.
//!
//! [`compute_curvature`] returns a [`CurvatureField`]: signed `kmax ≥ kmin` per vertex, positive
//! on convex surfaces with outward (counter-clockwise) faces, with principal directions and the
//! vertex normals used. Each method is one file in `methods/` and one [`CurvatureMethod`] variant.
//!
//! This crate is a pure function of a mesh and parameters: it reads no files, prints nothing,
//! and depends on no other stage crate.

mod methods;

use morphoseg_core::Mesh;
use morphoseg_core::artifact::Artifact;
pub use morphoseg_core::artifact::CurvatureField;

/// How curvature is estimated.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum CurvatureMethod {
    /// Rusinkiewicz 2004, as in trimesh2: per-face second fundamental form from vertex-normal
    /// differences, averaged over Voronoi corner areas. One ring, O(F), exact on spheres.
    #[default]
    Rusinkiewicz,
}

/// Parameters of [`compute_curvature`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CurvatureParams {
    /// The estimator.
    pub method: CurvatureMethod,
}

/// Why curvature cannot be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CurvatureError {
    /// The mesh breaks a structural invariant (index out of range, non-finite position).
    #[error("invalid mesh: {0}")]
    InvalidMesh(#[from] morphoseg_core::InvariantError),
}

/// Principal curvatures of every vertex.
///
/// Vertices in no usable face (isolated, or only in degenerate faces) get `kmax = kmin = 0`,
/// zero directions and a zero normal; boundary vertices get the average over the faces they
/// have. No output value is NaN.
pub fn compute_curvature(
    mesh: &Mesh,
    params: &CurvatureParams,
) -> Result<CurvatureField, CurvatureError> {
    mesh.validate()?;
    let field = match params.method {
        CurvatureMethod::Rusinkiewicz => methods::rusinkiewicz::curvature(mesh),
    };
    debug_assert!(field.validate().is_ok());
    Ok(field)
}

/// Voronoi area of every vertex (restricted to each triangle, so obtuse triangles are split
/// exactly); the areas sum to the surface area. The weights of the Rusinkiewicz average.
#[must_use]
pub fn vertex_areas(mesh: &Mesh) -> Vec<f64> {
    let mut areas = vec![0.0; mesh.positions.len()];
    for (f, face) in mesh.faces.iter().enumerate() {
        let corners = methods::rusinkiewicz::corner_areas(mesh.triangle(f));
        for (&v, a) in face.iter().zip(corners) {
            areas[v as usize] += a;
        }
    }
    areas
}
