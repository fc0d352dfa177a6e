//! The bound against the distance, and the bounded search against the full scan.

use morphoseg_mesh::descriptors::{Descriptors, Frame, Part, RegionDescriptor};
use proptest::prelude::*;

use super::*;
use crate::distance::Geometry;
use crate::index::{ModeWeights, SearchParams, search, search_bounded};
use crate::sections::IndexObjects;
use crate::{IndexBuilder, Mode, Query, Weights};

const LAYOUT: DescriptorLayout = DescriptorLayout {
    alpha: 5,
    beta: 3,
    rho: 8,
    egi_level: 1,
    shape_index: 6,
    d2: 4,
};

const REGION_LAYOUT: DescriptorLayout = DescriptorLayout {
    alpha: 2,
    beta: 2,
    rho: 2,
    egi_level: 0,
    shape_index: 2,
    d2: 2,
};

#[test]
fn a_shortened_row_is_the_row_without_its_egi() {
    let bound = HistogramBound::new(&LAYOUT);
    let row: Vec<u8> = (0..LAYOUT.len()).map(|i| i as u8).collect();
    let short = bound.shorten(&row, row.len());
    let egi = LAYOUT.range(Part::Egi);
    let expected: Vec<u8> = row[..egi.start]
        .iter()
        .chain(&row[egi.end..])
        .copied()
        .collect();
    assert_eq!(short, expected);
    assert_eq!(bound.len, LAYOUT.len() - LAYOUT.egi_cells());
    // Two rows, one after the other.
    let two: Vec<u8> = row.iter().chain(&row).copied().collect();
    assert_eq!(
        bound.shorten(&two, row.len()),
        [short.clone(), short].concat()
    );
}

fn row(bytes: &[u8]) -> Vec<u8> {
    bytes.iter().copied().cycle().take(LAYOUT.len()).collect()
}

proptest! {
    #[test]
    fn bounds_are_the_distance_without_the_egi(
        a in proptest::collection::vec(any::<u8>(), 1..64),
        b in proptest::collection::vec(any::<u8>(), 1..64),
        weights in proptest::array::uniform6(0.0f32..10.0),
    ) {
        let (a, b) = (row(&a), row(&b));
        let geometry = Geometry::new(&LAYOUT);
        let bound = HistogramBound::new(&LAYOUT);
        let exact = geometry.parts(&geometry.prepare(&a), &b);
        let bounds = bound.parts(&bound.shorten(&a, a.len()), &bound.shorten(&b, b.len()));
        for p in 0..6 {
            let expected = if p == 3 { 0.0 } else { exact[p] };
            prop_assert_eq!(bounds[p], expected, "part {}", p);
        }
        let weigh = |parts: &[f32; 6]| -> f32 { parts.iter().zip(&weights).map(|(d, w)| d * w).sum() };
        prop_assert!(weigh(&bounds) <= weigh(&exact));
    }
}

proptest! {
    #[test]
    fn at_least_counts_enough_values_and_not_many_more(
        values in proptest::collection::vec(prop_oneof![Just(0.0f32), Just(-0.0f32), 0.0f32..100.0], 1..300),
        count in 1usize..300,
    ) {
        let count = count.min(values.len());
        let cutoff = at_least(&values, count);
        let within = values.iter().filter(|v| v.total_cmp(&cutoff).is_le()).count();
        prop_assert!(within >= count, "{within} values under {cutoff}, {count} wanted");
        // Not more than the values within 1 % of the count-th.
        let mut sorted = values.clone();
        sorted.sort_by(f32::total_cmp);
        let limit = sorted[count - 1].max(0.0) * 1.01;
        prop_assert!(values.iter().filter(|v| **v <= limit).count() >= within);
    }
}

#[test]
fn bounds_of_another_index_are_refused() {
    let mut random = Coarse(3);
    let mut builder = IndexBuilder::new(String::new(), LAYOUT, REGION_LAYOUT, 0);
    for i in 0..20 {
        builder
            .add(format!("{i}"), [0; 32], &random.object(2, false), &[])
            .unwrap();
    }
    let (catalog, objects, regions) = builder.finish();
    let other = IndexObjects {
        row_len: objects.row_len,
        rows: objects.rows[..objects.row_len as usize * 10].to_vec(),
    };
    let bounds = RowBounds::new(&other, &LAYOUT);
    let query = random.object(2, false);
    let query = Query {
        descriptors: &query,
        regions: None,
        mode: Mode::Object,
    };
    let params = SearchParams {
        candidates: 5,
        ..SearchParams::default()
    };
    let fetch =
        |e: usize, views: bool| Ok(regions.read(&catalog.entries[e], views).unwrap().to_vec());
    let error = search_bounded(&catalog, &objects, &bounds, &query, &params, fetch).unwrap_err();
    assert!(matches!(error, SearchError::Inconsistent(_)), "{error}");
}

