//! The geometry kernel on shapes with known answers.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::geometry::{
    ClusteredProxy, FaceAreas, component_areas_and_volumes, component_volumes, signed_volume,
    weld_key,
};
use morphoseg_mesh::topology::EdgeTable;
use morphoseg_test_support::shapes;

#[test]
fn volumes_are_signed_by_the_winding_and_split_by_component() {
    let tet = shapes::tetrahedron();
    assert!((signed_volume(&tet) - 1.0 / 6.0).abs() < 1e-15);
    let inward = Mesh {
        faces: tet.faces.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        ..tet.clone()
    };
    assert!((signed_volume(&inward) + 1.0 / 6.0).abs() < 1e-15);
    // Two tetrahedra, one moved far away (the sums are taken about the first vertex).
    let mut two = tet.clone();
    two.positions
        .extend(tet.positions.iter().map(|p| [p[0] + 1e6, p[1], p[2]]));
    two.faces.extend(tet.faces.iter().map(|f| f.map(|v| v + 4)));
    let (labels, count) = EdgeTable::new(&two).face_components();
    assert_eq!((count, &labels[..]), (2, &[0, 0, 0, 0, 1, 1, 1, 1][..]));
    for volume in component_volumes(&two, &labels, count) {
        assert!((volume - 1.0 / 6.0).abs() < 1e-9, "{volume}");
    }
}

/// The chunked parallel sums against plain per-face sums: two components interleaved face by
/// face over more faces than one chunk holds, and the same answer at one thread and at four.
#[test]
fn component_sums_in_chunks_match_the_plain_sums() {
    let mut mesh = shapes::icosphere(6);
    mesh.faces.swap(3, 4); // one face away from the rest, so the minimum is not the first
    let label = |f: usize| u32::from(f.is_multiple_of(3));
    let mut plain = ([0.0f64; 2], [0.0f64; 2], f64::INFINITY);
    let origin = mesh.positions[0];
    for f in 0..mesh.faces.len() {
        let area = mesh.face_area(f);
        let [a, b, c] = mesh
            .triangle(f)
            .map(|p: [f64; 3]| [0, 1, 2].map(|k: usize| p[k] - origin[k]));
        let volume = (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]))
            / 6.0;
        plain.0[label(f) as usize] += area;
        plain.1[label(f) as usize] += volume;
        plain.2 = plain.2.min(area);
    }
    let sums = component_areas_and_volumes(&mesh, label, 2);
    for c in 0..2 {
        assert!(
            (sums.areas[c] - plain.0[c]).abs() < 1e-12 * plain.0[c],
            "{c}"
        );
        assert!(
            (sums.volumes[c] - plain.1[c]).abs() < 1e-12 * plain.1[c].abs(),
            "{c}"
        );
    }
    assert_eq!(sums.smallest_face, plain.2);
    let total: f64 = sums.volumes.iter().sum();
    assert!((total - signed_volume(&mesh)).abs() < 1e-12, "{total}");
    let on = |threads| {
        morphoseg_test_support::on_threads(threads, || component_areas_and_volumes(&mesh, label, 2))
    };
    assert_eq!(on(1), on(4), "bit for bit at any thread count");
    assert_eq!(on(1), sums);
    // Each face's area with the whole mesh's sums: the areas exactly the plain ones, the total
    // summed as one component's, the volume the signed volume up to rounding.
    let areas = FaceAreas::new(&mesh);
    assert!((0..mesh.faces.len()).all(|f| areas.per_face[f] == mesh.face_area(f)));
    let one = component_areas_and_volumes(&mesh, |_| 0, 1);
    assert_eq!(areas.total.to_bits(), one.areas[0].to_bits());
    assert!((areas.volume - signed_volume(&mesh)).abs() < 1e-12);
    let on = |threads| morphoseg_test_support::on_threads(threads, || FaceAreas::new(&mesh));
    assert_eq!(on(1), on(4));
}

#[test]
fn the_weld_key_is_the_bits_with_one_zero() {
    assert_eq!(weld_key([-0.0, 1.0, 2.0]), weld_key([0.0, 1.0, 2.0]));
    assert_ne!(
        weld_key([1.0, 1.0, 2.0]),
        weld_key([1.0 + f64::EPSILON, 1.0, 2.0])
    );
}

/// Issue 20 (case 11): a stray unreferenced vertex far away sets neither the size nor the unit
/// scale (every length given as a fraction of the diagonal would follow it).
#[test]
fn the_size_of_a_mesh_is_that_of_its_referenced_vertices() {
    let tet = shapes::tetrahedron();
    let mut stray = tet.clone();
    stray.positions.push([1e6, 0.0, 0.0]);
    assert_eq!(stray.bounding_box(), tet.bounding_box());
    assert_eq!(stray.diagonal().to_bits(), tet.diagonal().to_bits());
    assert_eq!(stray.unit_scale(), tet.unit_scale());
    // A stray among many vertices (past the first word of the marking's bit set).
    let sphere = morphoseg_mesh::sphere::icosphere(2);
    let mut inside = sphere.clone();
    inside.positions.insert(70, [-1e6, 3e5, 0.0]);
    for v in inside.faces.iter_mut().flatten() {
        *v += u32::from(*v >= 70);
    }
    assert_eq!(inside.bounding_box(), sphere.bounding_box());
    assert_eq!(inside.unit_scale(), sphere.unit_scale());
    // Without faces, every vertex counts.
    let points = Mesh {
        positions: stray.positions.clone(),
        faces: Vec::new(),
    };
    assert_eq!(points.bounding_box().unwrap().1[0], 1e6);
}

#[test]
fn a_proxy_keeps_the_winding_and_knows_each_face_s_source() {
    let sphere = morphoseg_mesh::sphere::icosphere(5);
    let proxy = ClusteredProxy::new(&sphere, 2_000);
    let kept = proxy.mesh.faces.len();
    assert!((1_000..=4_000).contains(&kept), "{kept} faces");
    assert_eq!(proxy.origin.len(), kept);
    assert!(
        proxy.origin.windows(2).all(|w| w[0] < w[1]),
        "in face order"
    );
    // Each proxy corner is the mean of a cluster of one grid cell, so it lies within a cell's
    // diagonal of the source face's corner; the volume keeps its sign and about its size.
    let reach = proxy.cell * 3f64.sqrt();
    for (face, &source) in proxy.mesh.faces.iter().zip(&proxy.origin) {
        let corners = sphere.faces[source as usize];
        for (&p, &q) in face.iter().zip(&corners) {
            let (p, q) = (
                proxy.mesh.positions[p as usize],
                sphere.positions[q as usize],
            );
            let d = (0..3).map(|i| (p[i] - q[i]).powi(2)).sum::<f64>().sqrt();
            assert!(d <= reach, "{d} > {reach}");
        }
    }
    let ratio = signed_volume(&proxy.mesh) / signed_volume(&sphere);
    assert!((0.9..=1.01).contains(&ratio), "{ratio}");
    // Given the area as FaceAreas sums it, the same proxy.
    let area = FaceAreas::new(&sphere).total;
    assert_eq!(ClusteredProxy::of_area(&sphere, 2_000, area), proxy);
}
