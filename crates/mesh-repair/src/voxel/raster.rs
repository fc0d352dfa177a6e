//! Exact scan conversion: where every ray of a direction crosses a set of triangles.
//!
//! Triangles are projected along the ray direction onto the integer lattice of ray origins in
//! fixed point, and a lattice point is covered when all three edge functions are positive, or
//! zero on a top-left edge. Two triangles sharing an edge on opposite sides cover each point of
//! it exactly once, and two folded over it (a silhouette) both or neither, so parity counts are
//! exact even for rays through edges and vertices.

use rayon::prelude::*;

use super::grid::{Direction, FRACTION_BITS};

/// A triangle ready for scan conversion: fixed-point and real corners in voxel units, and a tag
/// (its component).
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    /// Corners in fixed point.
    pub fixed: [[i64; 3]; 3],
    /// Corners in voxel units.
    pub real: [[f64; 3]; 3],
    /// Carried into every crossing.
    pub tag: u32,
}

/// The crossings of every ray of one direction, sorted by ray then depth.
#[derive(Clone, Debug)]
pub struct Crossings {
    /// The rays' direction and lattice.
    pub direction: Direction,
    u0: i64,
    v0: i64,
    nu: usize,
    nv: usize,
    offsets: Vec<u32>,
    depths: Vec<f64>,
    tags: Vec<u32>,
}

impl Crossings {
    /// Scan-converts `triangles` for the rays of `direction` over a grid of `dims` voxels.
    pub fn build(direction: Direction, dims: [usize; 3], triangles: &[Triangle]) -> Self {
        let ([u0, u1], [v0, v1]) = direction.lattice_bounds(dims);
        let (nu, nv) = ((u1 - u0 + 1) as usize, (v1 - v0 + 1) as usize);
        let hits: Vec<(u32, f64, u32)> = triangles
            .par_chunks(4096)
            .flat_map_iter(|chunk| {
                let mut out = Vec::new();
                for t in chunk {
                    rasterize(&direction, t, |u, v, depth| {
                        if (u0..=u1).contains(&u) && (v0..=v1).contains(&v) {
                            let ray = (u - u0) as usize + nu * (v - v0) as usize;
                            out.push((ray as u32, depth, t.tag));
                        }
                    });
                }
                out
            })
            .collect();
        let mut offsets = vec![0u32; nu * nv + 1];
        for &(ray, _, _) in &hits {
            offsets[ray as usize + 1] += 1;
        }
        for r in 0..nu * nv {
            offsets[r + 1] += offsets[r];
        }
        let mut cursor = offsets.clone();
        let mut order = vec![0u32; hits.len()];
        for (h, &(ray, _, _)) in hits.iter().enumerate() {
            order[cursor[ray as usize] as usize] = h as u32;
            cursor[ray as usize] += 1;
        }
        let mut depths = Vec::with_capacity(hits.len());
        let mut tags = Vec::with_capacity(hits.len());
        for r in 0..nu * nv {
            let run = &mut order[offsets[r] as usize..offsets[r + 1] as usize];
            run.sort_unstable_by(|&x, &y| {
                let (a, b) = (&hits[x as usize], &hits[y as usize]);
                a.1.total_cmp(&b.1).then(a.2.cmp(&b.2))
            });
            for &h in run.iter() {
                depths.push(hits[h as usize].1);
                tags.push(hits[h as usize].2);
            }
        }
        Self {
            direction,
            u0,
            v0,
            nu,
            nv,
            offsets,
            depths,
            tags,
        }
    }

    /// The depths and tags of the crossings of ray `(u, v)`, ascending by depth.
    pub fn ray(&self, u: i64, v: i64) -> (&[f64], &[u32]) {
        let (du, dv) = (u - self.u0, v - self.v0);
        if du < 0 || dv < 0 || du as usize >= self.nu || dv as usize >= self.nv {
            return (&[], &[]);
        }
        let r = du as usize + self.nu * dv as usize;
        let range = self.offsets[r] as usize..self.offsets[r + 1] as usize;
        (&self.depths[range.clone()], &self.tags[range])
    }

    /// The ray through voxel `p` and the voxel's depth along it.
    pub fn at_voxel(&self, p: [i64; 3]) -> (&[f64], &[u32], f64) {
        let (u, v, s) = self.direction.of_voxel(p);
        let (depths, tags) = self.ray(u, v);
        (depths, tags, s as f64)
    }

    /// Total number of crossings.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.depths.len()
    }
}

