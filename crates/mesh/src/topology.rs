//! Topology of a triangle mesh: the undirected edge table and the defect counts of `morphoseg info`.
//!
//! Everything here is O(F + V) plus small per-vertex sorts (no global sort of edges; the
//! parallel counting sorts of [`ByVertex`] take O(V) per range of faces), and works on the
//! file's own indices: two vertices at the same position are two vertices.

use std::sync::OnceLock;

use rayon::prelude::*;
use serde::Serialize;

use crate::Mesh;
use crate::union_find::UnionFind;

/// Marks a side of a face whose two corners are the same vertex (no undirected edge).
pub const NO_EDGE: u32 = u32::MAX;

/// Edges with more than two sides, where a dual graph needs two.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NonManifoldEdges {
    /// Number of non-manifold edges.
    pub count: usize,
    /// The first one, as `[a, b]` with `a < b`.
    pub first: [u32; 2],
    /// How many face sides use it.
    pub faces: usize,
}

/// The face sides of `mesh` on the edges where faces of different `face_labels` (one per face)
/// may meet, as `[lower vertex, higher vertex, side id]` (side `3f + i` runs from corner `i` of
/// face `f` to the next), sorted: the sides whose two ends are each touched by faces of more
/// than one label (or by a face labelled `u32::MAX − 1` or above, such as an unlabelled face's
/// `u32::MAX`: candidates the caller checks). Every edge whose faces carry more than one label
/// has all its sides here, in the order [`EdgeTable`] lists them (edges by vertex pair, sides
/// by id), so sums over these edges equal the table's to the bit. One pass over the faces and a sort of the few sides
/// near a boundary, instead of a table of every edge.
#[must_use]
pub fn sides_where_labels_meet(mesh: &Mesh, face_labels: &[u32]) -> Vec<[u32; 3]> {
    // Per vertex the one label its faces carry, or MIXED: one word per vertex, so the
    // scattered writes touch half the memory a label and a flag would.
    const UNSEEN: u32 = u32::MAX;
    const MIXED: u32 = u32::MAX - 1;
    let mut vertex_label = vec![UNSEEN; mesh.positions.len()];
    for (&face, &label) in mesh.faces.iter().zip(face_labels) {
        for v in face {
            let seen = &mut vertex_label[v as usize];
            if label >= MIXED {
                *seen = MIXED; // a label the markers use: a candidate, checked by the caller
            } else if *seen == UNSEEN {
                *seen = label;
            } else if *seen != label {
                *seen = MIXED;
            }
        }
    }
    let mixed = |v: u32| vertex_label[v as usize] == MIXED;
    let mut sides: Vec<[u32; 3]> = Vec::new();
    for (f, face) in mesh.faces.iter().enumerate().take(face_labels.len()) {
        for i in 0..3 {
            let (u, v) = (face[i], face[(i + 1) % 3]);
            if u != v && mixed(u) && mixed(v) {
                sides.push([u.min(v), u.max(v), (3 * f + i) as u32]);
            }
        }
    }
    sides.par_sort_unstable();
    sides
}

/// [`sides_where_labels_meet`]'s sides grouped by edge: each item the sides of one mesh edge.
pub fn sides_by_edge(sides: &[[u32; 3]]) -> impl Iterator<Item = &[[u32; 3]]> {
    sides.chunk_by(|x, y| x[..2] == y[..2])
}

/// Undirected edges of a mesh with the faces that use them.
///
/// A *side* is the directed pair `(faces[f][s], faces[f][(s + 1) % 3])` for `s` in 0..3; side id
/// `3f + s`. Every side with two distinct vertices belongs to exactly one edge.
#[derive(Clone, Debug)]
pub struct EdgeTable {
    /// #E edges `[a, b]` with `a < b`, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    /// #E + 1 offsets into `edge_sides`.
    pub offsets: Vec<u32>,
    /// The sides of each edge (side id `3f + s`), ascending; 1 side = boundary edge,
    /// 2 = manifold, 3 or more = non-manifold. A degenerate face can use an edge twice.
    pub edge_sides: Vec<u32>,
    /// #F.
    face_count: usize,
    /// [`EdgeTable::face_edges`], built on first use: the dual graph and most checks read the
    /// edges and their sides alone.
    face_edges: OnceLock<Vec<[u32; 3]>>,
}

