//! Lines of sight between the regions of an over-segmentation: how far two regions together
//! stop being one convex part.
//!
//! A part is (nearly) convex when the segment between two of its surface points stays inside
//! the solid (weak convexity, as in the lines-of-sight decompositions); two parts joined at a
//! concave waist see little of each other. Each region gets a fixed number of sample points,
//! placed by its area just inside its faces, and each pair of samples from different regions
//! is tested once against the whole mesh: the pair is blocked when its segment crosses a face.
//! A pair weighs the product of its samples' areas, so the blocked share between two unions of
//! regions is the sum of their regions' entries — updatable as regions merge.

use morphoseg_mesh::Mesh;
#[cfg(doc)]
use morphoseg_mesh::geometry::FaceAreas;
use morphoseg_mesh::geometry::{ClusteredProxy, signed_volume};
use morphoseg_mesh::locality::spatial_order;
use morphoseg_mesh::mesh::{add, cross, normalize, scale, sub, triangle_centroid};
use morphoseg_mesh::spatial::FaceIndex;
use rayon::prelude::*;

/// The most faces one segment test may try before it gives up (the pair then counts for
/// neither side): a fan of long slivers would otherwise cost a pass over the mesh per pair.
const MAX_TESTS: usize = 4_096;

/// The most regions the dense region-by-region tables are kept for; beyond it the cue is off.
pub const MAX_REGIONS: usize = 1_024;

/// The most sample points in all: fewer per region when there are many regions, so the pair
/// tests (half the square of this) stay bounded.
pub const MAX_SAMPLES: usize = 1_024;

/// Meshes with more faces are tested against a vertex-clustered proxy of about this many
/// (as the thickness stage does): the hierarchy over a million faces would cost more than
/// every test together, and a part's convexity is a coarse property.
pub const PROXY_FACES: usize = 20_000;

/// Blocked and total pair weights between every two regions of an over-segmentation.
#[derive(Clone, Debug, PartialEq)]
pub struct Sight {
    regions: usize,
    /// regions × regions: the weight of the blocked sample pairs between two regions.
    blocked: Vec<f64>,
    /// regions × regions: the weight of all the tested pairs between them.
    tested: Vec<f64>,
}

/// What the lines of sight are tested against: a mesh of at most [`PROXY_FACES`] faces itself,
/// a larger one's vertex-clustered proxy. It does not depend on the regions, so it can be made
/// while they are being cut.
#[derive(Clone, Debug, PartialEq)]
pub enum SightSurface<'a> {
    /// The mesh itself.
    Mesh(&'a Mesh),
    /// The proxy of a mesh of `faces` faces; each proxy face lies in the region of the face it
    /// was made from (a region the proxy loses has no samples, and no cue).
    Proxy {
        /// The mesh's face count.
        faces: usize,
        /// Its proxy.
        proxy: ClusteredProxy,
    },
}

impl<'a> SightSurface<'a> {
    /// The surface for `mesh`, whose surface area as [`FaceAreas`] sums it is `area` (it
    /// sizes a proxy's grid).
    #[must_use]
    pub fn new(mesh: &'a Mesh, area: f64) -> Self {
        if mesh.faces.len() > PROXY_FACES {
            Self::Proxy {
                faces: mesh.faces.len(),
                proxy: ClusteredProxy::of_area(mesh, PROXY_FACES, area),
            }
        } else {
            Self::Mesh(mesh)
        }
    }

    /// The face count of the mesh it stands for.
    fn mesh_faces(&self) -> usize {
        match self {
            Self::Mesh(mesh) => mesh.faces.len(),
            Self::Proxy { faces, .. } => *faces,
        }
    }
}

impl Sight {
    /// The lines of sight between the `regions` regions that `labels` (one per face of the
    /// mesh `surface` stands for) give, with `samples` points per region (at most
    /// [`MAX_SAMPLES`] in all), tested on `surface`; `None` when there are more than
    /// [`MAX_REGIONS`] regions or nothing to sample.
    #[must_use]
    pub fn new(
        surface: &SightSurface<'_>,
        labels: &[u32],
        regions: usize,
        samples: usize,
    ) -> Option<Self> {
        if regions > MAX_REGIONS || samples == 0 || labels.len() != surface.mesh_faces() {
            return None;
        }
        let samples = samples.min((MAX_SAMPLES / regions.max(1)).max(1));
        match surface {
            SightSurface::Mesh(mesh) => Self::tested_on(mesh, labels, regions, samples),
            SightSurface::Proxy { proxy, .. } => {
                let labels: Vec<u32> = proxy.origin.iter().map(|&f| labels[f as usize]).collect();
                Self::tested_on(&proxy.mesh, &labels, regions, samples)
            }
        }
    }

