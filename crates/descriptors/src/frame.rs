//! A surface's own frame: area-weighted centroid, continuous-PCA axes (Vranić), mean cord.

use morphoseg_mesh::descriptors::Frame;
use morphoseg_mesh::mesh::{cross, dot, norm, sub};
use nalgebra::{Matrix3, SymmetricEigen};

use crate::Faces;

/// The frame of the faces `members`.
///
/// The covariance is the exact integral over the triangles (each uniformly dense):
/// `∫ x xᵀ dA = (A/12)·(a aᵀ + b bᵀ + c cᵀ + 9 m mᵀ)` about the centroid, so it does not depend
/// on how the surface is tessellated. Each of the first two axes points to the side with more
/// third moment (`Σ A·sign(x)·x² > 0`), and the third completes a right-handed frame.
pub(crate) fn surface_frame(faces: &Faces<'_>, members: &[u32]) -> Frame {
    let mut area = 0.0;
    let mut centroid = [0.0; 3];
    for &f in members {
        let (a, m) = (faces.area[f as usize], faces.centre[f as usize]);
        area += a;
        for k in 0..3 {
            centroid[k] += a * m[k];
        }
    }
    if area <= 0.0 {
        return Frame {
            axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            scale: 1.0,
            ..Frame::default()
        };
    }
    centroid = centroid.map(|c| c / area);
    let mut covariance = Matrix3::<f64>::zeros();
    let mut mean_cord = 0.0;
    for &f in members {
        let a = faces.area[f as usize];
        let m = sub(faces.centre[f as usize], centroid);
        mean_cord += a * norm(m);
        let [p, q, r] = faces.mesh.triangle(f as usize).map(|p| sub(p, centroid));
        for i in 0..3 {
            for j in 0..3 {
                covariance[(i, j)] +=
                    a / 12.0 * (p[i] * p[j] + q[i] * q[j] + r[i] * r[j] + 9.0 * m[i] * m[j]);
            }
        }
    }
    covariance /= area;
    let eigen = SymmetricEigen::new(covariance);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eigen.eigenvalues[j].total_cmp(&eigen.eigenvalues[i]));
    let axis = |k: usize| {
        let c = eigen.eigenvectors.column(order[k]);
        [c[0], c[1], c[2]]
    };
    let orient = |e: [f64; 3]| {
        let skew: f64 = members
            .iter()
            .map(|&f| {
                let x = dot(sub(faces.centre[f as usize], centroid), e);
                faces.area[f as usize] * x * x.abs()
            })
            .sum();
        if skew < 0.0 { e.map(|v| -v) } else { e }
    };
    let (e1, e2) = (orient(axis(0)), orient(axis(1)));
    let e3 = cross(e1, e2);
    Frame {
        centroid,
        axes: [e1, e2, e3],
        spread: order.map(|i| eigen.eigenvalues[i].max(0.0)),
        scale: if mean_cord > 0.0 {
            mean_cord / area
        } else {
            1.0
        },
    }
}
