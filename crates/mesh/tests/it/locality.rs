//! The locality order: a renumbering that keeps every face, taken only when it pays.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::locality::{
    LocalityOrder, MIN_FACES, is_scattered, renumber_by_first_use, spatial_order,
};
use morphoseg_mesh::provenance::VertexOrder;
use morphoseg_test_support::shapes;

fn is_permutation(p: &[u32]) -> bool {
    let mut seen = vec![false; p.len()];
    p.iter()
        .all(|&i| (i as usize) < p.len() && !std::mem::replace(&mut seen[i as usize], true))
}

#[test]
fn the_order_is_a_renumbering_that_keeps_every_face() {
    let mut mesh = shapes::benchmark_icosphere(6);
    // A vertex no face uses, and a face with a repeated vertex.
    mesh.positions.push([5.0, 5.0, 5.0]);
    mesh.faces.push([7, 7, 9]);
    let order = LocalityOrder::of(&mesh);
    for p in [
        &order.old_face,
        &order.new_face,
        &order.old_vertex,
        &order.new_vertex,
    ] {
        assert!(is_permutation(p));
    }
    for (new, &old) in order.old_face.iter().enumerate() {
        assert_eq!(order.new_face[old as usize] as usize, new);
    }
    let local = order.apply(&mesh);
    assert_eq!(local.positions.len(), mesh.positions.len());
    for (f, face) in local.faces.iter().enumerate() {
        let old = mesh.faces[order.old_face[f] as usize];
        // Same corners, in the same order.
        for j in 0..3 {
            assert_eq!(order.old_vertex[face[j] as usize], old[j]);
            assert_eq!(
                local.positions[face[j] as usize],
                mesh.positions[old[j] as usize]
            );
        }
    }
    let ids: Vec<u32> = (0..local.positions.len() as u32).collect();
    let back = order.vertex_values_back(&ids);
    assert_eq!(back, order.new_vertex);
    assert_eq!(LocalityOrder::of(&mesh), order, "a function of the mesh");
}

#[test]
fn a_scattered_file_is_reordered_and_the_result_is_not() {
    let scattered = shapes::benchmark_icosphere(6);
    assert!(scattered.faces.len() >= MIN_FACES);
    assert!(is_scattered(&scattered));
    let local = LocalityOrder::of(&scattered).apply(&scattered);
    assert!(!is_scattered(&local));
    // Small meshes stay in file order whatever it is.
    assert!(!is_scattered(&shapes::benchmark_icosphere(5)));
}

#[test]
fn the_spatial_order_walks_the_same_points_whatever_order_they_come_in() {
    // Points on a sphere, some of them repeated, some in one Morton cell: listed forwards and
    // backwards, they are walked as the same sequence of positions.
    let mut points = shapes::benchmark_icosphere(3).positions;
    points.extend_from_within(..5);
    points.push([0.5, 0.5, 0.5]);
    points.push([0.5, 0.5, 0.500_000_1]);
    let reversed: Vec<[f64; 3]> = points.iter().rev().copied().collect();
    let walk = |points: &[[f64; 3]]| -> Vec<[f64; 3]> {
        let order = spatial_order(points);
        assert!(is_permutation(&order));
        order.iter().map(|&i| points[i as usize]).collect()
    };
    assert_eq!(walk(&points), walk(&reversed));
    // Neighbours along the walk are close: the mean step is a small part of the diameter.
    let walked = walk(&points);
    let steps: f64 = walked
        .windows(2)
        .map(|w| {
            (0..3)
                .map(|k| (w[1][k] - w[0][k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum();
    assert!(steps / (walked.len() - 1) as f64 <= 0.25, "{steps}");
    // Points that are not finite sort somewhere, without a panic, the same way every time.
    let odd = [
        [f64::NAN, 0.0, 0.0],
        [0.0, 1.0, 2.0],
        [f64::INFINITY, 0.0, -1.0],
    ];
    let order = spatial_order(&odd);
    assert!(is_permutation(&order));
    assert_eq!(order, spatial_order(&odd));
}

#[test]
fn first_use_order_numbers_vertices_as_the_faces_meet_them() {
    // Checked by hand: corners 3 1 2, 2 1 0, then the unused vertex 4.
    let mesh = Mesh {
        positions: (0..5).map(|i| [f64::from(i), 0.0, 0.0]).collect(),
        faces: vec![[3, 1, 2], [2, 1, 0]],
    };
    let mut renumbered = mesh.clone();
    let new_vertex = renumber_by_first_use(&mut renumbered);
    assert_eq!(new_vertex, vec![3, 1, 2, 0, 4]);
    assert_eq!(renumbered.faces, vec![[0, 1, 2], [2, 1, 3]]);
    let xs: Vec<f64> = renumbered.positions.iter().map(|p| p[0]).collect();
    assert_eq!(xs, vec![3.0, 1.0, 2.0, 0.0, 4.0]);
    // The map back as the load keeps it.
    let back = VertexOrder {
        in_mesh: new_vertex,
    };
    assert!(back.validate(5).is_ok());
    assert_eq!(*back.file_mesh(&renumbered), mesh);
    assert_eq!(*back.per_file_vertex(&xs), [0.0, 1.0, 2.0, 3.0, 4.0]);
}

#[test]
fn first_use_order_keeps_every_face_of_a_scattered_mesh_and_is_undone_exactly() {
    let mut mesh = shapes::benchmark_icosphere(6);
    mesh.positions.push([5.0, 5.0, 5.0]);
    mesh.faces.push([7, 7, 9]);
    let mut renumbered = mesh.clone();
    let new_vertex = renumber_by_first_use(&mut renumbered);
    assert!(is_permutation(&new_vertex));
    assert_eq!(renumbered.faces.len(), mesh.faces.len());
    for (face, old) in renumbered.faces.iter().zip(&mesh.faces) {
        for j in 0..3 {
            assert_eq!(face[j], new_vertex[old[j] as usize]);
            assert_eq!(
                renumbered.positions[face[j] as usize],
                mesh.positions[old[j] as usize]
            );
        }
    }
    // The vertex no face uses comes last.
    assert_eq!(
        *new_vertex.last().unwrap() as usize,
        mesh.positions.len() - 1
    );
    let mut again = mesh.clone();
    assert_eq!(
        renumber_by_first_use(&mut again),
        new_vertex,
        "a function of the mesh"
    );
    let back = VertexOrder {
        in_mesh: new_vertex,
    };
    assert_eq!(*back.file_mesh(&renumbered), mesh);
}

#[test]
fn a_vertex_order_must_be_a_permutation_of_the_vertices() {
    let order = |in_mesh: Vec<u32>| VertexOrder { in_mesh };
    assert!(order(vec![]).validate(3).is_ok(), "empty: the file's order");
    assert!(order(vec![2, 0, 1]).validate(3).is_ok());
    for bad in [vec![0, 1], vec![0, 1, 1], vec![0, 1, 3]] {
        assert!(order(bad.clone()).validate(3).is_err(), "{bad:?}");
    }
}
