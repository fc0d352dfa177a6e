//! Rusinkiewicz, "Estimating curvatures and their derivatives on triangle meshes", 3DPVT 2004,
//! following trimesh2 (`TriMesh_normals.cc`, `TriMesh_pointareas.cc`, `TriMesh_curvature.cc`):
//!
//! 1. vertex normals with Max's (1999) weights, exact for vertices on a sphere;
//! 2. Voronoi corner areas restricted to each triangle (obtuse triangles handled exactly);
//! 3. per face, the second fundamental form fitted by least squares to the normal differences
//!    along the three edges;
//! 4. per vertex, the corner-area-weighted average of the incident face tensors, each rotated
//!    into the vertex frame;
//! 5. one Jacobi rotation to principal values, stored as signed `kmax ≥ kmin` (trimesh2 orders
//!    by absolute value instead).

use morphoseg_mesh::Mesh;
use morphoseg_mesh::curvature::CurvatureField;
use morphoseg_mesh::locality::LocalityOrder;
use morphoseg_mesh::mesh::{add, cross, dot, norm, normalize, scale, sub};
use rayon::prelude::*;

use crate::neighbourhood::{VertexCorners, vertex_normals};

type Vec3 = [f64; 3];

/// A symmetric 2×2 tensor `[[ku, kuv], [kuv, kv]]` in some tangent frame.
#[derive(Clone, Copy, Debug, Default)]
struct Tensor {
    ku: f64,
    kuv: f64,
    kv: f64,
}

pub fn curvature(mesh: &Mesh) -> CurvatureField {
    // On a scattered mesh every corner of the per-vertex passes misses the cache: compute on
    // the mesh in locality order, its corners visited in file order (the same sums, bit for
    // bit), and carry the field back. Bumpy sphere of 1.31M faces, written by subdivision:
    // curvature stage 0.91 s -> 0.4 s.
    let Some(order) = LocalityOrder::when_scattered(mesh) else {
        return curvature_with(mesh, &VertexCorners::new(mesh));
    };
    let local = order.apply(mesh);
    curvature_with(&local, &VertexCorners::ranked(&local, &order.old_face))
        .gathered(&order.new_vertex)
}

/// The field of `mesh`, each vertex summing over its corners in the order `corners` lists them.
pub(crate) fn curvature_with(mesh: &Mesh, corners: &VertexCorners) -> CurvatureField {
    let normals = vertex_normals(mesh, corners);
    let corner_areas: Vec<[f64; 3]> = (0..mesh.faces.len())
        .into_par_iter()
        .map(|f| corner_areas(mesh.triangle(f)))
        .collect();
    let face_tensors: Vec<Option<(Vec3, Vec3, Tensor)>> = (0..mesh.faces.len())
        .into_par_iter()
        .map(|f| face_tensor(mesh, &normals, f))
        .collect();

    // One pass per vertex: frame, corner-weighted tensor, principal values, written straight
    // into the output arrays (no per-vertex intermediates: at 10⁶ vertices those cost more in
    // first-touched memory than in arithmetic). Each vertex sums its corners in face order, so
    // the result does not depend on threads.
    let n = mesh.positions.len();
    let mut field = CurvatureField {
        kmax: vec![0.0; n],
        kmin: vec![0.0; n],
        dir_max: vec![[0.0; 3]; n],
        dir_min: vec![[0.0; 3]; n],
        normals: Vec::new(),
    };
    (
        field.kmax.par_iter_mut(),
        field.kmin.par_iter_mut(),
        field.dir_max.par_iter_mut(),
        field.dir_min.par_iter_mut(),
    )
        .into_par_iter()
        .enumerate()
        .with_min_len(1 << 10)
        .for_each(|(v, (kmax, kmin, dir_max, dir_min))| {
            let normal = normals[v];
            if norm(normal) == 0.0 {
                return;
            }
            let (pu, pv) = initial_frame(mesh, normal, corners, v);
            let point_area: f64 = corners
                .of(v)
                .iter()
                .map(|&c| corner_areas[c as usize / 3][c as usize % 3])
                .sum();
            let mut acc = Tensor::default();
            if point_area > 0.0 {
                for &c in corners.of(v) {
                    let (f, j) = (c as usize / 3, c as usize % 3);
                    let Some((t, b, tensor)) = face_tensors[f] else {
                        continue;
                    };
                    let projected = project_tensor(t, b, tensor, pu, pv);
                    let weight = corner_areas[f][j] / point_area;
                    acc.ku += weight * projected.ku;
                    acc.kuv += weight * projected.kuv;
                    acc.kv += weight * projected.kv;
                }
            }
            (*kmax, *kmin, *dir_max, *dir_min) = diagonalize(pu, pv, acc, normal);
        });
    field.normals = normals;
    field
}

