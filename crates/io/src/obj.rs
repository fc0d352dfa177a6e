//! Wavefront OBJ: `v` positions and `f` polygons (`i`, `i/t`, `i//n`, `i/t/n`, negative =
//! relative); everything else (`vt`, `vn`, groups, materials, lines, points) is ignored, and a
//! `mtllib` whose file is missing is not an error. `\` joins a line with the next.
//!
//! Hand-written rather than `tobj`: tobj renumbers vertices per group in order of first use and
//! drops unreferenced ones, and morphoseg must keep the file's vertex order and counts.

use std::borrow::Cow;
use std::io::Write;

use super::builder::MeshBuilder;
use super::polygons::Polygons;
use super::text::{lines, parse_i64, parse_xyz, strip_comment, tokens, write_xyz_line};
use super::{Encoding, FaceLabels, FormatError, FormatResult, LoadedMesh, Location, MeshFormat};
use morphoseg_mesh::Mesh;

pub(super) fn parse(bytes: &[u8]) -> FormatResult<LoadedMesh> {
    // A rough upper bound from the size (a vertex line is at least 8 bytes) keeps the first
    // allocation proportional to the file.
    let mut builder = MeshBuilder::new(bytes.len() / 64, bytes.len() / 32, None);
    let mut polygon: Vec<i64> = Vec::with_capacity(8);
    let mut pending: Option<(usize, Vec<u8>)> = None;
    for (number, raw) in lines(bytes) {
        // Line continuation: keep collecting until a line does not end in `\`.
        let (number, line): (usize, Cow<'_, [u8]>) = match (pending.take(), raw.strip_suffix(b"\\"))
        {
            (None, None) => (number, Cow::Borrowed(raw)),
            (None, Some(head)) => {
                pending = Some((number, head.to_vec()));
                continue;
            }
            (Some((first, mut acc)), cont) => {
                acc.push(b' ');
                acc.extend_from_slice(cont.unwrap_or(raw));
                if cont.is_some() {
                    pending = Some((first, acc));
                    continue;
                }
                (first, Cow::Owned(acc))
            }
        };
        parse_line(strip_comment(&line), number, &mut builder, &mut polygon)?;
    }
    if let Some((number, line)) = pending {
        parse_line(strip_comment(&line), number, &mut builder, &mut polygon)?;
    }
    match builder.finish(MeshFormat::Obj, Encoding::Ascii) {
        // A forward reference past the last vertex: name it as written, with its line.
        Err(FormatError::IndexOutOfRange {
            face,
            index,
            vertex_count,
            at: None,
        }) => Err(FormatError::IndexOutOfRange {
            face,
            index: index + 1,
            vertex_count,
            at: line_of_polygon(bytes, face).map(Location::Line),
        }),
        result => result,
    }
}

/// The line of the `face`-th (0-based) `f` statement.
fn line_of_polygon(bytes: &[u8], face: usize) -> Option<usize> {
    lines(bytes)
        .filter(|(_, line)| tokens(strip_comment(line)).next() == Some(b"f"))
        .nth(face)
        .map(|(number, _)| number)
}

fn parse_line(
    line: &[u8],
    number: usize,
    builder: &mut MeshBuilder,
    polygon: &mut Vec<i64>,
) -> FormatResult<()> {
    let mut toks = tokens(line);
    match toks.next() {
        Some(b"v") => {
            let p = parse_xyz(&mut toks, number, "vertex")?;
            builder.push_vertex(p, Location::Line(number))
        }
        Some(b"f") => {
            polygon.clear();
            let vertex_count = builder.positions.len() as i64;
            for token in toks {
                let index_part = token.split(|&b| b == b'/').next().unwrap_or_default();
                let written = parse_i64(index_part, number)?;
                // 1-based; negative counts back from the last vertex defined so far.
                let index = match written {
                    0 => -1,
                    i if i < 0 => vertex_count + i,
                    i => i - 1,
                };
                if index < 0 {
                    return Err(FormatError::IndexOutOfRange {
                        face: builder.face_count_polygons(),
                        index: written,
                        vertex_count: vertex_count as usize,
                        at: Some(Location::Line(number)),
                    });
                }
                polygon.push(index);
            }
            builder.push_polygon(polygon, Location::Line(number))
        }
        _ => Ok(()),
    }
}

/// Name of the group and material of a region (zero-padded so they sort).
fn region_name(label: u32) -> String {
    if label == u32::MAX {
        "unassigned".into()
    } else {
        format!("region_{label:04}")
    }
}

/// Writes OBJ, one `f` line per face of `polygons`. With labels, a `g` + `usemtl` line opens
/// each run of faces of one region, so the face order of the mesh is kept (a region may be
/// opened more than once).
pub(super) fn write(
    w: &mut impl Write,
    mesh: &Mesh,
    labels: Option<&[u32]>,
    mtl_name: Option<&str>,
    polygons: &Polygons,
) -> std::io::Result<()> {
    writeln!(w, "# written by morphoseg {}", env!("CARGO_PKG_VERSION"))?;
    if let Some(name) = mtl_name {
        writeln!(w, "mtllib {name}")?;
    }
    for p in &mesh.positions {
        w.write_all(b"v ")?;
        write_xyz_line(w, *p)?;
    }
    let mut current = None;
    let mut vertices = Vec::with_capacity(8);
    for i in 0..polygons.len() {
        let f = polygons.face(mesh, i, &mut vertices);
        if let Some(labels) = labels
            && current != Some(labels[f])
        {
            let name = region_name(labels[f]);
            writeln!(w, "g {name}\nusemtl {name}")?;
            current = Some(labels[f]);
        }
        w.write_all(b"f")?;
        for v in &vertices {
            write!(w, " {}", v + 1)?;
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Writes the material library: one diffuse colour per region present in `labels`.
pub(super) fn write_mtl(w: &mut impl Write, labels: FaceLabels<'_>) -> std::io::Result<()> {
    let mut present: Vec<u32> = labels.labels.to_vec();
    present.sort_unstable();
    present.dedup();
    writeln!(w, "# written by morphoseg {}", env!("CARGO_PKG_VERSION"))?;
    for label in present {
        let [r, g, b] = (labels.colour)(label).map(|c| f64::from(c) / 255.0);
        writeln!(
            w,
            "newmtl {}\nKd {r:.4} {g:.4} {b:.4}\n",
            region_name(label)
        )?;
    }
    Ok(())
}
