//! Watershed cuts: Higra's 4×4 vector, both algorithms against each other and against the
//! drop-of-water checker on random graphs, filtering to every N, thread-count independence.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use morphoseg_comptree::{Attribute, Selection, TreeParams, component_tree};
use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_watershed::{Algorithm, check_watershed_cut, minima, watershed_cut};
use proptest::prelude::*;

fn graph(vertices: u32, sources: &[u32], targets: &[u32], weights: &[f64]) -> EdgeWeightedGraph {
    let edges = sources.iter().zip(targets).map(|(&a, &b)| [a, b]).collect();
    EdgeWeightedGraph::from_edges(vertices, edges, weights.to_vec()).unwrap()
}

/// True when two labelings are the same partition (a bijection between labels).
fn same_partition(a: &[u32], b: &[u32]) -> bool {
    let mut forward = std::collections::BTreeMap::new();
    let mut backward = std::collections::BTreeMap::new();
    a.len() == b.len()
        && a.iter().zip(b).all(|(&x, &y)| {
            *forward.entry(x).or_insert(y) == y && *backward.entry(y).or_insert(x) == x
        })
}

#[test]
fn higra_watershed_cut_4x4() {
    let g = graph(
        16,
        &[
            0, 0, 1, 1, 2, 2, 3, 4, 4, 5, 5, 6, 6, 7, 8, 8, 9, 9, 10, 10, 11, 12, 13, 14,
        ],
        &[
            1, 4, 2, 5, 3, 6, 7, 5, 8, 6, 9, 7, 10, 11, 9, 12, 10, 13, 11, 14, 15, 13, 14, 15,
        ],
        &[
            1., 2., 5., 5., 5., 8., 1., 4., 3., 4., 4., 1., 5., 2., 6., 3., 5., 4., 0., 7., 0., 3.,
            4., 0.,
        ],
    );
    let higra = [1, 1, 1, 2, 1, 1, 2, 2, 1, 1, 3, 3, 1, 1, 3, 3];
    for algorithm in [Algorithm::SpanningForest, Algorithm::MBorder] {
        let cut = watershed_cut(&g, &g.weights, algorithm).unwrap();
        assert_eq!(cut.minima, 3);
        assert!(
            same_partition(&cut.segmentation.labels, &higra),
            "{algorithm:?}"
        );
        assert_eq!(cut.segmentation.labels[0], 0, "labels by first vertex");
        check_watershed_cut(&g, &g.weights, &cut.segmentation.labels).unwrap();
    }
}

#[test]
fn checker_rejects_a_cut_that_is_not_a_watershed() {
    // Path 0–1–2–3 with minima at both ends; cutting at the low edge breaks the drop of water.
    let g = graph(4, &[0, 1, 2], &[1, 2, 3], &[0., 5., 1.]);
    let good = watershed_cut(&g, &g.weights, Algorithm::SpanningForest).unwrap();
    assert_eq!(good.segmentation.labels, vec![0, 0, 1, 1]);
    check_watershed_cut(&g, &g.weights, &[0, 0, 1, 1]).unwrap();
    let g2 = graph(4, &[0, 1, 2], &[1, 2, 3], &[0., 1., 5.]);
    assert!(check_watershed_cut(&g2, &g2.weights, &[0, 0, 1, 1]).is_err());
    // Two minima in one region.
    assert!(check_watershed_cut(&g, &g.weights, &[0, 0, 0, 0]).is_err());
}

#[test]
fn plateaus_isolated_vertices_and_infinite_edges() {
    // A plateau at level 2 touching a lower edge is not a minimum; vertex 5 is isolated.
    let g = graph(6, &[0, 1, 2, 3], &[1, 2, 3, 4], &[2., 2., 1., 3.]);
    let m = minima(&g, &g.weights);
    assert_eq!(m.count, 2, "{m:?}"); // {2,3} and the isolated 5
    let cut = watershed_cut(&g, &g.weights, Algorithm::SpanningForest).unwrap();
    assert_eq!(cut.segmentation.labels, vec![0, 0, 0, 0, 0, 1]);
    // +∞ edges never join regions.
    let weights = [0., f64::INFINITY, 0., 3.];
    let cut = watershed_cut(&g, &weights, Algorithm::MBorder).unwrap();
    assert_eq!(cut.segmentation.labels, vec![0, 0, 1, 1, 1, 2]);
    assert!(watershed_cut(&g, &[0., f64::NAN, 0., 1.], Algorithm::MBorder).is_err());
}

