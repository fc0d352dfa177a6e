//! Fragments of a mesh, the queries that fragment retrieval is measured with: three kinds, each
//! drawn from a seed, so the same mesh and seed give the same fragment on every machine.
//!
//! - [`FragmentKind::RegionSet`]: the largest regions of the object's own segmentation,
//!   covering 30–70 % of its area (a broken-off group of parts);
//! - [`FragmentKind::PlanarBreak`]: the faces on one side of a random plane, as many as make
//!   a share of the area drawn from 30–70 % (a clean break; faces are kept whole, by their
//!   centroid, so on a coarse mesh the last one may take it past 70 %; the cut is left open);
//! - [`FragmentKind::PartialScan`]: the faces seen from one random direction (a scan from one
//!   side: facing the viewer and not hidden behind another face, by ray casts on
//!   [`morphoseg_mesh::spatial`]), about half of a convex surface.

use morphoseg_mesh::Mesh;
use morphoseg_mesh::mesh::{cross, dot, normalize, sub, triangle_centroid};
use morphoseg_mesh::spatial::FaceIndex;
use rayon::prelude::*;

/// The share of the area a region set or planar break is drawn within.
pub const AREA_SHARE: std::ops::RangeInclusive<f64> = 0.3..=0.7;

/// How a fragment is cut from its object.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FragmentKind {
    /// The largest regions of the object's segmentation.
    RegionSet,
    /// One side of a plane.
    PlanarBreak,
    /// What one direction sees.
    PartialScan,
}

impl FragmentKind {
    /// Every kind, in report order.
    pub const ALL: [Self; 3] = [Self::RegionSet, Self::PlanarBreak, Self::PartialScan];

    /// Its name in reports.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::RegionSet => "region set",
            Self::PlanarBreak => "planar break",
            Self::PartialScan => "partial scan",
        }
    }
}

/// A fragment: the source's faces it keeps, ascending, and their share of its area.
#[derive(Clone, Debug, PartialEq)]
pub struct Fragment {
    /// Indices of the source's faces, ascending.
    pub faces: Vec<u32>,
    /// Their area over the source's.
    pub area_share: f64,
}

impl Fragment {
    /// The fragment as a mesh of its own: the kept faces in order, their vertices in order of
    /// first use.
    #[must_use]
    pub fn mesh(&self, source: &Mesh) -> Mesh {
        let mut index = vec![u32::MAX; source.positions.len()];
        let mut part = Mesh::default();
        for &f in &self.faces {
            let face = source.faces[f as usize].map(|v| {
                if index[v as usize] == u32::MAX {
                    index[v as usize] = part.positions.len() as u32;
                    part.positions.push(source.positions[v as usize]);
                }
                index[v as usize]
            });
            part.faces.push(face);
        }
        part
    }
}

/// The fragment of `kind` cut from `mesh` (valid, with faces) with `seed`; `labels` (one per
/// face) is the segmentation a region set is made of, a label of the face count or more
/// meaning no region (`u32::MAX` for a face the pipeline dropped). `None` when no fragment of
/// that kind exists: a region set of a segmentation whose regions cannot cover 30–70 % of the
/// area, a mesh without area, a scan that sees nothing.
#[must_use]
pub fn cut(kind: FragmentKind, mesh: &Mesh, labels: &[u32], seed: u64) -> Option<Fragment> {
    let mut random = SplitMix(seed ^ kind as u64);
    match kind {
        FragmentKind::RegionSet => region_set(mesh, labels, &mut random),
        FragmentKind::PlanarBreak => planar_break(mesh, &mut random),
        FragmentKind::PartialScan => partial_scan(mesh, &mut random),
    }
}

/// Each face's area and their sum; `None` for a mesh without area.
fn areas(mesh: &Mesh) -> Option<(Vec<f64>, f64)> {
    let areas: Vec<f64> = (0..mesh.faces.len()).map(|f| mesh.face_area(f)).collect();
    let total: f64 = areas.iter().sum();
    (total > 0.0).then_some((areas, total))
}

