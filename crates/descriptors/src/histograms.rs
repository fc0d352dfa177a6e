//! The histograms of one surface (the whole object or one region) in its frame.

use morphoseg_mesh::curvature::CurvatureField;

use morphoseg_mesh::descriptors::{DescriptorLayout, Frame, Part};
use morphoseg_mesh::mesh::{dot, norm, sub};
use morphoseg_mesh::sphere::SphereCells;

use crate::Faces;

/// Cord lengths over the mean cord are binned up to this (the last bin takes the rest).
const RHO_MAX: f64 = 3.0;
/// Sample distances over the mean cord are binned up to this.
const D2_MAX: f64 = 4.0;

/// Shape index and curvedness of every vertex.
pub(crate) struct PointShape {
    shape_index: Vec<f64>,
    curvedness: Vec<f64>,
}

impl PointShape {
    pub fn new(curvature: &CurvatureField) -> Self {
        let shape_index = curvature
            .kmax
            .iter()
            .zip(&curvature.kmin)
            .map(|(&k1, &k2)| std::f64::consts::FRAC_2_PI * (k1 + k2).atan2(k1 - k2))
            .collect();
        let curvedness = curvature
            .kmax
            .iter()
            .zip(&curvature.kmin)
            .map(|(&k1, &k2)| f64::midpoint(k1 * k1, k2 * k2).sqrt())
            .collect();
        Self {
            shape_index,
            curvedness,
        }
    }
}

/// Index of `value` ∈ [0, max] among `bins` equal bins (values beyond go to the last).
fn bin(value: f64, max: f64, bins: usize) -> usize {
    ((value / max * bins as f64) as usize).min(bins - 1)
}

/// All parts of the descriptor of the faces `members`, in `layout`, normalised part by part.
#[allow(clippy::too_many_arguments)] // one call site; a struct would only rename them
pub(crate) fn describe(
    faces: &Faces<'_>,
    members: &[u32],
    frame: &Frame,
    shape: &PointShape,
    layout: &DescriptorLayout,
    cells: &SphereCells,
    samples: usize,
    flat_curvedness: f64,
) -> Vec<f32> {
    let mut values = vec![0.0f64; layout.len()];
    let [alpha, beta, rho, egi, shape_index, d2] = Part::ALL.map(|p| layout.range(p));
    let (na, nb, nr) = (alpha.len(), beta.len(), rho.len());
    let n_shape = shape_index.len() - 1; // the last bin is the flat one
    let [e1, e2, e3] = frame.axes;
    for &f in members {
        let f = f as usize;
        let area = faces.area[f];
        if area == 0.0 {
            continue;
        }
        let cord = sub(faces.centre[f], frame.centroid);
        let length = norm(cord);
        if length > 0.0 {
            values[alpha.start + bin(dot(cord, e1).abs() / length, 1.0, na)] += area;
            values[beta.start + bin(dot(cord, e2).abs() / length, 1.0, nb)] += area;
        }
        values[rho.start + bin(length / frame.scale, RHO_MAX, nr)] += area;
        let n = faces.normal[f];
        let cell = cells.nearest([dot(n, e1), dot(n, e2), dot(n, e3)]);
        values[egi.start + cell as usize] += area;
        for &v in &faces.mesh.faces[f] {
            let v = v as usize;
            let b = if shape.curvedness[v] * frame.scale < flat_curvedness {
                n_shape
            } else {
                bin(shape.shape_index[v] + 1.0, 2.0, n_shape)
            };
            values[shape_index.start + b] += area / 3.0;
        }
    }
    let points = sample_points(faces, members, samples);
    for (i, p) in points.iter().enumerate() {
        for q in &points[i + 1..] {
            values[d2.start + bin(norm(sub(*p, *q)) / frame.scale, D2_MAX, d2.len())] += 1.0;
        }
    }
    for part in [alpha, beta, rho, egi, shape_index, d2] {
        let sum: f64 = values[part.clone()].iter().sum();
        if sum > 0.0 {
            for v in &mut values[part] {
                *v /= sum;
            }
        }
    }
    values.into_iter().map(|v| v as f32).collect()
}

/// `count` points spread over the faces by area: the j-th at quantile (j + ½)/count of the
/// cumulative area, at a point of its face from the additive recurrence of the plastic
/// number (a low-discrepancy sequence on the unit square, folded into the triangle). The
/// same faces in the same order always give the same points.
fn sample_points(faces: &Faces<'_>, members: &[u32], count: usize) -> Vec<[f64; 3]> {
    const PLASTIC: f64 = 1.324_717_957_244_746;
    let (a1, a2) = (1.0 / PLASTIC, 1.0 / (PLASTIC * PLASTIC));
    let mut cumulative = Vec::with_capacity(members.len());
    let mut total = 0.0;
    for &f in members {
        total += faces.area[f as usize];
        cumulative.push(total);
    }
    if total <= 0.0 {
        return Vec::new();
    }
    (0..count)
        .map(|j| {
            let target = (j as f64 + 0.5) / count as f64 * total;
            let i = cumulative
                .partition_point(|&c| c < target)
                .min(members.len() - 1);
            let [a, b, c] = faces.mesh.triangle(members[i] as usize);
            let (mut r, mut s) = ((0.5 + a1 * j as f64).fract(), (0.5 + a2 * j as f64).fract());
            if r + s > 1.0 {
                (r, s) = (1.0 - r, 1.0 - s);
            }
            std::array::from_fn(|k| a[k] + r * (b[k] - a[k]) + s * (c[k] - a[k]))
        })
        .collect()
}
