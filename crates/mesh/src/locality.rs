//! A memory order for meshes whose file order is scattered.
//!
//! A per-vertex pass over a mesh reads the faces around each vertex; when neighbouring faces
//! and vertices sit far apart in the arrays (a subdivided icosphere, a decimated scan: 69 % of
//! the armadillo's faces span more than 1,024 vertex indices), every corner is a cache miss and
//! the pass is bound by memory, not arithmetic. A stage can then compute on a copy in
//! [`LocalityOrder`] — vertices along a Morton curve, faces in the order of their first
//! vertex — and carry its per-vertex results back with
//! [`LocalityOrder::vertex_values_back`]. Faces keep their corner order, so each face's own
//! geometry is bit for bit the same; whether the stage's result is too depends on the order it
//! sums in (see `VertexCorners` in the curvature crate, which visits faces in the file's order).

use rayon::prelude::*;

use crate::Mesh;

/// Meshes with fewer faces are left in file order: their per-face and per-vertex arrays stay in
/// cache whatever the order.
pub const MIN_FACES: usize = 1 << 15;

/// Two indices this far apart are taken to be on different cache lines and pages.
const FAR: u32 = 1 << 10;

/// The faces and vertices of a mesh in an order that keeps neighbours close in memory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LocalityOrder {
    /// For each face of the reordered mesh, its index in the original.
    pub old_face: Vec<u32>,
    /// For each face of the original, its index in the reordered mesh.
    pub new_face: Vec<u32>,
    /// For each vertex of the reordered mesh, its index in the original.
    pub old_vertex: Vec<u32>,
    /// For each vertex of the original, its index in the reordered mesh.
    pub new_vertex: Vec<u32>,
}

/// Whether `mesh` is large and scattered enough to be worth reordering: at least
/// [`MIN_FACES`] faces, and a quarter of them out of place (spanning more than 1,024 vertex
/// indices, or starting more than 1,024 indices from the face before). One pass over the
/// faces. A Morton-ordered sphere has 5 % of its faces out of place, a file written by
/// subdivision 94 %.
#[must_use]
pub fn is_scattered(mesh: &Mesh) -> bool {
    let faces = &mesh.faces;
    if faces.len() < MIN_FACES {
        return false;
    }
    let out_of_place = (0..faces.len())
        .into_par_iter()
        .with_min_len(1 << 14)
        .filter(|&f| {
            let [a, b, c] = faces[f];
            let (low, high) = (a.min(b).min(c), a.max(b).max(c));
            let previous = faces[f.saturating_sub(1)];
            let previous_low = previous[0].min(previous[1]).min(previous[2]);
            high - low > FAR || low.abs_diff(previous_low) > FAR
        })
        .count();
    4 * out_of_place >= faces.len()
}

impl LocalityOrder {
    /// The order of `mesh` when [`is_scattered`] says it pays, else `None`.
    #[must_use]
    pub fn when_scattered(mesh: &Mesh) -> Option<Self> {
        is_scattered(mesh).then(|| Self::of(mesh))
    }

    /// Vertices sorted by the Morton code of their position (10 bits per axis over the
    /// bounding box; ties by index), faces by the first of their vertices in that order (ties
    /// by index): a function of the mesh alone. Two sorts of integers and a counting sort.
    #[must_use]
    pub fn of(mesh: &Mesh) -> Self {
        let vertices = mesh.positions.len();
        let mut keys: Vec<u64> = morton_codes(&mesh.positions)
            .into_par_iter()
            .enumerate()
            .map(|(v, code)| u64::from(code) << 32 | v as u64)
            .collect();
        keys.par_sort_unstable();
        let old_vertex: Vec<u32> = keys.par_iter().map(|&key| key as u32).collect();
        drop(keys);
        let new_vertex = inverse(&old_vertex);
        // Faces by their first vertex in the new order: a stable counting sort.
        let first: Vec<u32> = mesh
            .faces
            .par_iter()
            .map(|face| {
                face.map(|v| new_vertex[v as usize])
                    .into_iter()
                    .min()
                    .unwrap_or(0)
            })
            .collect();
        let mut offsets = vec![0u32; vertices + 1];
        for &v in &first {
            offsets[v as usize + 1] += 1;
        }
        for v in 0..vertices {
            offsets[v + 1] += offsets[v];
        }
        let mut old_face = vec![0u32; mesh.faces.len()];
        for (f, &v) in first.iter().enumerate() {
            old_face[offsets[v as usize] as usize] = f as u32;
            offsets[v as usize] += 1;
        }
        let new_face = inverse(&old_face);
        Self {
            old_face,
            new_face,
            old_vertex,
            new_vertex,
        }
    }

    /// The mesh in this order: the same faces, each with its corners in the same order.
    #[must_use]
    pub fn apply(&self, mesh: &Mesh) -> Mesh {
        let positions = gather(&mesh.positions, &self.old_vertex);
        let faces = self
            .old_face
            .par_iter()
            .map(|&f| mesh.faces[f as usize].map(|v| self.new_vertex[v as usize]))
            .collect();
        Mesh { positions, faces }
    }

