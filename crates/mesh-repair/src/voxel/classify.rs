//! Which voxel centres are inside: closed components by their own exact parity (united), each
//! open component by a vote of its parity counts over several ray directions (united too), and
//! the voxels an open surface passes through (so sheets survive as thin shells).
//!
//! The vote is per component, so crossings of two unrelated pieces (the triangles of a soup)
//! never pair up into a phantom solid: along a direction, a component votes *in* when an odd
//! number of its crossings lie before the voxel, *out* when an even number do (none at all
//! included), and abstains when the ray crosses it an odd number of times (through a hole).

use morphoseg_mesh::mesh::{cross, dot, sub};
use rayon::prelude::*;

use super::grid::Direction;
use super::raster::{Crossings, Triangle};

/// The inside-interval union of the closed components along the z rays.
struct ClosedUnion {
    nx: usize,
    offsets: Vec<u32>,
    /// `(start, end]` depth intervals, ascending per ray.
    intervals: Vec<(f64, f64)>,
}

impl ClosedUnion {
    /// Sweeps each z ray through the crossings of the closed components (tagged by component):
    /// inside while any component has an odd count. Also returns, per component, whether its
    /// own inside holds a voxel centre (a component thinner than a cell holds none).
    fn build(crossings: &Crossings, dims: [usize; 3], components: usize) -> (Self, Vec<bool>) {
        let [nx, ny, _] = dims;
        let mut offsets = Vec::with_capacity(nx * ny + 1);
        let mut intervals = Vec::new();
        let mut covers = vec![false; components];
        let mut active: Vec<(u32, f64)> = Vec::new();
        offsets.push(0);
        for j in 0..ny {
            for i in 0..nx {
                let (depths, tags, _) = crossings.at_voxel([i as i64, j as i64, 0]);
                active.clear();
                let mut union_start = 0.0;
                for (&depth, &tag) in depths.iter().zip(tags) {
                    if let Some(at) = active.iter().position(|&(t, _)| t == tag) {
                        let (_, start) = active.swap_remove(at);
                        if depth.floor() > start.floor() {
                            covers[tag as usize] = true;
                        }
                        if active.is_empty() {
                            intervals.push((union_start, depth));
                        }
                    } else {
                        if active.is_empty() {
                            union_start = depth;
                        }
                        active.push((tag, depth));
                    }
                }
                offsets.push(intervals.len() as u32);
            }
        }
        (
            Self {
                nx,
                offsets,
                intervals,
            },
            covers,
        )
    }

    fn contains(&self, i: usize, j: usize, k: f64) -> bool {
        let r = i + self.nx * j;
        let run = &self.intervals[self.offsets[r] as usize..self.offsets[r + 1] as usize];
        let n = run.partition_point(|&(_, end)| end < k);
        run.get(n).is_some_and(|&(start, _)| start < k)
    }
}

/// Decides every voxel of a grid, one z slice at a time.
pub struct Classifier {
    dims: [usize; 3],
    closed: Option<ClosedUnion>,
    open: Vec<Crossings>,
    /// Sorted ids `i + nx·(j + ny·k)` of the voxels a shell surface passes through.
    shell: Vec<u64>,
    /// Every open crossing belongs to one component (the common case of a scan): no
    /// bookkeeping per component.
    single_open: bool,
}

impl Classifier {
    /// `closed`: triangles of closed components tagged `0..components`; `open`: the others,
    /// voted on along `directions`; `shells`: triangles whose voxels are inside regardless.
    pub fn new(
        dims: [usize; 3],
        closed: &[Triangle],
        components: usize,
        open: &[Triangle],
        directions: &[Direction],
    ) -> (Self, Vec<bool>) {
        let (closed, covers) = if closed.is_empty() {
            (None, vec![false; components])
        } else {
            let z = Crossings::build(Direction::AXES[0], dims, closed);
            let (union, covers) = ClosedUnion::build(&z, dims, components);
            (Some(union), covers)
        };
        let open_crossings = if open.is_empty() {
            Vec::new()
        } else {
            directions
                .par_iter()
                .map(|d| Crossings::build(*d, dims, open))
                .collect()
        };
        let single_open = open
            .iter()
            .all(|t| t.tag == open.first().map_or(0, |f| f.tag));
        (
            Self {
                dims,
                closed,
                open: open_crossings,
                shell: Vec::new(),
                single_open,
            },
            covers,
        )
    }

