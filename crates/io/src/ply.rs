//! Stanford PLY: ASCII, binary little endian and binary big endian.
//!
//! Binary bodies go through a hand-written reader (the header is parsed here, element strides are
//! computed from it, unknown properties are skipped); ASCII bodies go through `ply-rs-bw`, which
//! is also kept as the reference the fast path is tested against ([`parse_generic`]). Faces come
//! from the `face` element (`vertex_indices` or `vertex_index`) or from a `tristrips` element
//! (`-1` restarts a strip; odd triangles are flipped; degenerate triangles are dropped).

use std::io::Write;

use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, Property};

use super::builder::MeshBuilder;
use super::polygons::Polygons;
use super::text::{write_f64, write_xyz_line};
use super::{Encoding, FormatError, FormatResult, LoadedMesh, Location, MeshFormat, WriteOptions};
use morphoseg_mesh::Mesh;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum PropertyKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct PropertyDef {
    name: String,
    kind: PropertyKind,
}

#[derive(Clone, Debug)]
struct ElementDef {
    name: String,
    count: u64,
    properties: Vec<PropertyDef>,
}

impl ElementDef {
    /// Bytes of one element when every list is empty (binary).
    fn min_binary_size(&self) -> u64 {
        self.properties
            .iter()
            .map(|p| match p.kind {
                PropertyKind::Scalar(s) | PropertyKind::List { count: s, .. } => s.size() as u64,
            })
            .sum()
    }

    /// Fixed stride when the element has no list.
    fn stride(&self) -> Option<usize> {
        self.properties
            .iter()
            .map(|p| match p.kind {
                PropertyKind::Scalar(s) => Some(s.size()),
                PropertyKind::List { .. } => None,
            })
            .sum()
    }

    fn property(&self, name: &str) -> Option<usize> {
        self.properties.iter().position(|p| p.name == name)
    }

    /// The face-index list of a `face` or `tristrips` element.
    fn index_list(&self) -> Option<usize> {
        self.properties.iter().position(|p| {
            matches!(p.kind, PropertyKind::List { .. })
                && (p.name == "vertex_indices" || p.name == "vertex_index")
        })
    }
}

struct Header {
    encoding: Encoding,
    elements: Vec<ElementDef>,
    body_offset: usize,
    /// Lines up to and including `end_header`.
    line_count: usize,
}

impl Header {
    /// Line of the first instance of element `name` in an ASCII body (one element per line).
    fn first_line_of(&self, name: &str) -> usize {
        let before: u64 = self
            .elements
            .iter()
            .take_while(|e| e.name != name)
            .map(|e| e.count)
            .sum();
        self.line_count + before as usize + 1
    }
}

fn syntax(line: usize, message: impl Into<String>) -> FormatError {
    FormatError::Syntax {
        at: Location::Line(line),
        message: message.into(),
    }
}

