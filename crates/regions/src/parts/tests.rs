//! Concavity on hand-checked solids, hand-checked merges on a strip, and properties on random
//! over-segmentations.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::geometry::ClusteredProxy;
use morphoseg_mesh::tree::Segmentation;
use morphoseg_test_support::shapes::{axis_cube, octahedron, three_faces_on_one_edge};
use proptest::prelude::*;

use super::*;
use crate::sight::SightSurface;

/// The lines of sight of `mesh` (at most `PROXY_FACES` faces) between the regions `labels`
/// give.
fn sight(mesh: &Mesh, labels: &[u32], regions: usize, samples: usize) -> Option<Sight> {
    Sight::new(&SightSurface::Mesh(mesh), labels, regions, samples)
}

/// The adjacency of `mesh`'s faces (closed and manifold).
fn adjacency(mesh: &Mesh) -> FaceAdjacency {
    FaceAdjacency::new(mesh).unwrap()
}

fn flipped(mesh: &Mesh) -> Mesh {
    let mut mesh = mesh.clone();
    for face in &mut mesh.faces {
        face.swap(1, 2);
    }
    mesh
}

/// An L-shaped polygon (counter-clockwise, its one reflex corner at vertex 3) extruded by 1:
/// bottom vertices 0–5, top 6–11, caps fanned from the reflex corner.
fn l_prism() -> Mesh {
    let outline = [
        [0.0, 0.0],
        [2.0, 0.0],
        [2.0, 1.0],
        [1.0, 1.0],
        [1.0, 2.0],
        [0.0, 2.0],
    ];
    let mut mesh = Mesh::default();
    for z in [0.0, 1.0] {
        mesh.positions
            .extend(outline.iter().map(|&[x, y]| [x, y, z]));
    }
    for [a, b] in [[4, 5], [5, 0], [0, 1], [1, 2]] {
        mesh.faces.push([3 + 6, a + 6, b + 6]);
        mesh.faces.push([3, b, a]);
    }
    for i in 0..6 {
        let j = (i + 1) % 6;
        mesh.faces.push([i, j, j + 6]);
        mesh.faces.push([i, j + 6, i + 6]);
    }
    mesh
}

#[test]
fn a_convex_solid_has_no_concave_edge_either_way_round() {
    for mesh in [axis_cube([0.0; 3], 2.0), octahedron()] {
        for mesh in [mesh.clone(), flipped(&mesh)] {
            let graph = adjacency(&mesh);
            let cues = EdgeCues::new(&mesh, &graph);
            assert_eq!(cues.concavity.len(), graph.faces.len());
            assert!(
                cues.concavity.iter().all(|&c| c == 0.0),
                "{:?}",
                cues.concavity
            );
        }
    }
    // The cube's 12 sides are 2 long and sharp creases (1 − cos 90° = 1), its 6 face
    // diagonals 2√2 and flat.
    let cube = axis_cube([0.0; 3], 2.0);
    let cues = EdgeCues::new(&cube, &adjacency(&cube));
    for (&length, &crease) in cues.length.iter().zip(&cues.crease) {
        let expected = if (length - 2.0).abs() < 1e-12 {
            1.0
        } else {
            0.0
        };
        assert!((crease - expected).abs() < 1e-12, "{length}: {crease}");
    }
    let mut lengths = EdgeCues::new(&cube, &adjacency(&cube)).length;
    lengths.sort_by(f64::total_cmp);
    assert_eq!(lengths.len(), 18);
    assert!(lengths[..12].iter().all(|&l| (l - 2.0).abs() < 1e-12));
    assert!(
        lengths[12..]
            .iter()
            .all(|&l| (l - 8f64.sqrt()).abs() < 1e-12)
    );
}

