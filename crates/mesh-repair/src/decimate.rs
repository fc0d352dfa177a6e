//! Quadric-error edge-collapse decimation (Garland & Heckbert 1997) that keeps a 2-manifold a
//! 2-manifold.
//!
//! Edges collapse in order of the quadric error of their best position (solved from the summed
//! quadrics, else the better of the endpoints and the midpoint); ties go to the lower
//! half-edge (see [`decimate`] for how the order is kept without a priority queue). A collapse is refused when it would break the link condition (the endpoints share
//! neighbours other than the two opposite corners), leave a vertex of fewer than three faces,
//! touch a boundary, or turn a surviving face by more than [`MAX_NORMAL_TURN`] or make it
//! degenerate. Only edges are contracted, never unconnected pairs, so components never merge.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{add, cross, dot, norm, scale, sub};
use rayon::prelude::*;

/// Largest angle a face's normal may turn in one collapse (cosine of ≈ 78°).
pub const MAX_NORMAL_TURN: f64 = 0.2;
/// Triangle quality (1 equilateral, 0 degenerate) under which a collapse may not make a face
/// worse.
pub const MIN_QUALITY: f64 = 0.05;

/// `4√3 · area / (sum of squared edge lengths)`, from the corners and twice the area.
fn quality([a, b, c]: [[f64; 3]; 3], double_area: f64) -> f64 {
    let sq = |p: [f64; 3], q: [f64; 3]| dot(sub(p, q), sub(p, q));
    let edges = sq(a, b) + sq(b, c) + sq(c, a);
    if edges > 0.0 {
        2.0 * 3f64.sqrt() * double_area / edges
    } else {
        0.0
    }
}
const NONE: u32 = u32::MAX;

/// A symmetric 4×4 quadric: `a², ab, ac, ad, b², bc, bd, c², cd, d²`.
#[derive(Clone, Copy, Debug, Default)]
struct Quadric([f64; 10]);

impl Quadric {
    fn plane([a, b, c]: [f64; 3], d: f64, weight: f64) -> Self {
        Self(
            [
                a * a,
                a * b,
                a * c,
                a * d,
                b * b,
                b * c,
                b * d,
                c * c,
                c * d,
                d * d,
            ]
            .map(|x| x * weight),
        )
    }

    fn add(self, other: Self) -> Self {
        Self(std::array::from_fn(|i| self.0[i] + other.0[i]))
    }

    fn error(&self, [x, y, z]: [f64; 3]) -> f64 {
        let q = &self.0;
        q[0] * x * x
            + 2.0 * q[1] * x * y
            + 2.0 * q[2] * x * z
            + 2.0 * q[3] * x
            + q[4] * y * y
            + 2.0 * q[5] * y * z
            + 2.0 * q[6] * y
            + q[7] * z * z
            + 2.0 * q[8] * z
            + q[9]
    }

    /// The minimiser of the error, when the 3×3 system is well conditioned (its determinant
    /// not below 1e-10 of its largest entry cubed).
    fn optimum(&self) -> Option<[f64; 3]> {
        let q = &self.0;
        let m = nalgebra::Matrix3::new(q[0], q[1], q[2], q[1], q[4], q[5], q[2], q[5], q[7]);
        let scale = m.amax();
        let det = m.determinant();
        if det.is_nan() || det.abs() <= 1e-10 * scale * scale * scale {
            return None;
        }
        // nalgebra inverts a 3×3 by cofactors (no pivoting search): as fast as Cramer's rule.
        let x = m.try_inverse()? * nalgebra::Vector3::new(-q[3], -q[6], -q[8]);
        Some([x[0], x[1], x[2]])
    }
}

/// Working half-edge mesh: half-edge `3f + k` runs from `faces[f][k]` to `faces[f][(k+1)%3]`.
struct HalfEdges {
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    alive: Vec<bool>,
    twin: Vec<u32>,
    out: Vec<u32>,
    quadrics: Vec<Quadric>,
    stamp: Vec<u32>,
    round: u32,
    ring_u: Vec<u32>,
    ring_v: Vec<u32>,
    /// Twice the smallest face area a collapse may leave (far above `core`'s degenerate limit).
    min_double_area: f64,
    /// Per vertex: a bound on how far the input surface it stands for lies from it.
    slack: Vec<f64>,
    /// The largest such bound a collapse may create.
    max_error: f64,
}