/// Regions by decreasing area (ties to the lower label) while they stay under a target drawn
/// from [`AREA_SHARE`], skipping a region that would take the set past its top.
fn region_set(mesh: &Mesh, labels: &[u32], random: &mut SplitMix) -> Option<Fragment> {
    if labels.len() != mesh.faces.len() {
        return None;
    }
    let (face_areas, total) = areas(mesh)?;
    // A segmentation has at most one region per face: larger labels are no region.
    let region_of = |label: u32| (label as usize) < labels.len();
    let regions = labels
        .iter()
        .filter(|&&l| region_of(l))
        .max()
        .map_or(0, |&m| m as usize + 1);
    let mut region_area = vec![0.0; regions];
    for (&label, &area) in labels.iter().zip(&face_areas) {
        if region_of(label) {
            region_area[label as usize] += area;
        }
    }
    let mut order: Vec<usize> = (0..regions).filter(|&r| region_area[r] > 0.0).collect();
    order.sort_by(|&a, &b| region_area[b].total_cmp(&region_area[a]).then(a.cmp(&b)));
    let target = random.within(AREA_SHARE);
    let mut chosen = vec![false; regions];
    let mut covered = 0.0;
    for r in order {
        if covered >= target {
            break;
        }
        if covered + region_area[r] / total <= *AREA_SHARE.end() {
            chosen[r] = true;
            covered += region_area[r] / total;
        }
    }
    if !AREA_SHARE.contains(&covered) {
        return None;
    }
    let faces = (0..mesh.faces.len() as u32)
        .filter(|&f| region_of(labels[f as usize]) && chosen[labels[f as usize] as usize])
        .collect();
    Some(Fragment {
        faces,
        area_share: covered,
    })
}

/// The faces whose centroids lie below a plane of random normal, placed so that they make a
/// share of the area drawn from [`AREA_SHARE`].
fn planar_break(mesh: &Mesh, random: &mut SplitMix) -> Option<Fragment> {
    let (face_areas, total) = areas(mesh)?;
    let normal = random.direction();
    let height: Vec<f64> = (0..mesh.faces.len())
        .map(|f| dot(normal, triangle_centroid(mesh.triangle(f))))
        .collect();
    let mut order: Vec<u32> = (0..mesh.faces.len() as u32).collect();
    order.sort_by(|&a, &b| {
        height[a as usize]
            .total_cmp(&height[b as usize])
            .then(a.cmp(&b))
    });
    let target = random.within(AREA_SHARE);
    let mut covered = 0.0;
    let mut faces = Vec::new();
    for f in order {
        if covered >= target {
            break;
        }
        covered += face_areas[f as usize] / total;
        faces.push(f);
    }
    faces.sort_unstable();
    Some(Fragment {
        faces,
        area_share: covered,
    })
}

/// The faces that face a random direction and whose centroid sees out along it past every
/// other face.
fn partial_scan(mesh: &Mesh, random: &mut SplitMix) -> Option<Fragment> {
    Scanner::new(mesh)?.towards(random.direction())
}

/// A mesh made ready to be scanned from many directions: its face index and face areas,
/// built once.
pub struct Scanner<'a> {
    mesh: &'a Mesh,
    index: FaceIndex,
    face_areas: Vec<f64>,
    total: f64,
    /// Rays start at the centroid: a hit closer than this is the face's own edge or a
    /// neighbour met at a grazing angle, not an occluder.
    near: f64,
    /// Whether the mesh is closed and wound inwards (its signed volume negative; an open
    /// mesh's volume has no sign to trust).
    inwards: bool,
}

impl<'a> Scanner<'a> {
    /// `mesh` (valid, with faces) ready to scan; `None` for a mesh without area.
    #[must_use]
    pub fn new(mesh: &'a Mesh) -> Option<Self> {
        let (face_areas, total) = areas(mesh)?;
        Some(Self {
            mesh,
            index: FaceIndex::new(mesh),
            face_areas,
            total,
            near: 1e-7 * mesh.diagonal(),
            inwards: closed(mesh) && morphoseg_mesh::geometry::signed_volume(mesh) < 0.0,
        })
    }

