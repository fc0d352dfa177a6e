//! Hand-checked fixtures of every format corner, and round trips between all formats.

use std::path::Path;

use morphoseg_io::{Encoding, MeshFormat, WriteOptions};
use morphoseg_mesh::Mesh;
use morphoseg_test_support::shapes;

use morphoseg_test_support::repo_testdata as testdata;
use morphoseg_test_support::shapes::tetrahedron;

fn load(name: &str) -> morphoseg_io::LoadedMesh {
    morphoseg_io::read_mesh(&testdata(&format!("meshes/{name}"))).unwrap()
}

#[test]
fn obj_quads_slashes_negative_indices_and_continuation() {
    let loaded = load("cube_quads.obj");
    assert_eq!(loaded.mesh.positions.len(), 8);
    assert_eq!(loaded.polygon_count, 6);
    assert_eq!(
        loaded.polygon_of_face,
        vec![0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]
    );
    // `f 1 2 6 \` + `5` is one quad; `f -8 -4 -1 -5` is 0 4 7 3.
    assert_eq!(
        &loaded.mesh.faces[4..8],
        &[[0, 1, 5], [0, 5, 4], [0, 4, 7], [0, 7, 3]]
    );
    let r = morphoseg_mesh::topology::analyze(&loaded.mesh);
    assert!(r.closed && r.manifold && r.oriented);
    assert_eq!(r.genus, Some(0));
}

#[test]
fn off_counts_on_keyword_line_colours_and_polygons() {
    let loaded = load("mixed_polygons.off");
    assert_eq!(loaded.mesh.positions.len(), 6);
    assert_eq!(loaded.polygon_count, 5);
    assert_eq!(&loaded.mesh.faces[..3], &[[0, 3, 2], [0, 2, 1], [0, 1, 4]]);
    assert_eq!(loaded.polygon_of_face, vec![0, 0, 1, 2, 3, 4]);
    let r = morphoseg_mesh::topology::analyze(&loaded.mesh);
    assert_eq!((r.unreferenced_vertices, r.genus), (1, Some(0)));
}

#[test]
fn ply_triangle_strips_alternate_orientation() {
    let loaded = load("strip.ply");
    assert_eq!(
        loaded.mesh.faces,
        vec![[0, 1, 2], [2, 1, 3], [2, 3, 4], [4, 3, 5]]
    );
    assert!(morphoseg_mesh::topology::analyze(&loaded.mesh).oriented);
}

#[test]
fn ply_ascii_and_big_endian_with_extra_properties() {
    let ascii = load("tet_ascii.ply");
    let big = load("tet_be.ply");
    assert_eq!(ascii.mesh, tetrahedron());
    assert_eq!(big.mesh, tetrahedron());
    assert_eq!(ascii.encoding, Encoding::Ascii);
    assert_eq!(big.encoding, Encoding::BinaryBigEndian);
}

#[test]
fn stl_ascii_and_binary_with_solid_header_are_welded() {
    let tet = tetrahedron();
    for name in ["tet_ascii.stl", "tet_solid_header.stl"] {
        let loaded = load(name);
        assert_eq!(loaded.mesh.positions.len(), 4, "{name}");
        assert_eq!(loaded.welded_vertices, 8, "{name}");
        for f in 0..4 {
            assert_eq!(loaded.mesh.triangle(f), tet.triangle(f), "{name} face {f}");
        }
    }
    assert_eq!(
        load("tet_solid_header.stl").encoding,
        Encoding::BinaryLittleEndian
    );
}

/// A mesh whose coordinates need double precision, with an unreferenced vertex.
fn awkward_mesh() -> Mesh {
    let mut mesh = shapes::icosphere(2);
    mesh.positions[3][0] = 1e-300;
    mesh.positions[4][1] = -123_456_789.123_456_79;
    mesh.positions.push([0.1, 0.2, 0.3]);
    mesh
}

