//! Local thickness of a triangle mesh: the Shape Diameter Function (Shapira, Shamir, Cohen-Or
//! 2008) at a sample of faces.
//!
//! From the centroid of each sampled face a cone of rays is cast inwards (around the inward
//! normal); a ray counts when the first face it meets faces away from it (the ray left the
//! solid there). The face's diameter is the mean of its rays' lengths within one standard
//! deviation of their median; a face whose rays all escape or first enter another part (an
//! open sheet, an inner shell) has none. Consumers average the samples over regions (the
//! component tree's thickness contrast), so a sample of faces spread over the mesh suffices
//! and the cost does not grow with the face count.
//!
//! A mesh with more faces than [`ThicknessParams::sdf_proxy`] is probed against a proxy of
//! about that many faces (vertex clustering on a uniform grid); hits nearer than two grid cells
//! are ignored there, since the proxy lies within a cell of the surface.
//!
//! Computed at an exact power-of-two unit scale and reported in the mesh's units. Ray casting
//! goes through `core::spatial` (the `bvh` crate). A pure function of a mesh and parameters:
//! no IO, no other stage crate.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::checked_number;
use morphoseg_mesh::geometry::{ClusteredProxy, signed_volume};
use morphoseg_mesh::mesh::{cross, dot, normalize, sub};
use morphoseg_mesh::params::StageParams;
use morphoseg_mesh::spatial::FaceIndex;
use morphoseg_mesh::thickness::Thickness;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

checked_number! {
    /// Rays per face of the shape diameter.
    SdfRays(u32, wide i64) = 16;
    |v| (1..=256).contains(&v), "an integer from 1 to 256"
}

checked_number! {
    /// Opening angle of the shape diameter's cone, degrees.
    SdfCone(f64, wide f64) = 120.0;
    |v| v.is_finite() && v > 0.0 && v < 180.0, "a number of degrees above 0 and below 180"
}

checked_number! {
    /// Faces that cast rays.
    SdfSamples(u32, wide i64) = 2000;
    |v| (0..=u32::MAX as i64).contains(&v), "0 (every face) or a positive integer below 2^32"
}

checked_number! {
    /// Faces of the proxy large meshes are probed against.
    SdfProxy(u32, wide i64) = 50_000;
    |v| (0..=u32::MAX as i64).contains(&v), "0 (never a proxy) or a positive integer below 2^32"
}

/// Parameters of the thickness stage ([`shape_diameter`]). The keys carry the `sdf_` prefix
/// because pipeline keys are flat across stages (`sdf_rays`, not `rays`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default, deny_unknown_fields)]
#[allow(clippy::struct_field_names)] // keys are flat across stages: `sdf_rays`, not `rays`
pub struct ThicknessParams {
    /// Shape diameter: rays cast inwards from each face (1–256).
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t))]
    pub sdf_rays: SdfRays,
    /// Shape diameter: full opening angle of the cone of rays, in degrees (CGAL's default:
    /// 120).
    #[cfg_attr(feature = "clap", arg(long, value_name = "DEG", default_value_t))]
    pub sdf_cone: SdfCone,
    /// Shape diameter: at most this many faces cast rays, spread over the mesh (0: every
    /// face).
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t))]
    pub sdf_samples: SdfSamples,
    /// Shape diameter: a mesh with more faces is probed against a vertex-clustered proxy of
    /// about this many faces, so the cost does not grow with the tessellation (0: never).
    #[cfg_attr(feature = "clap", arg(long, value_name = "N", default_value_t))]
    pub sdf_proxy: SdfProxy,
}

impl StageParams for ThicknessParams {}

/// Why the thickness cannot be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ThicknessError {
    /// The mesh breaks a structural invariant.
    #[error("invalid mesh: {0}")]
    InvalidMesh(#[from] morphoseg_mesh::InvariantError),
}

/// The shape diameter at a sample of the faces of `mesh`.
pub fn shape_diameter(mesh: &Mesh, params: &ThicknessParams) -> Result<Thickness, ThicknessError> {
    mesh.validate()?;
    let faces = mesh.faces.len();
    let (unit, scale) = mesh.normalised();
    let unit = &*unit;
    let outward = if signed_volume(unit) < 0.0 { -1.0 } else { 1.0 };
    let samples = sample_faces(faces, params.sdf_samples.get());
    let cone = cone_directions(
        params.sdf_rays.get(),
        params.sdf_cone.get().to_radians() / 2.0,
    );
    let proxy_faces = params.sdf_proxy.get() as usize;
    let target = if proxy_faces > 0 && faces > proxy_faces {
        let ClusteredProxy {
            mesh: proxy, cell, ..
        } = ClusteredProxy::new(unit, proxy_faces);
        Target::new(&proxy, outward, 2.0 * cell, false)
    } else {
        Target::new(unit, outward, 0.0, true)
    };
    let measured: Vec<(u32, f64)> = samples
        .par_iter()
        .with_min_len(16)
        .filter_map(|&f| {
            let normal = face_normal(unit, f as usize, outward);
            target
                .measure(unit, normal, &cone, f)
                .map(|d| (f, d / scale))
        })
        .collect();
    let artifact = Thickness {
        faces: measured.iter().map(|&(f, _)| f).collect(),
        diameter: measured.iter().map(|&(_, d)| d).collect(),
        face_count: faces as u32,
    };
    debug_assert!(artifact.validate().is_ok());
    Ok(artifact)
}