/// Tables are equal when their edges and sides are; the face edges follow from those.
impl PartialEq for EdgeTable {
    fn eq(&self, other: &Self) -> bool {
        self.face_count == other.face_count
            && self.edges == other.edges
            && self.offsets == other.offsets
            && self.edge_sides == other.edge_sides
    }
}

impl Eq for EdgeTable {}

impl EdgeTable {
    /// Builds the table in O(F): sides grouped by their lower vertex with a counting sort (one
    /// per range of faces, in parallel), then each vertex's small group gathered from the
    /// ranges and sorted by (higher vertex, side id), in parallel over chunks of vertices. The
    /// groups' order is the keys', so the table is the same at any thread count.
    ///
    /// The mesh must be valid ([`Mesh::validate`]).
    #[must_use]
    pub fn new(mesh: &Mesh) -> Self {
        table_of_groups(&sides_by_lower_vertex(mesh), mesh.faces.len())
    }

    /// #F × 3: the edge id of each side, or [`NO_EDGE`] when both corners are the same vertex.
    #[must_use]
    pub fn face_edges(&self) -> &[[u32; 3]] {
        self.face_edges.get_or_init(|| {
            let mut face_edges = vec![[NO_EDGE; 3]; self.face_count];
            for e in 0..self.len() {
                for &side in self.sides(e) {
                    face_edges[side as usize / 3][side as usize % 3] = e as u32;
                }
            }
            face_edges
        })
    }

    /// Number of edges (#E).
    #[must_use]
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// True when the mesh has no edge.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// The sides (`3f + s`) that use edge `edge`, ascending.
    #[must_use]
    pub fn sides(&self, edge: usize) -> &[u32] {
        &self.edge_sides[self.offsets[edge] as usize..self.offsets[edge + 1] as usize]
    }

    /// The interior edges — two sides on two different faces — in table order (sorted by mesh
    /// edge): the dual graph's edges. An edge with more than two sides is an error naming how
    /// many there are and the first.
    pub fn interior_edges(&self) -> Result<Vec<u32>, NonManifoldEdges> {
        let mut interior: Vec<u32> = Vec::with_capacity(self.len());
        let (mut count, mut first) = (0usize, None);
        for e in 0..self.len() {
            let sides = self.sides(e);
            match sides.len() {
                2 if sides[0] / 3 != sides[1] / 3 => interior.push(e as u32),
                0..=2 => {}
                _ => {
                    count += 1;
                    first.get_or_insert(e);
                }
            }
        }
        match first {
            Some(first) => Err(NonManifoldEdges {
                count,
                first: self.edges[first],
                faces: self.sides(first).len(),
            }),
            None => Ok(interior),
        }
    }

    /// Edge-connected components of the faces (through edges with any number of faces): the
    /// component of each face, numbered by first face, and their count.
    #[must_use]
    pub fn face_components(&self) -> (Vec<u32>, usize) {
        let faces = self.face_count;
        let mut sets = UnionFind::new(faces);
        for e in 0..self.len() {
            for pair in self.sides(e).windows(2) {
                sets.union(pair[0] / 3, pair[1] / 3);
            }
        }
        sets.labels()
    }
}

