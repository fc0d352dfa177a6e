//! The geometry kernel the stages share, each rule in one place: the key that welds vertices at
//! bit-identical positions, signed volumes (whole and per component), the fold between two
//! adjacent faces and the fold past which an edge is a sharp crease, and the vertex-clustered
//! proxy that large meshes are probed through.
//!
//! Vector arithmetic on `[f64; 3]` is in [`crate::mesh`] (`sub`, `cross`, `dot`, …), the
//! bounding-box diagonal is [`Mesh::diagonal`], face components are
//! [`crate::topology::EdgeTable::face_components`], small linear solves use nalgebra.

use rayon::prelude::*;
use rustc_hash::FxHashMap;

use crate::Mesh;
use crate::mesh::{cross, dot, normalize, sub};

/// The key two vertices share exactly when their positions are bit-identical, with `-0.0` and
/// `+0.0` alike: what "the same position" means for STL loading and the exact weld.
#[must_use]
pub fn weld_key(p: [f64; 3]) -> [u64; 3] {
    p.map(|c| (c + 0.0).to_bits())
}

/// The fold `1 − cos θ` past which an edge is a sharp crease: θ = 30° (the graph's sharp-crease
/// term, the part merge's crease cue).
pub const SHARP_FOLD: f64 = 1.0 - 0.866_025_403_784_438_6;

/// The fold between adjacent faces `f` and `g`: `1 − cos θ` for the angle θ between their
/// normals (0 flat, 1 at a right angle), positive where they form a valley (the centroid of `g`
/// lies above the plane of `f`, along its normal), negative at a ridge, 0 when degenerate.
#[must_use]
pub fn dihedral_fold(mesh: &Mesh, f: u32, g: u32) -> f64 {
    let normal = |face: u32| {
        let t = mesh.triangle(face as usize);
        normalize(cross(sub(t[1], t[0]), sub(t[2], t[0])))
    };
    let centroid = |face: u32| {
        let t = mesh.triangle(face as usize);
        std::array::from_fn::<f64, 3, _>(|i| (t[0][i] + t[1][i] + t[2][i]) / 3.0)
    };
    let (nf, ng) = (normal(f), normal(g));
    let fold = (1.0 - dot(nf, ng)).max(0.0);
    if dot(sub(centroid(g), centroid(f)), nf) > 0.0 {
        fold
    } else {
        -fold
    }
}

/// The signed volume the faces enclose (positive when they face outwards; a closed surface's
/// volume), by the divergence theorem about the first vertex, which keeps the sums well
/// conditioned far from the origin. The faces' shares are computed in parallel (the pass is
/// bound by reading the corners) and summed in face order: the same at any thread count.
#[must_use]
pub fn signed_volume(mesh: &Mesh) -> f64 {
    let origin = volume_origin(mesh);
    let shares: Vec<f64> = (0..mesh.faces.len())
        .into_par_iter()
        .with_min_len(1 << 12)
        .map(|f| tetrahedron_volume(mesh, f, origin))
        .collect();
    shares.iter().sum()
}

/// Each face's area, with their sum and the signed volume the faces enclose.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaceAreas {
    /// #F: each face's area.
    pub per_face: Vec<f64>,
    /// The surface area, summed as [`component_areas_and_volumes`] sums one component's.
    pub total: f64,
    /// The signed volume (as [`signed_volume`], up to rounding).
    pub volume: f64,
}

impl FaceAreas {
    /// The areas and volume of `mesh`, in one parallel pass over chunks of a fixed length
    /// summed in order: the same at any thread count.
    #[must_use]
    pub fn new(mesh: &Mesh) -> Self {
        let origin = volume_origin(mesh);
        let mut per_face = vec![0.0; mesh.faces.len()];
        let sums: Vec<[f64; 2]> = per_face
            .par_chunks_mut(SUM_CHUNK)
            .enumerate()
            .map(|(chunk, areas)| {
                let mut sum = [0.0; 2];
                for (f, area) in (chunk * SUM_CHUNK..).zip(areas) {
                    *area = mesh.face_area(f);
                    sum[0] += *area;
                    sum[1] += tetrahedron_volume(mesh, f, origin);
                }
                sum
            })
            .collect();
        let (mut total, mut volume) = (0.0, 0.0);
        for [area, v] in sums {
            total += area;
            volume += v;
        }
        Self {
            per_face,
            total,
            volume,
        }
    }
}

/// The signed volume of each component: `labels` gives each face's component (of `count`).
#[must_use]
pub fn component_volumes(mesh: &Mesh, labels: &[u32], count: usize) -> Vec<f64> {
    let origin = volume_origin(mesh);
    let per_face = (0..labels.len()).map(|f| tetrahedron_volume(mesh, f, origin));
    sum_by_component(labels, per_face, count)
}

/// Faces per chunk of [`component_areas_and_volumes`]'s partial sums (at least): fixed, so the
/// sums do not depend on the thread count.
const SUM_CHUNK: usize = 1 << 14;

/// The area and signed volume of each component, and the smallest face area.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentSums {
    /// Each component's area.
    pub areas: Vec<f64>,
    /// Each component's signed volume (as [`component_volumes`]).
    pub volumes: Vec<f64>,
    /// The smallest area of a face (infinite without faces; a NaN area, which finite
    /// positions cannot give, would be passed over).
    pub smallest_face: f64,
}

