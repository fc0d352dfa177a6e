//! Object File Format (ASCII): `OFF` / `COFF` / `NOFF` / ... header, counts, one vertex per line,
//! one polygon per line (`n i0 … in-1`, optional colour after the indices).

use std::io::Write;

use super::builder::MeshBuilder;
use super::polygons::Polygons;
use super::text::{
    lines, parse_count, parse_i64, parse_xyz, strip_comment, tokens, write_xyz_line,
};
use super::{Encoding, FaceLabels, FormatError, FormatResult, LoadedMesh, Location, MeshFormat};
use morphoseg_mesh::Mesh;

/// Shortest possible vertex line (`0 0 0\n`) and triangle line (`3 0 1 2\n`), for the
/// header-count check before allocating.
const MIN_VERTEX_BYTES: u64 = 6;
const MIN_FACE_BYTES: u64 = 8;

pub(super) fn looks_like_off(head: &[u8]) -> bool {
    let word: Vec<u8> = head
        .iter()
        .take_while(|b| b.is_ascii_alphanumeric())
        .copied()
        .collect();
    word.ends_with(b"OFF") && word.len() <= 6
}

pub(super) fn parse(bytes: &[u8]) -> FormatResult<LoadedMesh> {
    let mut lines = lines(bytes)
        .map(|(n, l)| (n, strip_comment(l)))
        .filter(|(_, l)| !l.trim_ascii().is_empty());
    let (header_line, header) = lines.next().ok_or(FormatError::Empty)?;
    let mut header_tokens = tokens(header);
    let keyword = header_tokens.next().unwrap_or_default();
    if !looks_like_off(keyword) {
        return Err(FormatError::Syntax {
            at: Location::Line(header_line),
            message: "missing OFF keyword".into(),
        });
    }
    if keyword.starts_with(b"4") || keyword.starts_with(b"n") {
        return Err(FormatError::Unsupported("4D and nD OFF files".into()));
    }
    if header_tokens
        .next()
        .is_some_and(|t| t.eq_ignore_ascii_case(b"BINARY"))
    {
        return Err(FormatError::Unsupported("binary OFF".into()));
    }
    // Counts follow on the keyword line (`OFF 8 6 0`) or on the next line.
    let mut counts_tokens: Vec<&[u8]> = tokens(header).skip(1).collect();
    let mut counts_line = header_line;
    if counts_tokens.is_empty() {
        let (n, line) = lines.next().ok_or_else(|| FormatError::Syntax {
            at: Location::Line(header_line + 1),
            message: "missing vertex and face counts".into(),
        })?;
        counts_tokens = tokens(line).collect();
        counts_line = n;
    }
    if counts_tokens.len() < 2 {
        return Err(FormatError::Syntax {
            at: Location::Line(counts_line),
            message: "expected `vertex_count face_count [edge_count]`".into(),
        });
    }
    let vertex_count = parse_count(counts_tokens[0], counts_line)?;
    let face_count = parse_count(counts_tokens[1], counts_line)?;
    let available = bytes.len() as u64;
    let needed = vertex_count
        .saturating_mul(MIN_VERTEX_BYTES)
        .saturating_add(face_count.saturating_mul(MIN_FACE_BYTES));
    if needed > available + 1 {
        return Err(FormatError::CountExceedsFile {
            element: "vertex and face".into(),
            count: vertex_count.saturating_add(face_count),
            needed,
            available,
        });
    }
    if vertex_count > u64::from(u32::MAX) {
        return Err(FormatError::TooManyVertices(vertex_count));
    }
    let (vertex_count, face_count) = (vertex_count as usize, face_count as usize);
    let mut builder = MeshBuilder::new(vertex_count, face_count, Some(vertex_count));

    let mut last_line = counts_line;
    for v in 0..vertex_count {
        let (n, line) = lines.next().ok_or(FormatError::Truncated {
            element: "vertex".into(),
            index: v as u64,
            at: Location::Line(last_line + 1),
        })?;
        last_line = n;
        let p = parse_xyz(&mut tokens(line), n, "vertex")?;
        builder.push_vertex(p, Location::Line(n))?;
    }
    let mut polygon: Vec<i64> = Vec::with_capacity(8);
    for f in 0..face_count {
        let (n, line) = lines.next().ok_or(FormatError::Truncated {
            element: "face".into(),
            index: f as u64,
            at: Location::Line(last_line + 1),
        })?;
        last_line = n;
        let mut toks = tokens(line);
        let count = parse_count(toks.next().unwrap_or_default(), n)?;
        polygon.clear();
        for _ in 0..count {
            let token = toks.next().ok_or_else(|| FormatError::Syntax {
                at: Location::Line(n),
                message: format!("face {f} announces {count} vertices but lists fewer"),
            })?;
            polygon.push(parse_i64(token, n)?);
        }
        builder.push_polygon(&polygon, Location::Line(n))?;
    }
    if lines.next().is_some() {
        builder
            .warnings
            .push("data after the last face was ignored".into());
    }
    builder.finish(MeshFormat::Off, Encoding::Ascii)
}

/// Writes ASCII OFF, one line per face of `polygons`; with labels, each face line carries its
/// region's RGB colour.
pub(super) fn write(
    w: &mut impl Write,
    mesh: &Mesh,
    labels: Option<FaceLabels<'_>>,
    polygons: &Polygons,
) -> std::io::Result<()> {
    writeln!(w, "OFF")?;
    writeln!(w, "{} {} 0", mesh.positions.len(), polygons.len())?;
    for p in &mesh.positions {
        write_xyz_line(w, *p)?;
    }
    let mut vertices = Vec::with_capacity(8);
    for i in 0..polygons.len() {
        let f = polygons.face(mesh, i, &mut vertices);
        write!(w, "{}", vertices.len())?;
        for v in &vertices {
            write!(w, " {v}")?;
        }
        match labels {
            Some(labels) => {
                let [r, g, b] = (labels.colour)(labels.labels[f]);
                writeln!(w, " {r} {g} {b}")?;
            }
            None => w.write_all(b"\n")?,
        }
    }
    Ok(())
}