#[test]
fn the_reflex_corner_of_an_l_prism_is_its_only_concave_edge() {
    for mesh in [l_prism(), flipped(&l_prism())] {
        let graph = adjacency(&mesh);
        assert_eq!(graph.faces.len(), 3 * mesh.faces.len() / 2, "closed");
        let cues = EdgeCues::new(&mesh, &graph);
        for (e, &c) in cues.concavity.iter().enumerate() {
            // A right angle: 1 − cos 90°.
            let expected = if graph.mesh_edges[e] == [3, 9] {
                1.0
            } else {
                0.0
            };
            assert!(
                (c - expected).abs() < 1e-12,
                "edge {:?}: {c}",
                graph.mesh_edges[e]
            );
        }
    }
}

/// A strip of `n` unit faces, face `i` joined to `i + 1` by an edge of length 1 and the given
/// concavity.
fn strip(concavity: &[f64]) -> (FaceAdjacency, EdgeCues) {
    let n = concavity.len() as u32 + 1;
    let m = concavity.len();
    let graph = FaceAdjacency {
        areas: FaceAreas {
            per_face: vec![1.0; n as usize],
            total: f64::from(n),
            volume: 0.0,
        },
        faces: (0..n - 1).map(|i| [i, i + 1]).collect(),
        mesh_edges: (0..m as u32).map(|e| [e, e + 1]).collect(),
    };
    let cues = EdgeCues {
        length: vec![1.0; m],
        concavity: concavity.to_vec(),
        crease: vec![0.0; m],
    };
    (graph, cues)
}

fn params(size: f64) -> PartParams {
    PartParams {
        part_merge: 4.0.try_into().unwrap(),
        part_size: size.try_into().unwrap(),
        ..PartParams::default()
    }
}

fn merged(concavity: &[f64], over: &[u32], regions: u32, size: f64) -> Vec<u32> {
    let (graph, cues) = strip(concavity);
    merge_parts(
        &graph,
        &cues,
        None,
        &Segmentation::from_labels(over),
        regions,
        &params(size),
    )
    .unwrap()
    .labels
}

#[test]
fn the_most_concave_boundary_is_the_one_left() {
    // Regions 0 | 1 | 2 | 3 (two faces each); only the boundary between 1 and 2 is concave.
    let concavity = [0.0, 0.1, 0.0, 0.5, 0.0, 0.1, 0.0];
    let over = [0, 0, 1, 1, 2, 2, 3, 3];
    assert_eq!(merged(&concavity, &over, 2, 0.0), [0, 0, 0, 0, 1, 1, 1, 1]);
    assert_eq!(merged(&concavity, &over, 2, 1.0), [0, 0, 0, 0, 1, 1, 1, 1]);
    // Three regions: boundaries 0|1 and 2|3 are as concave; the lower labels merge first.
    assert_eq!(merged(&concavity, &over, 3, 0.0), [0, 0, 0, 0, 1, 1, 2, 2]);
    // Nothing to merge when as many regions are asked as there are.
    assert_eq!(merged(&concavity, &over, 4, 0.0), over);
}

#[test]
fn the_size_term_merges_a_speck_across_a_deeper_crease_first() {
    // A one-face speck (region 0) behind a crease of 0.3, and two six-face regions behind 0.2.
    let mut concavity = vec![0.0; 12];
    concavity[0] = 0.3;
    concavity[6] = 0.2;
    let over: Vec<u32> = [0].into_iter().chain([1; 6]).chain([2; 6]).collect();
    let by_concavity = merged(&concavity, &over, 2, 0.0);
    assert_eq!(&by_concavity[..8], &[0, 1, 1, 1, 1, 1, 1, 1]);
    let by_cost = merged(&concavity, &over, 2, 1.0);
    assert_eq!(&by_cost[..7], &[0; 7]);
    assert_eq!(&by_cost[7..], &[1; 6]);
}