    /// The faces that face `towards` (a unit vector) and whose centroid sees out along it
    /// past every other face; `None` when none does. A closed mesh wound inwards (its signed
    /// volume negative) faces the other way round, so it shows the faces it would wound
    /// outwards; an open one is taken as wound (one component of several wound inwards
    /// shows nothing).
    #[must_use]
    pub fn towards(&self, towards: [f64; 3]) -> Option<Fragment> {
        let mesh = self.mesh;
        let outwards = if self.inwards {
            [-towards[0], -towards[1], -towards[2]]
        } else {
            towards
        };
        let seen: Vec<bool> = (0..mesh.faces.len())
            .into_par_iter()
            .with_min_len(256)
            .map(|f| {
                let [a, b, c] = mesh.triangle(f);
                let normal = normalize(cross(sub(b, a), sub(c, a)));
                // Only faces turned to the viewer can be seen: the ray casts, the cost, are
                // for them alone.
                if dot(normal, outwards) <= 0.0 {
                    return false;
                }
                !self.index.any_hit(
                    triangle_centroid([a, b, c]),
                    towards,
                    (self.near, f64::INFINITY),
                    |g| g as usize != f,
                )
            })
            .collect();
        let faces: Vec<u32> = (0..mesh.faces.len() as u32)
            .filter(|&f| seen[f as usize])
            .collect();
        if faces.is_empty() {
            return None;
        }
        let kept: f64 = faces.iter().map(|&f| self.face_areas[f as usize]).sum();
        Some(Fragment {
            faces,
            area_share: kept / self.total,
        })
    }
}

/// Whether every edge of `mesh` has two faces or more (no boundary).
fn closed(mesh: &Mesh) -> bool {
    let edges = morphoseg_mesh::topology::EdgeTable::new(mesh);
    (0..edges.len()).all(|e| edges.sides(e).len() > 1)
}

/// `count` directions spread evenly over the unit sphere (a Fibonacci lattice).
#[must_use]
pub fn spread_directions(count: usize) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / count as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let angle = golden * i as f64;
            [r * angle.cos(), r * angle.sin(), z]
        })
        .collect()
}