    fn tested_on(mesh: &Mesh, labels: &[u32], regions: usize, samples: usize) -> Option<Self> {
        let points = sample_points(mesh, labels, regions, samples);
        if points.is_empty() {
            return None;
        }
        let index = FaceIndex::new(mesh);
        // One row per sample: which later samples of other regions it cannot see (in order,
        // so the sums below are the same at any thread count).
        let rows: Vec<Vec<(u32, Option<bool>)>> = (0..points.len())
            .into_par_iter()
            .map(|i| {
                let (p, r, _) = points[i];
                points[i + 1..]
                    .iter()
                    .enumerate()
                    .filter(|(_, (_, s, _))| *s != r)
                    .map(|(j, &(q, _, _))| {
                        ((i + 1 + j) as u32, index.segment_blocked(p, q, MAX_TESTS))
                    })
                    .collect()
            })
            .collect();
        let mut sight = Self {
            regions,
            blocked: vec![0.0; regions * regions],
            tested: vec![0.0; regions * regions],
        };
        for (i, row) in rows.iter().enumerate() {
            let (_, r, wr) = points[i];
            for &(j, blocked) in row {
                let (_, s, ws) = points[j as usize];
                let Some(blocked) = blocked else { continue };
                let weight = wr * ws;
                for cell in [
                    r as usize * regions + s as usize,
                    s as usize * regions + r as usize,
                ] {
                    sight.tested[cell] += weight;
                    if blocked {
                        sight.blocked[cell] += weight;
                    }
                }
            }
        }
        Some(sight)
    }

    /// The regions the tables are for.
    #[must_use]
    pub fn regions(&self) -> usize {
        self.regions
    }

    /// The blocked share of the tested pairs between regions `r` and `s` (0 when none was
    /// tested).
    #[must_use]
    pub fn blocked_share(&self, r: u32, s: u32) -> f64 {
        let cell = r as usize * self.regions + s as usize;
        if self.tested[cell] > 0.0 {
            self.blocked[cell] / self.tested[cell]
        } else {
            0.0
        }
    }

    /// Region `s` folded into region `r`: its pairs with every region become `r`'s.
    pub fn fold(&mut self, r: u32, s: u32) {
        let (r, s, n) = (r as usize, s as usize, self.regions);
        for table in [&mut self.blocked, &mut self.tested] {
            for x in 0..n {
                let moved = table[s * n + x];
                table[r * n + x] += moved;
                table[s * n + x] = 0.0;
            }
            for x in 0..n {
                let moved = table[x * n + s];
                table[x * n + r] += moved;
                table[x * n + s] = 0.0;
            }
            // Pairs inside the union are no longer between two regions.
            table[r * n + r] = 0.0;
        }
    }
}

/// `samples` points per region, each at the face its area quantile falls on, moved inwards
/// from the face's centroid by a ten-thousandth of the mesh's diagonal; with its region and
/// the area it stands for. Faces are walked along a Morton curve through their centroids, not
/// in file order: the samples spread over the region, and a mesh with its faces or vertices
/// listed in another order gets the same samples (on a large mesh's proxy, up to the rounding
/// of the proxy's cluster positions, which are summed in vertex order).
fn sample_points(
    mesh: &Mesh,
    labels: &[u32],
    regions: usize,
    samples: usize,
) -> Vec<([f64; 3], u32, f64)> {
    let inwards = if signed_volume(mesh) < 0.0 { 1.0 } else { -1.0 } * 1e-4 * mesh.diagonal();
    let centroids: Vec<[f64; 3]> = (0..mesh.faces.len())
        .map(|f| triangle_centroid(mesh.triangle(f)))
        .collect();
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); regions];
    for f in spatial_order(&centroids) {
        if let Some(faces) = faces_of.get_mut(labels[f as usize] as usize) {
            faces.push(f);
        }
    }
    let mut points = Vec::with_capacity(regions * samples);
    for (region, faces) in faces_of.iter().enumerate() {
        let mut cumulative = Vec::with_capacity(faces.len());
        let mut total = 0.0;
        for &f in faces {
            total += mesh.face_area(f as usize);
            cumulative.push(total);
        }
        if total <= 0.0 || !total.is_finite() {
            continue;
        }
        for i in 0..samples {
            let quantile = (i as f64 + 0.5) / samples as f64 * total;
            let at = cumulative
                .partition_point(|&c| c < quantile)
                .min(faces.len() - 1);
            let face = faces[at] as usize;
            let t = mesh.triangle(face);
            let normal = normalize(cross(sub(t[1], t[0]), sub(t[2], t[0])));
            let point = add(centroids[face], scale(normal, inwards));
            points.push((point, region as u32, total / samples as f64));
        }
    }
    points
}