fn parse_header(bytes: &[u8]) -> FormatResult<Header> {
    if !bytes.starts_with(b"ply") {
        return Err(syntax(1, "not a PLY file: missing the `ply` magic line"));
    }
    let mut offset = 0;
    let mut encoding = None;
    let mut elements: Vec<ElementDef> = Vec::new();
    let mut number = 0;
    loop {
        number += 1;
        let rest = &bytes[offset..];
        let end = rest
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| syntax(number, "header ends without `end_header`"))?;
        let raw = &rest[..end];
        offset += end + 1;
        let line = std::str::from_utf8(raw)
            .map_err(|_| FormatError::NotUtf8 {
                at: Location::Line(number),
            })?
            .trim_end_matches('\r');
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        match words.as_slice() {
            ["ply"] if number == 1 => {}
            _ if number == 1 => return Err(syntax(1, "not a PLY file: first line must be `ply`")),
            ["format", kind, _version] => {
                encoding = Some(match *kind {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::BinaryLittleEndian,
                    "binary_big_endian" => Encoding::BinaryBigEndian,
                    other => return Err(syntax(number, format!("unknown PLY format `{other}`"))),
                });
            }
            ["comment" | "obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count
                    .parse::<u64>()
                    .map_err(|_| syntax(number, format!("invalid element count `{count}`")))?;
                elements.push(ElementDef {
                    name: (*name).to_string(),
                    count,
                    properties: vec![],
                });
            }
            ["property", rest @ ..] => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| syntax(number, "property before any element"))?;
                let type_of = |t: &str| {
                    Scalar::parse(t).ok_or_else(|| syntax(number, format!("unknown type `{t}`")))
                };
                let (kind, name) = match rest {
                    ["list", count, item, name] => {
                        let count = type_of(count)?;
                        if !count.is_integer() {
                            return Err(syntax(number, "list count type must be an integer"));
                        }
                        (
                            PropertyKind::List {
                                count,
                                item: type_of(item)?,
                            },
                            name,
                        )
                    }
                    [ty, name] => (PropertyKind::Scalar(type_of(ty)?), name),
                    _ => return Err(syntax(number, "malformed property line")),
                };
                element.properties.push(PropertyDef {
                    name: (*name).to_string(),
                    kind,
                });
            }
            ["end_header"] => break,
            _ => return Err(syntax(number, format!("unexpected header line `{line}`"))),
        }
    }
    let encoding = encoding.ok_or_else(|| syntax(number, "header has no `format` line"))?;
    Ok(Header {
        encoding,
        elements,
        body_offset: offset,
        line_count: number,
    })
}

/// Checks, before anything is allocated, that the body can hold every declared element.
fn check_counts(header: &Header, body_len: u64) -> FormatResult<()> {
    let mut needed_total: u64 = 0;
    for element in &header.elements {
        let per_element = match header.encoding {
            Encoding::Ascii => 2 * element.properties.len() as u64, // a digit and a separator
            _ => element.min_binary_size(),
        };
        let needed = element.count.saturating_mul(per_element);
        needed_total = needed_total.saturating_add(needed);
        if needed_total > body_len + 1 {
            return Err(FormatError::CountExceedsFile {
                element: element.name.clone(),
                count: element.count,
                needed,
                available: body_len,
            });
        }
    }
    Ok(())
}

fn vertex_element(header: &Header) -> FormatResult<(usize, [usize; 3])> {
    let index = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| FormatError::Unsupported("PLY without a `vertex` element".into()))?;
    let element = &header.elements[index];
    let mut xyz = [0; 3];
    for (slot, name) in xyz.iter_mut().zip(["x", "y", "z"]) {
        *slot = element
            .property(name)
            .filter(|&p| matches!(element.properties[p].kind, PropertyKind::Scalar(_)))
            .ok_or_else(|| {
                FormatError::Unsupported(format!("vertex element without scalar `{name}`"))
            })?;
    }
    if element.count > u64::from(u32::MAX) {
        return Err(FormatError::TooManyVertices(element.count));
    }
    Ok((index, xyz))
}

pub(super) fn parse(bytes: &[u8]) -> FormatResult<LoadedMesh> {
    let header = parse_header(bytes)?;
    check_counts(&header, (bytes.len() - header.body_offset) as u64)?;
    match header.encoding {
        Encoding::Ascii => parse_with_ply_rs_bw(bytes, &header),
        _ => parse_binary(bytes, &header),
    }
}

// ---------------------------------------------------------------------------------------------
// Binary fast path.

/// A bounds-checked cursor over the body; every read names the element it was reading.
struct Cursor<'a> {
    bytes: &'a [u8],
    offset: usize,
    big_endian: bool,
}

impl<'a> Cursor<'a> {
    fn take(&mut self, len: usize, element: &str, index: u64) -> FormatResult<&'a [u8]> {
        let end = self
            .offset
            .checked_add(len)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| FormatError::Truncated {
                element: element.to_string(),
                index,
                at: Location::Byte(self.bytes.len() as u64),
            })?;
        let slice = &self.bytes[self.offset..end];
        self.offset = end;
        Ok(slice)
    }
}

