//! Local quadric fitting over an n-ring, after libigl's `principal_curvature` (Panozzo, Puppo,
//! Rocca 2010):
//!
//! 1. the neighbourhood of a vertex is every vertex within `rings` edges (grown ring by ring
//!    until it has at least [`MIN_POINTS`] points);
//! 2. the local frame has `z` along the normalised sum of the neighbourhood's vertex normals;
//! 3. `z = a·u² + b·u·v + c·v² + d·u + e·v` (through the vertex, no constant term) is fitted by
//!    least squares to the neighbourhood;
//! 4. the principal curvatures are the eigenvalues of the shape operator `I⁻¹·II` of that
//!    surface at the vertex, negated so that convex surfaces with outward faces are positive.
//!
//! Unlike libigl, the shape operator is the exact Weingarten map (libigl writes `M·E − L·F` in
//! both off-diagonal slots), and the fit is solved in coordinates scaled to the neighbourhood
//! radius by a Cholesky factorisation of the 5×5 normal equations, not an SVD: the scaled
//! system is well conditioned and this is several times cheaper.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};

use morphoseg_mesh::Mesh;
use morphoseg_mesh::curvature::CurvatureField;
use morphoseg_mesh::mesh::{add, cross, dot, norm, normalize, scale, sub};
use rayon::prelude::*;

use crate::neighbourhood::{VertexCorners, VertexNeighbours, vertex_normals};

type Vec3 = [f64; 3];

/// Fewest neighbourhood points (the vertex included) for a fit of five unknowns with some
/// redundancy; libigl reports vertices with fewer as bad.
pub const MIN_POINTS: usize = 7;

/// The most points one fit takes (the nearest, breadth-first): six rings of a regular mesh
/// hold 127 vertices and no shared model reaches this, while without a bound every neighbour
/// of a vertex of degree 20,000 would fit 20,000 points (7 s for one such vertex).
pub const MAX_POINTS: usize = 1024;

/// Stamps of the breadth-first searches: every search of every call gets a value never used
/// before, so the per-thread `visited` arrays never need clearing.
static NEXT_STAMP: AtomicU64 = AtomicU64::new(1);

thread_local! {
    static SCRATCH: RefCell<Scratch> = const {
        RefCell::new(Scratch { visited: Vec::new(), points: Vec::new(), offsets: Vec::new() })
    };
}

/// Per-thread buffers of the neighbourhood search and fit.
struct Scratch {
    visited: Vec<u64>,
    points: Vec<u32>,
    offsets: Vec<Vec3>,
}

/// One vertex's result: `(kmax, kmin, dir_max, dir_min, normal)`.
type Principal = (f64, f64, Vec3, Vec3, Vec3);

pub fn curvature(mesh: &Mesh, rings: u32) -> CurvatureField {
    let vertex_count = mesh.positions.len();
    let corners = VertexCorners::new(mesh);
    let normals = vertex_normals(mesh, &corners);
    let neighbours = VertexNeighbours::new(mesh, &corners);
    let stamp_base = NEXT_STAMP.fetch_add(vertex_count as u64 + 1, Ordering::Relaxed);

    let principal: Vec<Principal> = (0..vertex_count)
        .into_par_iter()
        .with_min_len(256)
        .map(|v| {
            SCRATCH.with_borrow_mut(|scratch| {
                if scratch.visited.len() < vertex_count {
                    scratch.visited.resize(vertex_count, 0);
                }
                let stamp = stamp_base + v as u64;
                neighbours.rings_around(
                    v,
                    rings,
                    MIN_POINTS,
                    MAX_POINTS,
                    &mut scratch.visited,
                    stamp,
                    &mut scratch.points,
                );
                fit_vertex(mesh, &normals, &scratch.points, &mut scratch.offsets)
            })
        })
        .collect();

    let mut field = CurvatureField {
        kmax: Vec::with_capacity(vertex_count),
        kmin: Vec::with_capacity(vertex_count),
        dir_max: Vec::with_capacity(vertex_count),
        dir_min: Vec::with_capacity(vertex_count),
        normals: Vec::with_capacity(vertex_count),
    };
    for (kmax, kmin, dir_max, dir_min, normal) in principal {
        field.kmax.push(kmax);
        field.kmin.push(kmin);
        field.dir_max.push(dir_max);
        field.dir_min.push(dir_min);
        field.normals.push(normal);
    }
    field
}

