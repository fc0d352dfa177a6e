//! The cut row's watershed straight from the hierarchy against the watershed crate's Kruskal
//! relative to the minima of F′ on the spanning forest (what the row did before), on random
//! graphs with many equal weights, several components and isolated vertices; and its region
//! count against `kept`, which the parts row reads instead of running the cut.

use morphoseg_comptree::{Attribute, Ranking, Selection, cut, hierarchy, select};
use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_watershed::{Algorithm, watershed_cut};
use proptest::prelude::*;

fn selection() -> impl Strategy<Value = Selection> {
    prop_oneof![
        Just(Selection::All),
        (0u32..12).prop_map(Selection::Regions),
        (0u8..6).prop_map(|t| Selection::Threshold(f64::from(t))),
        (0u8..4).prop_map(|t| Selection::Relative(f64::from(t) / 4.0)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn the_hierarchy_cut_is_the_forest_watershed(
        vertices in 1u32..24,
        raw_edges in proptest::collection::vec((0u32..24, 0u32..24, 0u8..4), 0..50),
        areas in proptest::collection::vec(0u8..4, 24),
        by_volume in any::<bool>(),
        selection in selection(),
    ) {
        let (edges, weights): (Vec<[u32; 2]>, Vec<f64>) = raw_edges
            .into_iter()
            .filter(|&(a, b, _)| a < vertices && b < vertices && a != b)
            .map(|(a, b, w)| ([a, b], f64::from(w)))
            .unzip();
        let graph = EdgeWeightedGraph::from_edges(vertices, edges, weights).unwrap();
        let areas: Vec<f64> = areas[..vertices as usize].iter().map(|&a| f64::from(a)).collect();
        let attribute = if by_volume { Attribute::Volume } else { Attribute::Area };
        let hierarchy = hierarchy(&graph, Some(&areas), &Ranking::by(attribute)).unwrap();
        let selected = select(&hierarchy, selection);
        let forest = hierarchy.forest_graph(selected.forest_weights).unwrap();
        let expected = watershed_cut(&forest, &forest.weights, Algorithm::SpanningForest).unwrap();
        let (segmentation, kept) = cut(&hierarchy, selection);
        prop_assert_eq!(kept, selected.kept);
        // What the parts row reads instead of the cut: one region per kept minimum.
        prop_assert_eq!(segmentation.region_count as usize, morphoseg_comptree::kept(&hierarchy, selection));
        prop_assert_eq!(segmentation, expected.segmentation);
    }
}
