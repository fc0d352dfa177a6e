//! Spatial queries on triangle meshes, through a bounding volume hierarchy (the `bvh` crate):
//! the closest face to a point, and the faces a ray hits.
//!
//! Shared by the stages that compare or probe surfaces (the repair's face map and distances,
//! thickness rays); the geometry of one triangle (closest point, ray intersection) is written
//! here once.

use bvh::aabb::{Aabb, Bounded};
use bvh::bounding_hierarchy::{BHShape, BoundingHierarchy};
use bvh::bvh::Bvh;
use bvh::point_query::PointDistance;
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

use crate::Mesh;
use crate::mesh::{add, cross, dot, scale, sub};

/// One face in the hierarchy.
struct FaceShape {
    face: u32,
    corners: [[f64; 3]; 3],
    node: usize,
}

impl Bounded<f64, 3> for FaceShape {
    fn aabb(&self) -> Aabb<f64, 3> {
        let [a, b, c] = self.corners;
        let lo = std::array::from_fn::<f64, 3, _>(|i| a[i].min(b[i]).min(c[i]));
        let hi = std::array::from_fn::<f64, 3, _>(|i| a[i].max(b[i]).max(c[i]));
        Aabb::with_bounds(Point3::from(lo), Point3::from(hi))
    }
}

impl BHShape<f64, 3> for FaceShape {
    fn set_bh_node_index(&mut self, index: usize) {
        self.node = index;
    }

    fn bh_node_index(&self) -> usize {
        self.node
    }
}

impl PointDistance<f64, 3> for FaceShape {
    fn distance_squared(&self, query: Point3<f64>) -> f64 {
        let p = [query.x, query.y, query.z];
        let q = closest_point_on_triangle(p, self.corners);
        let d = sub(p, q);
        dot(d, d)
    }
}

/// A bounding volume hierarchy over the faces of a mesh.
pub struct FaceIndex {
    shapes: Vec<FaceShape>,
    bvh: Bvh<f64, 3>,
}

impl FaceIndex {
    /// Builds the hierarchy over every face of `mesh` (which must be valid).
    #[must_use]
    pub fn new(mesh: &Mesh) -> Self {
        let mut shapes: Vec<FaceShape> = (0..mesh.faces.len())
            .map(|f| FaceShape {
                face: f as u32,
                corners: mesh.triangle(f),
                node: 0,
            })
            .collect();
        let bvh = if shapes.is_empty() {
            Bvh { nodes: Vec::new() }
        } else {
            Bvh::build_par(&mut shapes)
        };
        Self { shapes, bvh }
    }

    /// The face closest to `point` and the distance to it; `None` for a mesh without faces.
    #[must_use]
    pub fn closest(&self, point: [f64; 3]) -> Option<(u32, f64)> {
        self.bvh
            .nearest_to(Point3::from(point), &self.shapes)
            .map(|(shape, distance)| (shape.face, distance))
    }

    /// [`FaceIndex::closest`] for many points, in parallel (same result as one by one).
    #[must_use]
    pub fn closest_many(&self, points: &[[f64; 3]]) -> Vec<Option<(u32, f64)>> {
        points
            .par_iter()
            .with_min_len(256)
            .map(|&p| self.closest(p))
            .collect()
    }

    /// The nearest face hit by the ray `origin + t·direction` with `t` in `(t_min, t_max)`
    /// for which `accept(face, t)` holds, and its `t`; ties go to the lower face index. `None`
    /// also when more than `max_tests` faces had to be tried before the nearest hit was
    /// certain: long slivers whose boxes all hold the ray (a fan of 40,000 of them) would
    /// otherwise make each ray cost a pass over the mesh.
    #[must_use]
    pub fn first_hit(
        &self,
        origin: [f64; 3],
        direction: [f64; 3],
        (t_min, t_max): (f64, f64),
        max_tests: usize,
        accept: impl Fn(u32, f64) -> bool,
    ) -> Option<(u32, f64)> {
        // The crate's box test counts a ray lying in a box's face plane as a miss (0 · ∞): a zero
        // direction component is replaced by the smallest positive number for culling only.
        let culling = direction.map(|d| if d == 0.0 { f64::MIN_POSITIVE } else { d });
        let ray = bvh::ray::Ray::new(Point3::from(origin), Vector3::from(culling));
        let mut best: Option<(u32, f64)> = None;
        for (tests, shape) in self
            .bvh
            .nearest_traverse_iterator(&ray, &self.shapes)
            .enumerate()
        {
            if let Some((_, t_best)) = best {
                // Shapes come in order of their box's entry distance: none can be nearer now.
                if ray_box_entry(origin, direction, &shape.aabb()) > t_best {
                    break;
                }
            }
            if tests == max_tests {
                return None;
            }
            if let Some(t) = ray_triangle(origin, direction, shape.corners)
                && t > t_min
                && t < t_max
                && accept(shape.face, t)
                && best.is_none_or(|(f, tb)| t < tb || (t == tb && shape.face < f))
            {
                best = Some((shape.face, t));
            }
        }
        best
    }
}

