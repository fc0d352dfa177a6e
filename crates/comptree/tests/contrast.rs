//! The region-level thickness contrast of [`Ranking`], checked by hand on a path graph.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used)]

use morphoseg_comptree::{Attribute, Ranking, Selection, hierarchy, select};
use morphoseg_mesh::graph::EdgeWeightedGraph;

/// Three basins on a path of six unit-area vertices: A = {0, 1} at level 1, B = {2, 3} at
/// level 2, C = {4, 5} at level 1, separated by passes at 4 (A–B) and 6 (AB–C).
///
/// By volume, B meets A at 4 holding 2·(4 − 2) = 4 against A's 2·(4 − 1) = 6, so B goes
/// extinct with 4; C meets AB at 6 holding 2·(6 − 1) = 10 against AB's 6 + 4 + 4·(6 − 4) = 18,
/// so C goes extinct with 10; A never does.
fn three_basins() -> EdgeWeightedGraph {
    let edges = (0..5).map(|i| [i, i + 1]).collect();
    EdgeWeightedGraph::from_edges(6, edges, vec![1.0, 4.0, 2.0, 6.0, 1.0]).unwrap()
}

const AREAS: [f64; 6] = [1.0; 6];

fn extinction(values: Option<&[f64]>, weight: f64) -> Vec<f64> {
    let ranking = Ranking {
        attribute: Attribute::Volume,
        contrast: values.map(|v| (v, weight)),
    };
    hierarchy(&three_basins(), Some(&AREAS), &ranking)
        .unwrap()
        .extinction
}

#[test]
fn without_contrast_the_ranking_is_the_volume() {
    assert_eq!(extinction(None, 0.0), [f64::INFINITY, 10.0, 4.0]);
    let flat = [0.5; 6];
    assert_eq!(extinction(Some(&flat), 2.0), [f64::INFINITY, 10.0, 4.0]);
    let thin_b = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
    assert_eq!(extinction(Some(&thin_b), 0.0), [f64::INFINITY, 10.0, 4.0]);
}

#[test]
fn a_basin_unlike_the_one_it_joins_outranks_a_larger_one() {
    // B's mean differs from A's by 1: it counts 4 · (1 + 2 · 1) = 12. AB's mean is
    // (0 + 0 + 1 + 1) / 4 = 0.5: a C at 0.5 counts its plain 10, a C at 0 counts
    // 10 · (1 + 2 · 0.5) = 20.
    let thin_b = [0.0, 0.0, 1.0, 1.0, 0.5, 0.5];
    assert_eq!(extinction(Some(&thin_b), 2.0), [f64::INFINITY, 12.0, 10.0]);
    let thin_b_far_c = [0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
    assert_eq!(
        extinction(Some(&thin_b_far_c), 2.0),
        [f64::INFINITY, 20.0, 12.0]
    );
}

#[test]
fn unknown_values_give_no_contrast() {
    // B has no known value: no factor for B; C's contrast is against A alone.
    let unknown_b = [0.0, 0.0, f64::NAN, f64::NAN, 1.0, 1.0];
    assert_eq!(
        extinction(Some(&unknown_b), 2.0),
        [f64::INFINITY, 30.0, 4.0]
    );
}

#[test]
fn the_kept_basins_follow_the_contrast() {
    let thin_b = [0.0, 0.0, 1.0, 1.0, 0.5, 0.5];
    let ranking = Ranking {
        attribute: Attribute::Volume,
        contrast: Some((&thin_b, 2.0)),
    };
    let with = hierarchy(&three_basins(), Some(&AREAS), &ranking).unwrap();
    let without = hierarchy(
        &three_basins(),
        Some(&AREAS),
        &Ranking::by(Attribute::Volume),
    )
    .unwrap();
    // The same three minima, in another order: the second kept basin is B with the contrast,
    // C without.
    let mut a = with.minima.clone();
    let mut b = without.minima.clone();
    assert_ne!(a, b);
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b);
    assert_eq!(with.minima[1], without.minima[2]);
    assert_eq!(select(&with, Selection::Regions(2)).kept, 2);
}

#[test]
fn contrast_values_must_fit_the_graph() {
    let short = [0.0; 5];
    let ranking = Ranking {
        attribute: Attribute::Volume,
        contrast: Some((&short, 1.0)),
    };
    assert!(hierarchy(&three_basins(), Some(&AREAS), &ranking).is_err());
    let infinite = [0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0];
    let ranking = Ranking {
        attribute: Attribute::Volume,
        contrast: Some((&infinite, 1.0)),
    };
    assert!(hierarchy(&three_basins(), Some(&AREAS), &ranking).is_err());
}
