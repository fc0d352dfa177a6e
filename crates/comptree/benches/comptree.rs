//! Component tree and filtering on the dual graph of the 1,310,720-face icosphere (the
//! benchmark graph of the guide, default map: amplitude 0.1, ~380k minima), and at 10k–4M
//! edges for the growth rate. `cargo bench -p morphoseg-comptree`.

use morphoseg_comptree::{Attribute, Selection, TreeParams, component_tree};
use morphoseg_test_support::shapes;

fn main() {
    divan::main();
}

const PARAMS_ALL: TreeParams = TreeParams {
    attribute: Attribute::Area,
    selection: Selection::All,
};

/// Subdivisions 5..9: 15,360 / 61,440 / 245,760 / 983,040 / 3,932,160 dual edges.
#[divan::bench(args = [5, 6, 7, 8, 9], sample_count = 5)]
fn tree_by_edges(bencher: divan::Bencher<'_, '_>, subdivisions: u32) {
    let graph = shapes::benchmark_dual_graph(subdivisions, 0.1, 12345);
    bencher
        .counter(divan::counter::ItemsCount::new(graph.edges.len()))
        .bench(|| component_tree(divan::black_box(&graph), None, &PARAMS_ALL));
}

#[divan::bench(args = ["area", "depth", "volume"], sample_count = 5)]
fn tree_and_filter_to_20_icosphere_faces_1310720(bencher: divan::Bencher<'_, '_>, attribute: &str) {
    let graph = shapes::benchmark_dual_graph(8, 0.1, 12345);
    let attribute = Attribute::ALL
        .into_iter()
        .find(|a| a.name() == attribute)
        .unwrap_or_default();
    let params = TreeParams {
        attribute,
        selection: Selection::Regions(20),
    };
    bencher.bench(|| component_tree(divan::black_box(&graph), None, &params));
}

/// The binary partition tree alone, then with its canonical form (what Higra's
/// `bpt_canonical` and `quasi_flat_zone_hierarchy` compute).
#[divan::bench(args = ["bpt", "bpt+canonical"], sample_count = 5)]
fn stages_icosphere_faces_1310720(bencher: divan::Bencher<'_, '_>, stage: &str) {
    let graph = shapes::benchmark_dual_graph(8, 0.1, 12345);
    bencher.bench(|| {
        let bpt = morphoseg_comptree::binary_partition_tree(divan::black_box(&graph));
        if stage == "bpt" {
            return bpt.parents.len();
        }
        morphoseg_comptree::canonical_tree(&bpt).0.len()
    });
}

#[divan::bench(sample_count = 5)]
fn edge_sort_edges_1966080(bencher: divan::Bencher<'_, '_>) {
    let graph = shapes::benchmark_dual_graph(8, 0.1, 12345);
    bencher.bench(|| morphoseg_mesh::graph::sorted_edge_order(divan::black_box(&graph.weights)));
}