/// The unit normal of face `f`, times `outward` (±1); NaN for a degenerate face.
fn face_normal(mesh: &Mesh, f: usize, outward: f64) -> [f64; 3] {
    let [a, b, c] = mesh.triangle(f);
    normalize(cross(sub(b, a), sub(c, a))).map(|x| x * outward)
}

/// `max` face indices spread evenly over `0..faces` (all of them when `max` is 0 or enough).
fn sample_faces(faces: usize, max: u32) -> Vec<u32> {
    let max = max as usize;
    if max == 0 || faces <= max {
        return (0..faces as u32).collect();
    }
    (0..max).map(|i| (i * faces / max) as u32).collect()
}

/// Unit directions in a cone of half-angle `half_angle` around +z, evenly spread over its
/// solid angle (a golden-angle spiral), the first nearest the axis.
fn cone_directions(rays: u32, half_angle: f64) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let drop = 1.0 - half_angle.cos();
    (0..rays)
        .map(|i| {
            let i = f64::from(i);
            let z = 1.0 - (i + 0.5) / f64::from(rays) * drop;
            let r = (1.0 - z * z).max(0.0).sqrt();
            [r * (i * golden).cos(), r * (i * golden).sin(), z]
        })
        .collect()
}

/// An orthonormal pair completing the unit vector `n` (Duff et al. 2017), so that a cone
/// around `n` has the same layout on every face.
fn basis(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let sign = 1f64.copysign(n[2]);
    let a = -1.0 / (sign + n[2]);
    let b = n[0] * n[1] * a;
    (
        [1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]],
        [b, sign + n[1] * n[1] * a, -n[1]],
    )
}

/// What the rays are cast against: the mesh itself or its proxy.
struct Target {
    index: FaceIndex,
    /// Outward unit normal of each target face.
    normals: Vec<[f64; 3]>,
    /// Hits nearer than this are ignored.
    nearest: f64,
    /// Whether the target faces are the mesh's (a ray then ignores its own face).
    own_faces: bool,
}

impl Target {
    fn new(mesh: &Mesh, outward: f64, nearest: f64, own_faces: bool) -> Self {
        let normals = (0..mesh.faces.len())
            .into_par_iter()
            .with_min_len(1 << 12)
            .map(|f| face_normal(mesh, f, outward))
            .collect();
        Self {
            index: FaceIndex::new(mesh),
            normals,
            nearest: nearest.max(1e-9),
            own_faces,
        }
    }

    /// The robust mean length of face `f`'s rays that leave the solid, `None` when none does.
    fn measure(&self, mesh: &Mesh, normal: [f64; 3], cone: &[[f64; 3]], f: u32) -> Option<f64> {
        if normal.iter().any(|c| !c.is_finite()) {
            return None; // a degenerate face has no inside
        }
        // Corners summed in vertex order, so that the winding does not change the origin.
        let mut corners = mesh.faces[f as usize];
        corners.sort_unstable();
        let [a, b, c] = corners.map(|v| mesh.positions[v as usize]);
        let origin = std::array::from_fn(|i| (a[i] + b[i] + c[i]) / 3.0);
        let axis = normal.map(|x| -x);
        let (u, v) = basis(axis);
        let mut lengths = Vec::with_capacity(cone.len());
        for &[x, y, z] in cone {
            let direction = std::array::from_fn(|i| u[i] * x + v[i] * y + axis[i] * z);
            let own = self.own_faces;
            if let Some((hit, t)) = self.index.first_hit(
                origin,
                direction,
                (self.nearest, f64::INFINITY),
                MAX_RAY_TESTS,
                |g, _| !own || g != f,
            ) && dot(self.normals[hit as usize], direction) > 0.0
            {
                lengths.push(t);
            }
        }
        robust_mean(&mut lengths)
    }
}

/// The most faces one ray tries before it counts as not measured. Rays on real meshes try at
/// most 175 (the shared PSB models, classic and broken models; 41 on the bumpy sphere's proxy);
/// a fan of long slivers, whose boxes all hold the ray, would make each ray a pass over the
/// mesh (a 40,000-face cone: 42 s).
const MAX_RAY_TESTS: usize = 1024;

/// The mean of the values within one standard deviation of their median.
fn robust_mean(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_unstable_by(f64::total_cmp);
    let n = values.len();
    let median = if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    };
    let mean = values.iter().sum::<f64>() / n as f64;
    let deviation = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    let (sum, count) = values
        .iter()
        .filter(|v| (*v - median).abs() <= deviation)
        .fold((0.0, 0usize), |(s, c), v| (s + v, c + 1));
    Some(if count == 0 {
        median
    } else {
        sum / count as f64
    })
}

/// This crate's identity in cache keys (see [`morphoseg_mesh::implementation!`]).
pub const IMPLEMENTATION: &str = morphoseg_mesh::implementation!();

#[cfg(test)]
mod tests;