#[test]
fn separate_components_stay_apart_and_lengths_are_checked() {
    let (mut graph, cues) = strip(&[0.0]);
    graph.areas.per_face = vec![1.0; 3];
    let over = Segmentation::from_labels(&[0, 1, 2]);
    let out = merge_parts(&graph, &cues, None, &over, 1, &params(0.5)).unwrap();
    assert_eq!(out.labels, [0, 0, 1]);
    let short = EdgeCues {
        length: Vec::new(),
        concavity: Vec::new(),
        crease: Vec::new(),
    };
    assert!(matches!(
        merge_parts(&graph, &short, None, &over, 1, &params(0.5)),
        Err(MergeError::CueMismatch { cues: 0, edges: 1 })
    ));
    // An edge naming a face that is not there.
    graph.faces[0] = [0, 3];
    assert!(matches!(
        merge_parts(&graph, &cues, None, &over, 1, &params(0.5)),
        Err(MergeError::Invalid(_))
    ));
}

#[test]
fn a_non_manifold_edge_is_an_error_naming_it() {
    let mesh = three_faces_on_one_edge();
    assert_eq!(
        FaceAdjacency::new(&mesh),
        Err(MergeError::NonManifold {
            count: 1,
            first: [0, 1]
        })
    );
}

proptest! {
    /// On a strip (one component), the result coarsens the over-segmentation into exactly
    /// min(asked, its regions) regions, whatever the cues.
    #[test]
    fn merges_coarsen_to_the_asked_count(
        over in prop::collection::vec(0u32..12, 2..60),
        seed in prop::collection::vec(0.0f64..1.0, 60),
        regions in 1u32..12,
        size in 0.0f64..2.0,
    ) {
        let over = Segmentation::from_labels(&over);
        let concavity = &seed[..over.labels.len() - 1];
        let (graph, cues) = strip(concavity);
        let out = merge_parts(&graph, &cues, None, &over, regions, &params(size)).unwrap();
        prop_assert_eq!(out.region_count, regions.min(over.region_count));
        let mut image = vec![u32::MAX; over.region_count as usize];
        for (&o, &m) in over.labels.iter().zip(&out.labels) {
            let slot = &mut image[o as usize];
            prop_assert!(*slot == u32::MAX || *slot == m, "region {} split", o);
            *slot = m;
        }
    }
}

/// The L-prism's faces labelled by arm: 0 where the centroid has x > 1 (the arm along x), 1
/// where y > 1, 2 for the corner block's faces.
fn l_prism_arms(mesh: &Mesh) -> Vec<u32> {
    (0..mesh.faces.len())
        .map(|f| {
            let t = mesh.triangle(f);
            let c = [0, 1].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0);
            if c[0] > 1.0 {
                0
            } else if c[1] > 1.0 {
                1
            } else {
                2
            }
        })
        .collect()
}

#[test]
fn lines_of_sight_see_across_a_convex_solid_and_not_round_a_corner() {
    // A cube cut into two halves sees itself whole, either orientation.
    let cube = axis_cube([0.0; 3], 2.0);
    for mesh in [cube.clone(), flipped(&cube)] {
        let halves: Vec<u32> = (0..mesh.faces.len())
            .map(|f| u32::from(mesh.triangle(f).iter().map(|p| p[0]).sum::<f64>() > 0.0))
            .collect();
        let sight = sight(&mesh, &halves, 2, 8).unwrap();
        assert_eq!(sight.blocked_share(0, 1), 0.0);
        assert_eq!(sight.blocked_share(1, 0), 0.0);
    }
    // The L-prism's two arms hide part of each other behind the reflex corner; each arm sees
    // all of the corner block between them.
    for mesh in [l_prism(), flipped(&l_prism())] {
        let arms = l_prism_arms(&mesh);
        let sight = sight(&mesh, &arms, 3, 16).unwrap();
        let across = sight.blocked_share(0, 1);
        assert!(across > 0.1 && across < 0.9, "{across}");
        assert_eq!(across, sight.blocked_share(1, 0));
        assert_eq!(sight.blocked_share(0, 2), 0.0);
        assert_eq!(sight.blocked_share(1, 2), 0.0);
    }
    // More regions than the tables are kept for, or no samples: no cue.
    let arms = l_prism_arms(&l_prism());
    assert!(sight(&l_prism(), &arms, 3, 0).is_none());
    assert!(sight(&l_prism(), &arms, crate::sight::MAX_REGIONS + 1, 8).is_none());
}