/// Calls `hit(u, v, depth)` for every lattice point the projection of `t` covers.
pub fn rasterize(direction: &Direction, t: &Triangle, mut hit: impl FnMut(i64, i64, f64)) {
    let project = |p: [i64; 3]| {
        let (u, v, _) = direction.of_voxel(p);
        [u, v]
    };
    let depth = |p: [f64; 3]| {
        let d = direction.d;
        d[0] as f64 * p[0] + d[1] as f64 * p[1] + d[2] as f64 * p[2]
    };
    let (a, mut b, mut c) = (
        project(t.fixed[0]),
        project(t.fixed[1]),
        project(t.fixed[2]),
    );
    let (da, mut db, mut dc) = (depth(t.real[0]), depth(t.real[1]), depth(t.real[2]));
    let mut area = edge(a, b, c);
    if area == 0 {
        return; // seen edge-on: the neighbours sharing its edges cover what it would
    }
    if area < 0 {
        std::mem::swap(&mut b, &mut c);
        std::mem::swap(&mut db, &mut dc);
        area = -area;
    }
    let one = 1i64 << FRACTION_BITS;
    let lo = |x: i64, y: i64, z: i64| x.min(y).min(z).div_euclid(one) + 1;
    let hi = |x: i64, y: i64, z: i64| x.max(y).max(z).div_euclid(one);
    // ceil for the lower bound: a point exactly on the bound is still tested below.
    let (u_lo, u_hi) = (lo(a[0] - 1, b[0] - 1, c[0] - 1), hi(a[0], b[0], c[0]));
    let (v_lo, v_hi) = (lo(a[1] - 1, b[1] - 1, c[1] - 1), hi(a[1], b[1], c[1]));
    let area_f = area as f64;
    for v in v_lo..=v_hi {
        for u in u_lo..=u_hi {
            let p = [u * one, v * one];
            let (w0, w1, w2) = (edge(b, c, p), edge(c, a, p), edge(a, b, p));
            if covers(w0, b, c) && covers(w1, c, a) && covers(w2, a, b) {
                let depth = (w0 as f64 * da + w1 as f64 * db + w2 as f64 * dc) / area_f;
                hit(u, v, depth);
            }
        }
    }
}

/// Twice the signed area of `(a, b, p)`: positive when `p` is left of `a → b`.
fn edge(a: [i64; 2], b: [i64; 2], p: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Inside the edge `a → b` of a counter-clockwise triangle: strictly left, or on it when it is
/// a top-left edge (going up, or horizontal going left).
fn covers(w: i64, a: [i64; 2], b: [i64; 2]) -> bool {
    let (du, dv) = (b[0] - a[0], b[1] - a[1]);
    w > 0 || (w == 0 && (dv > 0 || (dv == 0 && du < 0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::voxel::grid::Grid;
    use morphoseg_test_support::shapes;

    fn triangles(mesh: &morphoseg_mesh::Mesh, grid: &Grid) -> Vec<Triangle> {
        (0..mesh.faces.len())
            .map(|f| {
                let corners = mesh.triangle(f);
                Triangle {
                    fixed: corners.map(|p| grid.fixed(p)),
                    real: corners.map(|p| grid.to_grid(p)),
                    tag: 0,
                }
            })
            .collect()
    }

    #[test]
    fn a_closed_mesh_is_crossed_an_even_number_of_times_by_every_ray() {
        // An octahedron placed so that rays run exactly through its vertices and edges.
        let mesh = shapes::octahedron().scaled(2.0);
        let grid = Grid::around(&mesh, 8, 2);
        let tris = triangles(&mesh, &grid);
        for dir in Direction::AXES.iter().chain(&Direction::DIAGONALS) {
            let crossings = Crossings::build(*dir, grid.dims, &tris);
            let (u, v) = dir.lattice_bounds(grid.dims);
            for uu in u[0]..=u[1] {
                for vv in v[0]..=v[1] {
                    let (depths, _) = crossings.ray(uu, vv);
                    assert_eq!(depths.len() % 2, 0, "{dir:?} ray ({uu}, {vv})");
                }
            }
            assert!(crossings.len() > 0);
        }
        // The icosphere too, with a grid whose centres fall on its symmetry planes.
        let sphere = shapes::icosphere(3);
        let grid = Grid::around(&sphere, 20, 2);
        let tris = triangles(&sphere, &grid);
        for dir in Direction::AXES.iter().chain(&Direction::DIAGONALS) {
            let crossings = Crossings::build(*dir, grid.dims, &tris);
            let (u, v) = dir.lattice_bounds(grid.dims);
            for uu in u[0]..=u[1] {
                for vv in v[0]..=v[1] {
                    assert_eq!(crossings.ray(uu, vv).0.len() % 2, 0, "{dir:?}");
                }
            }
        }
    }

    #[test]
    fn a_shared_edge_is_covered_once_and_a_fold_twice_or_not_at_all() {
        let dir = Direction::AXES[0];
        let one = 1i64 << FRACTION_BITS;
        let tri = |pts: [[i64; 2]; 3]| Triangle {
            fixed: pts.map(|[x, y]| [x * one, y * one, 0]),
            real: pts.map(|[x, y]| [x as f64, y as f64, 0.0]),
            tag: 0,
        };
        let count = |ts: &[Triangle]| {
            let mut hits = std::collections::BTreeMap::new();
            for t in ts {
                rasterize(&dir, t, |u, v, _| *hits.entry((u, v)).or_insert(0) += 1);
            }
            hits
        };
        // A square split along its diagonal: every lattice point of it exactly once.
        let square = count(&[tri([[0, 0], [4, 0], [4, 4]]), tri([[0, 0], [4, 4], [0, 4]])]);
        assert!(square.values().all(|&n| n == 1), "{square:?}");
        // Folded over the diagonal: points on the fold are covered by both or neither.
        let fold = count(&[tri([[0, 0], [4, 0], [4, 4]]), tri([[0, 0], [4, 4], [4, 0]])]);
        for (&(u, v), &n) in &fold {
            assert!(n == 2 || u != v, "({u}, {v}): {n}");
        }
        // A fan around a vertex on a lattice point covers it once.
        let fan = count(&[
            tri([[0, 0], [3, 0], [0, 3]]),
            tri([[0, 0], [0, 3], [-3, 0]]),
            tri([[0, 0], [-3, 0], [0, -3]]),
            tri([[0, 0], [0, -3], [3, 0]]),
        ]);
        assert_eq!(fan[&(0, 0)], 1);
        assert!(fan.values().all(|&n| n == 1));
    }
}
