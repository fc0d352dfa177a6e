//! STL, binary and ASCII. STL stores every triangle with its own three corners, so exactly equal
//! positions are welded into shared vertices on load (in order of first appearance).
//!
//! Binary is recognised by its size (84 + 50 · count bytes), not by its first word: many binary
//! files start their 80-byte header with `solid`.

use std::io::Write;

use rustc_hash::FxHashMap;

use super::builder::MeshBuilder;
use super::text::{lines, parse_xyz, tokens};
use super::{Encoding, FormatError, FormatResult, LoadedMesh, Location, MeshFormat};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{cross, norm, sub};

const HEADER_BYTES: usize = 80;
const TRIANGLE_BYTES: usize = 50;

fn declared_triangles(bytes: &[u8]) -> Option<u64> {
    let count: [u8; 4] = bytes.get(HEADER_BYTES..HEADER_BYTES + 4)?.try_into().ok()?;
    Some(u64::from(u32::from_le_bytes(count)))
}

pub(super) fn looks_like_binary(bytes: &[u8]) -> bool {
    declared_triangles(bytes).is_some_and(|n| bytes.len() as u64 == 84 + n * TRIANGLE_BYTES as u64)
}

pub(super) fn parse(bytes: &[u8]) -> FormatResult<LoadedMesh> {
    // ASCII STL is text: a NUL byte early on means a binary file (perhaps truncated) whose
    // header happens to start with `solid`.
    let is_text = bytes.trim_ascii_start().starts_with(b"solid")
        && !bytes[..bytes.len().min(1024)].contains(&0);
    if looks_like_binary(bytes) || (!is_text && bytes.len() >= 84) {
        parse_binary(bytes)
    } else if is_text {
        parse_ascii(bytes)
    } else {
        Err(FormatError::Syntax {
            at: Location::Byte(0),
            message: format!(
                "{} bytes: too short for binary STL (84-byte header) and not ASCII STL (no `solid`)",
                bytes.len()
            ),
        })
    }
}

/// Welds corners with bit-identical positions (`-0.0` counts as `0.0`).
struct Welder {
    index_of: FxHashMap<[u64; 3], u32>,
    builder: MeshBuilder,
    corners: usize,
}

impl Welder {
    fn new(triangles: usize) -> Self {
        let mut index_of = FxHashMap::default();
        index_of.reserve(triangles / 2 + 1);
        Self {
            index_of,
            builder: MeshBuilder::new(triangles / 2 + 1, triangles, None),
            corners: 0,
        }
    }

    fn vertex(&mut self, p: [f64; 3], at: Location) -> FormatResult<u32> {
        self.corners += 1;
        let key = morphoseg_mesh::geometry::weld_key(p);
        if let Some(&index) = self.index_of.get(&key) {
            return Ok(index);
        }
        let index = self.builder.positions.len() as u32;
        self.builder.push_vertex(p, at)?;
        self.index_of.insert(key, index);
        Ok(index)
    }

    fn finish(self, encoding: Encoding) -> FormatResult<LoadedMesh> {
        let welded = self.corners - self.builder.positions.len();
        let mut loaded = self.builder.finish(MeshFormat::Stl, encoding)?;
        loaded.welded_vertices = welded;
        Ok(loaded)
    }
}

fn parse_binary(bytes: &[u8]) -> FormatResult<LoadedMesh> {
    let count = declared_triangles(bytes).unwrap_or(0);
    let available = (bytes.len() - 84) as u64;
    let needed = count * TRIANGLE_BYTES as u64;
    if needed > available {
        return Err(FormatError::CountExceedsFile {
            element: "triangle".into(),
            count,
            needed,
            available,
        });
    }
    let mut welder = Welder::new(count as usize);
    let body = &bytes[84..84 + needed as usize];
    for (t, record) in body.chunks_exact(TRIANGLE_BYTES).enumerate() {
        let mut tri = [0u32; 3];
        for (k, corner) in tri.iter_mut().enumerate() {
            let at = 12 + 12 * k;
            let p: [f64; 3] = std::array::from_fn(|c| {
                let o = at + 4 * c;
                f64::from(f32::from_le_bytes([
                    record[o],
                    record[o + 1],
                    record[o + 2],
                    record[o + 3],
                ]))
            });
            *corner = welder.vertex(p, Location::Byte((84 + t * TRIANGLE_BYTES + at) as u64))?;
        }
        welder.builder.push_triangle_unchecked_range(tri);
    }
    if needed < available {
        welder.builder.warnings.push(format!(
            "{} bytes after the {count} declared triangles were ignored",
            available - needed
        ));
    }
    welder.finish(Encoding::BinaryLittleEndian)
}

