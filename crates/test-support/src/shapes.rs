//! Synthetic meshes with known geometry, for tests, benchmarks and examples.

use morphoseg_mesh::Mesh;
pub use morphoseg_mesh::sphere::icosphere;
use morphoseg_mesh::sphere::onto_unit_sphere;

/// The unit tetrahedron with corners at the origin and the unit points, faces outward
/// (counter-clockwise seen from outside): the smallest closed manifold, the fixture of many
/// hand-checked tests.
#[must_use]
pub fn tetrahedron() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        faces: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    }
}

/// Three triangles on the one edge 0–1: the smallest non-manifold edge, for the errors that
/// name it.
#[must_use]
pub fn three_faces_on_one_edge() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
        ],
        faces: vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    }
}

/// The octahedron with corners at ±x, ±y, ±z, faces outward.
#[must_use]
pub fn octahedron() -> Mesh {
    Mesh {
        positions: vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ],
        faces: vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ],
    }
}

/// The axis-aligned cube of edge `side` with its lowest corner at `at`, two triangles per
/// side, faces outward; corner `c` is at `at + side · (c & 1, c >> 1 & 1, c >> 2 & 1)`.
#[must_use]
pub fn axis_cube(at: [f64; 3], side: f64) -> Mesh {
    let positions = (0..8u32)
        .map(|c| std::array::from_fn(|k| at[k] + side * f64::from(c >> k & 1)))
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let faces = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    Mesh { positions, faces }
}

/// Appends `other`'s vertices and faces to `mesh` (the faces renumbered), as separate parts.
pub fn append(mesh: &mut Mesh, other: &Mesh) {
    let offset = mesh.positions.len() as u32;
    mesh.positions.extend_from_slice(&other.positions);
    mesh.faces
        .extend(other.faces.iter().map(|f| f.map(|v| v + offset)));
}

