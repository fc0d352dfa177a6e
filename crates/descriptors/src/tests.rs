//! Hand-checked surfaces: a sphere, a plane, an asymmetric lump moved, turned and scaled.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::curvature::CurvatureField;
use morphoseg_mesh::descriptors::Part;
use morphoseg_test_support::shapes::icosphere;

use morphoseg_mesh::sphere::SphereCells;

use super::*;

/// A field with the same principal curvatures everywhere.
fn uniform_field(mesh: &Mesh, kmax: f64, kmin: f64) -> CurvatureField {
    let n = mesh.positions.len();
    CurvatureField {
        kmax: vec![kmax; n],
        kmin: vec![kmin; n],
        dir_max: vec![[0.0; 3]; n],
        dir_min: vec![[0.0; 3]; n],
        normals: vec![[0.0; 3]; n],
    }
}

fn part<'a>(values: &'a [f32], layout: &DescriptorLayout, part: Part) -> &'a [f32] {
    &values[layout.range(part)]
}

/// A lumpy, asymmetric closed surface: a sphere stretched along three axes with a bump.
fn lumpy() -> Mesh {
    let mut mesh = icosphere(3);
    for p in &mut mesh.positions {
        let bump = 1.0 + 0.4 * (-(p[0] - 0.8).powi(2) * 8.0).exp();
        *p = [
            3.0 * p[0] * bump,
            1.6 * p[1],
            0.9 * p[2] + 0.2 * p[0] * p[0],
        ];
    }
    mesh
}

#[test]
fn a_sphere_is_all_cap_with_unit_cords_and_a_flat_alpha() {
    let mesh = icosphere(4);
    let field = uniform_field(&mesh, 1.0, 1.0);
    let d = describe(
        &mesh,
        &field,
        &vec![0; mesh.faces.len()],
        1,
        &DescribeParams::default(),
    )
    .unwrap();
    let layout = d.object_layout;
    let shape = part(&d.object, &layout, Part::ShapeIndex);
    // S = +1 (a cap with outward normals) lands in the last non-flat bin.
    assert!((shape[shape.len() - 2] - 1.0).abs() < 1e-6, "{shape:?}");
    // Every face centre is about one mean cord away.
    let rho = part(&d.object, &layout, Part::Rho);
    let at_one = bin(1.0, 3.0, rho.len());
    assert!(rho[at_one - 1] + rho[at_one] > 0.999, "{rho:?}");
    // |cos| of a uniform direction is uniform on [0, 1].
    for value in part(&d.object, &layout, Part::Alpha) {
        assert!((value - 1.0 / 16.0).abs() < 0.01, "{value}");
    }
    // D2 on a sphere of radius R (= the mean cord): density d / 2 over [0, 2].
    let d2 = part(&d.object, &layout, Part::D2);
    let width = 4.0 / d2.len() as f64;
    for (k, value) in d2.iter().enumerate() {
        let (lo, hi) = (k as f64 * width, (k + 1) as f64 * width);
        let expected = if lo >= 2.0 {
            0.0
        } else {
            (hi.min(2.0).powi(2) - lo * lo) / 4.0
        };
        assert!(
            (f64::from(*value) - expected).abs() < 0.01,
            "bin {k}: {value} vs {expected}"
        );
    }
    d.validate().unwrap();
}

fn bin(value: f64, max: f64, bins: usize) -> usize {
    ((value / max * bins as f64) as usize).min(bins - 1)
}

#[test]
fn flat_faces_go_to_the_flat_bin_and_a_plane_is_one_egi_spike() {
    let mesh = Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        faces: vec![[0, 1, 2], [0, 2, 3]],
    };
    let field = uniform_field(&mesh, 0.0, 0.0);
    let d = describe(&mesh, &field, &[0, 0], 1, &DescribeParams::default()).unwrap();
    let shape = part(&d.object, &d.object_layout, Part::ShapeIndex);
    assert_eq!(shape[shape.len() - 1], 1.0);
    let egi = part(&d.object, &d.object_layout, Part::Egi);
    assert_eq!(egi.iter().filter(|v| **v > 0.0).count(), 1);
    // A plane's normal is its third axis.
    assert!(d.frame.axes[2][2].abs() > 0.999_999);
    assert!((d.boundary_fraction - 4.0 / 5.0).abs() < 1e-12);
}

/// Equal histograms, the EGI's under one of the proper axis flips (a symmetric surface leaves
/// the sign of an axis to rounding) and up to a face or two whose normal lies on a cell
/// boundary (rounding decides its side).
fn same_up_to_a_flip(a: &[f32], b: &[f32], layout: &DescriptorLayout) -> bool {
    let egi = layout.range(Part::Egi);
    let others = Part::ALL
        .iter()
        .filter(|p| **p != Part::Egi)
        .all(|p| layout.range(*p).all(|i| (a[i] - b[i]).abs() < 1e-4));
    let cells = SphereCells::new(u32::from(layout.egi_level));
    let flipped = cells.flips.iter().any(|flip| {
        let moved: f32 = flip
            .iter()
            .enumerate()
            .map(|(c, &to)| (a[egi.start + c] - b[egi.start + to as usize]).abs())
            .sum();
        moved < 4e-3
    });
    others && flipped
}