    /// Adds the voxels `triangles` pass through to the inside.
    pub fn add_shells(&mut self, triangles: &[Triangle]) {
        let [nx, ny, nz] = self.dims;
        let mut ids: Vec<u64> = triangles
            .par_chunks(1024)
            .flat_map_iter(|chunk| {
                let mut out = Vec::new();
                for t in chunk {
                    let lo = std::array::from_fn::<i64, 3, _>(|k| {
                        (t.real.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min) - 0.5).ceil()
                            as i64
                    });
                    let hi = std::array::from_fn::<i64, 3, _>(|k| {
                        (t.real
                            .iter()
                            .map(|p| p[k])
                            .fold(f64::NEG_INFINITY, f64::max)
                            + 0.5)
                            .floor() as i64
                    });
                    for k in lo[2].max(0)..=hi[2].min(nz as i64 - 1) {
                        for j in lo[1].max(0)..=hi[1].min(ny as i64 - 1) {
                            for i in lo[0].max(0)..=hi[0].min(nx as i64 - 1) {
                                let centre = [i as f64, j as f64, k as f64];
                                if triangle_overlaps_cell(t.real, centre) {
                                    out.push(
                                        i as u64 + nx as u64 * (j as u64 + ny as u64 * k as u64),
                                    );
                                }
                            }
                        }
                    }
                }
                out
            })
            .collect();
        ids.extend_from_slice(&self.shell);
        ids.par_sort_unstable();
        ids.dedup();
        self.shell = ids;
    }

    /// Writes slice `k` (1 = inside) into `out`, `nx × ny` values in x-fastest order.
    pub fn slice(&self, k: usize, out: &mut [u8]) {
        let [nx, ny, _] = self.dims;
        out.par_chunks_mut(nx).enumerate().for_each(|(j, row)| {
            let mut scratch = Scratch::default();
            for (i, cell) in row.iter_mut().enumerate() {
                *cell = u8::from(if self.single_open {
                    self.inside_single(i, j, k)
                } else {
                    self.inside(i, j, k, &mut scratch)
                });
            }
        });
        let base = (nx * ny * k) as u64;
        let end = base + (nx * ny) as u64;
        let from = self.shell.partition_point(|&id| id < base);
        for &id in self.shell[from..].iter().take_while(|&&id| id < end) {
            out[(id - base) as usize] = 1;
        }
    }

    /// [`Classifier::inside`] when all open crossings are of one component.
    fn inside_single(&self, i: usize, j: usize, k: usize) -> bool {
        if let Some(closed) = &self.closed
            && closed.contains(i, j, k as f64)
        {
            return true;
        }
        let p = [i as i64, j as i64, k as i64];
        let (mut inside, mut outside) = (0u32, 0u32);
        for crossings in &self.open {
            let (depths, _, s) = crossings.at_voxel(p);
            if depths.len() % 2 == 1 {
                continue; // through a hole: abstains
            }
            if depths.partition_point(|&d| d < s) % 2 == 1 {
                inside += 1;
            } else {
                outside += 1;
            }
        }
        inside > outside
    }

    fn inside(&self, i: usize, j: usize, k: usize, scratch: &mut Scratch) -> bool {
        if let Some(closed) = &self.closed
            && closed.contains(i, j, k as f64)
        {
            return true;
        }
        let p = [i as i64, j as i64, k as i64];
        scratch.votes.clear();
        for crossings in &self.open {
            let (depths, tags, s) = crossings.at_voxel(p);
            if depths.is_empty() {
                continue;
            }
            // This ray's crossings of each component: (component, total, before the voxel).
            scratch.ray.clear();
            for (&depth, &tag) in depths.iter().zip(tags) {
                let at = slot(&mut scratch.ray, tag);
                scratch.ray[at].1 += 1;
                if depth < s {
                    scratch.ray[at].2 += 1;
                }
            }
            for &(tag, total, before) in &scratch.ray {
                let at = slot(&mut scratch.votes, tag);
                if total % 2 == 1 {
                    scratch.votes[at].2 += 1; // through a hole: abstains
                } else if before % 2 == 1 {
                    scratch.votes[at].1 += 1;
                }
            }
        }
        // A direction that misses a component entirely votes out for it.
        let directions = self.open.len() as u32;
        scratch
            .votes
            .iter()
            .any(|&(_, inside, abstain)| inside > directions - inside - abstain)
    }
}