/// A random 4-connected grid with weights from a small set (ties) or distinct.
fn grid_strategy() -> impl Strategy<Value = (EdgeWeightedGraph, bool)> {
    (2u32..9, 2u32..9, any::<bool>(), any::<u64>()).prop_map(|(rows, cols, distinct, seed)| {
        let mut edges = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                let v = r * cols + c;
                if c + 1 < cols {
                    edges.push([v, v + 1]);
                }
                if r + 1 < rows {
                    edges.push([v, v + cols]);
                }
            }
        }
        let mut state = seed;
        let weights = edges
            .iter()
            .enumerate()
            .map(|(e, _)| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let r = (state >> 33) as f64;
                if distinct {
                    r + e as f64 / 1e6
                } else {
                    (state >> 61) as f64
                }
            })
            .collect();
        (
            EdgeWeightedGraph::from_edges(rows * cols, edges, weights).unwrap(),
            distinct,
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn both_algorithms_give_watershed_cuts_with_one_region_per_minimum((g, distinct) in grid_strategy()) {
        let msf = watershed_cut(&g, &g.weights, Algorithm::SpanningForest).unwrap();
        let border = watershed_cut(&g, &g.weights, Algorithm::MBorder).unwrap();
        prop_assert_eq!(msf.segmentation.region_count, msf.minima);
        prop_assert_eq!(border.segmentation.region_count, border.minima);
        check_watershed_cut(&g, &g.weights, &msf.segmentation.labels).unwrap();
        check_watershed_cut(&g, &g.weights, &border.segmentation.labels).unwrap();
        if distinct {
            prop_assert_eq!(&msf.segmentation.labels, &border.segmentation.labels);
        }
    }

    #[test]
    fn filtering_to_n_gives_exactly_n_regions((g, _) in grid_strategy(), attribute in 0usize..3) {
        let attribute = Attribute::ALL[attribute];
        let all = component_tree(&g, None, &TreeParams { attribute, selection: Selection::All }).unwrap();
        let minima = all.minima.len() as u32;
        prop_assert_eq!(minima, watershed_cut(&g, &g.weights, Algorithm::SpanningForest).unwrap().minima);
        for n in 1..=minima {
            let params = TreeParams { attribute, selection: Selection::Regions(n) };
            let filtered = component_tree(&g, None, &params).unwrap();
            prop_assert_eq!(filtered.kept, n);
            for algorithm in [Algorithm::SpanningForest, Algorithm::MBorder] {
                let cut = watershed_cut(&g, &filtered.filtered_weights, algorithm).unwrap();
                prop_assert_eq!(cut.segmentation.region_count, n);
                check_watershed_cut(&g, &filtered.filtered_weights, &cut.segmentation.labels).unwrap();
            }
        }
    }

    #[test]
    fn the_forest_alone_gives_the_same_cut_as_the_whole_filtered_graph(
        (g, _) in grid_strategy(),
        attribute in 0usize..3,
        n in 1u32..6,
    ) {
        let attribute = Attribute::ALL[attribute];
        let full = component_tree(&g, None, &TreeParams { attribute, selection: Selection::Regions(n) }).unwrap();
        let whole = watershed_cut(&g, &full.filtered_weights, Algorithm::SpanningForest).unwrap();
        let hierarchy = morphoseg_comptree::hierarchy(&g, None, &morphoseg_comptree::Ranking::by(attribute)).unwrap();
        let selected = morphoseg_comptree::select(&hierarchy, Selection::Regions(n));
        prop_assert_eq!(selected.kept, full.kept);
        let forest = hierarchy.forest_graph(selected.forest_weights).unwrap();
        let cut = watershed_cut(&forest, &forest.weights, Algorithm::SpanningForest).unwrap();
        prop_assert_eq!(cut.segmentation, whole.segmentation);
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count((g, _) in grid_strategy()) {
        let run = |threads| {
            morphoseg_test_support::on_threads(threads, || {
                let tree = component_tree(&g, None, &TreeParams { attribute: Attribute::Volume, selection: Selection::Regions(2) }).unwrap();
                let cut = watershed_cut(&g, &tree.filtered_weights, Algorithm::SpanningForest).unwrap();
                (tree, cut)
            })
        };
        prop_assert_eq!(run(1), run(2));
    }
}
