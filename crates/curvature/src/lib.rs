//! Per-vertex principal curvatures and directions of triangle meshes, with swappable estimation
//! methods.
//!
//! [`compute_curvature`] returns a [`CurvatureField`]: signed `kmax ≥ kmin` per vertex, positive
//! on convex surfaces with outward (counter-clockwise) faces, with principal directions and the
//! vertex normals used. Each method is one file in `methods/` and one [`Method`] variant; the
//! stage's parameters ([`CurvatureParams`]) are declared here once, for every front end.
//!
//! This crate is a pure function of a mesh and parameters: it reads no files, prints nothing,
//! and depends on no other stage crate.

mod methods;
mod neighbourhood;

use morphoseg_mesh::Mesh;
use morphoseg_mesh::checked_number;
pub use morphoseg_mesh::curvature::CurvatureField;
use morphoseg_mesh::params::StageParams;
use serde::{Deserialize, Serialize};

/// How curvature is estimated (`method`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Rusinkiewicz 2004 (trimesh2): one ring, fast, exact on spheres; noise-sensitive.
    #[default]
    Rusinkiewicz,
    /// Quadric fit over --rings rings (libigl-style): robust on noisy scans, slower.
    Quadric,
}

impl Method {
    /// The method's name (`rusinkiewicz`, `quadric`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Rusinkiewicz => "rusinkiewicz",
            Self::Quadric => "quadric",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Default neighbourhood of the quadric fit. The support trades bias for noise: on the
/// 100,110-face irregular torus (`tests/quadric.rs`), H rms clean / at normal noise
/// 0.02 × mean edge is 0.0039 / 1.02 at 2 rings, 0.0080 / 0.29 at 4, 0.0118 / 0.19 at 5
/// (libigl's default, which gives the same numbers) and 0.0164 / 0.137 at 6. Six rings is the
/// smallest support within 0.02 clean and 0.15 noisy there. Coarse meshes want fewer rings
/// (the bias grows with the support's size relative to the surface's radius of curvature).
pub const DEFAULT_QUADRIC_RINGS: u32 = 6;

checked_number! {
    /// Neighbourhood of the quadric fit in edge rings.
    Rings(u32, wide i64) = DEFAULT_QUADRIC_RINGS;
    |v| (1..=64).contains(&v), "an integer from 1 to 64"
}

/// Parameters of the curvature stage ([`compute_curvature`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
pub struct CurvatureParams {
    /// Curvature estimator.
    #[cfg_attr(feature = "clap", arg(long, value_enum, default_value_t))]
    pub method: Method,
    /// Neighbourhood of the quadric fit, in edge rings (1–64; only with --method quadric).
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t))]
    pub rings: Rings,
}

impl CurvatureParams {
    /// The quadric fit over `rings` rings.
    #[must_use]
    pub fn quadric(rings: Rings) -> Self {
        Self {
            method: Method::Quadric,
            rings,
        }
    }
}

impl StageParams for CurvatureParams {
    fn effective(&self) -> Self {
        match self.method {
            Method::Rusinkiewicz => Self {
                rings: Rings::default(),
                ..self.clone()
            },
            Method::Quadric => self.clone(),
        }
    }

    fn ignored(&self) -> Vec<&'static str> {
        if self.rings == self.effective().rings {
            Vec::new()
        } else {
            vec!["rings"]
        }
    }

    fn label(&self) -> Option<String> {
        Some(match self.method {
            Method::Rusinkiewicz => "rusinkiewicz".into(),
            Method::Quadric => format!("quadric rings={}", self.rings),
        })
    }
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
        Method::Rusinkiewicz => methods::rusinkiewicz::curvature(&mesh),
        Method::Quadric => methods::quadric::curvature(&mesh, params.rings.get()),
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

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();
