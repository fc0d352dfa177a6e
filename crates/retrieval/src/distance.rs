//! Distances between quantised descriptors.
//!
//! A part's distance is `Σ |a − b| / 255` over its bytes, the L1 distance between the square
//! roots of two histograms (0 for equal ones, at most 2·√bins). The EGI's takes the best of the
//! four proper flips of the query's axes (each a permutation of the sphere's cells). An object
//! distance weighs the parts; a region-set distance assigns query regions to object regions
//! one to one, at least total area-weighted cost (Kuhn–Munkres), and adds how differently the
//! matched regions share the area.

use std::ops::Range;

use morphoseg_mesh::descriptors::{DescriptorLayout, Part};
use morphoseg_mesh::sphere::SphereCells;
use pathfinding::prelude::{Matrix, kuhn_munkres_min};

use crate::encode::Block;

/// How parts and terms are weighed. The defaults were chosen by cross-validation on the shared
/// labelled subset (see the README's retrieval section).
#[derive(Clone, Debug, PartialEq)]
pub struct Weights {
    /// Per part (in [`Part::ALL`] order) of the object distance, in the object mode.
    pub object: [f32; 6],
    /// Per part of the object distance added to the region-set distance in the regions mode.
    pub partial: [f32; 6],
    /// Per part of the distance between two regions.
    pub region: [f32; 6],
    /// Weight of the symmetric region-set distance in the object mode.
    pub region_set: f32,
    /// Weight of the difference in area shares of matched regions.
    pub area: f32,
    /// Weight of the difference in layout of matched regions: how far apart their centroids
    /// are, each side over its own mean such distance.
    pub layout: f32,
    /// Cost of a query region left without a partner (the object has fewer regions).
    pub unmatched: f32,
    /// How much a query region that touches the query's open boundary (the edge of a
    /// fragment or scan) counts, over its area share: such a region is only part of what it
    /// was, so its histograms and share match its whole less well.
    pub cut: f32,
}

impl Default for Weights {
    fn default() -> Self {
        Self {
            object: [2.0, 1.0, 8.0, 1.0, 8.0, 2.0],
            partial: [1.0, 2.0, 0.5, 1.0, 8.0, 0.0],
            region: [1.0, 1.0, 1.0, 1.0, 2.0, 1.0],
            region_set: 0.25,
            area: 2.0,
            layout: 0.25,
            unmatched: 4.0,
            cut: 1.0,
        }
    }
}

impl Weights {
    /// The default weights of a query compared region by region (a fragment, a scan): the fit
    /// on every model with the index's 12 views, whose five-fold cross-validation found the
    /// source first for 2.4 points more fragments than [`Weights::default`] (paired standard
    /// error 1.2; docs/retrieval.md). Whole objects keep the defaults, which that fit would
    /// have cost 0.012 of DCG.
    #[must_use]
    pub fn fragments() -> Self {
        Self {
            object: [1.0, 1.0, 8.0, 0.5, 8.0, 2.0],
            partial: [1.0, 0.25, 0.5, 0.5, 8.0, 1.0],
            region: [0.5, 1.0, 0.0, 1.0, 1.0, 0.5],
            region_set: 1.0,
            area: 1.0,
            layout: 0.0,
            unmatched: 4.0,
            cut: 0.25,
        }
    }
}

/// Position of the EGI among the parts ([`Part::ALL`] order).
const EGI: usize = 3;

/// The weighted sum of part distances: the object distance, the first pass's ranking, and
/// (the same operations in the same order) its lower bounds in [`crate::bounds`].
pub(crate) fn weigh(parts: &[f32; 6], weights: &[f32; 6]) -> f32 {
    parts.iter().zip(weights).map(|(d, w)| d * w).sum()
}

/// Where each part lies in a layout's bytes, and how the EGI cells move under each flip.
#[derive(Clone, Debug)]
pub struct Geometry {
    ranges: [Range<usize>; 6],
    flips: [Vec<u16>; 4],
    len: usize,
}

impl Geometry {
    /// For descriptors of `layout`.
    #[must_use]
    pub fn new(layout: &DescriptorLayout) -> Self {
        let cells = SphereCells::shared(u32::from(layout.egi_level));
        Self {
            ranges: Part::ALL.map(|p| layout.range(p)),
            flips: cells.flips.clone(),
            len: layout.len(),
        }
    }