fn read_f64(b: &[u8], ty: Scalar, big_endian: bool) -> f64 {
    macro_rules! num {
        ($t:ty, $n:literal) => {{
            let a: [u8; $n] = std::array::from_fn(|i| b[i]);
            if big_endian {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            }
        }};
    }
    match ty {
        Scalar::I8 => f64::from(b[0] as i8),
        Scalar::U8 => f64::from(b[0]),
        Scalar::I16 => f64::from(num!(i16, 2)),
        Scalar::U16 => f64::from(num!(u16, 2)),
        Scalar::I32 => f64::from(num!(i32, 4)),
        Scalar::U32 => f64::from(num!(u32, 4)),
        Scalar::F32 => f64::from(num!(f32, 4)),
        Scalar::F64 => num!(f64, 8),
    }
}

/// Integer value of an integer-typed field (lists of indices and counts).
fn read_i64(b: &[u8], ty: Scalar, big_endian: bool) -> i64 {
    macro_rules! num {
        ($t:ty, $n:literal) => {{
            let a: [u8; $n] = std::array::from_fn(|i| b[i]);
            i64::from(if big_endian {
                <$t>::from_be_bytes(a)
            } else {
                <$t>::from_le_bytes(a)
            })
        }};
    }
    match ty {
        Scalar::I8 => i64::from(b[0] as i8),
        Scalar::U8 => i64::from(b[0]),
        Scalar::I16 => num!(i16, 2),
        Scalar::U16 => num!(u16, 2),
        Scalar::I32 => num!(i32, 4),
        Scalar::U32 => num!(u32, 4),
        // Float indices are rejected before reading; never reached for them.
        Scalar::F32 | Scalar::F64 => read_f64(b, ty, big_endian) as i64,
    }
}

fn parse_binary(bytes: &[u8], header: &Header) -> FormatResult<LoadedMesh> {
    let big_endian = header.encoding == Encoding::BinaryBigEndian;
    let (vertex_index, xyz) = vertex_element(header)?;
    let vertex_count = header.elements[vertex_index].count as usize;
    // Capacity for the faces, bounded by what the body can hold as triangles (a header may
    // promise many one-byte empty faces; those fail on the first one, before any growth).
    let body_len = (bytes.len() - header.body_offset) as u64;
    let face_hint: u64 = header
        .elements
        .iter()
        .filter(|e| e.name == "face")
        .map(|e| {
            let index_bytes = e.index_list().map_or(1, |p| match e.properties[p].kind {
                PropertyKind::List { item, .. } => item.size(),
                PropertyKind::Scalar(_) => 1,
            });
            e.count
                .min(body_len / (e.min_binary_size() + 3 * index_bytes as u64))
        })
        .sum();
    let mut builder = MeshBuilder::new(vertex_count, face_hint as usize, Some(vertex_count));
    let mut cursor = Cursor {
        bytes,
        offset: header.body_offset,
        big_endian,
    };
    for (e, element) in header.elements.iter().enumerate() {
        if e == vertex_index {
            read_vertices(&mut cursor, element, xyz, &mut builder)?;
        } else if let (Some(list), "face" | "tristrips") =
            (element.index_list(), element.name.as_str())
        {
            if let PropertyKind::List { item, .. } = element.properties[list].kind
                && !item.is_integer()
            {
                return Err(FormatError::Unsupported(
                    "floating-point face indices".into(),
                ));
            }
            read_index_lists(&mut cursor, element, list, &mut builder)?;
        } else {
            skip_element(&mut cursor, element)?;
        }
    }
    if cursor.offset < bytes.len() {
        builder.warnings.push(format!(
            "{} bytes after the last element were ignored",
            bytes.len() - cursor.offset
        ));
    }
    builder.finish(MeshFormat::Ply, header.encoding)
}

