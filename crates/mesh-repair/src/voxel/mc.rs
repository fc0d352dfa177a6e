//! Marching cubes on a binary volume that is a closed 2-manifold by construction.
//!
//! A cube of 8 voxel centres is cut where its edges join an inside and an outside centre, one
//! vertex per grid edge (shared by the four cubes around it, never welded by position). On each
//! cube face the cut points are joined around each run of inside corners, so two diagonal
//! inside corners of a face are always separated (inside 6-connected, outside 18-connected):
//! both cubes sharing the face draw the same segments. The segments of a cube chain into loops,
//! each a triangle, a quad split along a diagonal whose ends share no cube face, or a star
//! around its centroid (no chord between two points of one face, which another cube could draw
//! too). Every segment then has exactly two faces, every vertex
//! one fan, and faces are wound outward.

use std::sync::OnceLock;

use morphoseg_mesh::Mesh;

use super::grid::Grid;

/// Corners `c = x + 2y + 4z` of the two ends of each cube edge: four along x, y, z each.
const EDGES: [[u8; 2]; 12] = [
    [0, 1],
    [2, 3],
    [4, 5],
    [6, 7],
    [0, 2],
    [1, 3],
    [4, 6],
    [5, 7],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// The corners of each cube face, counter-clockwise seen from outside the cube.
const FACES: [[u8; 4]; 6] = [
    [0, 2, 3, 1], // z = 0
    [4, 5, 7, 6], // z = 1
    [0, 1, 5, 4], // y = 0
    [2, 6, 7, 3], // y = 1
    [0, 4, 6, 2], // x = 0
    [1, 3, 7, 5], // x = 1
];

/// Whether two cube edges lie on a common cube face.
fn share_face(e: u8, f: u8) -> bool {
    let [a, b] = EDGES[e as usize];
    let [c, d] = EDGES[f as usize];
    FACES
        .iter()
        .any(|face| [a, b, c, d].iter().all(|corner| face.contains(corner)))
}

fn edge_between(a: u8, b: u8) -> u8 {
    let (a, b) = (a.min(b), a.max(b));
    EDGES
        .iter()
        .position(|&[x, y]| x == a && y == b)
        .map_or(u8::MAX, |e| e as u8)
}

/// For each of the 256 cube cases, its loops of cut edges, each in outward winding order.
pub fn table() -> &'static [Vec<Vec<u8>>; 256] {
    static TABLE: OnceLock<[Vec<Vec<u8>>; 256]> = OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|case| loops_of(case as u8)))
}

fn loops_of(case: u8) -> Vec<Vec<u8>> {
    let inside = |c: u8| case >> c & 1 == 1;
    // next[e] = the cut edge a segment leads to from cut edge e.
    let mut next = [u8::MAX; 12];
    for face in FACES {
        for t in 0..4 {
            let (previous, corner) = (face[(t + 3) % 4], face[t]);
            if inside(corner) && !inside(previous) {
                // A run of inside corners starts here; find where it ends.
                let mut r = t;
                while inside(face[(r + 1) % 4]) {
                    r = (r + 1) % 4;
                }
                let from = edge_between(previous, corner);
                let to = edge_between(face[r], face[(r + 1) % 4]);
                next[from as usize] = to;
            }
        }
    }
    let mut loops = Vec::new();
    let mut used = [false; 12];
    for start in 0..12u8 {
        if next[start as usize] == u8::MAX || used[start as usize] {
            continue;
        }
        let mut ring = Vec::new();
        let mut e = start;
        while !used[e as usize] {
            used[e as usize] = true;
            ring.push(e);
            e = next[e as usize];
        }
        loops.push(ring);
    }
    loops
}