impl HalfEdges {
    fn new(mesh: &Mesh) -> Self {
        let n = mesh.positions.len();
        let mut out = vec![NONE; n];
        // Half-edges keyed by their undirected edge; a manifold edge has exactly two, in
        // opposite directions.
        let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(mesh.faces.len() * 3);
        for (f, face) in mesh.faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (face[k], face[(k + 1) % 3]);
                out[a as usize] = (3 * f + k) as u32;
                keyed.push((
                    (u64::from(a.min(b)) << 32) | u64::from(a.max(b)),
                    (3 * f + k) as u32,
                ));
            }
        }
        keyed.par_sort_unstable();
        let mut twin = vec![NONE; keyed.len()];
        let origin = |h: u32| mesh.faces[h as usize / 3][h as usize % 3];
        let mut i = 0;
        while i < keyed.len() {
            let mut j = i + 1;
            while j < keyed.len() && keyed[j].0 == keyed[i].0 {
                j += 1;
            }
            if j == i + 2 {
                let (x, y) = (keyed[i].1, keyed[i + 1].1);
                if origin(x) != origin(y) {
                    twin[x as usize] = y;
                    twin[y as usize] = x;
                }
            }
            i = j;
        }
        let mut quadrics = vec![Quadric::default(); n];
        for face in &mesh.faces {
            let [a, b, c] = face.map(|v| mesh.positions[v as usize]);
            let normal = cross(sub(b, a), sub(c, a));
            let length = norm(normal);
            if length > 0.0 {
                let unit = scale(normal, 1.0 / length);
                let q = Quadric::plane(unit, -dot(unit, a), 0.5 * length);
                for &v in face {
                    quadrics[v as usize] = quadrics[v as usize].add(q);
                }
            }
        }
        Self {
            positions: mesh.positions.clone(),
            faces: mesh.faces.clone(),
            alive: vec![true; mesh.faces.len()],
            twin,
            out,
            quadrics,
            stamp: vec![0; n],
            round: 0,
            ring_u: Vec::new(),
            ring_v: Vec::new(),
            slack: vec![0.0; n],
            max_error: f64::INFINITY,
            min_double_area: 2e-10 * mesh.diagonal_squared(),
        }
    }

    fn origin(&self, h: u32) -> u32 {
        self.faces[h as usize / 3][h as usize % 3]
    }

    fn target(&self, h: u32) -> u32 {
        self.faces[h as usize / 3][(h as usize % 3 + 1) % 3]
    }

    fn next(h: u32) -> u32 {
        h - h % 3 + (h % 3 + 1) % 3
    }

    fn previous(h: u32) -> u32 {
        h - h % 3 + (h % 3 + 2) % 3
    }

    /// The outgoing half-edges of `v`, around its fan; `None` when the fan is open (boundary)
    /// or does not close within `limit` steps.
    fn ring(&self, v: u32, limit: usize) -> Option<Vec<u32>> {
        let mut ring = Vec::with_capacity(8);
        self.ring_into(v, limit, &mut ring).then_some(ring)
    }

    /// [`HalfEdges::ring`] into `ring` (cleared first); false when the fan is open or too long.
    fn ring_into(&self, v: u32, limit: usize, ring: &mut Vec<u32>) -> bool {
        ring.clear();
        let start = self.out[v as usize];
        if start == NONE {
            return false;
        }
        let mut h = start;
        loop {
            ring.push(h);
            let t = self.twin[Self::previous(h) as usize];
            if t == NONE || ring.len() > limit {
                return false;
            }
            h = t;
            if h == start {
                return true;
            }
        }
    }

    /// Faces around `v` (0 when its fan is open or longer than `limit`).
    fn degree(&self, v: u32, limit: usize) -> usize {
        let start = self.out[v as usize];
        if start == NONE {
            return 0;
        }
        let (mut h, mut n) = (start, 0);
        loop {
            n += 1;
            let t = self.twin[Self::previous(h) as usize];
            if t == NONE || n > limit {
                return 0;
            }
            h = t;
            if h == start {
                return n;
            }
        }
    }

    /// Cost and position of collapsing half-edge `h`.
    fn cost(&self, h: u32) -> (f64, [f64; 3]) {
        let (u, v) = (self.origin(h) as usize, self.target(h) as usize);
        let q = self.quadrics[u].add(self.quadrics[v]);
        let (pu, pv) = (self.positions[u], self.positions[v]);
        let mid = scale(add(pu, pv), 0.5);
        let mut best = (q.error(mid), mid);
        for p in [pu, pv] {
            let e = q.error(p);
            if e < best.0 {
                best = (e, p);
            }
        }
        if let Some(p) = q.optimum() {
            // Only near the edge: far optima come from nearly flat quadrics.
            let reach = norm(sub(pu, pv));
            if norm(sub(p, mid)) <= reach {
                let e = q.error(p);
                if e <= best.0 {
                    best = (e, p);
                }
            }
        }
        (best.0.max(0.0), best.1)
    }

    /// Collapses `h` (origin into target, moved to `p`) if every check passes.
    fn collapse(&mut self, h: u32, p: [f64; 3]) -> bool {
        let t = self.twin[h as usize];
        if t == NONE {
            return false;
        }
        let (u, v) = (self.origin(h), self.target(h));
        let (mut ring_u, mut ring_v) = (
            std::mem::take(&mut self.ring_u),
            std::mem::take(&mut self.ring_v),
        );
        let ok = self.ring_into(u, 64, &mut ring_u)
            && self.ring_into(v, 64, &mut ring_v)
            && self.try_collapse(h, t, p, &ring_u, &ring_v);
        self.ring_u = ring_u;
        self.ring_v = ring_v;
        ok
    }

    fn try_collapse(
        &mut self,
        h: u32,
        t: u32,
        p: [f64; 3],
        ring_u: &[u32],
        ring_v: &[u32],
    ) -> bool {
        let (u, v) = (self.origin(h), self.target(h));
        let (a, b) = (self.target(Self::next(h)), self.target(Self::next(t)));
        // Link condition: u and v share exactly the neighbours a and b.
        self.round += 1;
        let round = self.round;
        for &x in ring_u {
            let w = self.target(x);
            self.stamp[w as usize] = round;
        }
        let shared = ring_v
            .iter()
            .filter(|&&x| self.stamp[self.target(x) as usize] == round)
            .count();
        if shared != 2 || a == b {
            return false;
        }
        // No vertex may end with fewer than three faces.
        if self.degree(a, 64) <= 3 || self.degree(b, 64) <= 3 || ring_u.len() + ring_v.len() <= 6 {
            return false;
        }
        // Surviving faces must not flip or degenerate.
        let (f1, f2) = (h / 3, t / 3);
        for &x in ring_u.iter().chain(ring_v) {
            let f = x / 3;
            if f == f1 || f == f2 {
                continue;
            }
            let corners = self.faces[f as usize];
            let old = corners.map(|w| self.positions[w as usize]);
            let new = corners.map(|w| {
                if w == u || w == v {
                    p
                } else {
                    self.positions[w as usize]
                }
            });
            let n_old = cross(sub(old[1], old[0]), sub(old[2], old[0]));
            let n_new = cross(sub(new[1], new[0]), sub(new[2], new[0]));
            let (l_old, l_new) = (norm(n_old), norm(n_new));
            if l_new <= self.min_double_area
                || dot(n_old, n_new) < MAX_NORMAL_TURN * l_old * l_new
                || (quality(new, l_new) < MIN_QUALITY && quality(new, l_new) < quality(old, l_old))
            {
                return false;
            }
        }
        // Error bound: the surfaces u and v stood for must stay within max_error of the new fan.
        let slack = if self.max_error.is_finite() {
            let (pu, pv) = (self.positions[u as usize], self.positions[v as usize]);
            let (mut du, mut dv) = (f64::INFINITY, f64::INFINITY);
            for &x in ring_u.iter().chain(ring_v) {
                let f = x / 3;
                if f == f1 || f == f2 {
                    continue;
                }
                let corners = self.faces[f as usize].map(|w| {
                    if w == u || w == v {
                        p
                    } else {
                        self.positions[w as usize]
                    }
                });
                let distance = |q: [f64; 3]| {
                    let c = morphoseg_mesh::spatial::closest_point_on_triangle(q, corners);
                    norm(sub(q, c))
                };
                du = du.min(distance(pu));
                dv = dv.min(distance(pv));
            }
            let bound = (self.slack[u as usize] + du).max(self.slack[v as usize] + dv);
            if bound > self.max_error {
                return false;
            }
            bound
        } else {
            0.0
        };
        // Relink: the outer twins of each removed face become each other's twins.
        for removed in [h, t] {
            let (x1, x2) = (Self::next(removed), Self::previous(removed));
            let (y1, y2) = (self.twin[x1 as usize], self.twin[x2 as usize]);
            self.twin[y1 as usize] = y2;
            self.twin[y2 as usize] = y1;
        }
        for &x in ring_u {
            let f = x as usize / 3;
            for w in &mut self.faces[f] {
                if *w == u {
                    *w = v;
                }
            }
        }
        self.alive[f1 as usize] = false;
        self.alive[f2 as usize] = false;
        // Fresh outgoing half-edges for v, a and b (theirs may have been in a removed face).
        let y = self.twin[Self::previous(h) as usize]; // u → a, now v → a
        self.out[v as usize] = y;
        self.out[a as usize] = self.twin[y as usize];
        let z = self.twin[Self::next(t) as usize]; // b → u, now b → v
        self.out[b as usize] = z;
        self.out[u as usize] = NONE;
        self.positions[v as usize] = p;
        self.quadrics[v as usize] = self.quadrics[v as usize].add(self.quadrics[u as usize]);
        self.slack[v as usize] = slack;
        true
    }
}