fn scalar_offsets(element: &ElementDef) -> Vec<(usize, Scalar)> {
    let mut offset = 0;
    element
        .properties
        .iter()
        .map(|p| {
            let PropertyKind::Scalar(s) = p.kind else {
                unreachable!("fixed-stride elements only")
            };
            let here = offset;
            offset += s.size();
            (here, s)
        })
        .collect()
}

fn read_vertices(
    cursor: &mut Cursor<'_>,
    element: &ElementDef,
    xyz: [usize; 3],
    builder: &mut MeshBuilder,
) -> FormatResult<()> {
    let big_endian = cursor.big_endian;
    if let Some(stride) = element.stride() {
        // Fixed stride: the size check was done on the header; slice the block once.
        let block = cursor.take(stride * element.count as usize, "vertex", 0)?;
        let offsets = scalar_offsets(element);
        let fields = xyz.map(|p| offsets[p]);
        let base = cursor.offset - block.len();
        for (v, record) in block.chunks_exact(stride).enumerate() {
            let p = fields.map(|(o, ty)| read_f64(&record[o..], ty, big_endian));
            builder.push_vertex(p, Location::Byte((base + v * stride) as u64))?;
        }
        return Ok(());
    }
    for v in 0..element.count {
        let start = cursor.offset;
        let mut p = [0.0; 3];
        for (i, property) in element.properties.iter().enumerate() {
            match property.kind {
                PropertyKind::Scalar(ty) => {
                    let b = cursor.take(ty.size(), "vertex", v)?;
                    if let Some(k) = xyz.iter().position(|&x| x == i) {
                        p[k] = read_f64(b, ty, big_endian);
                    }
                }
                PropertyKind::List { count, item } => skip_list(cursor, count, item, "vertex", v)?,
            }
        }
        builder.push_vertex(p, Location::Byte(start as u64))?;
    }
    Ok(())
}

fn skip_list(
    cursor: &mut Cursor<'_>,
    count: Scalar,
    item: Scalar,
    element: &str,
    index: u64,
) -> FormatResult<()> {
    let n = read_i64(
        cursor.take(count.size(), element, index)?,
        count,
        cursor.big_endian,
    );
    let n = usize::try_from(n).map_err(|_| FormatError::Syntax {
        at: Location::Byte((cursor.offset - count.size()) as u64),
        message: format!("{element} {index}: negative list length {n}"),
    })?;
    cursor.take(n.saturating_mul(item.size()), element, index)?;
    Ok(())
}

fn skip_element(cursor: &mut Cursor<'_>, element: &ElementDef) -> FormatResult<()> {
    if let Some(stride) = element.stride() {
        cursor.take(stride * element.count as usize, &element.name, 0)?;
        return Ok(());
    }
    for i in 0..element.count {
        for property in &element.properties {
            match property.kind {
                PropertyKind::Scalar(ty) => {
                    cursor.take(ty.size(), &element.name, i)?;
                }
                PropertyKind::List { count, item } => {
                    skip_list(cursor, count, item, &element.name, i)?;
                }
            }
        }
    }
    Ok(())
}