const UNDEFINED: Principal = (0.0, 0.0, [0.0; 3], [0.0; 3], [0.0; 3]);

/// Fits the quadric around `points[0]` and returns its principal curvatures; zeros when the
/// neighbourhood is too small, flat in the wrong way (collinear) or has no normal.
fn fit_vertex(mesh: &Mesh, normals: &[Vec3], points: &[u32], offsets: &mut Vec<Vec3>) -> Principal {
    if points.len() < MIN_POINTS {
        return UNDEFINED;
    }
    let origin = mesh.positions[points[0] as usize];
    // One pass over the neighbourhood's memory: offsets, the normal sum and the radius.
    offsets.clear();
    let mut normal_sum = normals[points[0] as usize];
    let mut radius_squared = 0.0f64;
    for &p in &points[1..] {
        let d = sub(mesh.positions[p as usize], origin);
        normal_sum = add(normal_sum, normals[p as usize]);
        radius_squared = radius_squared.max(dot(d, d));
        offsets.push(d);
    }
    let z = normalize(normal_sum);
    if norm(z) == 0.0 || radius_squared == 0.0 {
        return UNDEFINED;
    }
    // x: the first neighbour's direction projected on the tangent plane (any tangent works:
    // the result does not depend on it).
    let Some(x) = offsets
        .iter()
        .map(|&d| normalize(sub(d, scale(z, dot(d, z)))))
        .find(|x| norm(*x) > 0.0)
    else {
        return UNDEFINED;
    };
    let y = cross(z, x);
    let inv_radius = 1.0 / radius_squared.sqrt();
    let (xs, ys, zs) = (
        scale(x, inv_radius),
        scale(y, inv_radius),
        scale(z, inv_radius),
    );

    // Normal equations of the 5-parameter fit in radius-scaled coordinates: AᵀA for rows
    // [u², uv, v², u, v] has 12 distinct moments (u²v² appears twice, u²v and uv² three
    // times each), then Aᵀw.
    let mut m = [0.0f64; 14];
    let mut atb = [0.0f64; 5];
    for &d in offsets.iter() {
        let (u, v, w) = (dot(d, xs), dot(d, ys), dot(d, zs));
        let (uu, uv, vv) = (u * u, u * v, v * v);
        m[0] += uu * uu;
        m[1] += uu * uv;
        m[2] += uu * vv;
        m[3] += uu * u;
        m[4] += uu * v;
        m[6] += uv * vv;
        m[7] += uv * v;
        m[8] += vv * vv;
        m[10] += vv * v;
        m[11] += uu;
        m[12] += uv;
        m[13] += vv;
        atb[0] += uu * w;
        atb[1] += uv * w;
        atb[2] += vv * w;
        atb[3] += u * w;
        atb[4] += v * w;
    }
    let ata = [
        [m[0], m[1], m[2], m[3], m[4]],
        [m[1], m[2], m[6], m[4], m[7]],
        [m[2], m[6], m[8], m[7], m[10]],
        [m[3], m[4], m[7], m[11], m[12]],
        [m[4], m[7], m[10], m[12], m[13]],
    ];
    let Some([a, b, c, d, e]) = solve_cholesky(ata, atb) else {
        return UNDEFINED;
    };
    // Back to file units: w = a·u² + … with u = U/radius, w = W/radius.
    let (a, b, c) = (a * inv_radius, b * inv_radius, c * inv_radius);

    // Fundamental forms of the graph surface at the origin.
    let (fe, ff, fg) = (1.0 + d * d, d * e, 1.0 + e * e);
    let normal_len = (1.0 + d * d + e * e).sqrt();
    let (fl, fm, fn_) = (2.0 * a / normal_len, b / normal_len, 2.0 * c / normal_len);
    let det_i = fe * fg - ff * ff;
    // Shape operator S = I⁻¹ II.
    let s11 = (fg * fl - ff * fm) / det_i;
    let s12 = (fg * fm - ff * fn_) / det_i;
    let s21 = (fe * fm - ff * fl) / det_i;
    let s22 = (fe * fn_ - ff * fm) / det_i;
    let half_trace = 0.5 * (s11 + s22);
    let det_s = s11 * s22 - s12 * s21;
    let gap = (half_trace * half_trace - det_s).max(0.0).sqrt();
    // The graph bends away from z on convex surfaces: curvature is minus the eigenvalue.
    let (kmax, kmin) = (-(half_trace - gap), -(half_trace + gap));

    // Direction of kmax: eigenvector of S for the eigenvalue half_trace − gap, in (u, v).
    let lambda = half_trace - gap;
    let (p1, p2) = ((s12, lambda - s11), (lambda - s22, s21));
    let (alpha, beta) = if p1.0.hypot(p1.1) >= p2.0.hypot(p2.1) {
        p1
    } else {
        p2
    };
    let normal = normalize(sub(z, add(scale(x, d), scale(y, e))));
    // Tangent vector α·x_u + β·x_v, with x_u = (1, 0, d), x_v = (0, 1, e) in the local frame.
    let tangent = add(
        add(scale(x, alpha), scale(y, beta)),
        scale(z, alpha * d + beta * e),
    );
    let mut dir_max = normalize(sub(tangent, scale(normal, dot(tangent, normal))));
    if norm(dir_max) == 0.0 {
        // Umbilic: every direction is principal.
        dir_max = normalize(sub(x, scale(normal, dot(x, normal))));
    }
    let dir_min = normalize(cross(normal, dir_max));
    if !(kmax.is_finite() && kmin.is_finite()) {
        return UNDEFINED;
    }
    (kmax, kmin, dir_max, dir_min, normal)
}

