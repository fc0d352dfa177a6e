//! The benchmark metrics on hand-checked tiny meshes, and against the per-model reference values
//! of the 38-model Princeton subset (`../shared/testdata/psb/reference_metrics.json`: human
//! pairs, None, Every).

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use morphoseg_eval::{Metrics, compare, evaluate, mean_metrics};
use morphoseg_mesh::Mesh;

/// A unit square split into 4 triangles around its centre, faces 0..4 counter-clockwise from
/// the bottom: areas all 1/4.
fn square() -> Mesh {
    Mesh {
        positions: vec![
            [0., 0., 0.],
            [1., 0., 0.],
            [1., 1., 0.],
            [0., 1., 0.],
            [0.5, 0.5, 0.],
        ],
        faces: vec![[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
    }
}

#[test]
fn identical_segmentations_score_zero() {
    let m = compare(&square(), &[0, 0, 1, 1], &[5, 5, 7, 7])
        .unwrap()
        .metrics;
    assert_eq!(m.rand_index, 0.0);
    assert_eq!(m.hamming, 0.0);
    assert_eq!((m.gce, m.lce), (0.0, 0.0));
    assert_eq!(m.cut_discrepancy, Some(0.0));
}

#[test]
fn hand_computed_four_face_case() {
    // Ours: {0,1} {2,3}; truth: {0} {1,2,3}.
    let c = compare(&square(), &[0, 0, 1, 1], &[0, 1, 1, 1]).unwrap();
    assert_eq!((c.segments, c.reference_segments), (2, 2));
    let m = c.metrics;
    // Pairs (6): together in ours {01, 23}; in truth {12, 13, 23}; in both {23}.
    // Disagreements = 2 + 3 − 2·1 = 3 → 3/6.
    assert!((m.rand_index - 0.5).abs() < 1e-12);
    // Rm: truth {0}: best overlap 1/4, missing 0; truth {1,2,3}: best 1/2, missing 1/4 → 1/4.
    // Rf: ours {0,1}: best 1/4 → 1/4 missing; ours {2,3}: best 1/2 → 0 → 1/4.
    assert!((m.hamming_rm - 0.25).abs() < 1e-12 && (m.hamming_rf - 0.25).abs() < 1e-12);
    // GCE: e12 per face: f0 (0,0): 1 − (1/4)/(1/2) = 1/2; f1 (0,1): 1/2; f2, f3 (1,1): 0
    //   → Σ = 1; e21: f0: 0; f1: 1 − (1/4)/(3/4) = 2/3; f2, f3: 1 − (2/4)/(3/4) = 1/3 each
    //   → Σ = 4/3. GCE = min(1, 4/3)/4 = 1/4. LCE = (0 + 1/2 + 0 + 0)/4 = 1/8.
    assert!((m.gce - 0.25).abs() < 1e-12, "{}", m.gce);
    assert!((m.lce - 0.125).abs() < 1e-12, "{}", m.lce);
    // Cut vertices: ours {0, 2, 4} (edges 2–4, 0–4), truth {0, 1, 4} (edges 1–4, 0–4).
    // Vertex 1 (truth) to ours: via 4, √½; vertex 2 (ours) to truth: via 4, √½; the others
    // are on both cuts. Summed over both cuts, divided by the mean cut size (3 + 3) / 2 and by
    // the average radius (every centroid is 1/3 from the centre).
    let expected = (2.0 * 0.5f64.sqrt() / 3.0) / (1.0 / 3.0);
    assert!(
        (m.cut_discrepancy.unwrap() - expected).abs() < 1e-12,
        "{:?}",
        m.cut_discrepancy
    );
}

#[test]
fn labels_are_split_into_connected_components_and_degenerate_cases_hold() {
    // Label 0 on two faces that touch only at the centre vertex: two segments after splitting.
    let c = compare(&square(), &[0, 1, 0, 1], &[0, 0, 0, 0]).unwrap();
    assert_eq!(c.segments, 4);
    // None against anything: GCE = LCE = 0 by rule, no Cut Discrepancy.
    assert_eq!((c.metrics.gce, c.metrics.lce), (0.0, 0.0));
    assert_eq!(c.metrics.cut_discrepancy, None);
    assert!(compare(&square(), &[0, 0, 0], &[0, 0, 0, 0]).is_err());
}

fn psb() -> PathBuf {
    morphoseg_test_support::shared_testdata("psb")
}

fn close(ours: &Metrics, reference: &serde_json::Value, model: &str, row: &str) {
    let get = |key: &str| reference[key].as_f64();
    for (key, value) in [
        ("rand_index", ours.rand_index),
        ("hamming", ours.hamming),
        ("hamming_rm", ours.hamming_rm),
        ("hamming_rf", ours.hamming_rf),
        ("gce", ours.gce),
        ("lce", ours.lce),
    ] {
        let expected = get(key).unwrap();
        assert!(
            (value - expected).abs() < 1e-3,
            "model {model} {row} {key}: {value} vs {expected}"
        );
    }
    match (ours.cut_discrepancy, get("cut_discrepancy")) {
        (Some(a), Some(b)) => assert!((a - b).abs() < 1e-3, "model {model} {row} CD: {a} vs {b}"),
        (None, None) => {}
        (a, b) => panic!("model {model} {row} CD: {a:?} vs {b:?}"),
    }
}

/// Issue #5 acceptance: the per-model Human / None / Every values within 1e-3, all 38 models.
#[test]
#[ignore = "needs ../shared/testdata: cargo xtask test runs it (its shared-data suite)"]
fn reference_metrics_of_the_psb_subset() {
    let psb = psb();
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(psb.join("reference_metrics.json")).unwrap())
            .unwrap();
    let models = reference.as_object().unwrap();
    assert_eq!(models.len(), 38);
    for (model, rows) in models {
        let mesh = morphoseg_io::read_mesh(&psb.join(format!("data/off/{model}.off")))
            .unwrap()
            .mesh;
        let faces = mesh.faces.len();
        let mut truths: Vec<(String, Vec<u32>)> =
            std::fs::read_dir(psb.join(format!("data/seg/Benchmark/{model}")))
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.extension().is_some_and(|x| x == "seg"))
                .map(|p| {
                    (
                        p.display().to_string(),
                        morphoseg_io::read_seg(&p, Some(faces)).unwrap(),
                    )
                })
                .collect();
        // Pairs (first, second) in file-name order, as the reference values were made.
        truths.sort();
        let truths: Vec<Vec<u32>> = truths.into_iter().map(|(_, t)| t).collect();
        let none = vec![0u32; faces];
        let every: Vec<u32> = (0..faces as u32).collect();
        let mut pairs = Vec::new();
        for i in 0..truths.len() {
            for j in i + 1..truths.len() {
                pairs.push(compare(&mesh, &truths[i], &truths[j]).unwrap().metrics);
            }
        }
        close(&mean_metrics(&pairs), &rows["human"], model, "human");
        close(
            &evaluate(&mesh, &none, &truths).unwrap(),
            &rows["none"],
            model,
            "none",
        );
        close(
            &evaluate(&mesh, &every, &truths).unwrap(),
            &rows["every"],
            model,
            "every",
        );
    }
}
