//! The binary PLY fast path against `ply-rs-bw` (the reference), on random layouts: both
//! endiannesses, float or double coordinates, extra scalar and list properties around the ones
//! that matter, several list count and index types, polygons of 3 to 6 vertices.

use proptest::prelude::*;
use std::fmt::Write;

#[derive(Clone, Debug)]
#[allow(clippy::struct_excessive_bools)] // each flag is one independent layout choice
struct Layout {
    big_endian: bool,
    double: bool,
    extra_vertex_before: bool,
    extra_vertex_list: bool,
    face_count_type: &'static str,
    face_index_type: &'static str,
    extra_face_scalar: bool,
    extra_element: bool,
}

fn layout() -> impl Strategy<Value = Layout> {
    (
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        prop::sample::select(vec!["uchar", "ushort", "int"]),
        prop::sample::select(vec!["int", "uint"]),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(
            |(
                big_endian,
                double,
                extra_vertex_before,
                extra_vertex_list,
                face_count_type,
                face_index_type,
                extra_face_scalar,
                extra_element,
            )| Layout {
                big_endian,
                double,
                extra_vertex_before,
                extra_vertex_list,
                face_count_type,
                face_index_type,
                extra_face_scalar,
                extra_element,
            },
        )
}

struct Out {
    bytes: Vec<u8>,
    big_endian: bool,
}

impl Out {
    fn put(&mut self, le: &[u8]) {
        if self.big_endian {
            self.bytes.extend(le.iter().rev());
        } else {
            self.bytes.extend_from_slice(le);
        }
    }
    fn put_int(&mut self, ty: &str, v: i64) {
        match ty {
            "uchar" => self.put(&(v as u8).to_le_bytes()),
            "ushort" => self.put(&(v as u16).to_le_bytes()),
            "int" => self.put(&(v as i32).to_le_bytes()),
            _ => self.put(&(v as u32).to_le_bytes()),
        }
    }
}

fn write_ply(layout: &Layout, positions: &[[f64; 3]], polygons: &[Vec<u32>]) -> Vec<u8> {
    let coord = if layout.double { "double" } else { "float" };
    let mut header = format!(
        "ply\nformat {} 1.0\nelement vertex {}\n",
        if layout.big_endian {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        },
        positions.len()
    );
    if layout.extra_vertex_before {
        header += "property short weight\n";
    }
    write!(
        header,
        "property {coord} x\nproperty {coord} y\nproperty {coord} z\n"
    )
    .unwrap();
    if layout.extra_vertex_list {
        header += "property list uchar float texture\n";
    }
    if layout.extra_element {
        header += "element camera 2\nproperty double focal\nproperty list uint uchar tag\n";
    }
    writeln!(header, "element face {}", polygons.len()).unwrap();
    if layout.extra_face_scalar {
        header += "property uchar flags\n";
    }
    write!(
        header,
        "property list {} {} vertex_indices\nend_header\n",
        layout.face_count_type, layout.face_index_type
    )
    .unwrap();
    let mut out = Out {
        bytes: header.into_bytes(),
        big_endian: layout.big_endian,
    };
    for (i, p) in positions.iter().enumerate() {
        if layout.extra_vertex_before {
            out.put(&(i as i16).to_le_bytes());
        }
        for &c in p {
            if layout.double {
                out.put(&c.to_le_bytes());
            } else {
                out.put(&(c as f32).to_le_bytes());
            }
        }
        if layout.extra_vertex_list {
            let n = (i % 3) as u8;
            out.put(&[n]);
            for k in 0..n {
                out.put(&f32::from(k).to_le_bytes());
            }
        }
    }
    if layout.extra_element {
        for k in 0..2u8 {
            out.put(&f64::from(k).to_le_bytes());
            out.put(&u32::from(k).to_le_bytes());
            for _ in 0..k {
                out.put(&[7]);
            }
        }
    }
    for (f, poly) in polygons.iter().enumerate() {
        if layout.extra_face_scalar {
            out.put(&[(f % 256) as u8]);
        }
        out.put_int(layout.face_count_type, poly.len() as i64);
        for &i in poly {
            out.put_int(layout.face_index_type, i64::from(i));
        }
    }
    out.bytes
}

proptest! {
    #[test]
    fn fast_path_equals_ply_rs_bw(
        layout in layout(),
        positions in prop::collection::vec(prop::array::uniform3(-1e3f64..1e3), 1..20),
        raw_polygons in prop::collection::vec(prop::collection::vec(any::<u32>(), 3..7), 0..20),
    ) {
        let n = positions.len() as u32;
        let polygons: Vec<Vec<u32>> =
            raw_polygons.into_iter().map(|p| p.into_iter().map(|i| i % n).collect()).collect();
        let bytes = write_ply(&layout, &positions, &polygons);
        let fast = morphoseg_io::parse_mesh(&bytes, morphoseg_io::MeshFormat::Ply).unwrap();
        let reference = morphoseg_io::parse_ply_generic(&bytes).unwrap();
        prop_assert_eq!(&fast.mesh, &reference.mesh);
        prop_assert_eq!(&fast.polygon_of_face, &reference.polygon_of_face);
        prop_assert_eq!(fast.polygon_count, polygons.len());
        prop_assert_eq!(fast.encoding, reference.encoding);
    }
}

/// A run of plain triangles read in the tight loop, then a bad one: the error is the general
/// path's, naming the face and the index as written (negative `int`, past the vertices, or
/// past 2^31 as `uint`).
#[test]
fn a_bad_index_after_a_run_of_triangles_is_named() {
    for (index_type, bad, expected) in [
        ("int", -1i64, "): vertex index -1 out of range"),
        ("int", 4, "): vertex index 4 out of range"),
        ("uint", 1 << 31, "): vertex index 2147483648 out of range"),
    ] {
        let layout = Layout {
            big_endian: false,
            double: false,
            extra_vertex_before: false,
            extra_vertex_list: false,
            face_count_type: "uchar",
            face_index_type: index_type,
            extra_face_scalar: false,
            extra_element: false,
        };
        let positions = [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let good = write_ply(&layout, &positions, &[vec![0, 1, 2], vec![0, 2, 3]]);
        let mut bytes = write_ply(
            &layout,
            &positions,
            &[vec![0, 1, 2], vec![0, 2, 3], vec![1, 2, 3]],
        );
        assert!(morphoseg_io::parse_mesh_file(std::path::Path::new("g.ply"), &good).is_ok());
        // The last record's first index becomes the bad one.
        let at = bytes.len() - 12;
        let mut out = Out {
            bytes: Vec::new(),
            big_endian: false,
        };
        out.put_int(index_type, bad);
        bytes[at..at + 4].copy_from_slice(&out.bytes);
        let error = morphoseg_io::parse_mesh_file(std::path::Path::new("t.ply"), &bytes)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("face 3 (byte ") && error.contains(expected),
            "{index_type} {bad}: {error}"
        );
    }
}