/// Counts and flags reported by `morphoseg info`, all on the mesh's own indices.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TopologyReport {
    /// Number of vertices, referenced or not.
    pub vertices: usize,
    /// Number of triangles.
    pub faces: usize,
    /// Number of undirected edges between distinct vertices.
    pub edges: usize,
    /// Edges used by exactly one face side.
    pub boundary_edges: usize,
    /// Edges used by three or more face sides.
    pub nonmanifold_edges: usize,
    /// Vertices on no non-manifold edge whose incident faces form more than one fan
    /// (MeshLab's convention: vertices on non-manifold edges are counted as edge defects only).
    pub nonmanifold_vertices: usize,
    /// Connected components, faces joined through shared edges.
    pub components: usize,
    /// Faces with a repeated index or an area ≤ 1e-12 · (bounding-box diagonal)².
    pub degenerate_faces: usize,
    /// Faces whose vertex set equals that of an earlier face (in any order).
    pub duplicate_faces: usize,
    /// Vertices used by no face.
    pub unreferenced_vertices: usize,
    /// Manifold edges whose two faces traverse them in the same direction.
    pub inconsistent_edges: usize,
    /// No inconsistent edge.
    pub oriented: bool,
    /// No boundary edge (and at least one face).
    pub closed: bool,
    /// No non-manifold edge and no non-manifold vertex.
    pub manifold: bool,
    /// Euler characteristic V − E + F over referenced vertices.
    pub euler: i64,
    /// Genus, summed over components: `components − euler / 2`; only for closed manifolds.
    pub genus: Option<i64>,
    /// Total surface area.
    pub area: f64,
    /// Bounding box minimum (`None` for a mesh without vertices).
    pub bbox_min: Option<[f64; 3]>,
    /// Bounding box maximum.
    pub bbox_max: Option<[f64; 3]>,
}

/// Faces per range of [`ByVertex`], at least: below this one range does.
const FACE_RANGE: usize = 1 << 15;

/// Vertices per task of a pass over [`ByVertex`]'s groups.
const VERTEX_CHUNK: usize = 1 << 12;

/// Items that the faces of a mesh give its vertices (a side to its lower vertex, a link edge
/// to its corner, …), grouped by vertex: one counting sort per range of faces, in parallel,
/// and each vertex's group read from the ranges in turn, so in face order whatever the thread
/// count. The scattered writes of a counting sort are what costs on a mesh whose neighbours
/// sit far apart in memory, and the ranges share them out between the cores. Each range keeps
/// a start per vertex, so there are at most `4F / V` ranges: their starts never take more than
/// four entries per face (a mesh of few faces and many stray vertices gets one range).
pub struct ByVertex<T> {
    vertex_count: usize,
    /// Per range (at least one): where each vertex's items start in `items`.
    start: Vec<Vec<u32>>,
    items: Vec<Vec<T>>,
}

impl<T: Copy + Default + Send + Sync> ByVertex<T> {
    /// The items `give(f, face)` names for each face, up to three, each with its vertex
    /// (below `vertex_count`, as in a valid mesh).
    #[must_use]
    pub fn new(
        faces: &[[u32; 3]],
        vertex_count: usize,
        give: impl Fn(usize, [u32; 3]) -> [Option<(u32, T)>; 3] + Sync,
    ) -> Self {
        let ranges = rayon::current_num_threads()
            .min(faces.len() / FACE_RANGE)
            .min(4 * faces.len() / vertex_count.max(1))
            .max(1);
        let per_range = faces.len().div_ceil(ranges).max(1);
        let (mut start, mut items): (Vec<Vec<u32>>, Vec<Vec<T>>) = faces
            .par_chunks(per_range)
            .enumerate()
            .map(|(r, range)| {
                let first = r * per_range;
                let mut start = vec![0u32; vertex_count + 1];
                for (f, &face) in range.iter().enumerate() {
                    for (v, _) in give(first + f, face).into_iter().flatten() {
                        start[v as usize + 1] += 1;
                    }
                }
                for v in 0..vertex_count {
                    start[v + 1] += start[v];
                }
                let mut cursor = start.clone();
                let mut items = vec![T::default(); start[vertex_count] as usize];
                for (f, &face) in range.iter().enumerate() {
                    for (v, item) in give(first + f, face).into_iter().flatten() {
                        let slot = &mut cursor[v as usize];
                        items[*slot as usize] = item;
                        *slot += 1;
                    }
                }
                (start, items)
            })
            .unzip();
        if faces.is_empty() {
            start.push(vec![0; vertex_count + 1]);
            items.push(Vec::new());
        }
        Self {
            vertex_count,
            start,
            items,
        }
    }