/// Voronoi areas of the three corners of a triangle, restricted to the triangle; they sum to
/// its area. Zero for a degenerate triangle.
pub fn corner_areas(p: [Vec3; 3]) -> [f64; 3] {
    let e = [sub(p[2], p[1]), sub(p[0], p[2]), sub(p[1], p[0])];
    let area = 0.5 * norm(cross(e[0], e[1]));
    let l2 = e.map(|x| dot(x, x));
    let bcw = [0, 1, 2].map(|j| l2[j] * (l2[(j + 1) % 3] + l2[(j + 2) % 3] - l2[j]));
    if area <= 0.0 {
        return [0.0; 3];
    }
    let mut corners = [0.0; 3];
    if let Some(obtuse) = (0..3).find(|&j| bcw[j] <= 0.0) {
        // The two acute corners get the right triangles cut off by the perpendicular bisectors
        // of their edges to the obtuse corner; the obtuse corner gets the rest.
        let (k1, k2) = ((obtuse + 1) % 3, (obtuse + 2) % 3);
        // Edge joining `obtuse` and `k` is the one opposite the third corner.
        corners[k1] = -0.25 * l2[k2] * area / dot(e[obtuse], e[k2]);
        corners[k2] = -0.25 * l2[k1] * area / dot(e[obtuse], e[k1]);
        corners[obtuse] = area - corners[k1] - corners[k2];
    } else {
        let scale = 0.5 * area / (bcw[0] + bcw[1] + bcw[2]);
        for j in 0..3 {
            corners[j] = scale * (bcw[(j + 1) % 3] + bcw[(j + 2) % 3]);
        }
    }
    corners
}

/// A tangent frame at `v` from an incident edge (the last in face order, as trimesh2).
fn initial_frame(mesh: &Mesh, normal: Vec3, corners: &VertexCorners, v: usize) -> (Vec3, Vec3) {
    let Some(&c) = corners.of(v).last() else {
        return ([0.0; 3], [0.0; 3]);
    };
    let (f, j) = (c as usize / 3, c as usize % 3);
    let face = mesh.faces[f];
    let edge = sub(
        mesh.positions[face[(j + 1) % 3] as usize],
        mesh.positions[face[j] as usize],
    );
    let u = normalize(cross(edge, normal));
    (u, cross(normal, u))
}

/// The second fundamental form of face `f` in its own frame `(t, b)`, fitted to the vertex
/// normal differences along its edges; `None` when the fit is singular (degenerate face).
fn face_tensor(mesh: &Mesh, normals: &[Vec3], f: usize) -> Option<(Vec3, Vec3, Tensor)> {
    let p = mesh.triangle(f);
    let face = mesh.faces[f];
    let e = [sub(p[2], p[1]), sub(p[0], p[2]), sub(p[1], p[0])];
    let t = normalize(e[0]);
    let n = cross(e[0], e[1]);
    let b = normalize(cross(n, t));
    let (mut w, mut m) = ([[0.0; 3]; 3], [0.0; 3]);
    for j in 0..3 {
        let u = dot(e[j], t);
        let v = dot(e[j], b);
        w[0][0] += u * u;
        w[0][1] += u * v;
        w[2][2] += v * v;
        // Same direction as e[j] = p[j+2] - p[j+1].
        let dn = sub(
            normals[face[(j + 2) % 3] as usize],
            normals[face[(j + 1) % 3] as usize],
        );
        let (dnt, dnb) = (dot(dn, t), dot(dn, b));
        m[0] += dnt * u;
        m[1] += dnt * v + dnb * u;
        m[2] += dnb * v;
    }
    w[1][1] = w[0][0] + w[2][2];
    w[1][2] = w[0][1];
    w[1][0] = w[0][1];
    w[2][1] = w[1][2];
    let [ku, kuv, kv] = solve_ldlt(w, m)?;
    Some((t, b, Tensor { ku, kuv, kv }))
}

