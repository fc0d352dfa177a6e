//! Cells of the unit sphere for orientation histograms (the Extended Gaussian Image): the
//! vertices of a subdivided icosahedron, each the centre of its Voronoi cell, and the cell
//! permutations of the axis flips.
//!
//! The icosahedron's vertices are the cyclic permutations of (0, ±1, ±φ), so it maps onto
//! itself when any coordinate changes sign, and midpoint subdivision keeps that. Flipping the
//! axes of a principal-axes frame therefore permutes the cells: a histogram taken in one frame
//! is compared under all four proper flips by permuting it, without recomputing anything.

use crate::mesh::dot;
use rustc_hash::FxHashMap;

use crate::Mesh;

/// The proper axis flips (rotations by π about an axis, and the identity): sign per axis.
pub const PROPER_FLIPS: [[f64; 3]; 4] = [
    [1.0, 1.0, 1.0],
    [1.0, -1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
];

/// The cells of one subdivision level.
#[derive(Clone, Debug)]
pub struct SphereCells {
    /// Unit cell centres.
    pub centres: Vec<[f64; 3]>,
    /// For each proper flip (in [`PROPER_FLIPS`] order), the cell each cell goes to.
    pub flips: [Vec<u16>; 4],
    /// Coarse lookup: for each cell of a cube map over the sphere, the centres that can be
    /// nearest to a direction in it (the nearest search stays exact).
    lookup: CubeLookup,
}

impl SphereCells {
    /// `10 · 4^level + 2` cells: 12, 42, 162, 642 for levels 0 to 3 (at most level 5).
    #[must_use]
    pub fn new(level: u32) -> Self {
        let centres = icosphere(level.min(5)).positions;
        let mut cells = Self {
            lookup: CubeLookup::new(&centres),
            centres,
            flips: Default::default(),
        };
        cells.flips = PROPER_FLIPS.map(|sign| {
            let flipped = |c: &[f64; 3]| [sign[0] * c[0], sign[1] * c[1], sign[2] * c[2]];
            cells
                .centres
                .iter()
                .map(|c| cells.nearest(flipped(c)))
                .collect()
        });
        cells
    }

    /// The cells of `level` (0 to 3), built once per process: building the lookup takes
    /// milliseconds, a query or a description needs it every time.
    ///
    /// # Panics
    ///
    /// For a level above 3.
    #[must_use]
    pub fn shared(level: u32) -> &'static Self {
        static LEVELS: [std::sync::OnceLock<SphereCells>; 4] =
            [const { std::sync::OnceLock::new() }; 4];
        LEVELS[level as usize].get_or_init(|| Self::new(level))
    }

    /// Number of cells.
    #[must_use]
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false: there are at least 12 cells.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// The cell whose centre is nearest to `direction` (any length; ties go to the lower
    /// index). A zero direction gets cell 0.
    #[must_use]
    pub fn nearest(&self, direction: [f64; 3]) -> u16 {
        let candidates = self.lookup.candidates(direction);
        let mut best = (f64::NEG_INFINITY, 0u16);
        for &c in candidates {
            let d = dot(self.centres[c as usize], direction);
            if d > best.0 || (d == best.0 && c < best.1) {
                best = (d, c);
            }
        }
        best.1
    }
}

/// Texels per cube face side.
const CUBE_SIDE: usize = 16;

/// For each texel of the six cube faces, the cell centres that can be nearest to a direction
/// through it: those within the texel's angular radius plus the cell radius of the nearest.
#[derive(Clone, Debug)]
struct CubeLookup {
    /// Start of each texel's list in `cells` (6 · side² + 1 entries).
    offsets: Vec<u32>,
    cells: Vec<u16>,
}