    /// Number of vertices.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// How many items the vertices before `v` have.
    #[must_use]
    pub fn before(&self, v: usize) -> u32 {
        self.start.iter().map(|start| start[v]).sum()
    }

    /// Replaces `group`'s contents with vertex `v`'s items, in face order.
    pub fn group(&self, v: usize, group: &mut Vec<T>) {
        group.clear();
        for (start, items) in self.start.iter().zip(&self.items) {
            group.extend_from_slice(&items[start[v] as usize..start[v + 1] as usize]);
        }
    }

    /// The vertices of each task of a parallel pass over the groups, in order.
    #[must_use]
    pub fn chunks(&self) -> Vec<std::ops::Range<usize>> {
        let n = self.vertex_count();
        (0..n)
            .step_by(VERTEX_CHUNK)
            .map(|low| low..(low + VERTEX_CHUNK).min(n))
            .collect()
    }
}

/// The sides of a mesh grouped by their lower vertex, each as `higher vertex << 32 | side id`,
/// so that sorting a group orders it by the higher vertex and then by side id, touching no
/// face data. Sides whose two corners are one vertex are left out.
fn sides_by_lower_vertex(mesh: &Mesh) -> ByVertex<u64> {
    ByVertex::new(&mesh.faces, mesh.positions.len(), |f, face| {
        std::array::from_fn(|s| {
            let (u, v) = (face[s], face[(s + 1) % 3]);
            (u != v).then(|| (u.min(v), (u64::from(u.max(v)) << 32) | (3 * f + s) as u64))
        })
    })
}

/// Sorts each vertex's group of sides and reads the edges off it, in parallel over chunks of
/// vertices, twice: once to count each chunk's edges, then again to write the chunk's edges,
/// offsets and sides straight into its share of the table (sorting the small groups again
/// costs less than a second copy of the table would in time and peak memory).
fn table_of_groups(groups: &ByVertex<u64>, face_count: usize) -> EdgeTable {
    let chunks = groups.chunks();
    let edge_counts: Vec<usize> = chunks
        .par_iter()
        .map(|chunk| {
            let mut count = 0;
            each_edge(groups, chunk.clone(), |_, _| count += 1);
            count
        })
        .collect();
    let edge_count = edge_counts.iter().sum::<usize>();
    let mut edges = vec![[0u32; 2]; edge_count];
    let mut offsets = vec![0u32; edge_count + 1];
    let mut edge_sides = vec![0u32; groups.before(groups.vertex_count()) as usize];
    // Each chunk's share of the three arrays; the shares cover them exactly, in chunk order.
    let mut shares = Vec::with_capacity(chunks.len());
    let (mut edges_left, mut ends_left, mut sides_left) = (
        edges.as_mut_slice(),
        &mut offsets[1..],
        edge_sides.as_mut_slice(),
    );
    for (chunk, &count) in chunks.iter().zip(&edge_counts) {
        let sides = (groups.before(chunk.end) - groups.before(chunk.start)) as usize;
        let (e, rest_e) = edges_left.split_at_mut(count);
        let (o, rest_o) = ends_left.split_at_mut(count);
        let (s, rest_s) = sides_left.split_at_mut(sides);
        shares.push((chunk.clone(), e, o, s));
        (edges_left, ends_left, sides_left) = (rest_e, rest_o, rest_s);
    }
    shares
        .into_par_iter()
        .for_each(|(chunk, edges, ends, sides)| {
            // `end` counts the sides written so far, in the whole table.
            let base = groups.before(chunk.start);
            let (mut end, mut e) = (base, 0);
            each_edge(groups, chunk, |a, run| {
                let s = (end - base) as usize;
                for (slot, &key) in sides[s..s + run.len()].iter_mut().zip(run) {
                    *slot = key as u32;
                }
                end += run.len() as u32;
                edges[e] = [a as u32, (run[0] >> 32) as u32];
                ends[e] = end;
                e += 1;
            });
        });
    EdgeTable {
        edges,
        offsets,
        edge_sides,
        face_count,
        face_edges: OnceLock::new(),
    }
}