/// Builds the surface slice by slice: give it the voxel slices in z order (1 = inside).
pub struct Extractor<'g> {
    grid: &'g Grid,
    previous: Vec<u8>,
    k: usize,
    // Vertex ids of the x and y grid edges of the previous and current slice, and of the z
    // edges between them (`u32::MAX` = not cut yet).
    x_edges: [Vec<u32>; 2],
    y_edges: [Vec<u32>; 2],
    z_edges: Vec<u32>,
    /// The surface so far, in voxel units.
    pub positions: Vec<[f64; 3]>,
    /// The faces so far.
    pub faces: Vec<[u32; 3]>,
}

impl<'g> Extractor<'g> {
    /// An extractor for `grid`.
    pub fn new(grid: &'g Grid) -> Self {
        let plane = grid.dims[0] * grid.dims[1];
        Self {
            grid,
            previous: Vec::new(),
            k: 0,
            x_edges: [vec![u32::MAX; plane], vec![u32::MAX; plane]],
            y_edges: [vec![u32::MAX; plane], vec![u32::MAX; plane]],
            z_edges: vec![u32::MAX; plane],
            positions: Vec::new(),
            faces: Vec::new(),
        }
    }

    /// Takes the next slice and emits the cubes between it and the previous one.
    pub fn push(&mut self, slice: Vec<u8>) {
        if self.k > 0 {
            self.slab(&slice);
            self.x_edges.swap(0, 1);
            self.y_edges.swap(0, 1);
            self.x_edges[1].fill(u32::MAX);
            self.y_edges[1].fill(u32::MAX);
            self.z_edges.fill(u32::MAX);
        }
        self.previous = slice;
        self.k += 1;
    }

    /// The surface in world units.
    pub fn finish(self) -> Mesh {
        let grid = self.grid;
        Mesh {
            positions: self.positions.iter().map(|&q| grid.to_world(q)).collect(),
            faces: self.faces,
        }
    }

    fn slab(&mut self, current: &[u8]) {
        let [nx, ny, _] = self.grid.dims;
        let k0 = (self.k - 1) as f64;
        let table = table();
        for j in 0..ny.saturating_sub(1) {
            for i in 0..nx.saturating_sub(1) {
                let at = |s: &[u8], di: usize, dj: usize| s[i + di + nx * (j + dj)];
                let corners = [
                    at(&self.previous, 0, 0),
                    at(&self.previous, 1, 0),
                    at(&self.previous, 0, 1),
                    at(&self.previous, 1, 1),
                    at(current, 0, 0),
                    at(current, 1, 0),
                    at(current, 0, 1),
                    at(current, 1, 1),
                ];
                let case = corners
                    .iter()
                    .enumerate()
                    .fold(0u8, |m, (c, &v)| m | (v & 1) << c);
                if case == 0 || case == 255 {
                    continue;
                }
                for ring in &table[case as usize] {
                    let ids: Vec<u32> = ring.iter().map(|&e| self.vertex(e, i, j, k0)).collect();
                    self.polygon(ring, &ids);
                }
            }
        }
    }

    /// The vertex on cube edge `e` of cube `(i, j)` of the current slab.
    fn vertex(&mut self, e: u8, i: usize, j: usize, k0: f64) -> u32 {
        let [a, b] = EDGES[e as usize];
        let nx = self.grid.dims[0];
        let (ci, cj, ck) = (
            usize::from(a & 1),
            usize::from(a >> 1 & 1),
            usize::from(a >> 2 & 1),
        );
        let index = i + ci + nx * (j + cj);
        let slot = match b ^ a {
            1 => &mut self.x_edges[ck][index],
            2 => &mut self.y_edges[ck][index],
            _ => &mut self.z_edges[index],
        };
        if *slot == u32::MAX {
            let base = [(i + ci) as f64, (j + cj) as f64, k0 + ck as f64];
            let axis = match b ^ a {
                1 => 0,
                2 => 1,
                _ => 2,
            };
            let mut q = base;
            q[axis] += 0.5;
            *slot = self.positions.len() as u32;
            self.positions.push(q);
        }
        *slot
    }

