//! Reading a mesh whose length nothing backs — a pipe, a device, what a gzip member expands
//! to — with a bound tied to what a mesh needs, so that `/dev/zero`, `yes |` or a gzip bomb of
//! comments fail early instead of filling memory.
//!
//! - Binary content (a NUL among the first bytes) that is not a container the caller knows (a
//!   mesh artifact) is a binary STL: its 84-byte header counts the triangles, and the stream
//!   may not go past the 50 bytes each needs.
//! - Text may hold at most [`MAX_FILLER`] bytes, and no more than its data, in lines that carry
//!   no mesh data: blank lines, comments, statements no mesh format has.
//! - Anything else (a binary PLY, an artifact) stops at [`crate::MAX_DECOMPRESSED`].

use std::io::Read;

use crate::{FormatError, FormatResult, MAX_DECOMPRESSED};

/// Bytes of lines without mesh data a text stream may hold beyond its data (16 MiB).
pub const MAX_FILLER: usize = 16 << 20;

/// Bytes looked at before the content is told binary or text.
const SNIFF: usize = 512;

/// Bytes a binary STL may carry past its triangles (some writers pad).
const STL_SLACK: usize = 1 << 16;

/// What the content has been told to be.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Content {
    Unknown,
    /// Lines are classified as they complete; `scanned` bytes are done.
    Text {
        scanned: usize,
        data: usize,
        filler: usize,
    },
    /// A binary STL of this many bytes.
    BinaryStl {
        triangles: u32,
        length: usize,
    },
    /// Bounded only by [`MAX_DECOMPRESSED`].
    Other,
}

/// Reads all of `reader`, failing as soon as the bytes so far cannot be the start of a mesh of
/// reasonable size (see the module documentation). `known_binary` tells a binary container
/// the caller reads itself.
pub fn read_bounded(
    mut reader: impl Read,
    known_binary: &dyn Fn(&[u8]) -> bool,
) -> FormatResult<Vec<u8>> {
    let mut bytes = Vec::new();
    let mut chunk = vec![0u8; 1 << 16];
    let mut content = Content::Unknown;
    loop {
        let n = match reader.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(FormatError::from(e)),
        };
        let fresh = bytes.len();
        bytes.extend_from_slice(&chunk[..n]);
        content = check(&bytes, content, Some(fresh), known_binary)?;
    }
    check(&bytes, content, None, known_binary)?;
    Ok(bytes)
}

/// `content` after the bytes from `fresh` on arrived (`None`: at the end of the stream).
fn check(
    bytes: &[u8],
    mut content: Content,
    fresh: Option<usize>,
    known_binary: &dyn Fn(&[u8]) -> bool,
) -> FormatResult<Content> {
    let at_end = fresh.is_none();
    if bytes.len() as u64 > MAX_DECOMPRESSED {
        return Err(FormatError::Io(format!(
            "more than {} GiB: no mesh this tool reads is that large",
            MAX_DECOMPRESSED >> 30
        )));
    }
    if content == Content::Unknown && (bytes.len() >= SNIFF || at_end) {
        content = tell(bytes, known_binary);
    }
    match &mut content {
        Content::BinaryStl { triangles, length } if bytes.len() > *length + STL_SLACK => {
            Err(FormatError::Io(format!(
                "binary content that goes on past the {length} bytes of the {triangles} \
                 triangles its STL header counts (not a mesh, or not a binary STL)"
            )))
        }
        Content::Text {
            scanned,
            data,
            filler,
        } => {
            // Only the new bytes can hold the last line end.
            let end = match fresh {
                None => bytes.len(),
                Some(fresh) => {
                    let from = fresh.max(*scanned);
                    bytes[from..]
                        .iter()
                        .rposition(|&b| b == b'\n')
                        .map_or(*scanned, |i| from + i + 1)
                }
            };
            for line in bytes[*scanned..end].split_inclusive(|&b| b == b'\n') {
                if carries_data(line) {
                    *data += line.len();
                } else {
                    *filler += line.len();
                }
            }
            *scanned = end;
            // A line that never ends is filler too, as far as it goes.
            let pending = bytes.len() - end;
            if *filler + pending > MAX_FILLER + *data {
                return Err(FormatError::Io(format!(
                    "more than {} MiB of lines without mesh data (blank, comments, or no \
                     format's statements), more than its data: not a mesh",
                    MAX_FILLER >> 20
                )));
            }
            Ok(content)
        }
        _ => Ok(content),
    }
}