/// Merges two lists sorted by (cost, half-edge).
fn merge(a: &[(u64, u32)], b: &[(u64, u32)]) -> Vec<(u64, u32)> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        if a[i] <= b[j] {
            out.push(a[i]);
            i += 1;
        } else {
            out.push(b[j]);
            j += 1;
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

/// Decimates a closed 2-manifold `mesh` to at most `target_faces` faces (or as close as the
/// checks allow), moving no part of the surface farther than `max_error` (a bound accumulated
/// over the collapses; `f64::INFINITY` for none). Vertices and faces are renumbered in their
/// original order.
///
/// Collapses run in passes over the edges sorted by (cost, half-edge). A collapse moves one
/// vertex, so only the costs of the edges at that vertex change: they are skipped for the rest
/// of the pass, recomputed, and merged into the order for the next one. This is a priority
/// queue's greedy order without its stale entries; deterministic for any thread count.
#[must_use]
pub fn decimate(mesh: &Mesh, target_faces: usize, max_error: f64) -> Mesh {
    if mesh.faces.len() <= target_faces {
        return mesh.clone();
    }
    let mut he = HalfEdges::new(mesh);
    he.max_error = max_error;
    let mut faces = mesh.faces.len();
    let mut touched = vec![0u32; he.positions.len()];
    // The pass in which each vertex last moved (its edges' costs changed then).
    let mut moved = vec![0u32; he.positions.len()];
    let canonical = |he: &HalfEdges, h: u32| {
        let t = he.twin[h as usize];
        if t != NONE && t < h { t } else { h }
    };
    // Every edge once, by (cost, half-edge).
    let mut order: Vec<(u64, u32)> = {
        let he = &he;
        (0..he.twin.len() as u32)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&h| {
                let t = he.twin[h as usize];
                t != NONE && h < t
            })
            .map(|h| (he.cost(h).0.to_bits(), h))
            .collect()
    };
    order.par_sort_unstable();
    let mut pass = 0u32;
    while faces > target_faces {
        pass += 1;
        let mut changed = Vec::new();
        for &(_, h) in &order {
            if faces <= target_faces {
                break;
            }
            if !he.alive[h as usize / 3] {
                continue;
            }
            let (u, v) = (he.origin(h), he.target(h));
            // An edge at a vertex that moved this pass has a stale cost: next pass.
            if touched[u as usize] == pass || touched[v as usize] == pass {
                continue;
            }
            let (_, p) = he.cost(h);
            if !he.collapse(h, p) {
                continue;
            }
            faces -= 2;
            touched[u as usize] = pass;
            touched[v as usize] = pass;
            moved[v as usize] = pass;
            changed.push(v);
        }
        if changed.is_empty() {
            break;
        }
        // Costs change only for edges at a moved vertex: recompute those, keep the rest in
        // order, and merge.
        let mut fresh: Vec<u32> = Vec::new();
        for &v in &changed {
            if let Some(ring) = he.ring(v, 64) {
                fresh.extend(ring.into_iter().map(|x| canonical(&he, x)));
            }
        }
        fresh.sort_unstable();
        fresh.dedup();
        let mut fresh: Vec<(u64, u32)> = fresh
            .into_iter()
            .filter(|&h| he.alive[h as usize / 3] && he.twin[h as usize] != NONE)
            .map(|h| (he.cost(h).0.to_bits(), h))
            .collect();
        fresh.sort_unstable();
        let kept: Vec<(u64, u32)> = order
            .into_iter()
            .filter(|&(_, h)| {
                he.alive[h as usize / 3]
                    && canonical(&he, h) == h
                    && moved[he.origin(h) as usize] != pass
                    && moved[he.target(h) as usize] != pass
            })
            .collect();
        order = merge(&kept, &fresh);
    }
    he.surviving()
}

