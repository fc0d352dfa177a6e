//! Higra's own small test vectors (`../shared/guides/higra_vectors.json`, verified with higra
//! 0.6.13), inlined: binary partition tree, quasi-flat-zone hierarchy, extinction values of
//! the area, depth (dynamics) and volume hierarchies.

// Test helpers unwrap: a failure there is a failed test, not a crash on user data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use morphoseg_comptree::{Attribute, binary_partition_tree, canonical_tree, extinction_values};
use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_mesh::tree::ComponentTree;

fn graph(vertices: u32, sources: &[u32], targets: &[u32], weights: &[f64]) -> EdgeWeightedGraph {
    let edges = sources.iter().zip(targets).map(|(&a, &b)| [a, b]).collect();
    EdgeWeightedGraph::from_edges(vertices, edges, weights.to_vec()).unwrap()
}

fn path(weights: &[f64]) -> EdgeWeightedGraph {
    let n = weights.len() as u32;
    let sources: Vec<u32> = (0..n).collect();
    let targets: Vec<u32> = (1..=n).collect();
    graph(n + 1, &sources, &targets, weights)
}

/// Every internal node as (smallest leaf, leaf count, altitude): in a hierarchy the first two
/// identify a node, so equal sorted lists mean isomorphic trees with equal altitudes.
fn signature(parents: &[u32], altitudes: &[f64], leaves: usize) -> Vec<(u32, u32, i64)> {
    let n = parents.len();
    let mut first = vec![u32::MAX; n];
    let mut size = vec![0u32; n];
    for leaf in 0..leaves {
        first[leaf] = leaf as u32;
        size[leaf] = 1;
    }
    for node in 0..n - 1 {
        let p = parents[node] as usize;
        first[p] = first[p].min(first[node]);
        size[p] += size[node];
    }
    let mut signature: Vec<(u32, u32, i64)> = (leaves..n)
        .map(|node| {
            (
                first[node],
                size[node],
                (altitudes[node] * 1e6).round() as i64,
            )
        })
        .collect();
    signature.sort_unstable();
    signature
}

#[test]
fn bpt_canonical_5v_is_exact() {
    let g = graph(
        5,
        &[0, 0, 1, 1, 1, 2, 3],
        &[1, 2, 2, 3, 4, 4, 4],
        &[4., 6., 3., 7., 11., 8., 5.],
    );
    let bpt = binary_partition_tree(&g);
    assert_eq!(bpt.parents, vec![6, 5, 5, 7, 7, 6, 8, 8, 8]);
    assert_eq!(bpt.altitudes, vec![0., 0., 0., 0., 0., 3., 4., 5., 7.]);
    assert_eq!(bpt.building_edge, vec![2, 0, 6, 3]);
}

#[test]
fn bpt_and_qfz_2x3_with_ties() {
    let g = graph(
        6,
        &[0, 0, 1, 1, 2, 3, 4],
        &[1, 3, 2, 4, 5, 4, 5],
        &[1., 0., 2., 1., 1., 1., 2.],
    );
    let bpt = binary_partition_tree(&g);
    assert_eq!(bpt.parents, vec![6, 7, 9, 6, 8, 9, 7, 8, 10, 10, 10]);
    assert_eq!(
        bpt.altitudes,
        vec![0., 0., 0., 0., 0., 0., 0., 1., 1., 1., 2.]
    );
    assert_eq!(bpt.building_edge, vec![1, 0, 3, 4, 2]);
    let (tree, _) = canonical_tree(&bpt);
    tree.validate().unwrap();
    let expected_parents = [6, 7, 8, 6, 7, 8, 7, 9, 9, 9];
    let expected_altitudes = [0., 0., 0., 0., 0., 0., 0., 1., 1., 2.];
    assert_eq!(
        signature(&tree.parents, &tree.altitudes, 6),
        signature(&expected_parents, &expected_altitudes, 6)
    );
}

fn extinction_multiset(tree: &ComponentTree, attribute: Attribute) -> Vec<f64> {
    let (_, mut ext) = extinction_values(tree, None, attribute);
    ext.sort_by(f64::total_cmp);
    ext
}

#[test]
fn path7_dynamics_volume_and_area_extinctions_match_higra() {
    // Minima {0,1} at 1, {3,4} at 0, {5,6} at 8. Higra's hierarchy altitudes are the
    // extinction values of the minima that go extinct; the last survivor is +∞ here.
    let g = path(&[1., 4., 1., 0., 10., 8.]);
    let (tree, _) = canonical_tree(&binary_partition_tree(&g));
    let inf = f64::INFINITY;
    assert_eq!(
        extinction_multiset(&tree, Attribute::Depth),
        vec![2., 3., inf]
    );
    assert_eq!(
        extinction_multiset(&tree, Attribute::Volume),
        vec![4., 6., inf]
    );
    assert_eq!(
        extinction_multiset(&tree, Attribute::Area),
        vec![2., 2., inf]
    );
}

#[test]
fn path19_area_extinctions_with_plateau_merges() {
    // Five minima; three meet at once at level 1 and three at level 2.
    let g = path(&[
        0., 1., 0., 0., 1., 0., 0., 0., 0., 0., 2., 0., 0., 0., 0., 2., 0., 0.,
    ]);
    let (tree, _) = canonical_tree(&binary_partition_tree(&g));
    assert_eq!(
        extinction_multiset(&tree, Attribute::Area),
        vec![2., 3., 3., 5., f64::INFINITY]
    );
}

#[test]
fn disconnected_graph_gets_an_infinite_root_and_isolated_vertices_are_minima() {
    // Components {0,1,2} (one minimum {1,2}, with a parallel edge), {3,4}, and the isolated
    // vertex 5.
    let g = graph(6, &[0, 2, 3, 1], &[1, 1, 4, 2], &[1., 0.2, 0.5, 3.]);
    let bpt = binary_partition_tree(&g);
    assert_eq!(bpt.components, 3);
    let (tree, _) = canonical_tree(&bpt);
    tree.validate().unwrap();
    assert_eq!(tree.altitudes[tree.len() - 1], f64::INFINITY);
    let (minima, ext) = extinction_values(&tree, None, Attribute::Area);
    // {1,2} at 0.2 (vertex 0 joins at 1), {3,4} at 0.5, and leaf 5: none ever goes extinct.
    assert_eq!(minima.len(), 3);
    assert!(ext.iter().all(|e| *e == f64::INFINITY));
    assert!(minima.contains(&5));
}