#[test]
fn descriptors_do_not_change_when_the_surface_moves_turns_or_grows() {
    let mesh = lumpy();
    let labels: Vec<u32> = (0..mesh.faces.len())
        .map(|f| u32::from(mesh.triangle(f)[0][0] > 0.5))
        .collect();
    let field = uniform_field(&mesh, 0.7, -0.2);
    let params = DescribeParams::default();
    let before = describe(&mesh, &field, &labels, 2, &params).unwrap();
    // Rotate by a generic rotation, scale by 2.5, translate.
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    let (c2, s2) = (1.1f64.cos(), 1.1f64.sin());
    let moved = Mesh {
        positions: mesh
            .positions
            .iter()
            .map(|p| {
                let q = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
                let r = [q[0], c2 * q[1] - s2 * q[2], s2 * q[1] + c2 * q[2]];
                [2.5 * r[0] + 10.0, 2.5 * r[1] - 3.0, 2.5 * r[2] + 1.0]
            })
            .collect(),
        faces: mesh.faces.clone(),
    };
    let after = describe(
        &moved,
        &uniform_field(&moved, 0.7 / 2.5, -0.2 / 2.5),
        &labels,
        2,
        &params,
    )
    .unwrap();
    assert!(same_up_to_a_flip(
        &before.object,
        &after.object,
        &params.object
    ));
    assert_eq!(before.regions.len(), 2);
    for (a, b) in before.regions.iter().zip(&after.regions) {
        assert!(same_up_to_a_flip(&a.shape, &b.shape, &params.region));
        assert!((a.area_fraction - b.area_fraction).abs() < 1e-12);
        assert!((b.frame.scale / a.frame.scale - 2.5).abs() < 1e-9);
    }
    assert_eq!(before.adjacency, vec![[0, 1]]);
    assert_eq!(before.boundary_fraction, 0.0);
}

#[test]
fn the_frame_is_right_handed_and_sorted_by_spread() {
    let mesh = lumpy();
    let d = describe(
        &mesh,
        &uniform_field(&mesh, 1.0, 0.0),
        &vec![0; mesh.faces.len()],
        1,
        &DescribeParams::default(),
    )
    .unwrap();
    let [e1, e2, e3] = d.frame.axes;
    let det = morphoseg_mesh::mesh::dot(morphoseg_mesh::mesh::cross(e1, e2), e3);
    assert!((det - 1.0).abs() < 1e-9);
    assert!(d.frame.spread[0] >= d.frame.spread[1] && d.frame.spread[1] >= d.frame.spread[2]);
    // The long axis of the stretched sphere is x.
    assert!(e1[0].abs() > 0.99, "{e1:?}");
}

#[test]
fn empty_regions_are_left_out_and_the_rest_share_the_area() {
    let mesh = icosphere(2);
    let labels: Vec<u32> = (0..mesh.faces.len())
        .map(|f| if f % 2 == 0 { 0 } else { 2 })
        .collect();
    let d = describe(
        &mesh,
        &uniform_field(&mesh, 1.0, 1.0),
        &labels,
        3,
        &DescribeParams::default(),
    )
    .unwrap();
    assert_eq!(
        d.regions.iter().map(|r| r.label).collect::<Vec<_>>(),
        vec![0, 2]
    );
    let total: f64 = d.regions.iter().map(|r| r.area_fraction).sum();
    assert!((total - 1.0).abs() < 1e-12);
    d.validate().unwrap();
}

#[test]
fn mismatched_inputs_are_errors() {
    let mesh = icosphere(1);
    let field = uniform_field(&mesh, 1.0, 1.0);
    let params = DescribeParams::default();
    assert!(matches!(
        describe(&mesh, &field, &[0, 0], 1, &params),
        Err(DescribeError::Mismatch {
            what: "region labels",
            ..
        })
    ));
    let labels = vec![0; mesh.faces.len()];
    assert!(matches!(
        describe(&mesh, &field, &labels, 0, &params),
        Err(DescribeError::Label { face: 0, .. })
    ));
    let flat = Mesh {
        positions: vec![[0.0; 3]; 3],
        faces: vec![[0, 1, 2]],
    };
    assert_eq!(
        describe(&flat, &uniform_field(&flat, 0.0, 0.0), &[0], 1, &params),
        Err(DescribeError::NoArea)
    );
}