    /// Bytes of a descriptor.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// False: every layout has bins.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `bytes` (one descriptor) made ready to be compared against many.
    #[must_use]
    pub fn prepare(&self, bytes: &[u8]) -> Prepared {
        let egi = &bytes[self.ranges[EGI].clone()];
        let flipped = self.flips.clone().map(|flip| {
            let mut moved = vec![0u8; egi.len()];
            for (c, &to) in flip.iter().enumerate() {
                moved[to as usize] = egi[c];
            }
            moved
        });
        Prepared {
            bytes: bytes.to_vec(),
            flipped_egi: flipped,
        }
    }

    /// The distance of each part between a prepared descriptor and a stored one.
    #[must_use]
    pub fn parts(&self, query: &Prepared, stored: &[u8]) -> [f32; 6] {
        std::array::from_fn(|p| {
            let range = self.ranges[p].clone();
            let raw = if p == EGI {
                query
                    .flipped_egi
                    .iter()
                    .map(|q| sad(q, &stored[range.clone()]))
                    .min()
                    .unwrap_or(0)
            } else {
                sad(&query.bytes[range.clone()], &stored[range])
            };
            raw as f32 / 255.0
        })
    }

    /// The weighted distance.
    #[must_use]
    pub fn weighted(&self, weights: &[f32; 6], query: &Prepared, stored: &[u8]) -> f32 {
        weigh(&self.parts(query, stored), weights)
    }
}

impl Geometry {
    /// A descriptor as a vector for a Euclidean (L2) index: each histogram part's bytes over
    /// 255 scaled by the square root of its weight, so the squared L2 distance is the weighted
    /// sum of squared part differences — a stand-in for the weighted sum of absolute
    /// differences [`Geometry::parts`] measures, good enough to find candidates that the exact
    /// distance then ranks. The EGI is left out, as from the file search's lower bound
    /// ([`crate::bounds`]): it is the one part that needs four flips of the query (four
    /// searches), more than half the bytes, and a small share of the distance.
    #[must_use]
    pub fn ranking_vector(&self, bytes: &[u8], weights: &[f32; 6]) -> Vec<f32> {
        let mut vector = Vec::with_capacity(self.ranking_len());
        for (p, (range, w)) in self.ranges.iter().zip(weights).enumerate() {
            if p != EGI {
                let scale = w.max(0.0).sqrt() / 255.0;
                vector.extend(bytes[range.clone()].iter().map(|&b| f32::from(b) * scale));
            }
        }
        vector
    }

    /// The dimensions of a [`Geometry::ranking_vector`]: the bins of every part but the EGI.
    #[must_use]
    pub fn ranking_len(&self) -> usize {
        self.len - self.ranges[EGI].len()
    }
}

/// A descriptor ready to be compared: its bytes and its EGI under each proper flip.
#[derive(Clone, Debug)]
pub struct Prepared {
    bytes: Vec<u8>,
    flipped_egi: [Vec<u8>; 4],
}

/// Sum of absolute differences (vectorises to `psadbw`-style code).
pub(crate) fn sad(a: &[u8], b: &[u8]) -> u32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| u32::from(x.abs_diff(*y)))
        .sum()
}

/// A query's regions, prepared.
#[derive(Clone, Debug)]
pub struct QueryRegions {
    regions: Vec<Prepared>,
    /// Area shares among the query's regions (sum 1).
    shares: Vec<f32>,
    /// Centroids, in the object's mean cords.
    centroids: Vec<[f32; 3]>,
}

impl QueryRegions {
    /// The regions of `block` at `positions` (all when `None`), each weighed by its area
    /// share.
    #[must_use]
    pub fn new(geometry: &Geometry, block: &Block, positions: Option<&[usize]>) -> Self {
        let chosen: Vec<usize> =
            positions.map_or_else(|| (0..block.regions.len()).collect(), <[usize]>::to_vec);
        Self::weighed(geometry, block, &chosen, |_| 1.0)
    }