fn corner_positions_f32(mesh: &Mesh) -> Vec<[[f32; 3]; 3]> {
    (0..mesh.faces.len())
        .map(|f| mesh.triangle(f).map(|p| p.map(|c| c as f32)))
        .collect()
}

fn round_trip(mesh: &Mesh, dir: &Path, format: MeshFormat, ascii: bool) -> Mesh {
    let path = dir.join(format!("m{}.{}", u8::from(ascii), format.name()));
    morphoseg_io::write_mesh(
        &path,
        mesh,
        &WriteOptions {
            face_labels: None,
            ascii,
            vertex_colours: false,
            polygon_of_face: None,
        },
    )
    .unwrap();
    let loaded = morphoseg_io::read_mesh(&path).unwrap();
    assert_eq!(loaded.format, format);
    loaded.mesh
}

#[test]
fn every_format_to_every_other_and_back() {
    let dir = tempfile::tempdir().unwrap();
    let formats = [
        (MeshFormat::Ply, false),
        (MeshFormat::Ply, true),
        (MeshFormat::Obj, false),
        (MeshFormat::Off, false),
        (MeshFormat::Stl, false),
    ];
    let original = awkward_mesh();
    let referenced = {
        // STL cannot keep an unreferenced vertex; compare it on the referenced part.
        let mut m = original.clone();
        m.positions.pop();
        m
    };
    for &(a, ascii_a) in &formats {
        for &(b, ascii_b) in &formats {
            let source = if a == MeshFormat::Stl || b == MeshFormat::Stl {
                &referenced
            } else {
                &original
            };
            let there = round_trip(source, dir.path(), a, ascii_a);
            let back = round_trip(&there, dir.path(), b, ascii_b);
            let label = format!("{a:?}{ascii_a} -> {b:?}{ascii_b}");
            if a == MeshFormat::Stl || b == MeshFormat::Stl {
                // STL: f32 corners, vertices shared again by welding; face order kept.
                assert_eq!(back.faces.len(), source.faces.len(), "{label}");
                assert_eq!(
                    corner_positions_f32(&back),
                    corner_positions_f32(source),
                    "{label}"
                );
            } else {
                // Bit-exact positions, same indices, same order.
                assert_eq!(back, *source, "{label}");
            }
        }
    }
}

/// Binary PLY face records carry each face's own colour and label, for region numbers (a
/// colour table) and for labels past the face count or unassigned (asked each time).
#[test]
fn binary_ply_records_carry_each_faces_colour_and_label() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = shapes::icosphere(1);
    let mut labels: Vec<u32> = (0..mesh.faces.len() as u32).map(|f| f % 7).collect();
    for (case, extra) in [(0, None), (1, Some(u32::MAX)), (2, Some(1_000_000))] {
        if let Some(label) = extra {
            labels[5] = label;
        }
        let path = dir.path().join(format!("records{case}.ply"));
        let options = WriteOptions {
            face_labels: Some(morphoseg_io::FaceLabels {
                labels: &labels,
                colour: &test_colour,
            }),
            ascii: false,
            vertex_colours: false,
            polygon_of_face: None,
        };
        morphoseg_io::write_mesh(&path, &mesh, &options).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let body = bytes
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap()
            + 11;
        let header = String::from_utf8_lossy(&bytes[..body]);
        let coordinate = if header.contains("property float x") {
            4
        } else {
            8
        };
        let faces = &bytes[body + mesh.positions.len() * 3 * coordinate..];
        assert_eq!(faces.len(), mesh.faces.len() * 24, "case {case}");
        for (f, record) in faces.chunks_exact(24).enumerate() {
            let label = labels[f];
            let signed = if label == u32::MAX { -1 } else { label as i32 };
            assert_eq!(record[0], 3);
            assert_eq!(
                &record[13..16],
                &test_colour(label),
                "case {case}, face {f}"
            );
            assert_eq!(
                record[20..24],
                signed.to_le_bytes(),
                "case {case}, face {f}"
            );
        }
    }
}

