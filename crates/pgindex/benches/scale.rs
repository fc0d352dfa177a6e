//! The pgvector index at scale, on synthetic descriptors: push time, size in the database,
//! query latency (p50, p95) for whole-object and region queries, against the file index's
//! search on the same sections in memory, and how often the database's top 10 is the file's.
//!
//! Needs a PostgreSQL with pgvector: `tools/bench_pgvector.py` starts one (pgserver) and runs
//!
//!     MORPHOSEG_BENCH_DB="host=/tmp/pg user=postgres dbname=postgres" \
//!     MORPHOSEG_BENCH_OBJECTS=10000,100000 cargo bench -p morphoseg-pgindex --bench scale
//!
//! `MORPHOSEG_BENCH_REUSE=1` keeps the tables between runs (the push then finds every object
//! there already), for measuring queries again without a new HNSW build.
//!
//! Objects: 12 regions each; every histogram part a random distribution concentrated around
//! one of 64 prototypes (so that the collection has neighbourhoods, as real ones do).

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use morphoseg_descriptors::{OBJECT_LAYOUT, REGION_LAYOUT};
use morphoseg_mesh::descriptors::{DescriptorLayout, Descriptors, Frame, Part, RegionDescriptor};
use morphoseg_retrieval::index::SearchParams;
use morphoseg_retrieval::sections::{IndexCatalog, IndexObjects, IndexRegions};
use morphoseg_retrieval::{IndexBuilder, Mode, Query, RowBounds, search, search_bounded};

/// SplitMix64: a deterministic stream of uniform numbers in [0, 1).
struct Uniform(u64);

impl Uniform {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Histograms of `layout`, each part summing to 1: `prototype` plus noise.
fn histograms(layout: &DescriptorLayout, prototype: &[f32], random: &mut Uniform) -> Vec<f32> {
    let mut values: Vec<f32> = prototype.iter().map(|p| p + 0.5 * random.next()).collect();
    for part in Part::ALL {
        let range = layout.range(part);
        let sum: f32 = values[range.clone()].iter().sum();
        for v in &mut values[range] {
            *v /= sum;
        }
    }
    values
}

fn frame() -> Frame {
    Frame {
        centroid: [0.0; 3],
        axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        spread: [1.0, 0.5, 0.25],
        scale: 1.0,
    }
}

/// 64 prototype classes of object and region histograms, drawn from `seed`.
struct Classes {
    objects: Vec<Vec<f32>>,
    regions: Vec<Vec<f32>>,
}

impl Classes {
    fn new(seed: u64) -> Self {
        let mut random = Uniform(seed);
        let mut prototypes = |layout: &DescriptorLayout| -> Vec<Vec<f32>> {
            (0..64)
                .map(|_| (0..layout.len()).map(|_| random.next()).collect())
                .collect()
        };
        let objects = prototypes(&OBJECT_LAYOUT);
        let regions = prototypes(&REGION_LAYOUT);
        Self { objects, regions }
    }