fn read_index_lists(
    cursor: &mut Cursor<'_>,
    element: &ElementDef,
    list: usize,
    builder: &mut MeshBuilder,
) -> FormatResult<()> {
    let big_endian = cursor.big_endian;
    let strips = element.name == "tristrips";
    let name = element.name.as_str();
    let PropertyKind::List {
        count: count_ty,
        item,
    } = element.properties[list].kind
    else {
        unreachable!("index_list returns a list property")
    };
    // The common layout (`list uchar int|uint vertex_indices` alone, triangles) in a tight loop.
    let plain_triangles = !strips
        && element.properties.len() == 1
        && count_ty == Scalar::U8
        && matches!(item, Scalar::I32 | Scalar::U32);
    let run = if plain_triangles {
        if big_endian {
            triangle_run::<true>(cursor, element.count, item, builder)
        } else {
            triangle_run::<false>(cursor, element.count, item, builder)
        }
    } else {
        0
    };
    let mut indices: Vec<i64> = Vec::with_capacity(16);
    for f in run..element.count {
        let start = cursor.offset;
        if plain_triangles && cursor.bytes.get(start) == Some(&3) {
            let b = cursor.take(13, name, f)?;
            let tri: [i64; 3] =
                std::array::from_fn(|k| read_i64(&b[1 + 4 * k..], item, big_endian));
            builder.push_polygon(&tri, Location::Byte(start as u64))?;
            continue;
        }
        for (i, property) in element.properties.iter().enumerate() {
            match property.kind {
                PropertyKind::Scalar(ty) => {
                    cursor.take(ty.size(), name, f)?;
                }
                PropertyKind::List { count, item } if i == list => {
                    let at = cursor.offset;
                    let n = read_i64(cursor.take(count.size(), name, f)?, count, big_endian);
                    let n = usize::try_from(n).map_err(|_| FormatError::Syntax {
                        at: Location::Byte(at as u64),
                        message: format!("{name} {f}: negative list length {n}"),
                    })?;
                    let b = cursor.take(n.saturating_mul(item.size()), name, f)?;
                    indices.clear();
                    indices.extend(
                        b.chunks_exact(item.size())
                            .map(|c| read_i64(c, item, big_endian)),
                    );
                }
                PropertyKind::List { count, item } => skip_list(cursor, count, item, name, f)?,
            }
        }
        if strips {
            push_strips(&indices, builder, Location::Byte(start as u64))?;
        } else {
            builder.push_polygon(&indices, Location::Byte(start as u64))?;
        }
    }
    Ok(())
}

/// Takes the leading run of `3 a b c` records with 4-byte indices in range in one tight loop
/// and returns how many it took. The general loop goes on from the first record that is not
/// one, so every error is still its own.
fn triangle_run<const BIG_ENDIAN: bool>(
    cursor: &mut Cursor<'_>,
    count: u64,
    item: Scalar,
    builder: &mut MeshBuilder,
) -> u64 {
    // As `u32`, a negative `int` is at least 2^31: past any vertex count a 32-bit id allows
    // for `int`, so one bound covers both.
    let bound = if item == Scalar::I32 {
        builder.index_limit().min(1 << 31)
    } else {
        builder.index_limit()
    };
    let room = builder.triangles_left();
    let mut taken = 0;
    for record in cursor.bytes[cursor.offset..]
        .chunks_exact(13)
        .take(usize::try_from(count).unwrap_or(usize::MAX).min(room))
    {
        let index = |k: usize| {
            let b = [
                record[1 + 4 * k],
                record[2 + 4 * k],
                record[3 + 4 * k],
                record[4 + 4 * k],
            ];
            if BIG_ENDIAN {
                u32::from_be_bytes(b)
            } else {
                u32::from_le_bytes(b)
            }
        };
        let tri = [index(0), index(1), index(2)];
        if record[0] != 3 || tri.iter().any(|&v| u64::from(v) >= bound) {
            break;
        }
        builder.push_triangle_unchecked_range(tri);
        taken += 1;
    }
    cursor.offset += taken * 13;
    taken as u64
}

/// Decodes triangle strips: `-1` ends a strip, every second triangle is flipped to keep the
/// orientation, triangles with a repeated index (strip joints) are dropped.
fn push_strips(indices: &[i64], builder: &mut MeshBuilder, at: Location) -> FormatResult<()> {
    for strip in indices.split(|&i| i == -1) {
        for (k, w) in strip.windows(3).enumerate() {
            let tri = if k % 2 == 0 {
                [w[0], w[1], w[2]]
            } else {
                [w[1], w[0], w[2]]
            };
            if tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] {
                builder.push_polygon(&tri, at)?;
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// General path through ply-rs-bw (ASCII files, and the reference for the binary fast path).

fn scalar_value(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => f64::from(v),
        Property::UChar(v) => f64::from(v),
        Property::Short(v) => f64::from(v),
        Property::UShort(v) => f64::from(v),
        Property::Int(v) => f64::from(v),
        Property::UInt(v) => f64::from(v),
        Property::Float(v) => f64::from(v),
        Property::Double(v) => v,
        _ => return None,
    })
}

fn list_values(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&x| i64::from(x)).collect(),
        Property::ListUChar(v) => v.iter().map(|&x| i64::from(x)).collect(),
        Property::ListShort(v) => v.iter().map(|&x| i64::from(x)).collect(),
        Property::ListUShort(v) => v.iter().map(|&x| i64::from(x)).collect(),
        Property::ListInt(v) => v.iter().map(|&x| i64::from(x)).collect(),
        Property::ListUInt(v) => v.iter().map(|&x| i64::from(x)).collect(),
        _ => return None,
    })
}