impl HalfEdges {
    /// The live faces and the vertices they use, renumbered in their original order.
    fn surviving(&self) -> Mesh {
        let he = self;
        let mut used = vec![u32::MAX; he.positions.len()];
        let mut out = Mesh::default();
        let live: Vec<[u32; 3]> = he
            .faces
            .iter()
            .zip(&he.alive)
            .filter(|(_, alive)| **alive)
            .map(|(f, _)| *f)
            .collect();
        for f in &live {
            for &w in f {
                used[w as usize] = 0;
            }
        }
        for (w, slot) in used.iter_mut().enumerate() {
            if *slot == 0 {
                *slot = out.positions.len() as u32;
                out.positions.push(he.positions[w]);
            }
        }
        out.faces = live.iter().map(|f| f.map(|w| used[w as usize])).collect();
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check_manifold;
    use morphoseg_test_support::shapes;

    #[test]
    fn a_sphere_decimates_to_the_target_and_stays_a_closed_manifold() {
        let sphere = shapes::icosphere(5);
        let out = decimate(&sphere, 2000, f64::INFINITY);
        assert!(
            out.faces.len() <= 2000 && out.faces.len() > 1900,
            "{}",
            out.faces.len()
        );
        let check = check_manifold(&out);
        assert!(check.is_closed_manifold(), "{check:?}");
        assert_eq!(check.topology.genus, Some(0));
        // Still a sphere: every vertex near radius 1.
        for p in &out.positions {
            let r = norm(*p);
            assert!((r - 1.0).abs() < 0.01, "{r}");
        }
    }

    #[test]
    fn a_torus_keeps_its_genus_and_a_tetrahedron_its_faces() {
        let torus = shapes::torus(1.0, 0.3, 96, 48);
        let out = decimate(&torus, 500, f64::INFINITY);
        let check = check_manifold(&out);
        assert!(check.is_closed_manifold(), "{check:?}");
        assert_eq!(check.topology.genus, Some(1));
        assert!(out.faces.len() <= 500);
        let tet = shapes::tetrahedron();
        assert_eq!(decimate(&tet, 0, f64::INFINITY).faces.len(), 4);
    }

    #[test]
    fn an_error_bound_keeps_a_thin_plate_from_shrinking() {
        // A thin box 10 × 10 × 0.1, finely triangulated: unbounded QEM may eat its rim.
        let mut plate = shapes::icosphere(5);
        for p in &mut plate.positions {
            *p = [p[0] * 5.0, p[1] * 5.0, p[2] * 0.05];
        }
        let bounded = decimate(&plate, 200, 0.05);
        let extent = |m: &Mesh| {
            m.positions
                .iter()
                .map(|p| p[0])
                .fold(f64::NEG_INFINITY, f64::max)
        };
        assert!(extent(&bounded) > 5.0 - 0.06, "{}", extent(&bounded));
        assert!(check_manifold(&bounded).is_closed_manifold());
    }

    #[test]
    fn the_same_mesh_decimates_the_same_way() {
        let sphere = shapes::icosphere(4);
        assert_eq!(decimate(&sphere, 800, 0.01), decimate(&sphere, 800, 0.01));
    }
}