impl FaceIndex {
    /// How many faces accepted by `accept` the ray `origin + t·direction`, `t > 0`, crosses:
    /// odd when `origin` is inside a closed surface made of those faces (for a direction that
    /// meets no edge or vertex exactly).
    #[must_use]
    pub fn crossings(
        &self,
        origin: [f64; 3],
        direction: [f64; 3],
        accept: impl Fn(u32) -> bool,
    ) -> usize {
        let culling = direction.map(|d| if d == 0.0 { f64::MIN_POSITIVE } else { d });
        let ray = bvh::ray::Ray::new(Point3::from(origin), Vector3::from(culling));
        self.bvh
            .traverse(&ray, &self.shapes)
            .into_iter()
            .filter(|shape| accept(shape.face))
            .filter(|shape| ray_triangle(origin, direction, shape.corners).is_some_and(|t| t > 0.0))
            .count()
    }
}

impl FaceIndex {
    /// Whether the segment from `from` to `to` crosses a face strictly between its ends (a
    /// line of sight that leaves the solid, for two points inside it). At most `max_tests`
    /// faces are tried: `None` when that was not enough to say.
    #[must_use]
    pub fn segment_blocked(&self, from: [f64; 3], to: [f64; 3], max_tests: usize) -> Option<bool> {
        self.hit_within(from, sub(to, from), (0.0, 1.0), max_tests, |_| true)
    }

    /// Whether the ray `origin + t·direction` hits a face accepted by `accept` at some `t` in
    /// `(t_min, t_max)`: [`FaceIndex::first_hit`]`.is_some()` without finding the nearest,
    /// so the first hit found ends the search.
    #[must_use]
    pub fn any_hit(
        &self,
        origin: [f64; 3],
        direction: [f64; 3],
        range: (f64, f64),
        accept: impl Fn(u32) -> bool,
    ) -> bool {
        self.hit_within(origin, direction, range, usize::MAX, accept) == Some(true)
    }

    /// [`FaceIndex::any_hit`], trying at most `max_tests` faces (`None` when that was not
    /// enough to say).
    fn hit_within(
        &self,
        origin: [f64; 3],
        direction: [f64; 3],
        (t_min, t_max): (f64, f64),
        max_tests: usize,
        accept: impl Fn(u32) -> bool,
    ) -> Option<bool> {
        let culling = direction.map(|d| if d == 0.0 { f64::MIN_POSITIVE } else { d });
        let ray = bvh::ray::Ray::new(Point3::from(origin), Vector3::from(culling));
        let mut tests = 0;
        for shape in self.bvh.traverse_iterator(&ray, &self.shapes) {
            // The ray is unbounded: boxes wholly beyond the range cannot hold a hit in it.
            if ray_box_entry(origin, direction, &shape.aabb()) > t_max {
                continue;
            }
            if tests == max_tests {
                return None;
            }
            tests += 1;
            if ray_triangle(origin, direction, shape.corners)
                .is_some_and(|t| t > t_min && t < t_max && accept(shape.face))
            {
                return Some(true);
            }
        }
        Some(false)
    }
}

/// Where the ray enters `aabb` (−∞ when it starts inside; +∞ when it misses).
fn ray_box_entry(origin: [f64; 3], direction: [f64; 3], aabb: &Aabb<f64, 3>) -> f64 {
    let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        let inverse = 1.0 / direction[i];
        let (a, b) = (
            (aabb.min[i] - origin[i]) * inverse,
            (aabb.max[i] - origin[i]) * inverse,
        );
        let (near, far) = if a <= b { (a, b) } else { (b, a) };
        if !near.is_nan() {
            t0 = t0.max(near);
        }
        if !far.is_nan() {
            t1 = t1.min(far);
        }
    }
    if t0 <= t1 { t0 } else { f64::INFINITY }
}

/// The `t` at which the ray `origin + t·direction` crosses the triangle (Möller–Trumbore, both
/// sides); `None` when it misses or runs parallel to it.
#[must_use]
pub fn ray_triangle(
    origin: [f64; 3],
    direction: [f64; 3],
    [a, b, c]: [[f64; 3]; 3],
) -> Option<f64> {
    let (e1, e2) = (sub(b, a), sub(c, a));
    let p = cross(direction, e2);
    let det = dot(e1, p);
    let scale_of = dot(e1, e1).max(dot(e2, e2)) * dot(direction, direction).sqrt();
    if det.abs() <= 1e-14 * scale_of || !det.is_finite() {
        return None;
    }
    let inverse = 1.0 / det;
    let s = sub(origin, a);
    let u = dot(s, p) * inverse;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(direction, q) * inverse;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(dot(e2, q) * inverse)
}