/// SplitMix64 (Steele, Lea and Flood 2014): a tiny seeded generator whose stream is fixed by
/// its definition, so fragments do not change with a library's version.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn within(&mut self, range: std::ops::RangeInclusive<f64>) -> f64 {
        range.start() + (range.end() - range.start()) * self.uniform()
    }

    /// Uniform on the unit sphere (Archimedes: z uniform in [−1, 1], the angle around it too).
    fn direction(&mut self) -> [f64; 3] {
        let z = 2.0 * self.uniform() - 1.0;
        let angle = std::f64::consts::TAU * self.uniform();
        let r = (1.0 - z * z).max(0.0).sqrt();
        [r * angle.cos(), r * angle.sin(), z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere: `n` rings of `2n` quads, split in two.
    fn sphere(n: usize) -> Mesh {
        let mut mesh = Mesh::default();
        for i in 0..=n {
            let theta = std::f64::consts::PI * i as f64 / n as f64;
            for j in 0..2 * n {
                let phi = std::f64::consts::PI * j as f64 / n as f64;
                mesh.positions.push([
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ]);
            }
        }
        let at = |i: usize, j: usize| (i * 2 * n + j % (2 * n)) as u32;
        for i in 0..n {
            for j in 0..2 * n {
                let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
                if i > 0 {
                    mesh.faces.push([a, b, d]);
                }
                if i + 1 < n {
                    mesh.faces.push([b, c, d]);
                }
            }
        }
        mesh
    }

    fn share(mesh: &Mesh, faces: &[u32]) -> f64 {
        let (areas, total) = areas(mesh).unwrap();
        faces.iter().map(|&f| areas[f as usize]).sum::<f64>() / total
    }

    #[test]
    fn a_planar_break_keeps_one_side_of_a_plane_and_30_to_70_percent() {
        let mesh = sphere(24);
        for seed in 0..20 {
            let fragment = cut(FragmentKind::PlanarBreak, &mesh, &[], seed).unwrap();
            let kept = share(&mesh, &fragment.faces);
            assert!((fragment.area_share - kept).abs() < 1e-12);
            // Reaching the target takes at most one face more than the top of the range.
            assert!((0.3..0.72).contains(&kept), "seed {seed}: {kept}");
            // Every kept face's centroid lies below every dropped face's along some normal:
            // the plane's, which the same seed draws again.
            let mut random = SplitMix(seed ^ FragmentKind::PlanarBreak as u64);
            let normal = random.direction();
            let height = |f: usize| dot(normal, triangle_centroid(mesh.triangle(f)));
            let top = fragment
                .faces
                .iter()
                .map(|&f| height(f as usize))
                .fold(f64::MIN, f64::max);
            let dropped = (0..mesh.faces.len()).filter(|f| !fragment.faces.contains(&(*f as u32)));
            assert!(dropped.map(height).all(|h| h >= top));
        }
    }

    #[test]
    fn a_scan_of_a_sphere_sees_the_half_facing_it() {
        let mesh = sphere(24);
        for seed in 0..5 {
            let fragment = cut(FragmentKind::PartialScan, &mesh, &[], seed).unwrap();
            assert!(
                (0.45..0.55).contains(&fragment.area_share),
                "{}",
                fragment.area_share
            );
        }
    }

    #[test]
    fn spread_directions_are_unit_and_cover_the_sphere() {
        for count in [1, 6, 12, 32] {
            let directions = spread_directions(count);
            assert_eq!(directions.len(), count);
            for d in &directions {
                assert!((dot(*d, *d) - 1.0).abs() < 1e-12, "{d:?}");
            }
            // Their mean is the centre (no side favoured) for more than one.
            if count > 1 {
                let mean = [0, 1, 2].map(|k| directions.iter().map(|d| d[k]).sum::<f64>());
                assert!(
                    dot(mean, mean).sqrt() < 1e-9 * count as f64 + 0.5,
                    "{mean:?}"
                );
            }
        }
        // Every direction of a fine random sample is within 30° of one of 32 (the lattice's
        // largest gap is about 28°; 45° for 12).
        let directions = spread_directions(32);
        let mut random = SplitMix(5);
        for _ in 0..2000 {
            let d = random.direction();
            let nearest = directions.iter().map(|e| dot(d, *e)).fold(-1.0, f64::max);
            assert!(nearest > 30f64.to_radians().cos(), "{d:?}: {nearest}");
        }
    }

    #[test]
    fn a_scan_towards_a_direction_is_the_partial_scan_that_draws_it() {
        let mesh = sphere(16);
        let mut random = SplitMix(4 ^ FragmentKind::PartialScan as u64);
        assert_eq!(
            Scanner::new(&mesh).unwrap().towards(random.direction()),
            cut(FragmentKind::PartialScan, &mesh, &[], 4)
        );
        // Straight up, the upper half: every kept face's centroid is above the equator.
        let up = Scanner::new(&mesh)
            .unwrap()
            .towards([0.0, 0.0, 1.0])
            .unwrap();
        assert!(
            up.faces
                .iter()
                .all(|&f| triangle_centroid(mesh.triangle(f as usize))[2] > 0.0)
        );
        assert!((0.45..0.55).contains(&up.area_share), "{}", up.area_share);
    }

    #[test]
    fn a_closed_mesh_wound_inwards_shows_the_same_faces() {
        // A unit cube wound outwards: from above, its top's two triangles (the sides are
        // edge-on).
        let mut cube = Mesh::default();
        for z in [0.0, 1.0] {
            for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
                cube.positions.push([x, y, z]);
            }
        }
        cube.faces = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        assert!(morphoseg_mesh::geometry::signed_volume(&cube) > 0.0);
        let up = Scanner::new(&cube)
            .unwrap()
            .towards([0.0, 0.0, 1.0])
            .unwrap();
        assert_eq!(up.faces, [2, 3]);
        for face in &mut cube.faces {
            face.swap(1, 2);
        }
        let flipped = Scanner::new(&cube)
            .unwrap()
            .towards([0.0, 0.0, 1.0])
            .unwrap();
        assert_eq!(flipped, up);
    }

    #[test]
    fn a_scan_does_not_see_through_an_occluder() {
        // Two parallel unit squares at z = 0 and z = 1, both facing +z: seen steeply from
        // above, the lower one is hidden behind the upper one.
        let mut mesh = Mesh::default();
        for z in [0.0, 1.0] {
            let base = mesh.positions.len() as u32;
            mesh.positions
                .extend([[0.0, 0.0, z], [1.0, 0.0, z], [1.0, 1.0, z], [0.0, 1.0, z]]);
            mesh.faces
                .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
        }
        let mut steep = 0;
        for seed in 0..200 {
            let mut random = SplitMix(seed ^ FragmentKind::PartialScan as u64);
            let towards = random.direction();
            // Steeply from above, the top square covers the bottom one's centroids.
            if towards[2] > 0.95 {
                steep += 1;
                let fragment = cut(FragmentKind::PartialScan, &mesh, &[], seed).unwrap();
                assert_eq!(fragment.faces, vec![2, 3], "seed {seed}");
            }
        }
        assert!(steep > 0);
    }

    #[test]
    fn an_open_sheet_is_seen_whatever_its_first_vertex() {
        // A 10 × 10 grid facing +z with its middle vertex raised: about its first vertex its
        // "volume" is positive or negative by where that vertex lies, which must not matter.
        let n = 10u32;
        let mut mesh = Mesh::default();
        for j in 0..=n {
            for i in 0..=n {
                let raised = if (i, j) == (5, 5) { 0.5 } else { 0.0 };
                mesh.positions.push([f64::from(i), f64::from(j), raised]);
            }
        }
        let at = |i: u32, j: u32| j * (n + 1) + i;
        for j in 0..n {
            for i in 0..n {
                mesh.faces.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                mesh.faces.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let up = [0.0, 0.0, 1.0];
        let seen = Scanner::new(&mesh).unwrap().towards(up).unwrap();
        assert_eq!(seen.faces.len(), 200);
        // The raised vertex numbered first.
        let middle = at(5, 5);
        mesh.positions.swap(0, middle as usize);
        for face in &mut mesh.faces {
            for v in face {
                if *v == 0 {
                    *v = middle;
                } else if *v == middle {
                    *v = 0;
                }
            }
        }
        let renumbered = Scanner::new(&mesh).unwrap().towards(up).unwrap();
        assert_eq!(renumbered.faces.len(), 200);
    }

    #[test]
    fn a_region_set_takes_the_largest_regions_within_the_range() {
        let mesh = sphere(24);
        // Four bands by height (a sphere's zone has the area of its height): 15 %, 40 %, 25 %
        // and 20 % of the area.
        let labels: Vec<u32> = (0..mesh.faces.len())
            .map(|f| {
                let [a, b, c] = mesh.triangle(f);
                let z = (a[2] + b[2] + c[2]) / 3.0;
                if z < -0.7 {
                    0
                } else if z < 0.1 {
                    1
                } else if z < 0.6 {
                    2
                } else {
                    3
                }
            })
            .collect();
        for seed in 0..10 {
            let fragment = cut(FragmentKind::RegionSet, &mesh, &labels, seed).unwrap();
            assert!(AREA_SHARE.contains(&fragment.area_share));
            let kept: std::collections::BTreeSet<u32> =
                fragment.faces.iter().map(|&f| labels[f as usize]).collect();
            // The largest band, then the next (65 % in all) when the target asks for more
            // than 40 %; a third band would pass 70 %.
            assert!(kept.contains(&1), "{kept:?}");
            assert!(kept.len() == 1 || kept == [1, 2].into(), "{kept:?}");
        }
        // The same regions on the sphere scaled by 10 and by 0.1 give the same set, and a
        // face without a region (the pipeline's u32::MAX) is left out.
        for scale in [10.0, 0.1] {
            let mut scaled = mesh.clone();
            for p in &mut scaled.positions {
                *p = p.map(|c| c * scale);
            }
            assert_eq!(
                cut(FragmentKind::RegionSet, &scaled, &labels, 3).map(|f| f.faces),
                cut(FragmentKind::RegionSet, &mesh, &labels, 3).map(|f| f.faces),
            );
        }
        let mut dropped = labels.clone();
        dropped[0] = u32::MAX;
        let fragment = cut(FragmentKind::RegionSet, &mesh, &dropped, 3).unwrap();
        assert!(!fragment.faces.contains(&0));
        // One region: no set covers 30–70 %.
        assert_eq!(
            cut(
                FragmentKind::RegionSet,
                &mesh,
                &vec![0; mesh.faces.len()],
                1
            ),
            None
        );
    }

    #[test]
    fn fragments_depend_on_the_seed_only() {
        let mesh = sphere(16);
        for kind in [FragmentKind::PlanarBreak, FragmentKind::PartialScan] {
            assert_eq!(cut(kind, &mesh, &[], 7), cut(kind, &mesh, &[], 7));
            assert_ne!(cut(kind, &mesh, &[], 7), cut(kind, &mesh, &[], 8));
        }
        let fragment = cut(FragmentKind::PlanarBreak, &mesh, &[], 3).unwrap();
        let part = fragment.mesh(&mesh);
        assert_eq!(part.faces.len(), fragment.faces.len());
        assert!(part.validate().is_ok());
    }
}