    /// All regions of `block`, those marked in `cut` (each only part of what it was: it
    /// touches the edge of a fragment or scan) weighed `cut_weight` times their area share.
    /// When that leaves no weight, area shares alone.
    #[must_use]
    pub fn with_cut(geometry: &Geometry, block: &Block, cut: &[bool], cut_weight: f32) -> Self {
        let all: Vec<usize> = (0..block.regions.len()).collect();
        let factor = |p: usize| {
            if cut.get(p).copied().unwrap_or(false) {
                cut_weight.max(0.0)
            } else {
                1.0
            }
        };
        let kept: f32 = all
            .iter()
            .map(|&p| block.regions[p].area_fraction * factor(p))
            .sum();
        if kept > 0.0 {
            Self::weighed(geometry, block, &all, factor)
        } else {
            Self::weighed(geometry, block, &all, |_| 1.0)
        }
    }

    /// The regions at `chosen`, each weighed by its area share times `factor(position)`,
    /// the weights normalised to sum 1 (equal when they sum to 0).
    fn weighed(
        geometry: &Geometry,
        block: &Block,
        chosen: &[usize],
        factor: impl Fn(usize) -> f32,
    ) -> Self {
        let weight = |p: usize| block.regions[p].area_fraction * factor(p);
        let total: f32 = chosen.iter().map(|&p| weight(p)).sum();
        Self {
            regions: chosen
                .iter()
                .map(|&p| geometry.prepare(&block.regions[p].shape))
                .collect(),
            centroids: chosen.iter().map(|&p| block.regions[p].centroid).collect(),
            shares: chosen
                .iter()
                .map(|&p| {
                    if total > 0.0 {
                        weight(p) / total
                    } else {
                        1.0 / chosen.len() as f32
                    }
                })
                .collect(),
        }
    }

    /// Number of regions.
    #[must_use]
    pub fn len(&self) -> usize {
        self.regions.len()
    }

    /// True when no region was chosen.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.regions.is_empty()
    }
}

/// Region-set distances between a query and one object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegionSetDistance {
    /// Query regions matched into the object, weighted by the query's shares.
    pub query_to_object: f32,
    /// Object regions matched into the query, weighted by the object's shares.
    pub object_to_query: f32,
}

impl RegionSetDistance {
    /// No distance either way.
    pub const ZERO: Self = Self {
        query_to_object: 0.0,
        object_to_query: 0.0,
    };
}

/// Which ways [`region_set`] matches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ways {
    /// Both ways, as a whole-object comparison weighs them.
    Both,
    /// The query's regions into the object's alone, all that a regions-mode comparison
    /// reads: [`RegionSetDistance::object_to_query`] is then NaN.
    QueryToObject,
}

/// Matches the query's regions to `target`'s, `ways`.
#[must_use]
pub fn region_set(
    geometry: &Geometry,
    weights: &Weights,
    query: &QueryRegions,
    target: &Block,
    ways: Ways,
) -> RegionSetDistance {
    let (n, m) = (query.len(), target.regions.len());
    if n == 0 || m == 0 {
        let cost = if n == m { 0.0 } else { weights.unmatched };
        return RegionSetDistance {
            query_to_object: cost,
            object_to_query: match ways {
                Ways::Both => cost,
                Ways::QueryToObject => f32::NAN,
            },
        };
    }
    let mut cost = vec![0.0f32; n * m];
    for (i, q) in query.regions.iter().enumerate() {
        for (j, t) in target.regions.iter().enumerate() {
            cost[i * m + j] = geometry.weighted(&weights.region, q, &t.shape);
        }
    }
    let total: f32 = target.regions.iter().map(|r| r.area_fraction).sum();
    let target_shares: Vec<f32> = target
        .regions
        .iter()
        .map(|r| {
            if total > 0.0 {
                r.area_fraction / total
            } else {
                1.0 / m as f32
            }
        })
        .collect();
    let target_centroids: Vec<[f32; 3]> = target.regions.iter().map(|r| r.centroid).collect();
    let query_side = Side {
        shares: &query.shares,
        centroids: &query.centroids,
    };
    let target_side = Side {
        shares: &target_shares,
        centroids: &target_centroids,
    };
    let query_to_object = one_way(&cost, n, m, &query_side, &target_side, weights, false);
    let object_to_query = match ways {
        Ways::Both => one_way(&cost, n, m, &target_side, &query_side, weights, true),
        Ways::QueryToObject => f32::NAN,
    };
    RegionSetDistance {
        query_to_object,
        object_to_query,
    }
}