/// The point of triangle `abc` closest to `p` (Ericson, Real-Time Collision Detection §5.1.5),
/// also for degenerate triangles.
#[must_use]
pub fn closest_point_on_triangle(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> [f64; 3] {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 && d1 - d3 > 0.0 {
        return add(a, scale(ab, d1 / (d1 - d3)));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 && d2 - d6 > 0.0 {
        return add(a, scale(ac, d2 / (d2 - d6)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 && (d4 - d3) + (d5 - d6) > 0.0 {
        return add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
    }
    let sum = va + vb + vc;
    if sum > 0.0 && sum.is_finite() {
        let (v, w) = (vb / sum, vc / sum);
        return add(a, add(scale(ab, v), scale(ac, w)));
    }
    // Degenerate (collinear) triangle: the closest of its three edges.
    let on_segment = |x: [f64; 3], y: [f64; 3]| {
        let xy = sub(y, x);
        let len = dot(xy, xy);
        let t = if len > 0.0 {
            (dot(sub(p, x), xy) / len).clamp(0.0, 1.0)
        } else {
            0.0
        };
        add(x, scale(xy, t))
    };
    let candidates = [on_segment(a, b), on_segment(b, c), on_segment(c, a)];
    let distance = |q: [f64; 3]| dot(sub(p, q), sub(p, q));
    candidates
        .into_iter()
        .min_by(|x, y| distance(*x).total_cmp(&distance(*y)))
        .unwrap_or(a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sphere as shapes;

    #[test]
    fn closest_point_regions_of_a_triangle() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let near = |p: [f64; 3], q: [f64; 3]| (0..3).all(|i| (p[i] - q[i]).abs() < 1e-12);
        assert!(near(
            closest_point_on_triangle([0.2, 0.2, 5.0], t),
            [0.2, 0.2, 0.0]
        ));
        assert_eq!(
            closest_point_on_triangle([-1.0, -1.0, 0.0], t),
            [0.0, 0.0, 0.0]
        );
        assert_eq!(
            closest_point_on_triangle([2.0, -1.0, 1.0], t),
            [1.0, 0.0, 0.0]
        );
        assert_eq!(
            closest_point_on_triangle([0.5, -3.0, 0.0], t),
            [0.5, 0.0, 0.0]
        );
        let q = closest_point_on_triangle([1.0, 1.0, 0.0], t);
        assert!((q[0] - 0.5).abs() < 1e-12 && (q[1] - 0.5).abs() < 1e-12);
        // A degenerate triangle is a segment.
        let line = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        assert_eq!(
            closest_point_on_triangle([1.5, 3.0, 0.0], line),
            [1.5, 0.0, 0.0]
        );
    }

    #[test]
    fn the_index_finds_what_a_linear_scan_finds() {
        let mesh = shapes::icosphere(3);
        let index = FaceIndex::new(&mesh);
        for i in 0..200 {
            let t = f64::from(i);
            let p = [
                1.7 * (0.37 * t).sin(),
                1.3 * (0.71 * t).cos(),
                (0.13 * t).sin() * 0.5,
            ];
            let (face, distance) = index.closest(p).unwrap();
            let brute = (0..mesh.faces.len())
                .map(|f| {
                    let q = closest_point_on_triangle(p, mesh.triangle(f));
                    dot(sub(p, q), sub(p, q)).sqrt()
                })
                .fold(f64::INFINITY, f64::min);
            assert!((distance - brute).abs() < 1e-12, "{i}");
            let q = closest_point_on_triangle(p, mesh.triangle(face as usize));
            assert!((dot(sub(p, q), sub(p, q)).sqrt() - brute).abs() < 1e-12);
        }
    }

    #[test]
    fn crossings_tell_inside_from_outside() {
        let mesh = shapes::icosphere(3);
        let index = FaceIndex::new(&mesh);
        let d = [0.3713, 0.1927, 0.9083];
        assert_eq!(index.crossings([0.1, 0.05, 0.0], d, |_| true) % 2, 1);
        assert_eq!(index.crossings([1.5, 0.05, 0.0], d, |_| true) % 2, 0);
        assert_eq!(index.crossings([0.1, 0.05, 0.0], d, |_| false), 0);
    }

    #[test]
    fn segments_are_blocked_exactly_when_they_cross_the_surface() {
        let mesh = shapes::icosphere(3);
        let index = FaceIndex::new(&mesh);
        // Both ends inside: a chord of the ball stays inside.
        let inside = index.segment_blocked([-0.9, 0.0, 0.05], [0.0, 0.9, -0.1], usize::MAX);
        assert_eq!(inside, Some(false));
        // One end outside, or both outside across the ball: it crosses.
        let leaving = index.segment_blocked([0.0, 0.0, 0.0], [0.0, 1.5, 0.1], usize::MAX);
        assert_eq!(leaving, Some(true));
        let across = index.segment_blocked([-1.5, 0.02, 0.0], [1.5, 0.03, 0.0], usize::MAX);
        assert_eq!(across, Some(true));
        // Both outside, the segment short of the ball (its ray would hit it): not blocked.
        let short = index.segment_blocked([-3.0, 0.0, 0.0], [-2.0, 0.0, 0.0], usize::MAX);
        assert_eq!(short, Some(false));
        // Out of tests before the answer was certain.
        assert_eq!(index.segment_blocked([0.0; 3], [0.0, 1.5, 0.1], 0), None);
    }

    #[test]
    fn any_hit_is_a_linear_scan_for_a_hit_in_range() {
        // A torus shadows itself: rays from its faces' centroids, excluding the face, over
        // open and bounded ranges, along directions that meet it at every angle.
        let mesh = shapes::icosphere(2);
        let mut torus = mesh.clone();
        for p in &mut torus.positions {
            *p = [
                p[0] * 2.0 + 3.0 * (p[1] * 5.0).sin(),
                p[1],
                p[2] + 0.5 * p[0] * p[0],
            ];
        }
        for mesh in [mesh, torus] {
            let index = FaceIndex::new(&mesh);
            let mut hits = 0;
            for f in 0..mesh.faces.len() {
                let origin = crate::mesh::triangle_centroid(mesh.triangle(f));
                let k = f as f64;
                let direction = [(0.7 * k).sin(), (1.3 * k).cos(), (0.29 * k).sin() - 0.2];
                for range in [(1e-9, f64::INFINITY), (0.0, 0.3), (0.5, 2.0)] {
                    let accept = |g: u32| g as usize != f && g % 7 != 3;
                    let scanned = (0..mesh.faces.len() as u32).any(|g| {
                        accept(g)
                            && ray_triangle(origin, direction, mesh.triangle(g as usize))
                                .is_some_and(|t| t > range.0 && t < range.1)
                    });
                    assert_eq!(
                        index.any_hit(origin, direction, range, accept),
                        scanned,
                        "{f}"
                    );
                    let nearest =
                        index.first_hit(origin, direction, range, usize::MAX, |g, _| accept(g));
                    assert_eq!(nearest.is_some(), scanned, "{f}");
                    hits += usize::from(scanned);
                }
            }
            // Both answers occur.
            assert!(hits > 0 && hits < 3 * mesh.faces.len(), "{hits}");
        }
    }

    #[test]
    fn rays_hit_the_nearest_accepted_face() {
        let mesh = shapes::icosphere(3);
        let index = FaceIndex::new(&mesh);
        // From the centre along +x: the sphere at distance ≈ 1.
        let (_, t) = index
            .first_hit(
                [0.0; 3],
                [1.0, 0.0, 0.0],
                (0.0, f64::INFINITY),
                usize::MAX,
                |_, _| true,
            )
            .unwrap();
        assert!((t - 1.0).abs() < 0.01, "{t}");
        // From outside, through the whole sphere: the nearer side first.
        let (near_face, t) = index
            .first_hit(
                [-3.0, 0.01, 0.02],
                [1.0, 0.0, 0.0],
                (0.0, f64::INFINITY),
                usize::MAX,
                |_, _| true,
            )
            .unwrap();
        assert!((t - 2.0).abs() < 0.01, "{t}");
        let (_, t_far) = index
            .first_hit(
                [-3.0, 0.01, 0.02],
                [1.0, 0.0, 0.0],
                (0.0, f64::INFINITY),
                usize::MAX,
                |f, _| f != near_face,
            )
            .unwrap();
        assert!((t_far - 4.0).abs() < 0.01, "{t_far}");
        assert!(
            index
                .first_hit(
                    [0.0, 5.0, 0.0],
                    [1.0, 0.0, 0.0],
                    (0.0, f64::INFINITY),
                    usize::MAX,
                    |_, _| true
                )
                .is_none()
        );
        // A budget too small to be sure of the nearest hit gives none; one that suffices, the hit.
        let ray = |budget| {
            index.first_hit(
                [0.0; 3],
                [1.0, 0.0, 0.0],
                (0.0, f64::INFINITY),
                budget,
                |_, _| true,
            )
        };
        assert!(ray(0).is_none());
        assert_eq!(ray(1024), ray(usize::MAX));
    }
}