#[test]
fn folding_a_region_adds_its_pairs_to_the_survivor() {
    let mesh = l_prism();
    let arms = l_prism_arms(&mesh);
    let sight = sight(&mesh, &arms, 3, 16).unwrap();
    let mut folded = sight.clone();
    folded.fold(2, 1);
    // The union of the corner block and the y arm against the x arm: the pairs of both,
    // weighted by their areas (a share of the blocked weight, not a mean of shares).
    let share = folded.blocked_share(2, 0);
    let (a, b) = (sight.blocked_share(1, 0), sight.blocked_share(2, 0));
    assert!(
        share > b.min(a) && share < b.max(a),
        "{share} not between {a} and {b}"
    );
    assert_eq!(folded.blocked_share(1, 0), 0.0);
    assert_eq!(folded.blocked_share(0, 2), share);
}

#[test]
fn blocked_lines_of_sight_keep_the_arms_apart() {
    // Three regions of the L-prism, the corner block's boundaries with the arms given a
    // concavity of 0.5 and the arms' own (the reflex edge) none: by concavity alone the two
    // arms merge; with the lines of sight (a weight of 10 on a blocked share above 0.1) the
    // corner block joins an arm instead.
    let mesh = l_prism();
    let graph = adjacency(&mesh);
    let arms = l_prism_arms(&mesh);
    let concavity = graph
        .faces
        .iter()
        .map(|&[f, g]| {
            let pair = [arms[f as usize], arms[g as usize]];
            if pair.contains(&2) && pair != [2, 2] {
                0.5
            } else {
                0.0
            }
        })
        .collect();
    let cues = EdgeCues {
        length: vec![1.0; graph.faces.len()],
        concavity,
        crease: vec![0.0; graph.faces.len()],
    };
    let over = Segmentation::from_labels(&arms);
    let label_of = |labels: &[u32], arm: u32| labels[arms.iter().position(|&a| a == arm).unwrap()];
    let plain = merge_parts(&graph, &cues, None, &over, 2, &params(0.0)).unwrap();
    assert_eq!(label_of(&plain.labels, 0), label_of(&plain.labels, 1));
    let mut with_sight = params(0.0);
    with_sight.part_sight = 10.0.try_into().unwrap();
    let mut sight = sight(&mesh, &over.labels, over.region_count as usize, 16);
    let out = merge_parts(&graph, &cues, sight.as_mut(), &over, 2, &with_sight).unwrap();
    assert_ne!(
        label_of(&out.labels, 0),
        label_of(&out.labels, 1),
        "{:?}",
        out.labels
    );
}

