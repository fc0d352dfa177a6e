//! Hand-checked shapes (a sphere, tubes, a sheet), scale and winding invariance, the proxy,
//! sampling and determinism.

use super::*;
use morphoseg_test_support::shapes;

fn every_face() -> ThicknessParams {
    ThicknessParams {
        sdf_samples: 0.try_into().unwrap(),
        ..ThicknessParams::default()
    }
}

fn scaled(mesh: &Mesh, factor: f64) -> Mesh {
    Mesh {
        positions: mesh
            .positions
            .iter()
            .map(|p| p.map(|x| x * factor))
            .collect(),
        faces: mesh.faces.clone(),
    }
}

#[test]
fn a_sphere_is_one_and_a_half_radii_thick() {
    // A ray at angle θ to the inward normal crosses a sphere of radius r along the chord
    // 2r·cos θ; over a 120° cone (cos θ uniform in [1/2, 1]) the chords are uniform in [r, 2r]
    // and their mean within one deviation of the median is 1.5 r.
    let mesh = scaled(&shapes::icosphere(4), 3.0);
    let thickness = shape_diameter(&mesh, &every_face()).unwrap();
    assert_eq!(thickness.faces.len(), mesh.faces.len());
    for (&f, &d) in thickness.faces.iter().zip(&thickness.diameter) {
        assert!((d / 4.5 - 1.0).abs() < 0.03, "face {f}: {d}");
    }
}

#[test]
fn a_tube_twice_as_thick_measures_twice_as_thick() {
    let mean = |minor: f64| {
        let mesh = shapes::torus(3.0, minor, 96, 48);
        let t = shape_diameter(&mesh, &every_face()).unwrap();
        assert!(t.faces.len() > mesh.faces.len() * 9 / 10);
        t.diameter.iter().sum::<f64>() / t.diameter.len() as f64
    };
    let ratio = mean(0.6) / mean(0.3);
    assert!((ratio - 2.0).abs() < 0.1, "{ratio}");
}

#[test]
fn thickness_follows_the_scale_and_ignores_the_winding() {
    let mesh = shapes::icosphere(3);
    let base = shape_diameter(&mesh, &every_face()).unwrap();
    for factor in [1e-80, 1e-3, 1e3, 1e80] {
        let t = shape_diameter(&scaled(&mesh, factor), &every_face()).unwrap();
        assert_eq!(t.faces, base.faces);
        for (a, b) in t.diameter.iter().zip(&base.diameter) {
            assert!((a / factor / b - 1.0).abs() < 1e-9, "{factor}: {a} vs {b}");
        }
    }
    // Faces wound inwards: the inside is found from the signed volume. (The ray-triangle test
    // sees the corners in another order: lengths change in their last bits, which can move a
    // ray across the edge of a face's outlier window, one ray of 16: a few per cent on that
    // face, nothing on the mean.)
    let flipped = Mesh {
        positions: mesh.positions.clone(),
        faces: mesh.faces.iter().map(|&[a, b, c]| [a, c, b]).collect(),
    };
    let t = shape_diameter(&flipped, &every_face()).unwrap();
    assert_eq!(t.faces, base.faces);
    for (a, b) in t.diameter.iter().zip(&base.diameter) {
        assert!((a / b - 1.0).abs() < 0.05, "{a} vs {b}");
    }
    let mean = |d: &[f64]| d.iter().sum::<f64>() / d.len() as f64;
    assert!((mean(&t.diameter) / mean(&base.diameter) - 1.0).abs() < 1e-3);
}

#[test]
fn an_open_sheet_has_no_thickness() {
    let sheet = Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        faces: vec![[0, 1, 2], [0, 2, 3]],
    };
    let t = shape_diameter(&sheet, &every_face()).unwrap();
    assert!(t.faces.is_empty() && t.diameter.is_empty());
    assert_eq!(t.face_count, 2);
    let empty = Mesh {
        positions: Vec::new(),
        faces: Vec::new(),
    };
    assert_eq!(
        shape_diameter(&empty, &every_face()).unwrap(),
        Thickness::default()
    );
}

#[test]
fn samples_are_spread_over_the_faces() {
    let mesh = shapes::icosphere(4);
    let params = ThicknessParams {
        sdf_samples: 100.try_into().unwrap(),
        ..ThicknessParams::default()
    };
    let t = shape_diameter(&mesh, &params).unwrap();
    assert_eq!(t.faces.len(), 100);
    assert!(
        t.faces
            .windows(2)
            .all(|w| w[1] - w[0] == 51 || w[1] - w[0] == 52)
    );
    assert!(t.validate().is_ok());
}

#[test]
fn the_proxy_of_a_large_mesh_measures_what_the_mesh_measures() {
    let mesh = shapes::torus(3.0, 0.5, 384, 96); // 73,728 faces
    let exact = shape_diameter(
        &mesh,
        &ThicknessParams {
            sdf_samples: 500.try_into().unwrap(),
            sdf_proxy: 0.try_into().unwrap(),
            ..ThicknessParams::default()
        },
    )
    .unwrap();
    let proxied = shape_diameter(
        &mesh,
        &ThicknessParams {
            sdf_samples: 500.try_into().unwrap(),
            sdf_proxy: 5000.try_into().unwrap(),
            ..ThicknessParams::default()
        },
    )
    .unwrap();
    assert_eq!(proxied.faces, exact.faces);
    for (a, b) in proxied.diameter.iter().zip(&exact.diameter) {
        assert!((a / b - 1.0).abs() < 0.1, "{a} vs {b}");
    }
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let mesh = shapes::torus(2.0, 0.4, 64, 32);
    let run = |threads| {
        morphoseg_test_support::on_threads(threads, || {
            shape_diameter(&mesh, &every_face()).unwrap()
        })
    };
    assert_eq!(run(1), run(3));
}

#[test]
fn parameters_out_of_range_cannot_be_made() {
    assert!(SdfRays::try_from(0).is_err());
    assert!(SdfCone::try_from(180.0).is_err());
    assert!(SdfCone::try_from(f64::NAN).is_err());
    assert_eq!(
        "0".parse::<SdfRays>().unwrap_err(),
        format!("must be {}", SdfRays::RULE)
    );
}