fn tell(bytes: &[u8], known_binary: &dyn Fn(&[u8]) -> bool) -> Content {
    let head = &bytes[..bytes.len().min(SNIFF)];
    if known_binary(bytes) || crate::is_binary_ply(bytes) {
        return Content::Other;
    }
    if !head.contains(&0) && !head.is_empty() {
        return Content::Text {
            scanned: 0,
            data: 0,
            filler: 0,
        };
    }
    match bytes.get(80..84) {
        Some(count) => {
            let triangles = u32::from_le_bytes([count[0], count[1], count[2], count[3]]);
            Content::BinaryStl {
                triangles,
                length: 84 + 50 * triangles as usize,
            }
        }
        None => Content::Other,
    }
}

/// The first words of the statements of OBJ, OFF, PLY and ASCII STL.
const STATEMENTS: [&[u8]; 27] = [
    b"v",
    b"vt",
    b"vn",
    b"vp",
    b"f",
    b"l",
    b"p",
    b"o",
    b"g",
    b"s",
    b"usemtl",
    b"mtllib",
    b"ply",
    b"format",
    b"element",
    b"property",
    b"end_header",
    b"solid",
    b"facet",
    b"outer",
    b"vertex",
    b"endloop",
    b"endfacet",
    b"endsolid",
    b"OFF",
    b"COFF",
    b"NOFF",
];

/// Whether a text line holds mesh data: a number first, or a statement of OBJ, OFF, PLY or
/// ASCII STL.
fn carries_data(line: &[u8]) -> bool {
    let token = line.split(u8::is_ascii_whitespace).find(|t| !t.is_empty());
    let Some(token) = token else {
        return false;
    };
    if token[0].is_ascii_digit() || matches!(token[0], b'-' | b'+' | b'.') {
        return true;
    }
    STATEMENTS.contains(&token) || token.ends_with(b"OFF")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(bytes: &[u8]) -> FormatResult<Vec<u8>> {
        read_bounded(bytes, &|_| false)
    }

    #[test]
    fn meshes_read_whole() {
        let obj = b"# a comment\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        assert_eq!(read(obj).unwrap(), obj);
        let mut stl = vec![0u8; 80];
        stl.extend(2u32.to_le_bytes());
        stl.extend([7u8; 100]);
        assert_eq!(read(&stl).unwrap(), stl);
        let mut padded = stl.clone();
        padded.extend(vec![0u8; STL_SLACK]);
        assert!(read(&padded).is_ok());
        padded.push(0);
        assert!(read(&padded).is_err());
    }

    #[test]
    fn zeros_stop_at_the_stl_header() {
        let zeros = std::io::repeat(0).take(64 << 20);
        let error = read_bounded(zeros, &|_| false).unwrap_err().to_string();
        assert!(
            error.contains("0 triangles its STL header counts"),
            "{error}"
        );
    }

    #[test]
    fn endless_lines_without_data_stop_at_the_filler_bound() {
        let error = read_bounded(Yes, &|_| false).unwrap_err().to_string();
        assert!(error.contains("lines without mesh data"), "{error}");
    }

    #[test]
    fn comments_are_allowed_up_to_the_data_plus_the_bound() {
        let mut text = b"v 0 0 0\n".repeat(1000);
        text.extend(b"# comment line\n".repeat((MAX_FILLER / 15) - 10));
        assert!(read(&text).is_ok());
        text.extend(b"# comment line\n".repeat(2000));
        assert!(read(&text).is_err());
    }

    #[test]
    fn a_known_container_is_not_taken_for_an_stl() {
        let mut art = b"ART\0".to_vec();
        art.extend(vec![0u8; 2 * STL_SLACK]);
        assert!(read_bounded(art.as_slice(), &|b| b.starts_with(b"ART\0")).is_ok());
        assert!(read(&art).is_err());
    }

    #[test]
    fn a_gzip_bomb_of_comments_stops_at_the_filler_bound() {
        use std::io::Write;
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
            .unwrap();
        let comments = b"# comment\n".repeat(1 << 16);
        for _ in 0..(MAX_FILLER / comments.len() + 2) {
            gz.write_all(&comments).unwrap();
        }
        let bomb = gz.finish().unwrap();
        let error = crate::parse_mesh_file(std::path::Path::new("bomb.obj.gz"), &bomb)
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("gzip: more than 16 MiB of lines without"),
            "{error}"
        );
    }

    /// `yes`: the line "y" forever.
    struct Yes;
    impl Read for Yes {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            for (i, b) in buf.iter_mut().enumerate() {
                *b = if i % 2 == 0 { b'y' } else { b'\n' };
            }
            Ok(buf.len() & !1)
        }
    }
}
