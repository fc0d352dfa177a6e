//! The categorical colours of region labels: the pictures' and, passed to the mesh writers, the
//! coloured files'.

/// Colour of unassigned faces (`u32::MAX`).
pub const UNASSIGNED: [u8; 3] = [160, 160, 160];

/// 20 well-separated colours (Tableau 20 reordered so that consecutive labels contrast).
const BASE: [[u8; 3]; 20] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [188, 189, 34],
    [23, 190, 207],
    [127, 127, 127],
    [174, 199, 232],
    [255, 187, 120],
    [152, 223, 138],
    [255, 152, 150],
    [197, 176, 213],
    [196, 156, 148],
    [247, 182, 210],
    [219, 219, 141],
    [158, 218, 229],
    [199, 199, 199],
];

/// Deterministic colour of a label: the base table for the first 20, then darkened variants.
#[must_use]
pub fn label_colour(label: u32) -> [u8; 3] {
    if label == u32::MAX {
        return UNASSIGNED;
    }
    let base = BASE[label as usize % BASE.len()];
    let round = (label as usize / BASE.len()) % 4;
    let scale = [1.0, 0.7, 0.5, 0.85][round];
    base.map(|c| (f64::from(c) * scale).round() as u8)
}
