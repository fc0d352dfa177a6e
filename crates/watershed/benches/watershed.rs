//! Watershed cuts on the dual graph of the 1,310,720-face icosphere (the benchmark graph of
//! the guide), unfiltered and after filtering to 20 minima; 10k–4M edges for the growth rate.
//! `cargo bench -p morphoseg-watershed`.

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use morphoseg_comptree::{Attribute, Selection, TreeParams, component_tree};
use morphoseg_test_support::shapes;
use morphoseg_watershed::{Algorithm, watershed_cut};

fn main() {
    divan::main();
}

#[divan::bench(args = [5, 6, 7, 8, 9], sample_count = 5)]
fn watershed_by_edges(bencher: divan::Bencher<'_, '_>, subdivisions: u32) {
    let graph = shapes::benchmark_dual_graph(subdivisions, 0.1, 12345);
    bencher
        .counter(divan::counter::ItemsCount::new(graph.edges.len()))
        .bench(|| {
            watershed_cut(
                divan::black_box(&graph),
                &graph.weights,
                Algorithm::SpanningForest,
            )
            .unwrap()
        });
}

#[divan::bench(sample_count = 5)]
fn filter_to_20_by_area_then_watershed_faces_1310720(bencher: divan::Bencher<'_, '_>) {
    let graph = shapes::benchmark_dual_graph(8, 0.1, 12345);
    let params = TreeParams {
        attribute: Attribute::Area,
        selection: Selection::Regions(20),
    };
    bencher.bench(|| {
        let tree = component_tree(divan::black_box(&graph), None, &params).unwrap();
        let cut = watershed_cut(&graph, &tree.filtered_weights, Algorithm::SpanningForest).unwrap();
        assert_eq!(cut.segmentation.region_count, 20);
        cut
    });
}
