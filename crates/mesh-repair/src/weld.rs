//! Welding coincident vertices, and telling degenerate and duplicate faces: the clean-up both
//! methods start with.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::geometry::weld_key;
use morphoseg_mesh::topology::DEGENERATE_AREA_FRACTION;
use rustc_hash::FxHashMap;

/// A mesh after welding and dropping degenerate and duplicate faces.
pub struct Cleaned {
    /// The input's positions (welded vertices left unreferenced) and the kept faces, welded.
    pub mesh: Mesh,
    /// For each kept face, its input face.
    pub kept: Vec<u32>,
    /// For each input face, the earlier input face with the same welded vertices, if any.
    pub duplicate_of: Vec<Option<u32>>,
    /// Vertices merged into another.
    pub welded: usize,
    /// Faces dropped for having no area.
    pub degenerate: usize,
    /// Faces dropped as duplicates.
    pub duplicates: usize,
}

/// Welds (exactly, or within `tolerance`), then drops degenerate and duplicate faces.
pub fn clean(mesh: &Mesh, tolerance: f64) -> Cleaned {
    let map = weld(&mesh.positions, tolerance.max(0.0));
    let welded = map
        .iter()
        .enumerate()
        .filter(|&(v, &m)| m as usize != v)
        .count();
    let welded_mesh = Mesh {
        positions: mesh.positions.clone(),
        faces: mesh
            .faces
            .iter()
            .map(|f| f.map(|v| map[v as usize]))
            .collect(),
    };
    let threshold = degenerate_area(mesh);
    let duplicate_of = duplicates(&welded_mesh.faces);
    let (mut kept, mut degenerate, mut duplicate_count) = (Vec::new(), 0, 0);
    for f in 0..mesh.faces.len() {
        if is_degenerate(&welded_mesh, f, threshold) {
            degenerate += 1;
        } else if duplicate_of[f].is_some() {
            duplicate_count += 1;
        } else {
            kept.push(f as u32);
        }
    }
    let faces = kept
        .iter()
        .map(|&f| welded_mesh.faces[f as usize])
        .collect();
    Cleaned {
        mesh: Mesh {
            positions: welded_mesh.positions,
            faces,
        },
        kept,
        duplicate_of,
        welded,
        degenerate,
        duplicates: duplicate_count,
    }
}

/// The area under which a face counts as degenerate: `core`'s definition (a fraction of the
/// squared bounding-box diagonal), so repair and `info` agree.
pub fn degenerate_area(mesh: &Mesh) -> f64 {
    DEGENERATE_AREA_FRACTION * mesh.diagonal_squared()
}

/// A repeated index or an area at most `threshold`.
pub fn is_degenerate(mesh: &Mesh, face: usize, threshold: f64) -> bool {
    let [a, b, c] = mesh.faces[face];
    a == b || b == c || a == c || mesh.face_area(face) <= threshold
}

/// For every vertex, the vertex it is merged into: the lowest-index vertex at the same position
/// (bit for bit, with −0 = +0), or, with `tolerance > 0`, within that distance of an earlier
/// representative. Representatives map to themselves.
pub fn weld(positions: &[[f64; 3]], tolerance: f64) -> Vec<u32> {
    if tolerance > 0.0 {
        return weld_within(positions, tolerance);
    }
    let mut first: FxHashMap<[u64; 3], u32> = FxHashMap::default();
    first.reserve(positions.len());
    positions
        .iter()
        .enumerate()
        .map(|(v, &p)| *first.entry(weld_key(p)).or_insert(v as u32))
        .collect()
}

/// Welding within a distance: cells of the tolerance's size, each vertex merged into the
/// first representative within `tolerance` among the 27 cells around it.
fn weld_within(positions: &[[f64; 3]], tolerance: f64) -> Vec<u32> {
    let cell = |p: [f64; 3]| p.map(|c| (c / tolerance).floor() as i64);
    let mut representatives: FxHashMap<[i64; 3], Vec<u32>> = FxHashMap::default();
    let mut map = Vec::with_capacity(positions.len());
    for (v, &p) in positions.iter().enumerate() {
        let [x, y, z] = cell(p);
        let mut found: Option<u32> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = representatives.get(&[x + dx, y + dy, z + dz]) else {
                        continue;
                    };
                    for &r in list {
                        let q = positions[r as usize];
                        let d2: f64 = (0..3).map(|k| (p[k] - q[k]) * (p[k] - q[k])).sum();
                        if d2 <= tolerance * tolerance && found.is_none_or(|f| r < f) {
                            found = Some(r);
                        }
                    }
                }
            }
        }
        if let Some(r) = found {
            map.push(r);
        } else {
            representatives.entry([x, y, z]).or_default().push(v as u32);
            map.push(v as u32);
        }
    }
    map
}

/// The faces after welding with `map`, each sorted triple's first occurrence marked: for face
/// `f`, `Some(g)` when `g < f` has the same three vertices (a duplicate), else `None`.
pub fn duplicates(faces: &[[u32; 3]]) -> Vec<Option<u32>> {
    let mut first: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    first.reserve(faces.len());
    faces
        .iter()
        .enumerate()
        .map(|(f, face)| {
            let mut key = *face;
            key.sort_unstable();
            let earlier = *first.entry(key).or_insert(f as u32);
            (earlier != f as u32).then_some(earlier)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_weld_merges_bit_identical_positions_only() {
        let positions = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [-0.0, 0.0, 0.0],
            [1.0, 0.0, 1e-300],
            [1.0, 0.0, 0.0],
        ];
        assert_eq!(weld(&positions, 0.0), vec![0, 1, 0, 3, 1]);
        assert_eq!(weld(&positions, 1e-9), vec![0, 1, 0, 1, 1]);
    }

    #[test]
    fn duplicates_ignore_order_and_orientation() {
        let faces = [[0, 1, 2], [2, 1, 0], [1, 2, 3], [1, 2, 0]];
        assert_eq!(duplicates(&faces), vec![None, Some(0), None, Some(0)]);
    }
}
