//! The quadric fit against analytic surfaces, clean and with normal noise: sphere, cylinder,
//! irregular torus; the acceptance bounds of issue #3.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use morphoseg_curvature::{
    CurvatureField, CurvatureParams, DEFAULT_QUADRIC_RINGS, compute_curvature,
};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{add, norm, scale, sub};
use morphoseg_test_support::shapes;

fn quadric(mesh: &Mesh, rings: u32) -> CurvatureField {
    let params = CurvatureParams {
        method: morphoseg_curvature::Method::Quadric,
        rings: i64::from(rings).try_into().unwrap(),
    };
    compute_curvature(mesh, &params).unwrap()
}

fn rms(errors: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = errors.fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    (sum / n as f64).sqrt()
}

fn mean_edge_length(mesh: &Mesh) -> f64 {
    let total: f64 = mesh
        .faces
        .iter()
        .flat_map(|f| (0..3).map(move |j| (f[j], f[(j + 1) % 3])))
        .map(|(a, b)| norm(sub(mesh.positions[a as usize], mesh.positions[b as usize])))
        .sum();
    total / (3 * mesh.faces.len()) as f64
}

/// Standard normal samples from SplitMix64 + Box–Muller (deterministic).
fn gaussians(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (((z ^ (z >> 31)) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    move || (-2.0 * next().ln()).sqrt() * (std::f64::consts::TAU * next()).cos()
}

/// Moves every vertex along its true normal by σ = `noise` × mean edge length.
fn with_normal_noise(mesh: &Mesh, noise: f64, normal: impl Fn([f64; 3]) -> [f64; 3]) -> Mesh {
    let sigma = noise * mean_edge_length(mesh);
    let mut gaussian = gaussians(99);
    Mesh {
        positions: mesh
            .positions
            .iter()
            .map(|&p| add(p, scale(normal(p), sigma * gaussian())))
            .collect(),
        faces: mesh.faces.clone(),
    }
}

const BIG_R: f64 = 1.0;
const SMALL_R: f64 = 0.4;

fn torus_normal(p: [f64; 3]) -> [f64; 3] {
    let rho = p[0].hypot(p[1]);
    let centre = [BIG_R * p[0] / rho, BIG_R * p[1] / rho, 0.0];
    let d = sub(p, centre);
    scale(d, 1.0 / norm(d))
}

fn torus_mean_curvature(p: [f64; 3]) -> f64 {
    let rho = p[0].hypot(p[1]);
    let cos_v = (rho - BIG_R) / SMALL_R;
    0.5 * (1.0 / SMALL_R + cos_v / (BIG_R + SMALL_R * cos_v))
}

/// H rms of the quadric fit on the ~100k-face irregular torus; errors are measured at the
/// un-noised points.
fn irregular_torus_h_rms(noise: f64, rings: u32) -> f64 {
    let clean = shapes::jittered_torus(BIG_R, SMALL_R, 355, 141, 0.25, 7);
    let mesh = with_normal_noise(&clean, noise, torus_normal);
    let field = quadric(&mesh, rings);
    rms((0..clean.positions.len())
        .map(|v| 0.5 * (field.kmax[v] + field.kmin[v]) - torus_mean_curvature(clean.positions[v])))
}

#[test]
#[ignore = "measurement: cargo test -p morphoseg-curvature --release -- --ignored --nocapture"]
fn measure_rings_on_the_irregular_torus() {
    for rings in 1..=6 {
        let row: Vec<String> = [0.0, 0.02, 0.1]
            .iter()
            .map(|&noise| format!("{:.4}", irregular_torus_h_rms(noise, rings)))
            .collect();
        eprintln!(
            "rings {rings}: H rms clean / n0.02 / n0.1 = {}",
            row.join(" / ")
        );
    }
}

/// Issue #3 acceptance: H rms ≤ 0.02 clean and ≤ 0.15 at normal noise 0.02 × mean edge.
#[test]
fn irregular_torus_100k_faces_meets_the_accuracy_bounds() {
    let clean = irregular_torus_h_rms(0.0, DEFAULT_QUADRIC_RINGS);
    let noisy = irregular_torus_h_rms(0.02, DEFAULT_QUADRIC_RINGS);
    eprintln!("quadric rings {DEFAULT_QUADRIC_RINGS}: H rms clean {clean:.4}, n0.02 {noisy:.4}");
    assert!(clean <= 0.02, "clean H rms {clean}");
    assert!(noisy <= 0.15, "noisy H rms {noisy}");
}

#[test]
fn sphere_of_radius_r_has_both_curvatures_near_one_over_r() {
    for radius in [1.0, 0.01, 250.0] {
        let mesh = Mesh {
            positions: shapes::icosphere(5)
                .positions
                .iter()
                .map(|p| p.map(|c| c * radius))
                .collect(),
            faces: shapes::icosphere(5).faces,
        };
        let field = quadric(&mesh, 2);
        for v in 0..mesh.positions.len() {
            for k in [field.kmax[v], field.kmin[v]] {
                assert!((k * radius - 1.0).abs() < 2e-3, "r={radius} v={v}: {k}");
            }
            assert!(field.kmax[v] >= field.kmin[v]);
            // The fitted normal is the outward radial direction.
            let radial = scale(mesh.positions[v], 1.0 / radius);
            assert!(norm(sub(field.normals[v], radial)) < 1e-3);
        }
    }
}

#[test]
fn cylinder_gives_one_over_r_and_zero_with_axial_minimal_direction() {
    let radius = 0.5;
    let mesh = shapes::jittered_cylinder(radius, 2.0, 120, 96, 0.2, 3);
    // Two rings span about 0.13 radians of the circle here: the parabola's bias on a circle is
    // a fraction of a percent.
    let field = quadric(&mesh, 2);
    let interior: Vec<usize> = (0..mesh.positions.len())
        .filter(|&v| mesh.positions[v][2].abs() < 0.6)
        .collect();
    let kmax_rms = rms(interior.iter().map(|&v| field.kmax[v] - 1.0 / radius));
    let kmin_rms = rms(interior.iter().map(|&v| field.kmin[v]));
    eprintln!("cylinder: kmax rms {kmax_rms:.2e}, kmin rms {kmin_rms:.2e}");
    assert!(kmax_rms < 1e-2 && kmin_rms < 5e-3);
    for &v in &interior {
        // kmin runs along the axis.
        assert!(
            field.dir_min[v][2].abs() > 0.99,
            "vertex {v}: {:?}",
            field.dir_min[v]
        );
    }
}

#[test]
fn boundary_isolated_and_tiny_components_stay_finite() {
    // A single triangle (3 vertices: too few for a fit), an isolated vertex, and an open
    // grid patch whose boundary vertices have one-sided neighbourhoods.
    let mut mesh = shapes::jittered_cylinder(1.0, 1.0, 6, 8, 0.1, 1);
    let base = mesh.positions.len() as u32;
    mesh.positions.extend([
        [5.0, 0.0, 0.0],
        [6.0, 0.0, 0.0],
        [5.0, 1.0, 0.0],
        [9.0, 9.0, 9.0],
    ]);
    mesh.faces.push([base, base + 1, base + 2]);
    let field = quadric(&mesh, 2);
    assert!(field.kmax.iter().chain(&field.kmin).all(|k| k.is_finite()));
    for v in base as usize..mesh.positions.len() {
        assert_eq!((field.kmax[v], field.kmin[v]), (0.0, 0.0), "vertex {v}");
    }
    // Flat triangle fan: zero curvature, not NaN, even though it is exactly planar.
    let flat = Mesh {
        positions: (0..9)
            .map(|i| [f64::from(i % 3), f64::from(i / 3), 0.0])
            .collect(),
        faces: vec![
            [0, 1, 4],
            [0, 4, 3],
            [1, 2, 5],
            [1, 5, 4],
            [3, 4, 7],
            [3, 7, 6],
            [4, 5, 8],
            [4, 8, 7],
        ],
    };
    let field = quadric(&flat, 1);
    assert!(
        field
            .kmax
            .iter()
            .chain(&field.kmin)
            .all(|k| k.abs() < 1e-12)
    );
}