/// ply-rs-bw's error in the file's terms: the line, its text and the element the header says
/// it is (without the parser's grammar), else its message on one line.
fn parser_error(header: &Header, message: &str) -> FormatError {
    let line = message.split_once("Line ").and_then(|(_, rest)| {
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        digits.parse::<usize>().ok()
    });
    let text = message.split_once("String: '").map(|(_, rest)| {
        let end = rest
            .find(" Error:")
            .or_else(|| rest.find('\''))
            .unwrap_or(rest.len());
        rest[..end].trim().chars().take(60).collect::<String>()
    });
    match (line, text) {
        (Some(line), Some(text)) => {
            let mut first = header.line_count + 1;
            let mut element = None;
            for e in &header.elements {
                if (first as u64..first as u64 + e.count).contains(&(line as u64)) {
                    element = Some(e);
                    break;
                }
                first += e.count as usize;
            }
            let expected = element.map_or_else(
                || "a line of the body".to_owned(),
                |e| {
                    let names: Vec<&str> = e.properties.iter().map(|p| p.name.as_str()).collect();
                    format!("a `{}` element ({})", e.name, names.join(" "))
                },
            );
            syntax(
                line,
                format!("`{text}` is not {expected}: expected one number per property"),
            )
        }
        _ => FormatError::Parser(one_line(message)),
    }
}

/// ply-rs-bw's messages nest the failing line over several lines; an error is one line here.
fn one_line(message: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for part in message
        .lines()
        .map(str::trim)
        .filter(|p| !p.is_empty() && *p != "'")
    {
        if !parts.contains(&part) {
            parts.push(part);
        }
    }
    parts.join(" ")
}

/// Reads any PLY with `ply-rs-bw` (one map per element: simple and slow).
pub(super) fn parse_generic(bytes: &[u8]) -> FormatResult<LoadedMesh> {
    let header = parse_header(bytes)?;
    check_counts(&header, (bytes.len() - header.body_offset) as u64)?;
    parse_with_ply_rs_bw(bytes, &header)
}

/// The body through `ply-rs-bw`, given our already checked header (for counts and lines).
fn parse_with_ply_rs_bw(bytes: &[u8], header: &Header) -> FormatResult<LoadedMesh> {
    vertex_element(header)?;
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut &bytes[..])
        .map_err(|e| parser_error(header, &e.to_string()))?;
    let vertices = ply.payload.get("vertex").map_or(&[][..], Vec::as_slice);
    let faces = ply.payload.get("face").map_or(&[][..], Vec::as_slice);
    let strips = ply.payload.get("tristrips").map_or(&[][..], Vec::as_slice);
    let mut builder = MeshBuilder::new(vertices.len(), faces.len(), Some(vertices.len()));
    // Lines are exact for ASCII bodies (one element per line) and nominal for binary ones.
    let line = |name: &str, i: usize| Location::Line(header.first_line_of(name) + i);
    for (v, element) in vertices.iter().enumerate() {
        let mut p = [0.0; 3];
        for (c, name) in p.iter_mut().zip(["x", "y", "z"]) {
            *c = element
                .get(name)
                .and_then(scalar_value)
                .ok_or_else(|| FormatError::Syntax {
                    at: line("vertex", v),
                    message: format!("vertex {v} has no numeric `{name}`"),
                })?;
        }
        builder.push_vertex(p, line("vertex", v))?;
    }
    let index_list = |element: &DefaultElement, what: &str, i: usize| {
        element
            .get("vertex_indices")
            .or_else(|| element.get("vertex_index"))
            .and_then(list_values)
            .ok_or_else(|| FormatError::Syntax {
                at: line(what, i),
                message: format!("{what} {i} has no integer `vertex_indices` list"),
            })
    };
    for (f, element) in faces.iter().enumerate() {
        builder.push_polygon(&index_list(element, "face", f)?, line("face", f))?;
    }
    for (s, element) in strips.iter().enumerate() {
        push_strips(
            &index_list(element, "tristrips", s)?,
            &mut builder,
            line("tristrips", s),
        )?;
    }
    builder.finish(MeshFormat::Ply, header.encoding)
}