#[test]
fn labelled_outputs_keep_the_mesh_and_carry_labels() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = shapes::icosphere(1);
    let labels: Vec<u32> = (0..mesh.faces.len() as u32).map(|f| f % 3).collect();
    let options = WriteOptions {
        face_labels: Some(morphoseg_io::FaceLabels {
            labels: &labels,
            colour: &test_colour,
        }),
        ascii: false,
        vertex_colours: false,
        polygon_of_face: None,
    };
    for ext in ["ply", "obj", "off"] {
        let path = dir.path().join(format!("labelled.{ext}"));
        morphoseg_io::write_mesh(&path, &mesh, &options).unwrap();
        assert_eq!(morphoseg_io::read_mesh(&path).unwrap().mesh, mesh, "{ext}");
    }
    // PLY: the general reader sees label, quality and colour per face.
    let bytes = std::fs::read(dir.path().join("labelled.ply")).unwrap();
    let header = String::from_utf8_lossy(&bytes[..400]);
    for line in [
        "property uchar red",
        "property float quality",
        "property int label",
    ] {
        assert!(header.contains(line), "missing {line}");
    }
    let ascii = dir.path().join("labelled_ascii.ply");
    morphoseg_io::write_mesh(
        &ascii,
        &mesh,
        &WriteOptions {
            face_labels: Some(morphoseg_io::FaceLabels {
                labels: &labels,
                colour: &test_colour,
            }),
            ascii: true,
            vertex_colours: false,
            polygon_of_face: None,
        },
    )
    .unwrap();
    let text = std::fs::read_to_string(&ascii).unwrap();
    let faces: Vec<&str> = text.lines().rev().take(mesh.faces.len()).collect();
    let colour = test_colour(labels[79]);
    assert_eq!(
        faces[0],
        format!(
            "3 {} {} {} {} {} {} {} {}",
            mesh.faces[79][0],
            mesh.faces[79][1],
            mesh.faces[79][2],
            colour[0],
            colour[1],
            colour[2],
            labels[79],
            labels[79]
        )
    );
    // OBJ: one group and material per run of equal labels, and the material library.
    let obj = std::fs::read_to_string(dir.path().join("labelled.obj")).unwrap();
    assert_eq!(obj.matches("\ng region_").count(), labels.len());
    assert!(obj.contains("mtllib labelled.mtl"));
    let mtl = std::fs::read_to_string(dir.path().join("labelled.mtl")).unwrap();
    assert_eq!(mtl.matches("newmtl region_").count(), 3);
}

#[test]
fn seg_round_trip_and_face_count_check() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.seg");
    morphoseg_io::write_seg(&path, &[3, 1, 4, 1, 5]).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "3\n1\n4\n1\n5\n");
    assert_eq!(
        morphoseg_io::read_seg(&path, Some(5)).unwrap(),
        vec![3, 1, 4, 1, 5]
    );
    let error = morphoseg_io::read_seg(&path, Some(6))
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("a.seg") && error.contains("5 labels for a mesh of 6 faces"),
        "{error}"
    );
    // Past one write block, with the widest labels.
    let many: Vec<u32> = (0..20_000u32)
        .map(|i| i.wrapping_mul(2_654_435_761))
        .collect();
    morphoseg_io::write_seg(&path, &many).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        text.lines().nth(12_345),
        Some(many[12_345].to_string().as_str())
    );
    assert_eq!(
        morphoseg_io::read_seg(&path, Some(many.len())).unwrap(),
        many
    );
}

#[test]
fn atomic_writes_leave_no_temporary_files_and_report_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.ply");
    morphoseg_io::write_mesh(&path, &tetrahedron(), &WriteOptions::default()).unwrap();
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["t.ply".to_string()]);
    let missing = dir.path().join("no/such/dir/t.ply");
    let error =
        morphoseg_io::write_mesh(&missing, &tetrahedron(), &WriteOptions::default()).unwrap_err();
    assert!(error.to_string().contains("no/such/dir/t.ply"), "{error}");
}