/// One side of a match: area shares and centroids of its regions.
struct Side<'a> {
    shares: &'a [f32],
    centroids: &'a [[f32; 3]],
}

/// How differently the matched regions lie: for every two matched pairs, the distance between
/// their centroids on each side over that side's mean such distance, compared, weighted by
/// the product of their "from" shares. 0 for fewer than two pairs.
fn layout_difference(pairs: &[(usize, usize)], from: &Side<'_>, to: &Side<'_>) -> f32 {
    let distance = |c: &[[f32; 3]], a: usize, b: usize| {
        let d: f32 = (0..3).map(|k| (c[a][k] - c[b][k]).powi(2)).sum();
        d.sqrt()
    };
    let mut pair_weights = Vec::new();
    let (mut from_d, mut to_d) = (Vec::new(), Vec::new());
    for (i, &(f1, t1)) in pairs.iter().enumerate() {
        for &(f2, t2) in &pairs[i + 1..] {
            pair_weights.push(from.shares[f1] * from.shares[f2]);
            from_d.push(distance(from.centroids, f1, f2));
            to_d.push(distance(to.centroids, t1, t2));
        }
    }
    let total: f32 = pair_weights.iter().sum();
    let mean = |d: &[f32]| d.iter().zip(&pair_weights).map(|(x, w)| x * w).sum::<f32>() / total;
    let (from_mean, to_mean) = (mean(&from_d), mean(&to_d));
    if total <= 0.0 || from_mean <= 0.0 || to_mean <= 0.0 {
        return 0.0;
    }
    from_d
        .iter()
        .zip(&to_d)
        .zip(&pair_weights)
        .map(|((a, b), w)| w * (a / from_mean - b / to_mean).abs())
        .sum::<f32>()
        / total
}

/// Fixed-point scale of the assignment costs (Kuhn–Munkres wants an ordered integer type).
const COST_SCALE: f32 = 1e6;