/// Calls `edge(a, sides)` for each edge `[a, b]` of the vertices `chunk`, in order, with the
/// sorted keys of its sides.
fn each_edge(
    groups: &ByVertex<u64>,
    chunk: std::ops::Range<usize>,
    mut edge: impl FnMut(usize, &[u64]),
) {
    let mut group = Vec::new();
    for a in chunk {
        groups.group(a, &mut group);
        insertion_sort(&mut group);
        for run in group.chunk_by(|x, y| x >> 32 == y >> 32) {
            edge(a, run);
        }
    }
}

/// Sorts the few sides around one vertex (typically 3 to 6) without the call overhead of a
/// general sort; falls back to it for unusually large fans.
fn insertion_sort(keys: &mut [u64]) {
    if keys.len() > 32 {
        keys.sort_unstable();
        return;
    }
    for i in 1..keys.len() {
        let key = keys[i];
        let mut j = i;
        while j > 0 && keys[j - 1] > key {
            keys[j] = keys[j - 1];
            j -= 1;
        }
        keys[j] = key;
    }
}

/// Relative area under which a triangle counts as degenerate, times the squared bbox diagonal.
pub const DEGENERATE_AREA_FRACTION: f64 = 1e-12;

/// Computes every count of [`TopologyReport`]. The mesh must be valid ([`Mesh::validate`]).
#[must_use]
pub fn analyze(mesh: &Mesh) -> TopologyReport {
    let table = EdgeTable::new(mesh);
    analyze_with(mesh, &table)
}

/// [`analyze`] with an edge table the caller already has.
#[must_use]
pub fn analyze_with(mesh: &Mesh, table: &EdgeTable) -> TopologyReport {
    let vertex_count = mesh.positions.len();
    let face_count = mesh.faces.len();
    let bbox = mesh.bounding_box();
    let diagonal_sq = mesh.diagonal_squared();
    // The edge pass is sequential (union-find); the per-face counts run beside it.
    let (
        (edges, (nonmanifold_vertices, referenced_vertices)),
        (area, degenerate_faces, duplicate_faces),
    ) = rayon::join(
        || {
            let mut edges = edge_defects(mesh, table);
            let vertices = vertex_defects(mesh, &mut edges);
            (edges, vertices)
        },
        || face_defects(mesh, diagonal_sq),
    );

    let component_count = if face_count == 0 {
        0
    } else {
        table.face_components().1
    };
    let euler = referenced_vertices as i64 - table.len() as i64 + face_count as i64;
    let closed = face_count > 0 && edges.boundary == 0;
    let manifold = edges.nonmanifold == 0 && nonmanifold_vertices == 0;
    let genus = (closed && manifold && euler % 2 == 0).then(|| component_count as i64 - euler / 2);

    TopologyReport {
        vertices: vertex_count,
        faces: face_count,
        edges: table.len(),
        boundary_edges: edges.boundary,
        nonmanifold_edges: edges.nonmanifold,
        nonmanifold_vertices,
        components: component_count,
        degenerate_faces,
        duplicate_faces,
        unreferenced_vertices: vertex_count - referenced_vertices,
        inconsistent_edges: edges.inconsistent,
        oriented: edges.inconsistent == 0,
        closed,
        manifold,
        euler,
        genus,
        area,
        bbox_min: bbox.map(|b| b.0),
        bbox_max: bbox.map(|b| b.1),
    }
}

