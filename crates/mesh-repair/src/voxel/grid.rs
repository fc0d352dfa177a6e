//! The voxel grid and the ray directions of the parity vote, with the fixed-point projection
//! that makes the inside test exact.

use morphoseg_mesh::Mesh;

/// Fractional bits of the fixed-point coordinates (in voxel units): vertices are snapped to
/// 1/16384 of a cell, which keeps every edge function of a 4096-cell grid inside `i64`.
pub const FRACTION_BITS: u32 = 14;
const ONE: f64 = (1u64 << FRACTION_BITS) as f64;

/// A regular grid of voxel centres covering a mesh with a margin of empty cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Cells along x, y, z.
    pub dims: [usize; 3],
    /// World position of the centre of voxel (0, 0, 0).
    pub origin: [f64; 3],
    /// Edge length of a cell.
    pub cell: f64,
}

impl Grid {
    /// `resolution` cells on the longest side of the mesh's bounding box, `margin` empty cells
    /// around it; the mesh is centred in the grid.
    pub fn around(mesh: &Mesh, resolution: u32, margin: usize) -> Self {
        let (lo, hi) = mesh.bounding_box().unwrap_or(([0.0; 3], [1.0; 3]));
        let extent = std::array::from_fn::<f64, 3, _>(|i| hi[i] - lo[i]);
        let longest = extent.iter().copied().fold(0.0, f64::max);
        let cell = if longest > 0.0 {
            longest / f64::from(resolution)
        } else {
            1.0
        };
        let dims = extent.map(|e| (e / cell).ceil().max(1.0) as usize + 2 * margin);
        let origin = std::array::from_fn(|i| {
            let centre = 0.5 * (lo[i] + hi[i]);
            centre - 0.5 * (dims[i] as f64 - 1.0) * cell
        });
        Self { dims, origin, cell }
    }

    /// A point in voxel units (voxel centres at integers).
    pub fn to_grid(&self, p: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| (p[i] - self.origin[i]) / self.cell)
    }

    /// A point in voxel units back in world units.
    pub fn to_world(&self, q: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.origin[i] + q[i] * self.cell)
    }

    /// Fixed-point voxel-unit coordinates of a world point.
    pub fn fixed(&self, p: [f64; 3]) -> [i64; 3] {
        self.to_grid(p).map(|c| (c * ONE).round() as i64)
    }
}

/// A family of parallel rays through every voxel centre: along `d`, indexed by the integer
/// lattice coordinates `(a·p, b·p)`, with depth `d·p` along the ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Direction {
    /// The ray direction.
    pub d: [i64; 3],
    /// First lattice coordinate.
    pub a: [i64; 3],
    /// Second lattice coordinate.
    pub b: [i64; 3],
}

impl Direction {
    /// The three axes: z first (the sweep direction), then x and y.
    pub const AXES: [Self; 3] = [
        Self::new([0, 0, 1], [1, 0, 0], [0, 1, 0]),
        Self::new([1, 0, 0], [0, 1, 0], [0, 0, 1]),
        Self::new([0, 1, 0], [0, 0, 1], [1, 0, 0]),
    ];

    /// The six face diagonals and four body diagonals (with the axes, the 13 line directions
    /// of a cube's 26-neighbourhood). Each `(a, b)` maps ℤ³ onto ℤ² with kernel ℤ·d, so every
    /// voxel centre lies on exactly one ray.
    pub const DIAGONALS: [Self; 10] = [
        Self::new([1, 1, 0], [1, -1, 0], [0, 0, 1]),
        Self::new([1, -1, 0], [1, 1, 0], [0, 0, 1]),
        Self::new([1, 0, 1], [1, 0, -1], [0, 1, 0]),
        Self::new([1, 0, -1], [1, 0, 1], [0, 1, 0]),
        Self::new([0, 1, 1], [0, 1, -1], [1, 0, 0]),
        Self::new([0, 1, -1], [0, 1, 1], [1, 0, 0]),
        Self::new([1, 1, 1], [1, 0, -1], [0, 1, -1]),
        Self::new([1, 1, -1], [1, 0, 1], [0, 1, 1]),
        Self::new([1, -1, 1], [1, 1, 0], [0, 1, 1]),
        Self::new([1, -1, -1], [1, 1, 0], [1, 0, 1]),
    ];

    const fn new(d: [i64; 3], a: [i64; 3], b: [i64; 3]) -> Self {
        Self { d, a, b }
    }

    /// `(u, v, depth)` of an integer lattice point.
    pub fn of_voxel(&self, p: [i64; 3]) -> (i64, i64, i64) {
        (dot(self.a, p), dot(self.b, p), dot(self.d, p))
    }

    /// The range of `u` and `v` over the grid (from its corners).
    pub fn lattice_bounds(&self, dims: [usize; 3]) -> ([i64; 2], [i64; 2]) {
        let (mut u, mut v) = ([i64::MAX, i64::MIN], [i64::MAX, i64::MIN]);
        for corner in 0..8 {
            let p = std::array::from_fn(|i| {
                if corner >> i & 1 == 1 {
                    dims[i] as i64 - 1
                } else {
                    0
                }
            });
            let (cu, cv, _) = self.of_voxel(p);
            u = [u[0].min(cu), u[1].max(cu)];
            v = [v[0].min(cv), v[1].max(cv)];
        }
        (u, v)
    }
}

fn dot(x: [i64; 3], y: [i64; 3]) -> i64 {
    x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_direction_puts_each_voxel_on_one_ray() {
        for dir in Direction::AXES.iter().chain(&Direction::DIAGONALS) {
            // a and b are orthogonal to d, and the map has kernel d: a unit step along d keeps
            // (u, v) and changes the depth.
            assert_eq!(dir.of_voxel(dir.d).0, 0, "{dir:?}");
            assert_eq!(dir.of_voxel(dir.d).1, 0, "{dir:?}");
            assert!(dir.of_voxel(dir.d).2 > 0);
            // Onto ℤ²: some integer point reaches (1, 0) and (0, 1).
            let mut hits = [false; 2];
            for x in -2..=2 {
                for y in -2..=2 {
                    for z in -2..=2 {
                        match dir.of_voxel([x, y, z]) {
                            (1, 0, _) => hits[0] = true,
                            (0, 1, _) => hits[1] = true,
                            _ => {}
                        }
                    }
                }
            }
            assert_eq!(hits, [true, true], "{dir:?}");
        }
    }

    #[test]
    fn the_grid_covers_the_mesh_with_a_margin() {
        let mesh = morphoseg_test_support::shapes::icosphere(1);
        let grid = Grid::around(&mesh, 10, 2);
        assert_eq!(grid.dims, [14, 14, 14]);
        let q = grid.to_grid([-1.0, -1.0, -1.0]);
        assert!(q.iter().all(|&c| (c - 1.5).abs() < 1e-9), "{q:?}");
        assert!((grid.to_world(grid.to_grid([0.3, 0.2, 0.1]))[0] - 0.3).abs() < 1e-12);
    }
}