/// SplitMix64 in [0, 1), on a coarse grid so that equal rows and tied distances occur.
struct Coarse(u64);

impl Coarse {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) % 4) as f32 / 3.0
    }

    fn histograms(&mut self, layout: &DescriptorLayout) -> Vec<f32> {
        (0..layout.len()).map(|_| self.next()).collect()
    }

    fn object(&mut self, regions: u32, open: bool) -> Descriptors {
        Descriptors {
            object_layout: LAYOUT,
            region_layout: REGION_LAYOUT,
            frame: Frame {
                scale: 1.0,
                ..Frame::default()
            },
            object: self.histograms(&LAYOUT),
            area: 1.0,
            boundary_fraction: if open { 0.5 } else { 0.0 },
            regions: (0..regions)
                .map(|label| RegionDescriptor {
                    label,
                    area_fraction: f64::from(self.next()) + 0.1,
                    // An open query's odd regions touch its boundary (the cut weight applies).
                    boundary_edges: u32::from(open) * (label % 2),
                    frame: Frame {
                        centroid: [f64::from(self.next()), 0.0, 0.0],
                        scale: 0.5,
                        ..Frame::default()
                    },
                    shape: self.histograms(&REGION_LAYOUT),
                })
                .collect(),
            adjacency: Vec::new(),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn a_bounded_search_finds_what_the_full_scan_finds(
        seed in any::<u64>(),
        objects in 1usize..120,
        repeats in 1usize..4,
        k in 0usize..12,
        candidates in 0usize..40,
        open in any::<bool>(),
        mode in prop_oneof![Just(Mode::Auto), Just(Mode::Object), Just(Mode::Regions)],
    ) {
        let mut random = Coarse(seed);
        let mut builder = IndexBuilder::new(String::new(), LAYOUT, REGION_LAYOUT, 0);
        let distinct: Vec<Descriptors> = (0..objects).map(|i| random.object(1 + (i % 4) as u32, false)).collect();
        // Repeated objects tie exactly: the order of entries must break the ties alike.
        for r in 0..repeats {
            for (i, d) in distinct.iter().enumerate() {
                builder.add(format!("{r}/{i}"), [0; 32], d, &[]).unwrap();
            }
        }
        let (catalog, index_objects, regions) = builder.finish();
        let fetch = |e: usize, views: bool| Ok(regions.read(&catalog.entries[e], views).unwrap().to_vec());
        let bounds = RowBounds::new(&index_objects, &LAYOUT);
        // Cut regions of an open query weigh half: the second pass's regions differ from
        // their area shares too.
        let weights = Weights { cut: 0.5, ..Weights::default() };
        let params = SearchParams { k, candidates, weights: ModeWeights::same(weights), ..SearchParams::default() };
        for q in 0..4 {
            // An indexed object as the first query: distance 0, tied with its repeats.
            let descriptors = if q == 0 { distinct[0].clone() } else { random.object(3, open) };
            let query = Query { descriptors: &descriptors, regions: None, mode };
            let full = search(&catalog, &index_objects, &query, &params, fetch).unwrap();
            let bounded = search_bounded(&catalog, &index_objects, &bounds, &query, &params, fetch).unwrap();
            prop_assert_eq!(&full, &bounded);
        }
    }
}

/// An index's `k` best as (path, distance), with every entry a candidate.
fn ranked(
    index: &IndexBuilder,
    query: &Query<'_>,
    k: usize,
    weights: &Weights,
) -> Vec<(String, f32)> {
    ranked_per_mode(index, query, k, ModeWeights::same(weights.clone()))
}

/// [`ranked`] with each mode's own weights.
fn ranked_per_mode(
    index: &IndexBuilder,
    query: &Query<'_>,
    k: usize,
    weights: ModeWeights,
) -> Vec<(String, f32)> {
    let (catalog, objects, regions) = index.clone().finish();
    let fetch =
        |e: usize, views: bool| Ok(regions.read(&catalog.entries[e], views).unwrap().to_vec());
    let params = SearchParams {
        k,
        candidates: catalog.entries.len(),
        weights,
        ..SearchParams::default()
    };
    let hits = search(&catalog, &objects, query, &params, fetch).unwrap();
    hits.iter()
        .map(|h| (catalog.entries[h.entry].path.clone(), h.distance))
        .collect()
}

proptest! {
    #[test]
    fn a_fragment_is_as_near_an_object_as_its_nearest_view(
        seed in any::<u64>(),
        objects in 1usize..12,
        views in 0usize..4,
        open in any::<bool>(),
        negative in any::<bool>(),
    ) {
        // The search skips matching a view whose parts alone are no nearer than the nearest
        // so far, which holds only while no region-set distance can be negative: weights
        // that make them negative must be searched in full.
        let weights = if negative {
            Weights { unmatched: -2.0, region: [1.0, -0.5, 1.0, 1.0, 2.0, 1.0], ..Weights::default() }
        } else {
            Weights::default()
        };
        // Plain references: the objects alone, and every view indexed as an object of its
        // own, named after the object it shows.
        let mut random = Coarse(seed);
        let mut with_views = IndexBuilder::new(String::new(), LAYOUT, REGION_LAYOUT, views as u16);
        let mut alone = IndexBuilder::new(String::new(), LAYOUT, REGION_LAYOUT, 0);
        let mut flat = IndexBuilder::new(String::new(), LAYOUT, REGION_LAYOUT, 0);
        for i in 0..objects {
            let object = random.object(1 + (i % 3) as u32, false);
            let seen: Vec<Descriptors> =
                (0..views).map(|v| random.object(1 + v as u32, true)).collect();
            with_views.add(format!("{i}"), [0; 32], &object, &seen).unwrap();
            alone.add(format!("{i}"), [0; 32], &object, &[]).unwrap();
            for d in std::iter::once(&object).chain(&seen) {
                flat.add(format!("{i}"), [0; 32], d, &[]).unwrap();
            }
        }
        for q in 0..3 {
            let descriptors = random.object(1 + q, open);
            let query = Query { descriptors: &descriptors, regions: None, mode: Mode::Auto };
            let found = ranked(&with_views, &query, objects, &weights);
            let expected = if open {
                // Each object at the distance of the nearest of it and its views.
                let mut nearest: Vec<(String, f32)> = Vec::new();
                for (path, distance) in ranked(&flat, &query, flat.len(), &weights) {
                    if !nearest.iter().any(|(p, _)| *p == path) {
                        nearest.push((path, distance));
                    }
                }
                nearest
            } else {
                // A whole-object query does not look at views.
                ranked(&alone, &query, objects, &weights)
            };
            prop_assert_eq!(found, expected);
        }
    }

    #[test]
    fn each_mode_reads_its_own_weights(
        seed in any::<u64>(),
        objects in 1usize..12,
        views in 0usize..3,
        open in any::<bool>(),
    ) {
        // The defaults' two sets: a whole-object query must rank as with the object weights
        // alone, an open one (compared region by region) as with the fragment weights alone.
        let mut random = Coarse(seed);
        let mut index = IndexBuilder::new(String::new(), LAYOUT, REGION_LAYOUT, views as u16);
        for i in 0..objects {
            let object = random.object(1 + (i % 3) as u32, false);
            let seen: Vec<Descriptors> =
                (0..views).map(|v| random.object(1 + v as u32, true)).collect();
            index.add(format!("{i}"), [0; 32], &object, &seen).unwrap();
        }
        let defaults = ModeWeights::default();
        prop_assert_eq!(&defaults.regions, &Weights::fragments());
        prop_assert_eq!(defaults.of(Mode::Auto), &Weights::default());
        for q in 0..3 {
            let descriptors = random.object(1 + q, open);
            let query = Query { descriptors: &descriptors, regions: None, mode: Mode::Auto };
            let alone = if open { &defaults.regions } else { &defaults.object };
            prop_assert_eq!(
                ranked_per_mode(&index, &query, objects, defaults.clone()),
                ranked(&index, &query, objects, alone)
            );
        }
    }
}
