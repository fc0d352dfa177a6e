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

/// Welds (exactly, or within `tolerance`), mends zero-area faces so that a closed surface stays
/// closed (see [`mend_slivers`]), then drops degenerate and duplicate faces.
pub fn clean(mesh: &Mesh, tolerance: f64) -> Cleaned {
    let map = weld(&mesh.positions, tolerance.max(0.0));
    let welded = map
        .iter()
        .enumerate()
        .filter(|&(v, &m)| m as usize != v)
        .count();
    let threshold = degenerate_area(mesh);
    let welded_faces: Vec<[u32; 3]> = mesh
        .faces
        .iter()
        .map(|f| f.map(|v| map[v as usize]))
        .collect();
    let (faces, source) = mend_slivers(&mesh.positions, welded_faces, threshold);
    let candidates = Mesh {
        positions: mesh.positions.clone(),
        faces,
    };
    let duplicate_among = duplicates(&candidates.faces);
    let mut duplicate_of = vec![None; mesh.faces.len()];
    let (mut kept, mut kept_faces) = (Vec::new(), Vec::new());
    let mut dropped = vec![true; mesh.faces.len()];
    for (c, &f) in source.iter().enumerate() {
        if is_degenerate(&candidates, c, threshold) {
            continue;
        }
        if let Some(earlier) = duplicate_among[c] {
            if duplicate_of[f as usize].is_none() && source[earlier as usize] != f {
                duplicate_of[f as usize] = Some(source[earlier as usize]);
            }
            continue;
        }
        dropped[f as usize] = false;
        kept.push(f);
        kept_faces.push(candidates.faces[c]);
    }
    // Counted per input face: dropped as a duplicate when it has an earlier twin, else as
    // degenerate (its area was zero, or mending it merged two of its vertices).
    let duplicates = (0..mesh.faces.len())
        .filter(|&f| dropped[f] && duplicate_of[f].is_some())
        .count();
    let degenerate = dropped.iter().filter(|d| **d).count() - duplicates;
    Cleaned {
        mesh: Mesh {
            positions: candidates.positions,
            faces: kept_faces,
        },
        kept,
        duplicate_of,
        welded,
        degenerate,
        duplicates,
    }
}

/// Below this ratio of its shortest to its longest edge, a zero-area face is a cap (two corners
/// at one point: they are merged); above it, a needle (a corner on the opposite edge: the face
/// across that edge is split at the corner). Either way the surface keeps its shape, and a
/// closed surface stays closed once the zero-area face is dropped (dropping alone would open
/// it along the face's three edges).
pub const CAP_EDGE_RATIO: f64 = 1e-3;

/// Mends the zero-area faces of `faces` (three distinct vertices, area at most `threshold`):
/// caps merge their shortest edge, needles split the face across their longest edge. Returns
/// the faces, in input order with each split face's second half right after it, and each
/// one's input face. The zero-area faces stay, for the caller to drop.
fn mend_slivers(
    positions: &[[f64; 3]],
    mut faces: Vec<[u32; 3]>,
    threshold: f64,
) -> (Vec<[u32; 3]>, Vec<u32>) {
    use morphoseg_mesh::mesh::{norm, sub};
    let point = |v: u32| positions[v as usize];
    let slivers: Vec<usize> = (0..faces.len())
        .filter(|&f| {
            let [a, b, c] = faces[f];
            a != b
                && b != c
                && a != c
                && morphoseg_mesh::mesh::triangle_area([point(a), point(b), point(c)]) <= threshold
        })
        .collect();
    let identity = |faces: Vec<[u32; 3]>| {
        let source = (0..faces.len() as u32).collect();
        (faces, source)
    };
    if slivers.is_empty() {
        return identity(faces);
    }
    // Each sliver's edges from longest to shortest, as (from, to, opposite corner).
    let edges = |face: [u32; 3]| {
        let mut e: [(u32, u32, u32); 3] =
            std::array::from_fn(|k| (face[k], face[(k + 1) % 3], face[(k + 2) % 3]));
        let length = |&(a, b, _): &(u32, u32, u32)| norm(sub(point(a), point(b)));
        e.sort_by(|x, y| length(y).total_cmp(&length(x)));
        (e, length(&e[2]) <= CAP_EDGE_RATIO * length(&e[0]))
    };
    // Caps: merge each one's shortest edge into its lower vertex.
    let mut merged: FxHashMap<u32, u32> = FxHashMap::default();
    let resolve = |merged: &FxHashMap<u32, u32>, mut v: u32| {
        while let Some(&to) = merged.get(&v) {
            v = to;
        }
        v
    };
    let mut needles = Vec::new();
    for &f in &slivers {
        let (e, cap) = edges(faces[f]);
        if cap {
            let (a, b) = (resolve(&merged, e[2].0), resolve(&merged, e[2].1));
            if a != b {
                merged.insert(a.max(b), a.min(b));
            }
        } else {
            needles.push((f, e[0]));
        }
    }
    if !merged.is_empty() {
        for face in &mut faces {
            *face = face.map(|v| resolve(&merged, v));
        }
    }
    // Needles: the one other face on the long edge, split at the needle's apex.
    let wanted: FxHashMap<(u32, u32), usize> = needles
        .iter()
        .enumerate()
        .map(|(n, &(_, (a, b, _)))| ((a.min(b), a.max(b)), n))
        .collect();
    let mut across: Vec<Vec<usize>> = vec![Vec::new(); needles.len()];
    for (f, face) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (face[k], face[(k + 1) % 3]);
            if let Some(&n) = wanted.get(&(a.min(b), a.max(b))) {
                across[n].push(f);
            }
        }
    }
    let mut second_half: FxHashMap<usize, [u32; 3]> = FxHashMap::default();
    for (n, &(needle, (a, b, apex))) in needles.iter().enumerate() {
        let others: Vec<usize> = across[n].iter().copied().filter(|&g| g != needle).collect();
        let [other] = others[..] else { continue };
        let face = faces[other];
        if second_half.contains_key(&other)
            || face.contains(&apex)
            || !is_rotation(faces[needle], [a, b, apex])
        {
            continue;
        }
        // `other` runs b → a (opposite to the needle's a → b) and has a third corner e.
        let Some(k) = (0..3).find(|&k| face[k] == b && face[(k + 1) % 3] == a) else {
            continue;
        };
        let e = face[(k + 2) % 3];
        faces[other] = [b, apex, e];
        second_half.insert(other, [apex, a, e]);
    }
    if second_half.is_empty() {
        return identity(faces);
    }
    let mut out = Vec::with_capacity(faces.len() + second_half.len());
    let mut source = Vec::with_capacity(out.capacity());
    for (f, face) in faces.into_iter().enumerate() {
        out.push(face);
        source.push(f as u32);
        if let Some(&half) = second_half.get(&f) {
            out.push(half);
            source.push(f as u32);
        }
    }
    (out, source)
}

/// Whether `x` is `y` rotated (the same face, the same winding).
fn is_rotation(x: [u32; 3], y: [u32; 3]) -> bool {
    (0..3).any(|k| x == [y[k], y[(k + 1) % 3], y[(k + 2) % 3]])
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