/// Solves the symmetric positive definite 3×3 system `a x = b` by LDLᵀ; `None` when a pivot is
/// not positive (as trimesh2's `ldltdc`).
fn solve_ldlt(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let mut l = [[0.0; 3]; 3];
    let mut d = [0.0; 3];
    for i in 0..3 {
        let mut sum = a[i][i];
        for k in 0..i {
            sum -= l[i][k] * l[i][k] * d[k];
        }
        if sum <= 0.0 || !sum.is_finite() {
            return None;
        }
        d[i] = sum;
        l[i][i] = 1.0;
        for r in i + 1..3 {
            let mut s = a[r][i];
            for k in 0..i {
                s -= l[r][k] * l[i][k] * d[k];
            }
            l[r][i] = s / d[i];
        }
    }
    let mut y = [0.0; 3];
    for i in 0..3 {
        y[i] = b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>();
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        x[i] = y[i] / d[i] - (i + 1..3).map(|k| l[k][i] * x[k]).sum::<f64>();
    }
    Some(x)
}

/// Rotates the frame `(u, v)` about `old_normal × new_normal` so that its normal `u × v` becomes
/// `new_normal` (the minimal rotation).
fn rotate_frame(u: Vec3, v: Vec3, new_normal: Vec3) -> (Vec3, Vec3) {
    let old_normal = cross(u, v);
    let ndot = dot(old_normal, new_normal);
    if ndot <= -1.0 {
        return (scale(u, -1.0), scale(v, -1.0));
    }
    let perp_old = sub(new_normal, scale(old_normal, ndot));
    let dperp = scale(add(old_normal, new_normal), 1.0 / (1.0 + ndot));
    (
        sub(u, scale(dperp, dot(u, perp_old))),
        sub(v, scale(dperp, dot(v, perp_old))),
    )
}

/// Re-expresses a tensor given in frame `(old_u, old_v)` in the frame `(new_u, new_v)`, after
/// rotating the new frame into the old frame's plane.
fn project_tensor(old_u: Vec3, old_v: Vec3, t: Tensor, new_u: Vec3, new_v: Vec3) -> Tensor {
    let (ru, rv) = rotate_frame(new_u, new_v, cross(old_u, old_v));
    let (u1, v1) = (dot(ru, old_u), dot(ru, old_v));
    let (u2, v2) = (dot(rv, old_u), dot(rv, old_v));
    Tensor {
        ku: t.ku * u1 * u1 + 2.0 * t.kuv * u1 * v1 + t.kv * v1 * v1,
        kuv: t.ku * u1 * u2 + t.kuv * (u1 * v2 + u2 * v1) + t.kv * v1 * v2,
        kv: t.ku * u2 * u2 + 2.0 * t.kuv * u2 * v2 + t.kv * v2 * v2,
    }
}