fn parse_ascii(bytes: &[u8]) -> FormatResult<LoadedMesh> {
    let mut welder = Welder::new(bytes.len() / 256);
    let mut loop_corners: Vec<i64> = Vec::with_capacity(4);
    let mut loop_start: Option<usize> = None;
    for (n, line) in lines(bytes) {
        let mut toks = tokens(line);
        match toks.next() {
            Some(b"vertex") => {
                if loop_start.is_none() {
                    return Err(FormatError::Syntax {
                        at: Location::Line(n),
                        message: "`vertex` outside `outer loop`".into(),
                    });
                }
                let p = parse_xyz(&mut toks, n, "vertex")?;
                loop_corners.push(i64::from(welder.vertex(p, Location::Line(n))?));
            }
            Some(b"outer") => {
                loop_corners.clear();
                loop_start = Some(n);
            }
            Some(b"endloop") => {
                let start = loop_start.take().ok_or_else(|| FormatError::Syntax {
                    at: Location::Line(n),
                    message: "`endloop` without `outer loop`".into(),
                })?;
                welder
                    .builder
                    .push_polygon(&loop_corners, Location::Line(start))?;
            }
            // `solid name`, `facet normal …`, `endfacet`, `endsolid`: structure only.
            _ => {}
        }
    }
    if let Some(start) = loop_start {
        return Err(FormatError::Truncated {
            element: "facet".into(),
            index: welder.builder.face_count_polygons() as u64,
            at: Location::Line(start),
        });
    }
    welder.finish(Encoding::Ascii)
}

/// Refuses a mesh with a coordinate that a 32-bit float (all STL stores) cannot hold.
pub(super) fn check_range(mesh: &Mesh) -> FormatResult<()> {
    for (v, p) in mesh.positions.iter().enumerate() {
        if let Some(&x) = p
            .iter()
            .find(|x| x.is_nan() || x.abs() > f64::from(f32::MAX))
        {
            return Err(FormatError::Unsupported(format!(
                "vertex {}: coordinate {x:e} does not fit the 32-bit floats STL stores (write .ply, .obj or .off)",
                v + 1
            )));
        }
    }
    Ok(())
}

/// Writes binary STL with per-face unit normals (positions rounded to `f32`, as STL requires).
pub(super) fn write(w: &mut impl Write, mesh: &Mesh) -> std::io::Result<()> {
    let mut header = [b' '; HEADER_BYTES];
    let text = format!(
        "binary STL written by morphoseg {}",
        env!("CARGO_PKG_VERSION")
    );
    header[..text.len()].copy_from_slice(text.as_bytes());
    w.write_all(&header)?;
    let count = u32::try_from(mesh.faces.len())
        .map_err(|_| std::io::Error::other("more than 2^32 - 1 triangles for STL"))?;
    w.write_all(&count.to_le_bytes())?;
    let mut record = [0u8; TRIANGLE_BYTES];
    for f in 0..mesh.faces.len() {
        let [a, b, c] = mesh.triangle(f);
        let n = cross(sub(b, a), sub(c, a));
        let len = norm(n);
        let n = if len > 0.0 {
            n.map(|x| x / len)
        } else {
            [0.0; 3]
        };
        for (slot, v) in [n, a, b, c].iter().enumerate() {
            for (k, &coordinate) in v.iter().enumerate() {
                let o = 12 * slot + 4 * k;
                record[o..o + 4].copy_from_slice(&(coordinate as f32).to_le_bytes());
            }
        }
        w.write_all(&record)?;
    }
    Ok(())
}