// ---------------------------------------------------------------------------------------------
// Writer.

/// Writes PLY: binary little endian (or ASCII), vertices as `float` when every coordinate is
/// exactly an `f32` and as `double` otherwise (so a round trip is bit-exact), faces as
/// `list uchar int vertex_indices`, and with labels `uchar red green blue`, `float quality` and
/// `int label` (MeshLab reads colour and quality; trimesh keeps `label`).
///
/// With `vertex_colours` (and labels) every vertex is split into one per region among its
/// faces and carries that region's `uchar red green blue` too: what viewers that read only
/// vertex colours (Blender's PLY importer) show.
pub(super) fn write(
    w: &mut impl Write,
    mesh: &Mesh,
    options: &WriteOptions<'_>,
) -> std::io::Result<()> {
    match options.face_labels {
        Some(labels) if options.vertex_colours => {
            let (split, vertex_labels) = split_by_label(mesh, labels.labels);
            write_with(w, &split, options, Some(&vertex_labels))
        }
        _ => write_with(w, mesh, options, None),
    }
}

/// The mesh with one vertex per distinct (vertex, label) pair of its faces' corners, numbered
/// in that order, and each new vertex's label. Faces keep their order.
fn split_by_label(mesh: &Mesh, labels: &[u32]) -> (Mesh, Vec<u32>) {
    let mut corners: Vec<(u32, u32)> = mesh
        .faces
        .iter()
        .zip(labels)
        .flat_map(|(face, &label)| face.map(|v| (v, label)))
        .collect();
    corners.sort_unstable();
    corners.dedup();
    let index = |v: u32, label: u32| corners.partition_point(|&c| c < (v, label)) as u32;
    let faces = mesh
        .faces
        .iter()
        .zip(labels)
        .map(|(face, &label)| face.map(|v| index(v, label)))
        .collect();
    let positions = corners
        .iter()
        .map(|&(v, _)| mesh.positions[v as usize])
        .collect();
    let vertex_labels = corners.iter().map(|&(_, label)| label).collect();
    (Mesh { positions, faces }, vertex_labels)
}

/// The header of [`write_with`]'s file: `single`-precision coordinates or double, and colour
/// properties on the vertices when they carry them.
fn write_header(
    w: &mut impl Write,
    mesh: &Mesh,
    faces: usize,
    options: &WriteOptions<'_>,
    single: bool,
    vertex_colours: bool,
) -> std::io::Result<()> {
    let coordinate = if single { "float" } else { "double" };
    let format = if options.ascii {
        "ascii"
    } else {
        "binary_little_endian"
    };
    write!(
        w,
        "ply\nformat {format} 1.0\ncomment written by morphoseg {}\nelement vertex {}\n",
        env!("CARGO_PKG_VERSION"),
        mesh.positions.len()
    )?;
    for axis in ["x", "y", "z"] {
        writeln!(w, "property {coordinate} {axis}")?;
    }
    if vertex_colours {
        w.write_all(b"property uchar red\nproperty uchar green\nproperty uchar blue\n")?;
    }
    writeln!(
        w,
        "element face {faces}\nproperty list uchar int vertex_indices"
    )?;
    if options.face_labels.is_some() {
        w.write_all(
            b"property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float quality\nproperty int label\n",
        )?;
    }
    w.write_all(b"end_header\n")
}