    /// Per-vertex values of the reordered mesh, back in the original vertex order.
    #[must_use]
    pub fn vertex_values_back<T: Copy + Send + Sync>(&self, values: &[T]) -> Vec<T> {
        gather(values, &self.new_vertex)
    }
}

/// Renumbers the vertices of `mesh` in the order its faces first use them (the vertices no
/// face uses after, in file order), in place, and returns for each original vertex its index
/// now. The faces stay where they are, each with its corners in order: cheaper than a
/// [`LocalityOrder`], and every per-face array, face provenance included, stays as it was; a
/// pass that walks the faces then reads vertices close together, as far as the file's faces
/// are close together. A function of the mesh alone, which must be valid
/// ([`Mesh::validate`]): one pass over the corners numbers the vertices, then the faces are
/// rewritten in place and the positions gathered, in parallel.
pub fn renumber_by_first_use(mesh: &mut Mesh) -> Vec<u32> {
    let vertices = mesh.positions.len();
    let mut new_vertex = vec![u32::MAX; vertices];
    let mut next = 0u32;
    let corners = mesh.faces.iter().flatten();
    for v in corners.copied().chain(0..vertices as u32) {
        let slot = &mut new_vertex[v as usize];
        if *slot == u32::MAX {
            *slot = next;
            next += 1;
        }
    }
    mesh.positions = gather(&mesh.positions, &inverse(&new_vertex));
    mesh.faces
        .par_iter_mut()
        .for_each(|face| *face = face.map(|v| new_vertex[v as usize]));
    new_vertex
}

/// `values[index[i]]` for each `i`.
#[must_use]
pub fn gather<T: Copy + Send + Sync>(values: &[T], index: &[u32]) -> Vec<T> {
    index.par_iter().map(|&i| values[i as usize]).collect()
}

/// The Morton code of each point: 10 bits per axis over the points' bounding box.
fn morton_codes(points: &[[f64; 3]]) -> Vec<u32> {
    let (lo, hi) = points
        .par_iter()
        .fold(
            || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |(lo, hi), p| (array_min(lo, *p), array_max(hi, *p)),
        )
        .reduce(
            || ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]),
            |(lo, hi), (a, b)| (array_min(lo, a), array_max(hi, b)),
        );
    // Cells per unit length on each axis; a flat axis puts every point in cell 0.
    let cells = [0, 1, 2].map(|k| {
        let extent = hi[k] - lo[k];
        if extent > 0.0 { 1023.0 / extent } else { 0.0 }
    });
    points
        .par_iter()
        .map(|p| {
            // `as` saturates (and maps NaN to 0): a cell is always in 0..1024.
            let cell = |k: usize| (((p[k] - lo[k]) * cells[k]) as u32).min(1023);
            spread_bits(cell(0)) | spread_bits(cell(1)) << 1 | spread_bits(cell(2)) << 2
        })
        .collect()
}

/// The indices of `points` along a Morton curve, ties broken by the coordinates themselves
/// (then by index, for equal points): a function of the points as a set, so a caller that
/// walks its elements in this order does the same work whatever order the file gave them.
#[must_use]
pub fn spatial_order(points: &[[f64; 3]]) -> Vec<u32> {
    let codes = morton_codes(points);
    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    order.par_sort_unstable_by(|&a, &b| {
        let (a, b) = (a as usize, b as usize);
        codes[a]
            .cmp(&codes[b])
            .then_with(|| {
                (0..3)
                    .map(|k| points[a][k].total_cmp(&points[b][k]))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .then(a.cmp(&b))
    });
    order
}

/// The inverse of a permutation of `0..n`.
pub(crate) fn inverse(permutation: &[u32]) -> Vec<u32> {
    let mut inverse = vec![0u32; permutation.len()];
    for (i, &p) in permutation.iter().enumerate() {
        inverse[p as usize] = i as u32;
    }
    inverse
}

fn array_min(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0].min(b[0]), a[1].min(b[1]), a[2].min(b[2])]
}

fn array_max(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0].max(b[0]), a[1].max(b[1]), a[2].max(b[2])]
}

/// The ten low bits of `x` spread to every third bit (bit i to bit 3i).
fn spread_bits(x: u32) -> u32 {
    let mut x = x & 0x3ff;
    x = (x | x << 16) & 0x0300_00ff;
    x = (x | x << 8) & 0x0300_f00f;
    x = (x | x << 4) & 0x030c_30c3;
    (x | x << 2) & 0x0924_9249
}

#[cfg(test)]
mod tests {
    use super::spread_bits;

    #[test]
    fn spread_bits_puts_bit_i_at_3i() {
        for i in 0..10 {
            assert_eq!(spread_bits(1 << i), 1 << (3 * i));
        }
        assert_eq!(spread_bits(0x3ff), 0x0924_9249);
        assert_eq!(spread_bits(0x400), 0, "only ten bits");
    }
}
