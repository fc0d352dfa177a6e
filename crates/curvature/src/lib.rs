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
mod neighbourhood;

use morphoseg_mesh::Mesh;
pub use morphoseg_mesh::curvature::CurvatureField;

/// How curvature is estimated.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum CurvatureMethod {
    /// Rusinkiewicz 2004, as in trimesh2: per-face second fundamental form from vertex-normal
    /// differences, averaged over Voronoi corner areas. One ring, O(F), exact on spheres.
    #[default]
    Rusinkiewicz,
    /// Local quadric fit over the vertices within `rings` edges, after libigl's
    /// `principal_curvature`: robust to noise (the fit averages it out), slower, and slightly
    /// biased on coarse meshes by the size of its support. `rings` below 1 is treated as 1.
    QuadricFit {
        /// Neighbourhood size in edge rings ([`DEFAULT_QUADRIC_RINGS`] by default).
        rings: u32,
    },
}

/// Default neighbourhood of [`CurvatureMethod::QuadricFit`]. The support trades bias for noise:
/// on the 100,110-face irregular torus (`tests/quadric.rs`), H rms clean / at normal noise
/// 0.02 × mean edge is 0.0039 / 1.02 at 2 rings, 0.0080 / 0.29 at 4, 0.0118 / 0.19 at 5
/// (libigl's default, which gives the same numbers) and 0.0164 / 0.137 at 6. Six rings is the
/// smallest support within 0.02 clean and 0.15 noisy there. Coarse meshes want fewer rings
/// (the bias grows with the support's size relative to the surface's radius of curvature).
pub const DEFAULT_QUADRIC_RINGS: u32 = 6;

impl CurvatureMethod {
    /// The method's name on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Rusinkiewicz => "rusinkiewicz",
            Self::QuadricFit { .. } => "quadric",
        }
    }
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
    InvalidMesh(#[from] morphoseg_mesh::InvariantError),
}

/// Principal curvatures of every vertex.
///
/// Vertices in no usable face (isolated, or only in degenerate faces) get `kmax = kmin = 0`,
/// zero directions and a zero normal; boundary vertices get the average over the faces they
/// have (Rusinkiewicz) or a fit over the one-sided neighbourhood they have (quadric). A quadric
/// fit whose neighbourhood has fewer than 7 vertices in its whole component, or is degenerate
/// (collinear), also gives zeros. No output value is NaN.
pub fn compute_curvature(
    mesh: &Mesh,
    params: &CurvatureParams,
) -> Result<CurvatureField, CurvatureError> {
    mesh.validate()?;
    // Computed at unit scale (exact), so no squared length under- or overflows at any scale.
    let (mesh, scale) = mesh.normalised();
    let mut field = match params.method {
        CurvatureMethod::Rusinkiewicz => methods::rusinkiewicz::curvature(&mesh),
        CurvatureMethod::QuadricFit { rings } => methods::quadric::curvature(&mesh, rings.max(1)),
    };
    // Curvature is an inverse length: back to the input's units.
    for k in field.kmax.iter_mut().chain(&mut field.kmin) {
        *k *= scale;
    }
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
