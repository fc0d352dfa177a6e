//! The `.glb` output read back with the `gltf` crate: one primitive and material per label,
//! each region's triangles exactly the mesh's faces of that label, unit normals, the label
//! table in `extras`; and a `.glb` input refused with a message.

use std::collections::BTreeMap;

use morphoseg_io::{FaceLabels, WriteOptions, write_mesh};
use morphoseg_test_support::shapes;

type Triangle = [[u32; 3]; 3];

/// A triangle as the bits of its corners' single-precision coordinates.
fn key(corners: [[f32; 3]; 3]) -> Triangle {
    corners.map(|p| p.map(f32::to_bits))
}

#[test]
fn a_labelled_glb_has_one_primitive_per_region_with_its_faces() {
    let mesh = shapes::icosphere(2);
    // Three regions by height, and two faces unassigned.
    let mut labels: Vec<u32> = (0..mesh.faces.len())
        .map(|f| {
            let z = mesh.triangle(f).iter().map(|p| p[2]).sum::<f64>();
            match z {
                z if z > 0.5 => 2,
                z if z < -0.5 => 0,
                _ => 1,
            }
        })
        .collect();
    labels[3] = u32::MAX;
    labels[10] = u32::MAX;
    let colour = |label: u32| match label {
        0 => [255, 0, 0],
        1 => [0, 255, 0],
        2 => [0, 0, 255],
        _ => [128, 128, 128],
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("regions.glb");
    let options = WriteOptions {
        face_labels: Some(FaceLabels {
            labels: &labels,
            colour: &colour,
        }),
        ascii: false,
        vertex_colours: false,
        polygon_of_face: None,
    };
    write_mesh(&path, &mesh, &options).unwrap();

    let (document, buffers, _) = gltf::import(&path).unwrap();
    let gltf_mesh = document.meshes().next().unwrap();
    let primitives: Vec<_> = gltf_mesh.primitives().collect();
    assert_eq!(primitives.len(), 4);
    assert_eq!(document.materials().count(), 4);

    let mut expected: BTreeMap<i64, Vec<Triangle>> = BTreeMap::new();
    for (f, &label) in labels.iter().enumerate() {
        let id = if label == u32::MAX {
            -1
        } else {
            i64::from(label)
        };
        let corners = mesh.triangle(f).map(|p| p.map(|c| c as f32));
        expected.entry(id).or_default().push(key(corners));
    }
    for primitive in &primitives {
        let extras: serde_json::Value =
            serde_json::from_str(primitive.extras().as_ref().unwrap().get()).unwrap();
        let id = extras["region"].as_i64().unwrap();
        let reader = primitive.reader(|b| Some(&buffers[b.index()]));
        let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let normals: Vec<[f32; 3]> = reader.read_normals().unwrap().collect();
        assert_eq!(normals.len(), positions.len());
        for n in &normals {
            let length = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            assert!((length - 1.0).abs() < 1e-5, "{n:?}");
        }
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        let mut found: Vec<Triangle> = indices
            .chunks_exact(3)
            .map(|t| key([0, 1, 2].map(|j| positions[t[j] as usize])))
            .collect();
        let mut want = expected[&id].clone();
        found.sort_unstable();
        want.sort_unstable();
        assert_eq!(found, want, "region {id}");
        assert_eq!(extras["faces"].as_u64().unwrap() as usize, want.len());
        let rgb = primitive
            .material()
            .pbr_metallic_roughness()
            .base_color_factor();
        let bytes = colour(if id < 0 { u32::MAX } else { id as u32 });
        for k in 0..3 {
            // sRGB bytes of 0 and 255 are linear 0 and 1.
            assert!(
                (rgb[k] - f32::from(bytes[k]) / 255.0).abs() < 0.3,
                "{rgb:?} {bytes:?}"
            );
        }
    }
    let scene = document.scenes().next().unwrap();
    let table: serde_json::Value =
        serde_json::from_str(scene.extras().as_ref().unwrap().get()).unwrap();
    let ids: Vec<i64> = table["morphoseg"]["regions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["id"].as_i64().unwrap())
        .collect();
    assert_eq!(ids, [0, 1, 2, -1]);
}

#[test]
fn an_unlabelled_glb_is_one_primitive_and_a_glb_input_is_refused() {
    let mesh = shapes::octahedron();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plain.glb");
    write_mesh(&path, &mesh, &WriteOptions::default()).unwrap();
    let (document, _, _) = gltf::import(&path).unwrap();
    assert_eq!(document.meshes().next().unwrap().primitives().count(), 1);
    let error = morphoseg_io::read_mesh(&path).unwrap_err().to_string();
    assert!(error.contains("glTF is written here, not read"), "{error}");
}
