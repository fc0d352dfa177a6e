//! Morphological closing of a volume given slice by slice (dilation then erosion by a cube of
//! side 2r + 1), keeping only 2r + 1 slices per stage in memory.

use std::collections::VecDeque;

/// Max (dilation) or min (erosion) over a window.
#[derive(Clone, Copy)]
enum Op {
    Dilate,
    Erode,
}

impl Op {
    fn combine(self, a: u8, b: u8) -> u8 {
        match self {
            Self::Dilate => a.max(b),
            Self::Erode => a.min(b),
        }
    }
}

/// A 1-D window filter along x then y inside one slice; outside the grid counts as empty.
fn planar(slice: &[u8], [nx, ny, _]: [usize; 3], r: usize, op: Op) -> Vec<u8> {
    let mut along_x = vec![0u8; slice.len()];
    for j in 0..ny {
        for i in 0..nx {
            let (lo, hi) = (i.saturating_sub(r), (i + r).min(nx - 1));
            let mut v = if i < r || i + r >= nx {
                0
            } else {
                slice[lo + nx * j]
            };
            for x in lo..=hi {
                v = op.combine(v, slice[x + nx * j]);
            }
            along_x[i + nx * j] = v;
        }
    }
    let mut out = vec![0u8; slice.len()];
    for j in 0..ny {
        let (lo, hi) = (j.saturating_sub(r), (j + r).min(ny - 1));
        for i in 0..nx {
            let mut v = if j < r || j + r >= ny {
                0
            } else {
                along_x[i + nx * lo]
            };
            for y in lo..=hi {
                v = op.combine(v, along_x[i + nx * y]);
            }
            out[i + nx * j] = v;
        }
    }
    out
}

/// The slices of `op` applied to the stream `source` (slices `0..nz` in order).
struct Windowed<S> {
    source: S,
    dims: [usize; 3],
    r: usize,
    op: Op,
    window: VecDeque<Vec<u8>>,
    /// Index of the first slice in `window`.
    first: usize,
    next_out: usize,
}

impl<S: Iterator<Item = Vec<u8>>> Iterator for Windowed<S> {
    type Item = Vec<u8>;

    fn next(&mut self) -> Option<Vec<u8>> {
        let nz = self.dims[2];
        let m = self.next_out;
        if m >= nz {
            return None;
        }
        let (lo, hi) = (m.saturating_sub(self.r), (m + self.r).min(nz - 1));
        while self.first + self.window.len() <= hi {
            let slice = self.source.next()?;
            self.window
                .push_back(planar(&slice, self.dims, self.r, self.op));
        }
        while self.first < lo {
            self.window.pop_front();
            self.first += 1;
        }
        self.next_out += 1;
        let plane = self.dims[0] * self.dims[1];
        // Beyond the grid is empty: it adds nothing to a dilation and empties an erosion.
        let beyond = m < self.r || m + self.r >= nz;
        let mut out = match self.op {
            Op::Dilate => vec![0u8; plane],
            Op::Erode if beyond => return Some(vec![0u8; plane]),
            Op::Erode => self.window[0].clone(),
        };
        for slice in &self.window {
            for (o, &v) in out.iter_mut().zip(slice) {
                *o = self.op.combine(*o, v);
            }
        }
        Some(out)
    }
}

/// The closing of the stream `source` by radius `r`, as a stream.
pub fn closing(
    source: impl Iterator<Item = Vec<u8>>,
    dims: [usize; 3],
    r: usize,
) -> impl Iterator<Item = Vec<u8>> {
    let dilated = Windowed {
        source,
        dims,
        r,
        op: Op::Dilate,
        window: VecDeque::new(),
        first: 0,
        next_out: 0,
    };
    Windowed {
        source: dilated,
        dims,
        r,
        op: Op::Erode,
        window: VecDeque::new(),
        first: 0,
        next_out: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::closing;

    #[test]
    fn closing_fills_a_one_voxel_gap_and_keeps_the_rest() {
        // A 7×7×7 block with a one-voxel slot cut through its middle slice, in a 13³ grid.
        let dims = [13, 13, 13];
        let inside = |i: usize, j: usize, k: usize| {
            let block = (3..10).contains(&i) && (3..10).contains(&j) && (3..10).contains(&k);
            block && !(k == 6 && i == 6)
        };
        let slices = (0..13).map(|k| {
            let mut s = vec![0u8; 169];
            for j in 0..13 {
                for i in 0..13 {
                    s[i + 13 * j] = u8::from(inside(i, j, k));
                }
            }
            s
        });
        let closed: Vec<Vec<u8>> = closing(slices, dims, 1).collect();
        assert_eq!(closed.len(), 13);
        for k in 0..13 {
            for j in 0..13 {
                for i in 0..13 {
                    let block =
                        (3..10).contains(&i) && (3..10).contains(&j) && (3..10).contains(&k);
                    assert_eq!(closed[k][i + 13 * j], u8::from(block), "({i}, {j}, {k})");
                }
            }
        }
    }
}