/// Solves the symmetric positive definite 5×5 system given by its upper triangle; `None` when
/// it is singular to working precision (a degenerate neighbourhood).
fn solve_cholesky(upper: [[f64; 5]; 5], rhs: [f64; 5]) -> Option<[f64; 5]> {
    let mut l = [[0.0f64; 5]; 5];
    let trace: f64 = (0..5).map(|i| upper[i][i]).sum();
    for j in 0..5 {
        let mut diagonal = upper[j][j];
        for k in 0..j {
            diagonal -= l[j][k] * l[j][k];
        }
        if diagonal.is_nan() || diagonal <= 1e-12 * trace {
            return None;
        }
        let diagonal = diagonal.sqrt();
        l[j][j] = diagonal;
        for i in j + 1..5 {
            let mut sum = upper[j][i];
            for k in 0..j {
                sum -= l[i][k] * l[j][k];
            }
            l[i][j] = sum / diagonal;
        }
    }
    let mut y = [0.0f64; 5];
    for i in 0..5 {
        let mut sum = rhs[i];
        for k in 0..i {
            sum -= l[i][k] * y[k];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0f64; 5];
    for i in (0..5).rev() {
        let mut sum = y[i];
        for k in i + 1..5 {
            sum -= l[k][i] * x[k];
        }
        x[i] = sum / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::solve_cholesky;

    #[test]
    fn cholesky_solves_spd_and_refuses_singular() {
        // A = Bᵀ B + I for a fixed B: symmetric positive definite.
        let b = [
            [1.0, 2.0, 0.0, 1.0, 3.0],
            [0.0, 1.0, 4.0, 2.0, 1.0],
            [2.0, 0.0, 1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0, 1.0, 0.0],
            [0.0, 3.0, 0.0, 1.0, 2.0],
        ];
        let mut a = [[0.0; 5]; 5];
        for i in 0..5 {
            for j in 0..5 {
                a[i][j] = (0..5).map(|k| b[k][i] * b[k][j]).sum::<f64>() + f64::from(i == j);
            }
        }
        let rhs = [1.0, -2.0, 3.0, 0.5, 4.0];
        let x = solve_cholesky(a, rhs).unwrap();
        for i in 0..5 {
            let lhs: f64 = (0..5).map(|j| a[i][j] * x[j]).sum();
            assert!((lhs - rhs[i]).abs() < 1e-10, "row {i}: {lhs} vs {}", rhs[i]);
        }
        assert!(solve_cholesky([[0.0; 5]; 5], rhs).is_none());
    }
}
