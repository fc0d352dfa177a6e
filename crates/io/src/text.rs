//! Byte-level helpers shared by the text readers: lines with numbers, tokens, numbers.

use super::{FormatError, FormatResult, Location};

/// Lines of a text file without their terminator (`\n` or `\r\n`), numbered from 1.
pub(super) fn lines(bytes: &[u8]) -> impl Iterator<Item = (usize, &[u8])> {
    bytes.split(|&b| b == b'\n').enumerate().map(|(i, line)| {
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        (i + 1, line)
    })
}

/// The part of a line before a `#` comment.
pub(super) fn strip_comment(line: &[u8]) -> &[u8] {
    match memchr(b'#', line) {
        Some(i) => &line[..i],
        None => line,
    }
}

fn memchr(needle: u8, haystack: &[u8]) -> Option<usize> {
    haystack.iter().position(|&b| b == needle)
}

/// Whitespace-separated tokens.
pub(super) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(u8::is_ascii_whitespace)
        .filter(|t| !t.is_empty())
}

fn as_str(token: &[u8], line: usize) -> FormatResult<&str> {
    std::str::from_utf8(token).map_err(|_| FormatError::NotUtf8 {
        at: Location::Line(line),
    })
}

/// A floating-point number (finite or not; callers check finiteness with context).
pub(super) fn parse_f64(token: &[u8], line: usize) -> FormatResult<f64> {
    as_str(token, line)?
        .parse::<f64>()
        .map_err(|_| FormatError::InvalidNumber {
            at: Location::Line(line),
            token: String::from_utf8_lossy(token).into_owned(),
        })
}

/// A signed decimal integer; a fast path for plain digits, `str::parse` otherwise.
pub(super) fn parse_i64(token: &[u8], line: usize) -> FormatResult<i64> {
    if !token.is_empty() && token.len() < 19 && token.iter().all(u8::is_ascii_digit) {
        return Ok(token
            .iter()
            .fold(0i64, |acc, &d| acc * 10 + i64::from(d - b'0')));
    }
    as_str(token, line)?
        .parse::<i64>()
        .map_err(|_| FormatError::InvalidNumber {
            at: Location::Line(line),
            token: String::from_utf8_lossy(token).into_owned(),
        })
}

/// A non-negative count from a header.
pub(super) fn parse_count(token: &[u8], line: usize) -> FormatResult<u64> {
    let value = parse_i64(token, line)?;
    u64::try_from(value).map_err(|_| FormatError::Syntax {
        at: Location::Line(line),
        message: format!("negative count {value}"),
    })
}

/// Three coordinates from the first three tokens of an iterator.
pub(super) fn parse_xyz<'a>(
    tokens: &mut impl Iterator<Item = &'a [u8]>,
    line: usize,
    what: &str,
) -> FormatResult<[f64; 3]> {
    let mut p = [0.0; 3];
    for (k, c) in p.iter_mut().enumerate() {
        let token = tokens.next().ok_or_else(|| FormatError::Syntax {
            at: Location::Line(line),
            message: format!("{what} has {k} coordinates, expected 3"),
        })?;
        *c = parse_f64(token, line)?;
    }
    Ok(p)
}

/// Formats an `f64` so that parsing it back gives the same bits: Rust prints the shortest such
/// decimal; exponent notation keeps tiny and huge values short.
pub(super) fn write_f64(w: &mut impl std::io::Write, value: f64) -> std::io::Result<()> {
    let magnitude = value.abs();
    if magnitude != 0.0 && !(1e-5..1e16).contains(&magnitude) {
        write!(w, "{value:e}")
    } else {
        write!(w, "{value}")
    }
}

/// Writes `x y z` and a newline, each coordinate as by [`write_f64`].
pub(super) fn write_xyz_line(w: &mut impl std::io::Write, p: [f64; 3]) -> std::io::Result<()> {
    write_f64(w, p[0])?;
    w.write_all(b" ")?;
    write_f64(w, p[1])?;
    w.write_all(b" ")?;
    write_f64(w, p[2])?;
    w.write_all(b"\n")
}
