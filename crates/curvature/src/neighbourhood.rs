//! Vertex neighbourhoods shared by the estimators: corners per vertex, one-ring neighbours,
//! n-ring search, and Max-weighted vertex normals.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{add, cross, dot, normalize, scale, sub};
use rayon::prelude::*;

type Vec3 = [f64; 3];

/// The corners (`3f + j`) of every vertex, in face order: a counting sort, so that per-vertex
/// sums can run in parallel and still add in a fixed order.
pub struct VertexCorners {
    offsets: Vec<u32>,
    corners: Vec<u32>,
}

impl VertexCorners {
    pub fn new(mesh: &Mesh) -> Self {
        let mut offsets = vec![0u32; mesh.positions.len() + 1];
        for face in &mesh.faces {
            for &v in face {
                offsets[v as usize + 1] += 1;
            }
        }
        for i in 0..mesh.positions.len() {
            offsets[i + 1] += offsets[i];
        }
        let mut cursor = offsets.clone();
        let mut corners = vec![0u32; mesh.faces.len() * 3];
        for (f, face) in mesh.faces.iter().enumerate() {
            for (j, &v) in face.iter().enumerate() {
                corners[cursor[v as usize] as usize] = (3 * f + j) as u32;
                cursor[v as usize] += 1;
            }
        }
        Self { offsets, corners }
    }

    /// The corners of every vertex of `mesh` with its faces ranked by `rank` (a permutation):
    /// the same lists as [`VertexCorners::new`] on the mesh whose face `rank[f]` is face `f`
    /// here, up to the renumbering. A mesh in
    /// [`LocalityOrder`](morphoseg_mesh::locality::LocalityOrder) ranks its faces by their
    /// index in the file (`old_face`), so each vertex sums its corners in the file's order and
    /// the results are the same to the bit.
    pub fn ranked(mesh: &Mesh, rank: &[u32]) -> Self {
        let mut lists = Self::new(mesh);
        let offsets = &lists.offsets;
        let mut slices: Vec<&mut [u32]> = Vec::with_capacity(mesh.positions.len());
        let mut rest = lists.corners.as_mut_slice();
        for v in 0..mesh.positions.len() {
            let (list, tail) = rest.split_at_mut((offsets[v + 1] - offsets[v]) as usize);
            slices.push(list);
            rest = tail;
        }
        slices
            .par_iter_mut()
            .with_min_len(1 << 10)
            .for_each(|list| {
                // A face with a repeated vertex gives it two corners: in corner order, as `new`.
                list.sort_unstable_by_key(|&c| (rank[c as usize / 3], c % 3));
            });
        drop(slices);
        lists
    }

    pub fn of(&self, v: usize) -> &[u32] {
        &self.corners[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }
}

/// Unit vertex normals from Max's weights: each face adds its (area-scaled) normal divided by
/// the squared lengths of the two edges at the corner. Faces with a zero-length edge add nothing.
pub fn vertex_normals(mesh: &Mesh, corners: &VertexCorners) -> Vec<Vec3> {
    let corner_weighted_normal = |c: u32| -> Vec3 {
        let (f, j) = (c as usize / 3, c as usize % 3);
        let p = mesh.triangle(f);
        // The two edges at corner j.
        let a = sub(p[(j + 1) % 3], p[j]);
        let b = sub(p[(j + 2) % 3], p[j]);
        let c = sub(p[(j + 2) % 3], p[(j + 1) % 3]);
        let (la, lb) = (dot(a, a), dot(b, b));
        if la == 0.0 || lb == 0.0 || dot(c, c) == 0.0 {
            return [0.0; 3];
        }
        scale(cross(sub(p[1], p[0]), sub(p[2], p[0])), 1.0 / (la * lb))
    };
    (0..mesh.positions.len())
        .into_par_iter()
        .map(|v| {
            normalize(
                corners
                    .of(v)
                    .iter()
                    .fold([0.0; 3], |acc, &c| add(acc, corner_weighted_normal(c))),
            )
        })
        .collect()
}

/// The distinct one-ring neighbours of every vertex, ascending (CSR).
pub struct VertexNeighbours {
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
}

impl VertexNeighbours {
    pub fn new(mesh: &Mesh, corners: &VertexCorners) -> Self {
        let lists: Vec<Vec<u32>> = (0..mesh.positions.len())
            .into_par_iter()
            .map(|v| {
                let mut list: Vec<u32> = Vec::with_capacity(2 * corners.of(v).len());
                for &c in corners.of(v) {
                    let face = mesh.faces[c as usize / 3];
                    let j = c as usize % 3;
                    list.extend([face[(j + 1) % 3], face[(j + 2) % 3]]);
                }
                list.sort_unstable();
                list.dedup();
                list.retain(|&w| w as usize != v);
                list
            })
            .collect();
        let mut offsets = Vec::with_capacity(lists.len() + 1);
        offsets.push(0u32);
        let mut neighbours = Vec::with_capacity(lists.iter().map(Vec::len).sum());
        for list in &lists {
            neighbours.extend_from_slice(list);
            offsets.push(neighbours.len() as u32);
        }
        Self {
            offsets,
            neighbours,
        }
    }

    pub fn of(&self, v: usize) -> &[u32] {
        &self.neighbours[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }

    /// The vertices within `rings` edges of `v` (breadth-first, `v` first), extended ring by
    /// ring while fewer than `min_count` are found and the component has more, and cut at
    /// `max_count` (the nearest first, in breadth-first order), so that the neighbours of a
    /// vertex of huge degree do not each gather its whole ring. `visited` is scratch of one
    /// entry per vertex; `stamp` must differ from every earlier stamp written into it (callers
    /// use the vertex index plus a per-call offset).
    #[allow(clippy::too_many_arguments)] // scratch buffers passed in to keep the loop allocation-free
    pub fn rings_around(
        &self,
        v: usize,
        rings: u32,
        min_count: usize,
        max_count: usize,
        visited: &mut [u64],
        stamp: u64,
        out: &mut Vec<u32>,
    ) {
        // Branch-free insertion: every neighbour is written at `len`, which only advances for
        // unvisited ones (whether a neighbour is new is unpredictable, so a branch mispredicts
        // about half the time).
        out.clear();
        out.push(v as u32);
        visited[v] = stamp;
        let (mut len, mut ring_start, mut ring) = (1usize, 0usize, 0u32);
        'rings: while ring_start < len && (ring < rings || len < min_count) {
            let ring_end = len;
            for i in ring_start..ring_end {
                let around = self.of(out[i] as usize);
                if out.len() < len + around.len() {
                    out.resize(2 * (len + around.len()), 0);
                }
                for &w in around {
                    if len >= max_count {
                        break 'rings;
                    }
                    let fresh = visited[w as usize] != stamp;
                    visited[w as usize] = stamp;
                    out[len] = w;
                    len += usize::from(fresh);
                }
            }
            ring_start = ring_end;
            ring += 1;
        }
        out.truncate(len);
    }
}