    /// `n` objects, object `i` of class `i mod 64`, with the noise drawn from `seed`.
    fn objects(&self, n: usize, seed: u64) -> impl Iterator<Item = Descriptors> + '_ {
        let mut random = Uniform(seed);
        (0..n).map(move |i| {
            let class = i % 64;
            Descriptors {
                object_layout: OBJECT_LAYOUT,
                region_layout: REGION_LAYOUT,
                frame: frame(),
                object: histograms(&OBJECT_LAYOUT, &self.objects[class], &mut random),
                area: 1.0,
                boundary_fraction: 0.0,
                regions: (0..12)
                    .map(|r| RegionDescriptor {
                        label: r,
                        area_fraction: 1.0 / 12.0,
                        boundary_edges: 0,
                        frame: Frame {
                            centroid: [f64::from(r), 0.0, 0.0],
                            ..frame()
                        },
                        shape: histograms(
                            &REGION_LAYOUT,
                            &self.regions[(class + r as usize) % 64],
                            &mut random,
                        ),
                    })
                    .collect(),
                adjacency: (0..11).map(|r| [r, r + 1]).collect(),
            }
        })
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// p50 and p95 of `times` (ms).
fn summary(mut times: Vec<f64>) -> String {
    times.sort_by(f64::total_cmp);
    format!(
        "p50 {:.1} ms p95 {:.1} ms",
        percentile(&times, 0.5),
        percentile(&times, 0.95)
    )
}

/// The sections of an index, built in memory.
struct Sections {
    catalog: IndexCatalog,
    objects: IndexObjects,
    regions: IndexRegions,
}

impl Sections {
    fn block(&self, entry: usize, with_views: bool) -> Vec<u8> {
        let info = &self.catalog.entries[entry];
        self.regions.read(info, with_views).unwrap().to_vec()
    }
}

/// The file index's searches, every row scored and bounded (asserted equal), timed; the
/// results' paths, object queries then region queries.
fn file_queries(n: usize, index: &Sections, queries: &[Descriptors]) -> Vec<Vec<String>> {
    let Sections {
        catalog, objects, ..
    } = index;
    let params = SearchParams::default();
    let started = Instant::now();
    let bounds = RowBounds::new(objects, &catalog.object_layout);
    println!(
        "scale: {n} objects: row bounds made in {:.0} ms",
        started.elapsed().as_secs_f64() * 1e3
    );
    let mut results = Vec::new();
    for mode in [Mode::Object, Mode::Regions] {
        let (mut scan_ms, mut bounded_ms) = (Vec::new(), Vec::new());
        for q in queries {
            let query = Query {
                descriptors: q,
                regions: None,
                mode,
            };
            let started = Instant::now();
            let hits = search(catalog, objects, &query, &params, |e, v| {
                Ok(index.block(e, v))
            })
            .unwrap();
            scan_ms.push(started.elapsed().as_secs_f64() * 1e3);
            let started = Instant::now();
            let bounded = search_bounded(catalog, objects, &bounds, &query, &params, |e, v| {
                Ok(index.block(e, v))
            })
            .unwrap();
            bounded_ms.push(started.elapsed().as_secs_f64() * 1e3);
            assert_eq!(
                hits, bounded,
                "the bounded search differs from the full scan"
            );
            results.push(
                hits.iter()
                    .map(|h| catalog.entries[h.entry].path.clone())
                    .collect(),
            );
        }
        println!(
            "scale: {n} objects, {} queries, file index in memory: every row scored {}; bounded {}",
            mode.name(),
            summary(scan_ms),
            summary(bounded_ms)
        );
    }
    results
}

/// The push and the database's searches, timed after `warm_up`'s, and compared with the
/// file's results.
fn database_queries(
    n: usize,
    db: &mut morphoseg_pgindex::Database,
    index: &Sections,
    (warm_up, queries): (&[Descriptors], &[Descriptors]),
    file_results: &[Vec<String>],
) {
    let params = SearchParams::default();
    let started = Instant::now();
    db.push(&index.catalog, &index.objects, &index.regions, &params)
        .unwrap();
    let pushed = started.elapsed().as_secs_f64();
    let bytes = db.size_in_bytes().unwrap();
    println!(
        "scale: {n} objects pushed in {pushed:.1} s, {:.0} MB in the database",
        bytes as f64 / 1e6
    );
    // Other queries first, untimed, as a serving database has its hot pages in memory.
    for q in warm_up {
        for mode in [Mode::Object, Mode::Regions] {
            let query = Query {
                descriptors: q,
                regions: None,
                mode,
            };
            db.search(&query, &params).unwrap();
        }
    }
    let mut expected = file_results.iter();
    for mode in [Mode::Object, Mode::Regions] {
        let (mut db_ms, mut same, mut shared) = (Vec::new(), 0usize, 0usize);
        for q in queries {
            let query = Query {
                descriptors: q,
                regions: None,
                mode,
            };
            let started = Instant::now();
            let (_, from_db) = db.search(&query, &params).unwrap();
            db_ms.push(started.elapsed().as_secs_f64() * 1e3);
            let from_db: Vec<String> = from_db.into_iter().map(|(p, _)| p).collect();
            let from_file = expected.next().unwrap();
            same += usize::from(*from_file == from_db);
            shared += from_db.iter().filter(|p| from_file.contains(p)).count();
        }
        println!(
            "scale: {n} objects, {} queries, database: {}; top 10 identical to the file's {same} of {}, \
             overlap {:.3}",
            mode.name(),
            summary(db_ms),
            queries.len(),
            shared as f64 / (queries.len() * params.k) as f64
        );
    }
}

fn main() {
    let url = std::env::var("MORPHOSEG_BENCH_DB").ok();
    if url.is_none() {
        println!(
            "scale: MORPHOSEG_BENCH_DB not set (tools/bench_pgvector.py sets it): the file index only"
        );
    }
    let sizes: Vec<usize> = std::env::var("MORPHOSEG_BENCH_OBJECTS")
        .unwrap_or_else(|_| "10000".into())
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    // Keeps the tables of an earlier run (a push then adds nothing) and leaves them behind.
    let reuse = std::env::var_os("MORPHOSEG_BENCH_REUSE").is_some();
    let classes = Classes::new(7);
    // Queries are new objects of the collection's classes (fresh noise), as a real query
    // resembles some of what is indexed.
    let queries: Vec<Descriptors> = classes.objects(50, 99).collect();
    let warm_up: Vec<Descriptors> = classes.objects(100, 98).collect();
    for n in sizes {
        let started = Instant::now();
        let mut builder = IndexBuilder::new(String::new(), OBJECT_LAYOUT, REGION_LAYOUT, 0);
        for (i, d) in classes.objects(n, 11).enumerate() {
            builder.add(format!("object{i}"), [0; 32], &d, &[]).unwrap();
        }
        let (catalog, objects, regions) = builder.finish();
        let index = Sections {
            catalog,
            objects,
            regions,
        };
        let built = started.elapsed().as_secs_f64();
        let file_bytes = index.catalog.entries.len() * 64
            + index.objects.rows.len()
            + index.regions.blocks.len();
        println!(
            "scale: {n} objects × 12 regions: sections built in {built:.1} s, about {:.0} MB as a file",
            file_bytes as f64 / 1e6
        );
        let file_results = file_queries(n, &index, &queries);
        let Some(url) = &url else { continue };
        let mut db = morphoseg_pgindex::Database::connect(url, &format!("bench{n}")).unwrap();
        if !reuse {
            db.drop_tables().unwrap();
        }
        database_queries(n, &mut db, &index, (&warm_up, &queries), &file_results);
        if !reuse {
            db.drop_tables().unwrap();
        }
    }
}