#[test]
fn format_is_sniffed_when_the_extension_says_nothing() {
    let dir = tempfile::tempdir().unwrap();
    for format in ["ply", "off", "obj", "stl"] {
        let path = dir.path().join(format!("m.{format}"));
        morphoseg_io::write_mesh(&path, &tetrahedron(), &WriteOptions::default()).unwrap();
        let renamed = dir.path().join(format!("{format}.mesh"));
        std::fs::rename(&path, &renamed).unwrap();
        let loaded = morphoseg_io::read_mesh(&renamed).unwrap();
        assert_eq!(loaded.format.name(), format);
    }
}

#[test]
fn gzip_compressed_meshes_and_segmentations_read_like_the_plain_files() {
    use std::io::Write;
    let gzip = |bytes: &[u8]| {
        let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
        encoder.write_all(bytes).unwrap();
        encoder.finish().unwrap()
    };
    let dir = tempfile::tempdir().unwrap();
    let plain = testdata("meshes/mixed_polygons.off");
    let bytes = std::fs::read(&plain).unwrap();
    let packed = dir.path().join("mixed.off.gz");
    std::fs::write(&packed, gzip(&bytes)).unwrap();
    let (a, b) = (
        morphoseg_io::read_mesh(&plain).unwrap(),
        morphoseg_io::read_mesh(&packed).unwrap(),
    );
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.polygon_of_face, b.polygon_of_face);
    // Without the inner extension the content decides.
    let anonymous = dir.path().join("mesh.gz");
    std::fs::write(&anonymous, gzip(&bytes)).unwrap();
    assert_eq!(morphoseg_io::read_mesh(&anonymous).unwrap().mesh, a.mesh);
    // Content over extension inside the stream too (issue 20, case 16): PLY bytes in
    // `x.obj.gz` are read as PLY, with the warning a plain misnamed file gets.
    let ply = std::fs::read(testdata("meshes/strip.ply")).unwrap();
    let misnamed = dir.path().join("x.obj.gz");
    std::fs::write(&misnamed, gzip(&ply)).unwrap();
    let loaded = morphoseg_io::read_mesh(&misnamed).unwrap();
    assert_eq!(loaded.mesh, load("strip.ply").mesh);
    assert!(
        loaded.warnings[0].contains("content is PLY"),
        "{:?}",
        loaded.warnings
    );
    // A damaged stream is an error naming the file.
    let mut damaged = gzip(&bytes);
    damaged.truncate(damaged.len() / 2);
    let broken = dir.path().join("broken.off.gz");
    std::fs::write(&broken, damaged).unwrap();
    let error = morphoseg_io::read_mesh(&broken).unwrap_err().to_string();
    assert!(
        error.contains("broken.off.gz") && error.contains("gzip"),
        "{error}"
    );
    // Segmentations too.
    let seg = dir.path().join("labels.seg.gz");
    std::fs::write(&seg, gzip(b"0\n1\n1\n")).unwrap();
    assert_eq!(
        morphoseg_io::read_seg(&seg, Some(3)).unwrap(),
        vec![0, 1, 1]
    );
}

/// A palette for the writers (the real one is the renderer's): distinct per label.
fn test_colour(label: u32) -> [u8; 3] {
    let [a, b, c, _] = label.wrapping_mul(2_654_435_761).to_le_bytes();
    [a, b, c]
}

#[test]
fn binary_ply_is_told_from_text_and_compressed_input() {
    assert!(morphoseg_io::is_binary_ply(
        b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nend_header\n"
    ));
    assert!(morphoseg_io::is_binary_ply(
        b"ply\r\ncomment made by hand\r\nformat binary_big_endian 1.0\r\nend_header\r\n"
    ));
    for text in [
        &b"ply\nformat ascii 1.0\nelement vertex 0\nend_header\n"[..],
        // A format line after the first element is not the file's format.
        b"ply\nelement vertex 0\ncomment format binary_little_endian\nend_header\n",
        b"v 0 0 0\nf 1 1 1\n",
        b"\x1f\x8b\x08\x00",
        b"",
    ] {
        assert!(!morphoseg_io::is_binary_ply(text));
    }
}