/// Total area, degenerate faces and duplicate faces.
fn face_defects(mesh: &Mesh, diagonal_sq: f64) -> (f64, usize, usize) {
    let threshold = DEGENERATE_AREA_FRACTION * diagonal_sq;
    let areas: Vec<f64> = (0..mesh.faces.len())
        .into_par_iter()
        .map(|f| mesh.face_area(f))
        .collect();
    let degenerate = mesh
        .faces
        .iter()
        .zip(&areas)
        .filter(|&(&[a, b, c], &area)| a == b || b == c || a == c || area <= threshold)
        .count();
    // Summed in face order, so the total does not depend on the thread count.
    (
        areas.iter().sum(),
        degenerate,
        count_duplicate_faces(&mesh.faces),
    )
}

/// What one pass over the edges finds.
struct EdgeDefects {
    boundary: usize,
    nonmanifold: usize,
    inconsistent: usize,
    on_nonmanifold_edge: Vec<bool>,
    /// Over corners `3f + c`: corners of one vertex joined across its manifold edges, so each
    /// remaining root is one fan of faces around that vertex.
    fans: UnionFind,
}

fn edge_defects(mesh: &Mesh, table: &EdgeTable) -> EdgeDefects {
    let face_count = mesh.faces.len();
    let mut d = EdgeDefects {
        boundary: 0,
        nonmanifold: 0,
        inconsistent: 0,
        on_nonmanifold_edge: vec![false; mesh.positions.len()],
        fans: UnionFind::new(face_count * 3),
    };
    let corner_of = |face: u32, vertex: u32| -> u32 {
        let c = mesh.faces[face as usize]
            .iter()
            .position(|&v| v == vertex)
            .unwrap_or(0);
        face * 3 + c as u32
    };
    let first_vertex_of_side = |side: u32| mesh.faces[side as usize / 3][side as usize % 3];
    for (edge, &[a, b]) in table.edges.iter().enumerate() {
        let sides = table.sides(edge);
        match sides.len() {
            1 => d.boundary += 1,
            2 => {
                let (f, g) = (sides[0] / 3, sides[1] / 3);
                if f != g {
                    // Consistent neighbours traverse the shared edge in opposite directions.
                    if first_vertex_of_side(sides[0]) == first_vertex_of_side(sides[1]) {
                        d.inconsistent += 1;
                    }
                    d.fans.union(corner_of(f, a), corner_of(g, a));
                    d.fans.union(corner_of(f, b), corner_of(g, b));
                }
            }
            _ => {
                d.nonmanifold += 1;
                d.on_nonmanifold_edge[a as usize] = true;
                d.on_nonmanifold_edge[b as usize] = true;
            }
        }
    }
    d
}

/// Non-manifold vertices (more than one fan, on no non-manifold edge) and referenced vertices.
fn vertex_defects(mesh: &Mesh, edges: &mut EdgeDefects) -> (usize, usize) {
    let vertex_count = mesh.positions.len();
    let mut referenced = vec![false; vertex_count];
    let mut fan_count = vec![0u32; vertex_count];
    for (f, face) in mesh.faces.iter().enumerate() {
        for (c, &v) in face.iter().enumerate() {
            // A repeated index is one corner of that vertex, not two fans.
            if face[..c].contains(&v) {
                continue;
            }
            referenced[v as usize] = true;
            let corner = (f * 3 + c) as u32;
            if edges.fans.find(corner) == corner {
                fan_count[v as usize] += 1;
            }
        }
    }
    let nonmanifold = (0..vertex_count)
        .filter(|&v| fan_count[v] > 1 && !edges.on_nonmanifold_edge[v])
        .count();
    (nonmanifold, referenced.iter().filter(|&&r| r).count())
}

/// Faces whose vertex set (as a sorted triple) already appeared earlier.
fn count_duplicate_faces(faces: &[[u32; 3]]) -> usize {
    let mut keys: Vec<u128> = faces
        .par_iter()
        .map(|f| {
            let mut s = *f;
            s.sort_unstable();
            (u128::from(s[0]) << 64) | (u128::from(s[1]) << 32) | u128::from(s[2])
        })
        .collect();
    keys.par_sort_unstable();
    keys.windows(2).filter(|w| w[0] == w[1]).count()
}