fn write_with(
    w: &mut impl Write,
    mesh: &Mesh,
    options: &WriteOptions<'_>,
    vertex_labels: Option<&[u32]>,
) -> std::io::Result<()> {
    let single = mesh
        .positions
        .iter()
        .flatten()
        .all(|&c| f64::from(c as f32) == c);
    let polygons = Polygons::new(mesh, options.polygon_of_face);
    write_header(
        w,
        mesh,
        polygons.len(),
        options,
        single,
        vertex_labels.is_some(),
    )?;
    let mut vertices = Vec::with_capacity(8);
    let label_of = |f: usize| options.face_labels.map(|l| l.labels[f]);
    // A label's colour, asked once per label (a face takes a table lookup) when the labels
    // are region numbers, as they are from a segmentation.
    let palette: Vec<[u8; 3]> = options
        .face_labels
        .and_then(|l| {
            let top = l.labels.iter().filter(|&&x| x != u32::MAX).max()?;
            (*top as usize <= l.labels.len()).then(|| (0..=*top).map(l.colour).collect())
        })
        .unwrap_or_default();
    let colour = |label: u32| match palette.get(label as usize) {
        Some(&known) => known,
        None => options.face_labels.map_or([0; 3], |l| (l.colour)(label)),
    };
    // `u32::MAX` (unassigned) is written as label -1.
    let signed = |label: u32| if label == u32::MAX { -1 } else { label as i32 };
    let vertex_colour = |v: usize| vertex_labels.map(|l| colour(l[v]));
    if options.ascii {
        for (v, p) in mesh.positions.iter().enumerate() {
            match vertex_colour(v) {
                Some([r, g, b]) => {
                    for c in p {
                        write_f64(w, *c)?;
                        w.write_all(b" ")?;
                    }
                    writeln!(w, "{r} {g} {b}")?;
                }
                None => write_xyz_line(w, *p)?,
            }
        }
        for i in 0..polygons.len() {
            let f = polygons.face(mesh, i, &mut vertices);
            write!(w, "{}", vertices.len())?;
            for v in &vertices {
                write!(w, " {v}")?;
            }
            if let Some(label) = label_of(f) {
                let [r, g, bl] = colour(label);
                let s = signed(label);
                write!(w, " {r} {g} {bl} {s} {s}")?;
            }
            w.write_all(b"\n")?;
        }
        return Ok(());
    }
    // Records go out in blocks, not one small write each.
    let mut block = Vec::with_capacity(24 * 4096);
    for (chunk, positions) in mesh.positions.chunks(4096).enumerate() {
        block.clear();
        for (k, p) in positions.iter().enumerate() {
            for c in p {
                if single {
                    block.extend_from_slice(&(*c as f32).to_le_bytes());
                } else {
                    block.extend_from_slice(&c.to_le_bytes());
                }
            }
            if let Some(rgb) = vertex_colour(chunk * 4096 + k) {
                block.extend_from_slice(&rgb);
            }
        }
        w.write_all(&block)?;
    }
    block.clear();
    for i in 0..polygons.len() {
        let f = polygons.face(mesh, i, &mut vertices);
        // At most 255 vertices (`Polygons`).
        block.push(vertices.len() as u8);
        for &v in &vertices {
            block.extend_from_slice(&(v as i32).to_le_bytes());
        }
        if let Some(label) = label_of(f) {
            block.extend_from_slice(&colour(label));
            let s = signed(label);
            block.extend_from_slice(&(s as f32).to_le_bytes());
            block.extend_from_slice(&s.to_le_bytes());
        }
        if block.len() >= 24 * 4096 {
            w.write_all(&block)?;
            block.clear();
        }
    }
    w.write_all(&block)
}