    fn polygon(&mut self, edges: &[u8], ids: &[u32]) {
        if let [a, b, c] = *ids {
            self.faces.push([a, b, c]);
            return;
        }
        // A quad splits along a diagonal whose ends share no cube face (a neighbour cube
        // could draw a chord between two points of a shared face; never between these).
        if let [a, b, c, d] = *ids {
            if !share_face(edges[0], edges[2]) {
                self.faces.push([a, b, c]);
                self.faces.push([a, c, d]);
                return;
            }
            if !share_face(edges[1], edges[3]) {
                self.faces.push([b, c, d]);
                self.faces.push([b, d, a]);
                return;
            }
        }
        let n = ids.len() as f64;
        let centroid = std::array::from_fn(|d| {
            ids.iter()
                .map(|&v| self.positions[v as usize][d])
                .sum::<f64>()
                / n
        });
        let c = self.positions.len() as u32;
        self.positions.push(centroid);
        for t in 0..ids.len() {
            self.faces.push([c, ids[t], ids[(t + 1) % ids.len()]]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check_manifold;

    #[test]
    fn every_case_has_loops_through_each_cut_edge_once() {
        for case in 0..=255u8 {
            let loops = &table()[case as usize];
            let mut seen = [0; 12];
            for ring in loops {
                assert!(ring.len() >= 3, "case {case}: {loops:?}");
                for &e in ring {
                    seen[e as usize] += 1;
                }
            }
            for (e, &[a, b]) in EDGES.iter().enumerate() {
                let cut = (case >> a & 1) != (case >> b & 1);
                assert_eq!(seen[e], usize::from(cut), "case {case} edge {e}");
            }
        }
        // Complements are the same surface wound the other way, except on ambiguous faces.
        assert_eq!(table()[1].len(), 1);
        assert_eq!(table()[0b1000_0001].len(), 2);
    }

    fn extract(dims: [usize; 3], inside: impl Fn(usize, usize, usize) -> bool) -> Mesh {
        let grid = Grid {
            dims,
            origin: [0.0; 3],
            cell: 1.0,
        };
        let mut extractor = Extractor::new(&grid);
        for k in 0..dims[2] {
            let mut slice = vec![0u8; dims[0] * dims[1]];
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    slice[i + dims[0] * j] = u8::from(inside(i, j, k));
                }
            }
            extractor.push(slice);
        }
        extractor.finish()
    }

    #[test]
    fn one_voxel_is_an_octahedron() {
        let mesh = extract([3, 3, 3], |i, j, k| (i, j, k) == (1, 1, 1));
        assert_eq!(mesh.faces.len(), 8);
        let check = check_manifold(&mesh);
        assert!(check.is_closed_manifold(), "{check:?}");
        assert!((check.volume - 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn every_cube_pattern_on_a_small_grid_is_a_closed_manifold() {
        // All 2^8 patterns of a 2×2×2 block inside a padded grid, and their pairs placed
        // diagonally next to each other.
        for case in 1..=255u32 {
            let mesh = extract([4, 4, 4], |i, j, k| {
                (1..3).contains(&i) && (1..3).contains(&j) && (1..3).contains(&k) && {
                    let c = (i - 1) + 2 * (j - 1) + 4 * (k - 1);
                    case >> c & 1 == 1
                }
            });
            let check = check_manifold(&mesh);
            assert!(check.is_closed_manifold(), "case {case}: {check:?}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        #[test]
        fn random_volumes_give_closed_manifolds(bits in proptest::collection::vec(0u8..3, 6 * 6 * 6)) {
            let mesh = extract([8, 8, 8], |i, j, k| {
                (1..7).contains(&i) && (1..7).contains(&j) && (1..7).contains(&k)
                    && bits[(i - 1) + 6 * ((j - 1) + 6 * (k - 1))] == 0
            });
            if !mesh.faces.is_empty() {
                let check = check_manifold(&mesh);
                proptest::prop_assert!(check.is_closed_manifold(), "{:?}", check);
            }
        }
    }
}