/// Each component's area and signed volume, `label(f)` giving face `f`'s component (of
/// `count`), and the smallest face area: one parallel pass over the faces that stores nothing
/// per face. Chunks of a fixed length are summed in face order, then the chunks in order: the
/// same at any thread count.
#[must_use]
pub fn component_areas_and_volumes(
    mesh: &Mesh,
    label: impl Fn(usize) -> u32 + Sync,
    count: usize,
) -> ComponentSums {
    let origin = volume_origin(mesh);
    // At least 16 faces per component in a chunk: the partial sums take no more memory than
    // the faces they sum.
    let chunk = SUM_CHUNK.max(16 * count);
    let partials: Vec<(Vec<[f64; 2]>, f64)> = (0..mesh.faces.len().div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let mut sums = vec![[0.0; 2]; count];
            let mut smallest = f64::INFINITY;
            for f in c * chunk..((c + 1) * chunk).min(mesh.faces.len()) {
                let area = mesh.face_area(f);
                smallest = smallest.min(area);
                let sum = &mut sums[label(f) as usize];
                sum[0] += area;
                sum[1] += tetrahedron_volume(mesh, f, origin);
            }
            (sums, smallest)
        })
        .collect();
    let mut totals = ComponentSums {
        areas: vec![0.0; count],
        volumes: vec![0.0; count],
        smallest_face: f64::INFINITY,
    };
    for (sums, smallest) in partials {
        totals.smallest_face = totals.smallest_face.min(smallest);
        for (c, [area, volume]) in sums.into_iter().enumerate() {
            totals.areas[c] += area;
            totals.volumes[c] += volume;
        }
    }
    totals
}

/// Per-face values summed by component (`labels`, of `count`) in face order, so the sums do
/// not depend on the thread count.
#[must_use]
pub fn sum_by_component(
    labels: &[u32],
    values: impl IntoIterator<Item = f64>,
    count: usize,
) -> Vec<f64> {
    let mut sums = vec![0.0; count];
    for (&label, value) in labels.iter().zip(values) {
        sums[label as usize] += value;
    }
    sums
}

/// The point volumes are taken about: the first vertex, which keeps the sums well conditioned
/// far from the origin.
fn volume_origin(mesh: &Mesh) -> [f64; 3] {
    mesh.positions.first().copied().unwrap_or([0.0; 3])
}

/// The signed volume of the tetrahedron of face `f` and `origin`.
fn tetrahedron_volume(mesh: &Mesh, f: usize, origin: [f64; 3]) -> f64 {
    let [a, b, c] = mesh.triangle(f).map(|p| sub(p, origin));
    dot(a, cross(b, c)) / 6.0
}

/// A coarse stand-in for a large mesh: vertices clustered on a uniform grid, each cluster at
/// its vertices' mean, faces kept when their three corners fall in three clusters (Rossignac
/// and Borrel's vertex clustering). Windings are kept, so the proxy faces the same way as the
/// mesh. Shared by the stages that cast rays at large meshes (thickness, lines of sight).
#[derive(Clone, Debug, PartialEq)]
pub struct ClusteredProxy {
    /// The proxy (clusters that lost every face stay as unreferenced vertices: harmless for
    /// rays).
    pub mesh: Mesh,
    /// The grid's cell size: how far the proxy may stray from the mesh.
    pub cell: f64,
    /// Per proxy face, the mesh face it was made from.
    pub origin: Vec<u32>,
}

impl ClusteredProxy {
    /// A proxy of about `faces` faces.
    #[must_use]
    pub fn new(mesh: &Mesh, faces: usize) -> Self {
        let area = component_areas_and_volumes(mesh, |_| 0, 1).areas[0];
        Self::of_area(mesh, faces, area)
    }

    /// A proxy of about `faces` faces of `mesh`, whose surface area (the sum of its face
    /// areas, which sizes the grid) the caller already has.
    #[must_use]
    pub fn of_area(mesh: &Mesh, faces: usize, area: f64) -> Self {
        // A closed surface meets about 1.5 · area / h² cells of a grid of cell h (the mean of
        // |nx| + |ny| + |nz| over directions), and has twice as many faces as vertices.
        let cell = (3.0 * area / faces.max(1) as f64)
            .sqrt()
            .max(f64::MIN_POSITIVE);
        // Clusters numbered in vertex order: deterministic whatever the hash order.
        let mut clusters: FxHashMap<[i64; 3], u32> =
            FxHashMap::with_capacity_and_hasher(faces, rustc_hash::FxBuildHasher);
        let mut sums: Vec<[f64; 4]> = Vec::with_capacity(faces);
        let cluster: Vec<u32> = mesh
            .positions
            .iter()
            .map(|p| {
                let key = p.map(|x| (x / cell).floor() as i64);
                let next = sums.len() as u32;
                let c = *clusters.entry(key).or_insert(next);
                if c == next {
                    sums.push([0.0; 4]);
                }
                let s = &mut sums[c as usize];
                for i in 0..3 {
                    s[i] += p[i];
                }
                s[3] += 1.0;
                c
            })
            .collect();
        let positions = sums
            .iter()
            .map(|s| [s[0] / s[3], s[1] / s[3], s[2] / s[3]])
            .collect();
        let (faces, origin) = mesh
            .faces
            .iter()
            .enumerate()
            .map(|(f, t)| (t.map(|v| cluster[v as usize]), f as u32))
            .filter(|([a, b, c], _)| a != b && b != c && a != c)
            .unzip();
        Self {
            mesh: Mesh { positions, faces },
            cell,
            origin,
        }
    }
}
