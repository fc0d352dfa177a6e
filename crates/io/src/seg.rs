//! The Princeton Segmentation Benchmark's `.seg`: one segment id per face per line, in the face
//! order of the mesh, no header.

use std::path::Path;

use super::text::{lines, parse_i64, strip_comment, tokens};
use super::{FormatError, FormatResult, Location, MeshIoError};

/// Parses `.seg` text into one label per line (blank lines are skipped).
pub fn parse_seg(bytes: &[u8]) -> FormatResult<Vec<u32>> {
    let mut labels = Vec::with_capacity(bytes.len() / 2);
    for (n, line) in lines(bytes) {
        let mut toks = tokens(strip_comment(line));
        let Some(token) = toks.next() else { continue };
        if toks.next().is_some() {
            return Err(FormatError::Syntax {
                at: Location::Line(n),
                message: "expected one label per line".into(),
            });
        }
        let value = parse_i64(token, n)?;
        if value < 0 {
            return Err(FormatError::Syntax {
                at: Location::Line(n),
                message: format!("label {value} is negative (labels are 0 or more)"),
            });
        }
        let label = u32::try_from(value)
            .ok()
            .filter(|&l| l != u32::MAX)
            .ok_or_else(|| FormatError::Syntax {
                at: Location::Line(n),
                message: format!("label {value} too large"),
            })?;
        labels.push(label);
    }
    Ok(labels)
}

/// Reads a `.seg` file (optionally gzip-compressed); with `face_count`, checks that it has one
/// label per face.
pub fn read_seg(path: &Path, face_count: Option<usize>) -> Result<Vec<u32>, MeshIoError> {
    let bytes = std::fs::read(path).map_err(|e| FormatError::from(e).at_path(path))?;
    let bytes = super::decompressed(&bytes).map_err(|e| e.at_path(path))?;
    let labels = parse_seg(&bytes).map_err(|e| e.at_path(path))?;
    if let Some(faces) = face_count
        && labels.len() != faces
    {
        return Err(FormatError::Syntax {
            at: Location::Line(labels.len().min(faces) + 1),
            message: format!("{} labels for a mesh of {faces} faces", labels.len()),
        }
        .at_path(path));
    }
    Ok(labels)
}

/// Writes one label per line, atomically.
pub fn write_seg(path: &Path, labels: &[u32]) -> Result<(), MeshIoError> {
    super::write_alone(&[path.to_path_buf()], |outputs| {
        write_seg_to(outputs, path, labels)
    })
}

/// [`write_seg`] into a command's outputs, where `path` was claimed (`-`: standard output).
pub fn write_seg_to(
    outputs: &mut super::Outputs,
    path: &Path,
    labels: &[u32],
) -> Result<(), MeshIoError> {
    outputs
        .write(path, |w| {
            let mut digits = itoa::Buffer::new();
            let mut text = Vec::with_capacity(64 << 10);
            for chunk in labels.chunks(8192) {
                text.clear();
                for &label in chunk {
                    text.extend_from_slice(digits.format(label).as_bytes());
                    text.push(b'\n');
                }
                w.write_all(&text)?;
            }
            Ok(())
        })
        .map_err(|e| crate::output_failed(path, &e))
}