/// Principal curvatures and directions of a vertex tensor: `(kmax, kmin, dir_max, dir_min)`.
fn diagonalize(u: Vec3, v: Vec3, t: Tensor, normal: Vec3) -> (f64, f64, Vec3, Vec3) {
    let (ru, rv) = rotate_frame(u, v, normal);
    let (c, s, tt) = if t.kuv == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        let h = 0.5 * (t.kv - t.ku) / t.kuv;
        let tt = if h < 0.0 {
            1.0 / (h - (1.0 + h * h).sqrt())
        } else {
            1.0 / (h + (1.0 + h * h).sqrt())
        };
        let c = 1.0 / (1.0 + tt * tt).sqrt();
        (c, tt * c, tt)
    };
    let k1 = t.ku - tt * t.kuv;
    let k2 = t.kv + tt * t.kuv;
    let d1 = normalize(sub(scale(ru, c), scale(rv, s)));
    let d2 = normalize(add(scale(ru, s), scale(rv, c)));
    if k1 >= k2 {
        (k1, k2, d1, normalize(cross(normal, d1)))
    } else {
        (k2, k1, d2, normalize(cross(normal, d2)))
    }
}

#[cfg(test)]
mod tests {
    use super::{VertexCorners, corner_areas, curvature, curvature_with, solve_ldlt};
    use morphoseg_mesh::locality::is_scattered;
    use morphoseg_test_support::shapes;

    #[test]
    fn a_scattered_mesh_computed_in_locality_order_gives_the_same_bits() {
        let mut mesh = shapes::benchmark_icosphere(6);
        for p in &mut mesh.positions {
            let r = 1.0 + 0.08 * (5.0 * p[0]).sin() * (6.0 * p[1]).sin() * (7.0 * p[2]).sin();
            *p = p.map(|c| c * r);
        }
        // A face with a repeated vertex (two corners of one vertex in one face), and a vertex
        // no face uses.
        mesh.faces.push([3, 3, 40]);
        mesh.positions.push([9.0, 9.0, 9.0]);
        assert!(is_scattered(&mesh), "the fixture takes the reordered path");
        let reordered = curvature(&mesh);
        let plain = curvature_with(&mesh, &VertexCorners::new(&mesh));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let bits3 = |v: &[[f64; 3]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&reordered.kmax), bits(&plain.kmax));
        assert_eq!(bits(&reordered.kmin), bits(&plain.kmin));
        assert_eq!(bits3(&reordered.dir_max), bits3(&plain.dir_max));
        assert_eq!(bits3(&reordered.dir_min), bits3(&plain.dir_min));
        assert_eq!(bits3(&reordered.normals), bits3(&plain.normals));
    }

    #[test]
    fn corner_areas_of_an_acute_and_an_obtuse_triangle() {
        // Equilateral: a third each.
        let h = 3f64.sqrt() / 2.0;
        let a = corner_areas([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, h, 0.0]]);
        for c in a {
            assert!((c - h / 6.0).abs() < 1e-15);
        }
        // Obtuse at corner 2 (apex at (0.5, 0.1)): area 0.05. The acute corners get the right
        // triangles under the bisectors of their edges to corner 2, not Meyer's A/4.
        let a = corner_areas([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.1, 0.0]]);
        let area = 0.05;
        assert!((a.iter().sum::<f64>() - area).abs() < 1e-15);
        // Edge 0–2 has length² 0.26; the right triangle at corner 0 with legs |e|/2 and
        // |e|/2·tan(θ0), tan θ0 = 0.2: area = 0.26 · 0.2 / 8.
        let expected = 0.26 * 0.2 / 8.0;
        assert!(
            (a[0] - expected).abs() < 1e-15 && (a[1] - expected).abs() < 1e-15,
            "{a:?}"
        );
        assert!((a[2] - (area - 2.0 * expected)).abs() < 1e-15);
    }

    #[test]
    fn ldlt_solves_spd_and_refuses_singular() {
        let a = [[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]];
        let x = solve_ldlt(a, [1.0, 2.0, 3.0]).unwrap();
        for (r, &rhs) in a.iter().zip(&[1.0, 2.0, 3.0]) {
            let lhs: f64 = r.iter().zip(&x).map(|(a, b)| a * b).sum();
            assert!((lhs - rhs).abs() < 1e-12);
        }
        assert!(solve_ldlt([[0.0; 3]; 3], [1.0; 3]).is_none());
    }
}