impl CubeLookup {
    fn new(centres: &[[f64; 3]]) -> Self {
        let mut offsets = vec![0u32];
        let mut cells = Vec::new();
        for face in 0..6 {
            for v in 0..CUBE_SIDE {
                for u in 0..CUBE_SIDE {
                    let corners = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5)].map(
                        |(du, dv)| {
                            crate::mesh::normalize(cube_direction(
                                face,
                                (u as f64 + du) / CUBE_SIDE as f64,
                                (v as f64 + dv) / CUBE_SIDE as f64,
                            ))
                        },
                    );
                    let centre = corners[4];
                    // The texel lies within this angle of its centre direction.
                    let spread = corners[..4]
                        .iter()
                        .map(|c| dot(*c, centre).clamp(-1.0, 1.0).acos())
                        .fold(0.0, f64::max);
                    // A centre can win somewhere in the texel only if its angle to the texel
                    // centre is at most that of the texel centre's nearest plus twice the spread.
                    let nearest = centres
                        .iter()
                        .map(|c| dot(*c, centre))
                        .fold(f64::NEG_INFINITY, f64::max)
                        .clamp(-1.0, 1.0)
                        .acos();
                    let limit = nearest + 2.0 * spread + 1e-9;
                    // Compared as cosines (the arc cosine decreases on [-1, 1]): one cosine per
                    // texel, not an arc cosine per centre, which took most of a query's start.
                    let least_cos = if limit < std::f64::consts::PI {
                        limit.cos()
                    } else {
                        -1.0
                    };
                    for (c, centre_c) in centres.iter().enumerate() {
                        if dot(*centre_c, centre).clamp(-1.0, 1.0) >= least_cos {
                            cells.push(c as u16);
                        }
                    }
                    offsets.push(cells.len() as u32);
                }
            }
        }
        Self { offsets, cells }
    }

    fn candidates(&self, d: [f64; 3]) -> &[u16] {
        let (face, u, v) = cube_coordinates(d);
        let texel = |t: f64| ((t * CUBE_SIDE as f64) as usize).min(CUBE_SIDE - 1);
        let i = face * CUBE_SIDE * CUBE_SIDE + texel(v) * CUBE_SIDE + texel(u);
        &self.cells[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
}

/// The direction through texel coordinates `(u, v)` ∈ [0, 1]² of cube face `face`
/// (0/1: ±x, 2/3: ±y, 4/5: ±z).
fn cube_direction(face: usize, u: f64, v: f64) -> [f64; 3] {
    let (a, b) = (2.0 * u - 1.0, 2.0 * v - 1.0);
    let s = if face.is_multiple_of(2) { 1.0 } else { -1.0 };
    match face / 2 {
        0 => [s, a, b],
        1 => [a, s, b],
        _ => [a, b, s],
    }
}

/// The inverse of [`cube_direction`] (a zero direction lands on face 0).
fn cube_coordinates(d: [f64; 3]) -> (usize, f64, f64) {
    let abs = d.map(f64::abs);
    let axis = if abs[0] >= abs[1] && abs[0] >= abs[2] {
        0
    } else if abs[1] >= abs[2] {
        1
    } else {
        2
    };
    let m = abs[axis];
    if m == 0.0 {
        return (0, 0.5, 0.5);
    }
    let face = 2 * axis + usize::from(d[axis] < 0.0);
    let (a, b) = match axis {
        0 => (d[1], d[2]),
        1 => (d[0], d[2]),
        _ => (d[0], d[1]),
    };
    let to_unit = |t: f64| (0.5 * (t / m + 1.0)).clamp(0.0, 1.0);
    (face, to_unit(a), to_unit(b))
}

/// A unit icosphere: the icosahedron with every triangle split into four `subdivisions` times,
/// vertices pushed onto the unit sphere. `20 · 4^subdivisions` faces (8 subdivisions:
/// 1,310,720 faces, 655,362 vertices), outward-oriented, closed, genus 0.
#[must_use]
pub fn icosphere(subdivisions: u32) -> Mesh {
    let t = f64::midpoint(1.0, 5f64.sqrt());
    let mut positions: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .into_iter()
    .map(onto_unit_sphere)
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoint_of: FxHashMap<(u32, u32), u32> = FxHashMap::default();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<[f64; 3]>| {
            *midpoint_of.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (pa, pb) = (positions[a as usize], positions[b as usize]);
                positions.push(onto_unit_sphere([
                    pa[0] + pb[0],
                    pa[1] + pb[1],
                    pa[2] + pb[2],
                ]));
                (positions.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for &[a, b, c] in &faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    Mesh { positions, faces }
}

/// `p` divided by its length (each coordinate divided, not multiplied by the reciprocal: the
/// icosphere's positions are part of the descriptor layouts and test fixtures, bit for bit).
#[must_use]
pub fn onto_unit_sphere(p: [f64; 3]) -> [f64; 3] {
    let n = crate::mesh::norm(p);
    p.map(|c| c / n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_counts_follow_the_subdivision() {
        for (level, count) in [(0, 12), (1, 42), (2, 162), (3, 642)] {
            assert_eq!(SphereCells::new(level).len(), count);
        }
    }

    #[test]
    fn flips_are_permutations_that_move_centres_exactly() {
        let cells = SphereCells::new(2);
        for (flip, sign) in cells.flips.iter().zip(PROPER_FLIPS) {
            let mut seen = vec![false; cells.len()];
            for (c, &to) in flip.iter().enumerate() {
                assert!(!seen[to as usize]);
                seen[to as usize] = true;
                let c = cells.centres[c];
                let expected = [sign[0] * c[0], sign[1] * c[1], sign[2] * c[2]];
                assert_eq!(cells.centres[to as usize], expected);
            }
        }
    }

    /// The plain reference of [`SphereCells::nearest`].
    fn nearest_by_scan(centres: &[[f64; 3]], direction: [f64; 3]) -> u16 {
        let mut best = (f64::NEG_INFINITY, 0u16);
        for (c, centre) in centres.iter().enumerate() {
            let d = dot(*centre, direction);
            if d > best.0 {
                best = (d, c as u16);
            }
        }
        best.1
    }

    /// The candidate lists as first written, with an arc cosine per centre.
    fn lookup_by_angles(centres: &[[f64; 3]]) -> CubeLookup {
        let angle = |a: [f64; 3], b: [f64; 3]| dot(a, b).clamp(-1.0, 1.0).acos();
        let mut offsets = vec![0u32];
        let mut cells = Vec::new();
        for face in 0..6 {
            for v in 0..CUBE_SIDE {
                for u in 0..CUBE_SIDE {
                    let at = |du: f64, dv: f64| {
                        crate::mesh::normalize(cube_direction(
                            face,
                            (u as f64 + du) / CUBE_SIDE as f64,
                            (v as f64 + dv) / CUBE_SIDE as f64,
                        ))
                    };
                    let centre = at(0.5, 0.5);
                    let spread = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
                        .map(|(du, dv)| angle(at(du, dv), centre))
                        .into_iter()
                        .fold(0.0, f64::max);
                    let nearest = centres
                        .iter()
                        .map(|c| angle(*c, centre))
                        .fold(f64::INFINITY, f64::min);
                    let limit = nearest + 2.0 * spread + 1e-9;
                    cells.extend(
                        (0..centres.len() as u16)
                            .filter(|&c| angle(centres[c as usize], centre) <= limit),
                    );
                    offsets.push(cells.len() as u32);
                }
            }
        }
        CubeLookup { offsets, cells }
    }

    #[test]
    fn candidate_lists_are_those_of_the_angles() {
        for level in 0..4 {
            let cells = SphereCells::new(level);
            let reference = lookup_by_angles(&cells.centres);
            assert_eq!(cells.lookup.offsets, reference.offsets, "level {level}");
            assert_eq!(cells.lookup.cells, reference.cells, "level {level}");
        }
    }

    #[test]
    fn nearest_agrees_with_a_full_scan() {
        let cells = SphereCells::new(2);
        // A deterministic spread of directions, including axis-aligned and cube-edge ones.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut directions = vec![
            [1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [1.0, 1.0, 1.0],
            [0.0, 0.0, 0.0],
        ];
        directions.extend((0..20_000).map(|_| [next(), next(), next()]));
        for d in directions {
            let scan = nearest_by_scan(&cells.centres, d);
            let fast = cells.nearest(d);
            let (a, b) = (
                dot(cells.centres[scan as usize], d),
                dot(cells.centres[fast as usize], d),
            );
            assert!((a - b).abs() <= 1e-12, "{d:?}: {scan} vs {fast}");
        }
    }
}