/// A torus around the z axis with tube radius `minor` at distance `major` from the axis,
/// `rings × sides` quads split into two triangles each; outward-oriented, closed, genus 1.
#[must_use]
pub fn torus(major: f64, minor: f64, rings: u32, sides: u32) -> Mesh {
    use std::f64::consts::TAU;
    let mut positions = Vec::with_capacity((rings * sides) as usize);
    for i in 0..rings {
        let u = TAU * f64::from(i) / f64::from(rings);
        for j in 0..sides {
            let v = TAU * f64::from(j) / f64::from(sides);
            let r = major + minor * v.cos();
            positions.push([r * u.cos(), r * u.sin(), minor * v.sin()]);
        }
    }
    let id = |i: u32, j: u32| (i % rings) * sides + (j % sides);
    let mut faces = Vec::with_capacity((2 * rings * sides) as usize);
    for i in 0..rings {
        for j in 0..sides {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    Mesh { positions, faces }
}

/// [`torus`] with every vertex moved in parameter space by up to `jitter` grid steps in each
/// direction (deterministic from `seed`): irregular sampling, vertices still exactly on the
/// torus. Keep `jitter` ≤ 0.25 to avoid fold-overs.
#[must_use]
pub fn jittered_torus(
    major: f64,
    minor: f64,
    rings: u32,
    sides: u32,
    jitter: f64,
    seed: u64,
) -> Mesh {
    use std::f64::consts::TAU;
    let mut mesh = torus(major, minor, rings, sides);
    let mut uniform = splitmix_uniform(seed);
    for i in 0..rings {
        for j in 0..sides {
            let u = TAU * (f64::from(i) + jitter * uniform()) / f64::from(rings);
            let v = TAU * (f64::from(j) + jitter * uniform()) / f64::from(sides);
            let r = major + minor * v.cos();
            mesh.positions[(i * sides + j) as usize] = [r * u.cos(), r * u.sin(), minor * v.sin()];
        }
    }
    mesh
}

/// An open cylinder of `radius` around the z axis from `−length/2` to `length/2`: `rings`
/// circles of `sides` vertices, each vertex moved in parameter space by up to `jitter` grid
/// steps (deterministic from `seed`; the end circles keep their height). Faces point outward.
#[must_use]
pub fn jittered_cylinder(
    radius: f64,
    length: f64,
    rings: u32,
    sides: u32,
    jitter: f64,
    seed: u64,
) -> Mesh {
    use std::f64::consts::TAU;
    let mut uniform = splitmix_uniform(seed);
    let mut positions = Vec::with_capacity((rings * sides) as usize);
    for i in 0..rings {
        let interior = i > 0 && i + 1 < rings;
        for j in 0..sides {
            let di = if interior { jitter * uniform() } else { 0.0 };
            let z = length * ((f64::from(i) + di) / f64::from(rings - 1) - 0.5);
            let a = TAU * (f64::from(j) + jitter * uniform()) / f64::from(sides);
            positions.push([radius * a.cos(), radius * a.sin(), z]);
        }
    }
    let mut faces = Vec::with_capacity((2 * (rings - 1) * sides) as usize);
    for i in 0..rings - 1 {
        for j in 0..sides {
            let a = i * sides + j;
            let b = i * sides + (j + 1) % sides;
            let (c, d) = (a + sides, b + sides);
            faces.push([a, b, d]);
            faces.push([a, d, c]);
        }
    }
    Mesh { positions, faces }
}

/// [`icosphere`] numbered as in `guides/watershed-and-trees.md` §6 (the mesh Higra was timed
/// on): each subdivision numbers the new vertices by their sorted edge key `min·V + max`, and
/// writes the new faces in four blocks over all old faces — corner 0's, corner 1's, corner 2's,
/// then the middle triangles — so neighbouring faces end up far apart in memory.
#[must_use]
pub fn benchmark_icosphere(subdivisions: u32) -> Mesh {
    let mut mesh = icosphere(0);
    for _ in 0..subdivisions {
        let n = mesh.positions.len() as u64;
        let key = |a: u32, b: u32| u64::from(a.min(b)) * n + u64::from(a.max(b));
        let mut keys: Vec<u64> = (0..3)
            .flat_map(|j| mesh.faces.iter().map(move |f| (f[j], f[(j + 1) % 3])))
            .map(|(a, b)| key(a, b))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        let midpoint = |a: u32, b: u32| -> u32 {
            let rank = keys.binary_search(&key(a, b)).unwrap_or_default();
            (n as usize + rank) as u32
        };
        for &k in &keys {
            let (a, b) = ((k / n) as usize, (k % n) as usize);
            let (pa, pb) = (mesh.positions[a], mesh.positions[b]);
            mesh.positions.push(onto_unit_sphere([
                pa[0] + pb[0],
                pa[1] + pb[1],
                pa[2] + pb[2],
            ]));
        }
        let old = std::mem::take(&mut mesh.faces);
        let mids: Vec<[u32; 3]> = old
            .iter()
            .map(|&[a, b, c]| [midpoint(a, b), midpoint(b, c), midpoint(c, a)])
            .collect();
        let corner = |j: usize| {
            old.iter().zip(&mids).map(move |(f, m)| match j {
                0 => [f[0], m[0], m[2]],
                1 => [f[1], m[1], m[0]],
                2 => [f[2], m[2], m[1]],
                _ => [m[0], m[1], m[2]],
            })
        };
        mesh.faces = (0..4).flat_map(corner).collect();
    }
    mesh
}

/// The benchmark graph of `guides/watershed-and-trees.md` §6: the dual graph of
/// `icosphere(subdivisions)` (mesh edges sorted by `(min, max)`, source the smaller face) with
/// weights `sin 3x + cos 4y + sin 5z + amplitude·noise(e)` at the mesh edge's midpoint, `noise`
/// the SplitMix64 finaliser of `seed + e + 0x9E3779B97F4A7C15` scaled to [0, 1), on
/// [`benchmark_icosphere`]. Subdivision 8
/// gives 1,310,720 vertices and 1,966,080 edges; Higra's timings in the guide are on this graph.
#[must_use]
pub fn benchmark_dual_graph(
    subdivisions: u32,
    amplitude: f64,
    seed: u64,
) -> morphoseg_mesh::graph::EdgeWeightedGraph {
    let mesh = benchmark_icosphere(subdivisions);
    let table = morphoseg_mesh::topology::EdgeTable::new(&mesh);
    let mut edges = Vec::with_capacity(table.len());
    let mut weights = Vec::with_capacity(table.len());
    for e in 0..table.len() {
        let sides = table.sides(e);
        if sides.len() != 2 {
            continue;
        }
        let (f, g) = (sides[0] / 3, sides[1] / 3);
        let [a, b] = table.edges[e];
        let (p, q) = (mesh.positions[a as usize], mesh.positions[b as usize]);
        let (x, y, z) = (
            0.5 * (p[0] + q[0]),
            0.5 * (p[1] + q[1]),
            0.5 * (p[2] + q[2]),
        );
        let index = edges.len() as u64;
        let mut h = seed.wrapping_add(index).wrapping_add(0x9E37_79B9_7F4A_7C15);
        h = (h ^ (h >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        h = (h ^ (h >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        h ^= h >> 31;
        let noise = (h >> 11) as f64 / (1u64 << 53) as f64;
        edges.push([f.min(g), f.max(g)]);
        weights.push((3.0 * x).sin() + (4.0 * y).cos() + (5.0 * z).sin() + amplitude * noise);
    }
    morphoseg_mesh::graph::EdgeWeightedGraph::from_edges(mesh.faces.len() as u32, edges, weights)
        .unwrap_or_default()
}

/// Uniform values in [−1, 1) from SplitMix64: small, deterministic, good enough for test
/// geometry.
fn splitmix_uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed ^ 0x9E37_79B9_7F4A_7C15;
    move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::benchmark_dual_graph;

    /// The first dual edges of the 2-subdivision benchmark graph as numpy builds them from the
    /// guide's description (`tools/bench_watershed.py`): same numbering, same weights.
    #[test]
    fn benchmark_graph_matches_the_numpy_construction() {
        let g = benchmark_dual_graph(2, 0.1, 12345);
        assert_eq!((g.vertex_count, g.edges.len()), (320, 480));
        assert_eq!(&g.edges[..4], &[[1, 2], [0, 1], [2, 3], [3, 4]]);
        for (w, expected) in g.weights.iter().zip([
            -1.803_518_679_492_867,
            -1.266_571_786_219_518_7,
            -2.524_094_076_435_119,
            -2.302_916_645_804_804_5,
        ]) {
            assert!((w - expected).abs() < 1e-15, "{w} vs {expected}");
        }
    }
}