#[test]
fn vertex_colours_split_vertices_along_region_boundaries() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = tetrahedron();
    let labels = [0, 0, 1, 1];
    let write = |name: &str, ascii: bool| {
        let path = dir.path().join(name);
        let options = WriteOptions {
            face_labels: Some(morphoseg_io::FaceLabels {
                labels: &labels,
                colour: &test_colour,
            }),
            ascii,
            vertex_colours: true,
            polygon_of_face: None,
        };
        morphoseg_io::write_mesh(&path, &mesh, &options).unwrap();
        path
    };
    // One vertex per (vertex, label) pair among the faces' corners, by a plain set.
    let pairs: std::collections::BTreeSet<(u32, u32)> = mesh
        .faces
        .iter()
        .zip(labels)
        .flat_map(|(f, l)| f.map(|v| (v, l)))
        .collect();
    assert_eq!(
        pairs.len(),
        8,
        "every tetrahedron vertex touches both regions"
    );
    let text = std::fs::read_to_string(write("split.ply", true)).unwrap();
    let (header, body) = text.split_once("end_header\n").unwrap();
    assert!(header.contains(&format!(
        "element vertex {}\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 4",
        pairs.len()
    )) || header.contains(&format!(
        "element vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 4",
        pairs.len()
    )), "{header}");
    let lines: Vec<Vec<&str>> = body.lines().map(|l| l.split(' ').collect()).collect();
    let (vertices, faces) = lines.split_at(pairs.len());
    for (f, face) in faces.iter().enumerate() {
        // `3 a b c r g b quality label`: each corner has its face's colour.
        let colour = &face[4..7];
        for corner in &face[1..4] {
            let v: usize = corner.parse().unwrap();
            assert_eq!(&vertices[v][3..6], colour, "face {f}");
        }
    }
    // Binary: the same faces, corner for corner, at the same places.
    let read = morphoseg_io::read_mesh(&write("split_binary.ply", false))
        .unwrap()
        .mesh;
    assert_eq!(read.positions.len(), pairs.len());
    assert_eq!(read.faces.len(), mesh.faces.len());
    for (a, b) in read.faces.iter().zip(&mesh.faces) {
        for k in 0..3 {
            assert_eq!(read.positions[a[k] as usize], mesh.positions[b[k] as usize]);
        }
    }
}

#[test]
fn polygons_are_written_back_as_polygons() {
    let dir = tempfile::tempdir().unwrap();
    let loaded = load("cube_quads.obj");
    let labels: Vec<u32> = loaded.polygon_of_face.iter().map(|p| p % 2).collect();
    for (ext, ascii) in [
        ("obj", false),
        ("off", false),
        ("ply", false),
        ("ply", true),
    ] {
        let path = dir.path().join(format!("cube_{ascii}.{ext}"));
        let options = WriteOptions {
            face_labels: Some(morphoseg_io::FaceLabels {
                labels: &labels,
                colour: &test_colour,
            }),
            ascii,
            vertex_colours: false,
            polygon_of_face: Some(&loaded.polygon_of_face),
        };
        morphoseg_io::write_mesh(&path, &loaded.mesh, &options).unwrap();
        // Read back: the same six quads, split the same way.
        let again = morphoseg_io::read_mesh(&path).unwrap();
        assert_eq!(again.polygon_count, 6, "{ext} {ascii}");
        assert_eq!(
            again.polygon_of_face, loaded.polygon_of_face,
            "{ext} {ascii}"
        );
        assert_eq!(again.mesh, loaded.mesh, "{ext} {ascii}");
    }
}