/// Assigns each "from" region (rows of `cost` unless `transposed`) to a distinct "to" region
/// at least total cost `share · cost`; a "from" region left over (more of them than "to"
/// regions) costs `weights.unmatched`. Adds the area term over the matched pairs.
fn one_way(
    cost: &[f32],
    n: usize,
    m: usize,
    from: &Side<'_>,
    to: &Side<'_>,
    weights: &Weights,
    transposed: bool,
) -> f32 {
    let (from_shares, to_shares) = (from.shares, to.shares);
    let (from_len, to_len) = if transposed { (m, n) } else { (n, m) };
    let at = |f: usize, t: usize| {
        if transposed {
            cost[t * m + f]
        } else {
            cost[f * m + t]
        }
    };
    // Kuhn–Munkres needs rows ≤ columns: with more "from" regions, assign "to" regions to them.
    let pairs: Vec<(usize, usize)> = if from_len <= to_len {
        let matrix = Matrix::from_fn(from_len, to_len, |(f, t)| {
            (from_shares[f] * at(f, t) * COST_SCALE).round() as i64
        });
        let (_, assignment) = kuhn_munkres_min(&matrix);
        assignment.into_iter().enumerate().collect()
    } else {
        let matrix = Matrix::from_fn(to_len, from_len, |(t, f)| {
            (from_shares[f] * at(f, t) * COST_SCALE).round() as i64
        });
        let (_, assignment) = kuhn_munkres_min(&matrix);
        assignment
            .into_iter()
            .enumerate()
            .map(|(t, f)| (f, t))
            .collect()
    };
    let mut matched = vec![false; from_len];
    let mut total = 0.0;
    let (mut from_mass, mut to_mass) = (0.0f32, 0.0f32);
    for &(f, t) in &pairs {
        matched[f] = true;
        total += from_shares[f] * at(f, t);
        from_mass += from_shares[f];
        to_mass += to_shares[t];
    }
    for f in (0..from_len).filter(|f| !matched[*f]) {
        total += from_shares[f] * weights.unmatched;
    }
    if weights.area > 0.0 && from_mass > 0.0 && to_mass > 0.0 {
        let area: f32 = pairs
            .iter()
            .map(|&(f, t)| (from_shares[f] / from_mass - to_shares[t] / to_mass).abs())
            .sum();
        total += weights.area * area;
    }
    if weights.layout > 0.0 {
        total += weights.layout * layout_difference(&pairs, from, to);
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encode::EncodedRegion;

    const LAYOUT: DescriptorLayout = DescriptorLayout {
        alpha: 2,
        beta: 2,
        rho: 2,
        egi_level: 0,
        shape_index: 1,
        d2: 2,
    };

    fn region(area: f32, fill: u8) -> EncodedRegion {
        EncodedRegion {
            area_fraction: area,
            scale: 1.0,
            centroid: [f32::from(fill), 0.0, 0.0],
            shape: vec![fill; LAYOUT.len()],
        }
    }

    #[test]
    fn ranking_vectors_square_the_weighted_part_differences() {
        let geometry = Geometry::new(&LAYOUT);
        let weights = [2.0, 1.0, 0.0, 4.0, 8.0, 0.5];
        let a: Vec<u8> = (0..LAYOUT.len()).map(|i| (i * 37 % 256) as u8).collect();
        let b: Vec<u8> = (0..LAYOUT.len()).map(|i| (i * 91 % 256) as u8).collect();
        let (va, vb) = (
            geometry.ranking_vector(&a, &weights),
            geometry.ranking_vector(&b, &weights),
        );
        assert_eq!(va.len(), LAYOUT.len() - LAYOUT.egi_cells());
        let l2: f32 = va.iter().zip(&vb).map(|(x, y)| (x - y) * (x - y)).sum();
        // Every part but the EGI (weighed 4 here, so that leaving it out shows).
        let expected: f32 = Part::ALL
            .iter()
            .zip(&weights)
            .filter(|(p, _)| **p != Part::Egi)
            .map(|(&p, w)| {
                let squares: f32 = LAYOUT
                    .range(p)
                    .map(|i| ((f32::from(a[i]) - f32::from(b[i])) / 255.0).powi(2))
                    .sum();
                w * squares
            })
            .sum();
        assert!(
            (l2 - expected).abs() < 1e-4 * expected.max(1.0),
            "{l2} {expected}"
        );
    }

    #[test]
    fn part_distances_are_l1_over_255_and_the_egi_takes_the_best_flip() {
        let geometry = Geometry::new(&LAYOUT);
        let mut a = vec![0u8; LAYOUT.len()];
        let mut b = a.clone();
        a[0] = 255;
        b[1] = 255;
        let egi = LAYOUT.range(Part::Egi);
        // An EGI with one cell, and the same EGI flipped about x (another cell).
        let cells = SphereCells::new(0);
        a[egi.start + 3] = 200;
        b[egi.start + cells.flips[1][3] as usize] = 200;
        let parts = geometry.parts(&geometry.prepare(&a), &b);
        // Both alpha bins differ by 255.
        assert_eq!(parts[0], 2.0);
        assert_eq!(parts[3], 0.0);
        assert_eq!(parts[4], 0.0);
        let w = [2.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(geometry.weighted(&w, &geometry.prepare(&a), &b), 4.0);
    }

    #[test]
    fn a_fragment_matches_the_object_it_was_cut_from() {
        let geometry = Geometry::new(&LAYOUT);
        let weights = Weights {
            area: 0.0,
            ..Weights::default()
        };
        let object = Block {
            regions: vec![region(0.5, 10), region(0.3, 100), region(0.2, 200)],
            ..Block::default()
        };
        let other = Block {
            regions: vec![region(0.5, 50), region(0.5, 150)],
            ..Block::default()
        };
        // The fragment holds the object's regions 1 and 2, in another order.
        let fragment = Block {
            regions: vec![region(0.6, 200), region(0.4, 100)],
            ..Block::default()
        };
        let query = QueryRegions::new(&geometry, &fragment, None);
        let source = region_set(&geometry, &weights, &query, &object, Ways::Both);
        assert_eq!(source.query_to_object, 0.0);
        // One-way from the object: its region 0 has no equal, and costs its share.
        assert!(source.object_to_query > 0.0);
        let elsewhere = region_set(&geometry, &weights, &query, &other, Ways::Both);
        assert!(elsewhere.query_to_object > 0.0);
        // Restricted to the first fragment region, only that one counts.
        let one = QueryRegions::new(&geometry, &fragment, Some(&[0]));
        assert_eq!(one.len(), 1);
        assert_eq!(
            region_set(&geometry, &weights, &one, &object, Ways::Both).query_to_object,
            0.0
        );
    }

    #[test]
    fn more_query_regions_than_object_regions_pay_for_the_unmatched() {
        let geometry = Geometry::new(&LAYOUT);
        let weights = Weights {
            area: 0.0,
            unmatched: 3.0,
            ..Weights::default()
        };
        let object = Block {
            regions: vec![region(1.0, 10)],
            ..Block::default()
        };
        let query = Block {
            regions: vec![region(0.75, 10), region(0.25, 10)],
            ..Block::default()
        };
        let regions = QueryRegions::new(&geometry, &query, None);
        let matched = |ways| region_set(&geometry, &weights, &regions, &object, ways);
        let d = matched(Ways::Both);
        // The larger query region matches at cost 0, the smaller pays 3 · 0.25.
        assert!((d.query_to_object - 0.75).abs() < 1e-6, "{d:?}");
        assert_eq!(d.object_to_query, 0.0);
        // One way: the same query-to-object distance, the other not computed.
        let one = matched(Ways::QueryToObject);
        assert_eq!(one.query_to_object, d.query_to_object);
        assert!(one.object_to_query.is_nan());
    }

    #[test]
    fn the_area_term_counts_how_differently_matched_regions_share_the_area() {
        let geometry = Geometry::new(&LAYOUT);
        let weights = Weights {
            area: 1.0,
            ..Weights::default()
        };
        let a = Block {
            regions: vec![region(0.5, 10), region(0.5, 100)],
            ..Block::default()
        };
        let b = Block {
            regions: vec![region(0.8, 10), region(0.2, 100)],
            ..Block::default()
        };
        let d = region_set(
            &geometry,
            &weights,
            &QueryRegions::new(&geometry, &a, None),
            &b,
            Ways::Both,
        );
        assert!((d.query_to_object - 0.6).abs() < 1e-6, "{d:?}");
    }

    #[test]
    fn a_cut_region_counts_its_weight_times_its_share() {
        let geometry = Geometry::new(&LAYOUT);
        let weights = Weights {
            area: 0.0,
            layout: 0.0,
            unmatched: 3.0,
            ..Weights::default()
        };
        let object = Block {
            regions: vec![region(1.0, 10)],
            ..Block::default()
        };
        // Region 0 matches the object's only region; region 1, the cut one, is left over and
        // pays `unmatched` times its share.
        let query = Block {
            regions: vec![region(0.5, 10), region(0.5, 200)],
            ..Block::default()
        };
        let cut = [false, true];
        let distance = |cut_weight: f32| {
            let regions = QueryRegions::with_cut(&geometry, &query, &cut, cut_weight);
            region_set(&geometry, &weights, &regions, &object, Ways::Both).query_to_object
        };
        // Shares 0.5 / 0.5; 2/3 / 1/3 at weight 0.5; 1 / 0 at weight 0.
        assert!((distance(1.0) - 1.5).abs() < 1e-6, "{}", distance(1.0));
        assert!((distance(0.5) - 1.0).abs() < 1e-6, "{}", distance(0.5));
        assert!(distance(0.0).abs() < 1e-6, "{}", distance(0.0));
        // Weight 1 is the plain area weighting.
        let plain = QueryRegions::new(&geometry, &query, None);
        assert_eq!(
            region_set(&geometry, &weights, &plain, &object, Ways::Both).query_to_object,
            distance(1.0)
        );
        // Every region cut at weight 0 leaves no weight: the area shares count again.
        let all_cut = QueryRegions::with_cut(&geometry, &query, &[true, true], 0.0);
        assert_eq!(
            region_set(&geometry, &weights, &all_cut, &object, Ways::Both).query_to_object,
            distance(1.0)
        );
    }
}