/// The index of `tag`'s entry in `list`, added with zero counts when missing.
fn slot(list: &mut Vec<(u32, u32, u32)>, tag: u32) -> usize {
    if let Some(at) = list.iter().position(|entry| entry.0 == tag) {
        at
    } else {
        list.push((tag, 0, 0));
        list.len() - 1
    }
}

/// Per-row scratch of [`Classifier::inside`].
#[derive(Default)]
struct Scratch {
    /// (component, crossings on the ray, crossings before the voxel).
    ray: Vec<(u32, u32, u32)>,
    /// (component, directions voting in, directions abstaining).
    votes: Vec<(u32, u32, u32)>,
}

/// Whether triangle `t` meets the unit cell centred at `c` (separating axis test:
/// Akenine-Möller, "Fast 3D triangle-box overlap testing").
pub fn triangle_overlaps_cell(t: [[f64; 3]; 3], c: [f64; 3]) -> bool {
    let h = 0.5 + 1e-9;
    let v: [[f64; 3]; 3] = t.map(|p| [p[0] - c[0], p[1] - c[1], p[2] - c[2]]);
    let e = [sub(v[1], v[0]), sub(v[2], v[1]), sub(v[0], v[2])];
    // The cell's face normals.
    for k in 0..3 {
        let (lo, hi) = (
            v[0][k].min(v[1][k]).min(v[2][k]),
            v[0][k].max(v[1][k]).max(v[2][k]),
        );
        if lo > h || hi < -h {
            return false;
        }
    }
    // The triangle's plane.
    let n = cross(e[0], e[1]);
    let r = h * (n[0].abs() + n[1].abs() + n[2].abs());
    if dot(n, v[0]).abs() > r {
        return false;
    }
    // The nine edge × axis directions.
    for edge in e {
        for k in 0..3 {
            let mut axis = [0.0; 3];
            axis[k] = 1.0;
            let a = cross(edge, axis);
            let p = v.map(|q| dot(a, q));
            let r = h * (a[0].abs() + a[1].abs() + a[2].abs());
            let (lo, hi) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
            if lo > r || hi < -r {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::triangle_overlaps_cell;

    #[test]
    fn triangle_cell_overlap() {
        let t = [[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [0.0, 3.0, 0.0]];
        assert!(triangle_overlaps_cell(t, [1.0, 1.0, 0.0]));
        assert!(triangle_overlaps_cell(t, [1.0, 1.0, 0.4]));
        assert!(!triangle_overlaps_cell(t, [1.0, 1.0, 0.6]));
        // Beyond the hypotenuse x + y = 3: the cell at (2.4, 2.4) spans x + y ≥ 3.8.
        assert!(!triangle_overlaps_cell(t, [2.4, 2.4, 0.0]));
        assert!(triangle_overlaps_cell(t, [1.8, 1.8, 0.0]));
        // A triangle inside one cell.
        let tiny = [[0.1, 0.1, 0.1], [0.2, 0.1, 0.1], [0.1, 0.2, 0.1]];
        assert!(triangle_overlaps_cell(tiny, [0.0, 0.0, 0.0]));
    }
}