proptest! {
    /// The boundary edges are the whole adjacency's edges between two regions, in its order,
    /// and merge exactly as all edges do.
    #[test]
    fn the_edges_between_regions_merge_as_all_edges_do(
        seeds in prop::collection::vec(0u32..400, 1..12),
        scattered in prop::collection::vec((0usize..384, 0u32..4), 0..40),
        regions in 1u32..6,
    ) {
        // Regions grown as runs of the torus's faces from the seeded starts, with some faces
        // relabelled at random (regions that touch at a vertex only, or not at all).
        let mesh = morphoseg_test_support::shapes::torus(2.0, 0.7, 16, 12);
        let mut starts = seeds;
        starts.sort_unstable();
        let mut labels: Vec<u32> = (0..mesh.faces.len() as u32)
            .map(|f| starts.partition_point(|&s| s <= f) as u32)
            .collect();
        for &(f, label) in &scattered {
            labels[f] = 100 + label;
        }
        let over = Segmentation::from_labels(&labels);
        let all = adjacency(&mesh);
        let boundary = FaceAdjacency::between_regions(&mesh, &over.labels, FaceAreas::new(&mesh)).unwrap();
        // The whole adjacency's edges between two labels, in its order.
        let (faces, mesh_edges): (Vec<[u32; 2]>, Vec<[u32; 2]>) = all
            .faces
            .iter()
            .zip(&all.mesh_edges)
            .filter(|(fg, _)| over.labels[fg[0] as usize] != over.labels[fg[1] as usize])
            .map(|(&f, &e)| (f, e))
            .unzip();
        prop_assert_eq!(&boundary.faces, &faces);
        prop_assert_eq!(&boundary.mesh_edges, &mesh_edges);
        prop_assert_eq!(&boundary.areas, &all.areas);
        let merge = |adjacency: &FaceAdjacency| {
            let cues = EdgeCues::new(&mesh, adjacency);
            merge_parts(adjacency, &cues, None, &over, regions, &params(0.25)).unwrap()
        };
        prop_assert_eq!(merge(&boundary), merge(&all));
    }
}

#[test]
fn the_edges_between_regions_see_a_non_manifold_edge_where_labels_meet() {
    // Three faces on one edge: an error when the labels differ across it, unseen when one
    // region holds all three (nothing there for the merge to read).
    let mesh = three_faces_on_one_edge();
    assert_eq!(
        FaceAdjacency::between_regions(&mesh, &[0, 0, 1], FaceAreas::new(&mesh)),
        Err(MergeError::NonManifold {
            count: 1,
            first: [0, 1]
        })
    );
    let one_region =
        FaceAdjacency::between_regions(&mesh, &[0, 0, 0], FaceAreas::new(&mesh)).unwrap();
    assert!(one_region.faces.is_empty());
}

#[test]
fn the_edges_between_regions_need_a_label_per_face() {
    let cube = axis_cube([0.0; 3], 1.0);
    assert!(matches!(
        FaceAdjacency::between_regions(&cube, &[0; 3], FaceAreas::new(&cube)),
        Err(MergeError::LengthMismatch {
            labels: 3,
            vertices: 12
        })
    ));
    // Areas of another mesh are refused too.
    let short = FaceAreas::new(&octahedron());
    assert!(matches!(
        FaceAdjacency::between_regions(&cube, &[0; 12], short),
        Err(MergeError::Invalid(_))
    ));
}

/// A mesh past `PROXY_FACES` is tested on its proxy, each proxy face in its source face's
/// region: two hemispheres of a sphere see each other whole (it is convex), and labels of
/// another length give no cue.
#[test]
fn a_large_mesh_is_tested_on_its_proxy() {
    let sphere = morphoseg_mesh::sphere::icosphere(6);
    assert!(sphere.faces.len() > crate::sight::PROXY_FACES);
    let surface = SightSurface::new(&sphere, FaceAreas::new(&sphere).total);
    let SightSurface::Proxy { faces, proxy } = &surface else {
        panic!("no proxy for {} faces", sphere.faces.len());
    };
    assert_eq!(*faces, sphere.faces.len());
    assert_eq!(
        proxy,
        &ClusteredProxy::new(&sphere, crate::sight::PROXY_FACES)
    );
    let halves: Vec<u32> = (0..sphere.faces.len())
        .map(|f| {
            let [a, b, c] = sphere.triangle(f);
            u32::from(a[2] + b[2] + c[2] > 0.0)
        })
        .collect();
    let sight = Sight::new(&surface, &halves, 2, 8).unwrap();
    assert!(
        sight.blocked_share(0, 1) < 0.05,
        "{}",
        sight.blocked_share(0, 1)
    );
    assert!(Sight::new(&surface, &halves[1..], 2, 8).is_none());
}
