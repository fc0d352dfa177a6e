//! One query against 10⁵ indexed objects (target: ≤ 50 ms with the re-ranking), and the size
//! of such an index (target: ≤ 200 MB, printed before the timings).
//!
//! `cargo bench -p morphoseg-retrieval`. The objects are synthetic: random histograms in the
//! default layouts, with `REGIONS` regions each, more than the default pipeline gives the
//! shared labelled subset's meshes on average (see the README's retrieval section).

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used)]

use std::sync::OnceLock;

use morphoseg_mesh::descriptors::{DescriptorLayout, Descriptors, Frame, Part, RegionDescriptor};
use morphoseg_retrieval::index::SearchParams;
use morphoseg_retrieval::sections::{IndexCatalog, IndexObjects, IndexRegions};
use morphoseg_retrieval::{Hit, IndexBuilder, Mode, Query, RowBounds, search, search_bounded};

const OBJECTS: usize = 100_000;
const REGIONS: usize = 12;

const OBJECT_LAYOUT: DescriptorLayout = DescriptorLayout {
    alpha: 16,
    beta: 16,
    rho: 32,
    egi_level: 2,
    shape_index: 32,
    d2: 32,
};
const REGION_LAYOUT: DescriptorLayout = DescriptorLayout {
    alpha: 8,
    beta: 8,
    rho: 16,
    egi_level: 1,
    shape_index: 16,
    d2: 16,
};

/// A deterministic xorshift stream in [0, 1).
struct Random(u64);

impl Random {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Random histograms, each part summing to 1.
    fn descriptor(&mut self, layout: &DescriptorLayout) -> Vec<f32> {
        let mut values: Vec<f32> = (0..layout.len()).map(|_| self.next().powi(3)).collect();
        for part in Part::ALL {
            let range = layout.range(part);
            let sum: f32 = values[range.clone()].iter().sum();
            for v in &mut values[range] {
                *v /= sum;
            }
        }
        values
    }

    fn object(&mut self) -> Descriptors {
        let frame = Frame {
            scale: 1.0,
            ..Frame::default()
        };
        let regions = (0..REGIONS)
            .map(|r| RegionDescriptor {
                label: r as u32,
                area_fraction: 1.0 / REGIONS as f64,
                boundary_edges: 0,
                frame: Frame {
                    centroid: [self.next().into(), self.next().into(), self.next().into()],
                    scale: 0.3,
                    ..Frame::default()
                },
                shape: self.descriptor(&REGION_LAYOUT),
            })
            .collect();
        Descriptors {
            object_layout: OBJECT_LAYOUT,
            region_layout: REGION_LAYOUT,
            frame,
            object: self.descriptor(&OBJECT_LAYOUT),
            area: 1.0,
            boundary_fraction: 0.0,
            regions,
            adjacency: (0..REGIONS as u32 - 1).map(|r| [r, r + 1]).collect(),
        }
    }
}

struct Index {
    catalog: IndexCatalog,
    objects: IndexObjects,
    regions: IndexRegions,
    query: Descriptors,
}

fn index() -> &'static Index {
    static INDEX: OnceLock<Index> = OnceLock::new();
    INDEX.get_or_init(|| {
        let mut random = Random(0x2545_f491_4f6c_dd1d);
        let mut builder = IndexBuilder::new(String::new(), OBJECT_LAYOUT, REGION_LAYOUT, 0);
        for i in 0..OBJECTS {
            let path = format!("collection/part-{:03}/object-{i:06}.ply", i % 1000);
            builder.add(path, [0; 32], &random.object(), &[]).unwrap();
        }
        let (catalog, objects, regions) = builder.finish();
        Index {
            catalog,
            objects,
            regions,
            query: random.object(),
        }
    })
}

fn main() {
    let index = index();
    // The object rows and region blocks are the index file but for its small catalogue and
    // the container's headers.
    let bytes = index.objects.rows.len() + index.regions.blocks.len();
    println!(
        "index of {OBJECTS} objects with {REGIONS} regions each: {:.1} MB of rows and blocks ({} bytes per object)",
        bytes as f64 / 1e6,
        bytes / OBJECTS
    );
    divan::main();
}

fn run(mode: Mode, bounded: bool) -> Vec<Hit> {
    let index = index();
    let query = Query {
        descriptors: &index.query,
        regions: None,
        mode,
    };
    let fetch = |entry: usize, views: bool| {
        let e = &index.catalog.entries[entry];
        Ok(index.regions.read(e, views).unwrap().to_vec())
    };
    let params = SearchParams::default();
    if bounded {
        let bounds = bounds();
        search_bounded(
            &index.catalog,
            &index.objects,
            bounds,
            &query,
            &params,
            fetch,
        )
        .unwrap()
    } else {
        search(&index.catalog, &index.objects, &query, &params, fetch).unwrap()
    }
}

/// The index's row bounds, made once (as an open index makes them at its first query).
fn bounds() -> &'static RowBounds {
    static BOUNDS: OnceLock<RowBounds> = OnceLock::new();
    BOUNDS.get_or_init(|| {
        let index = index();
        RowBounds::new(&index.objects, &index.catalog.object_layout)
    })
}

/// Object mode: every row scored, the best 256 re-ranked with their regions.
#[divan::bench(sample_count = 10)]
fn query_100k_objects_object_mode() -> Vec<Hit> {
    run(Mode::Object, false)
}

/// Regions mode (a fragment): the same, ranked by the region-set distance.
#[divan::bench(sample_count = 10)]
fn query_100k_objects_regions_mode() -> Vec<Hit> {
    run(Mode::Regions, false)
}

/// Object mode with the row bounds: only the rows that can compete scored, the same results.
#[divan::bench(sample_count = 10)]
fn query_100k_objects_object_mode_bounded() -> Vec<Hit> {
    run(Mode::Object, true)
}

/// Regions mode with the row bounds.
#[divan::bench(sample_count = 10)]
fn query_100k_objects_regions_mode_bounded() -> Vec<Hit> {
    run(Mode::Regions, true)
}
