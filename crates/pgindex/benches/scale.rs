//! The pgvector index at scale, on synthetic descriptors: push time, size in the database,
//! query latency (p50, p95) for whole-object and region queries, against the file index's
//! search on the same sections in memory, and how often the database's top 10 is the file's.
//!
//! Needs a PostgreSQL with pgvector: `tools/bench_pgvector.py` starts one (pgserver) and runs
//!
//!     MORPHOSEG_BENCH_DB="host=/tmp/pg user=postgres dbname=postgres" \
//!     MORPHOSEG_BENCH_OBJECTS=10000,100000 cargo bench -p morphoseg-pgindex --bench scale
//!
//! Objects: 12 regions each; every histogram part a random distribution concentrated around
//! one of 64 prototypes (so that the collection has neighbourhoods, as real ones do).

// A benchmark whose input cannot be prepared should stop loudly.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use morphoseg_descriptors::{OBJECT_LAYOUT, REGION_LAYOUT};
use morphoseg_mesh::descriptors::{DescriptorLayout, Descriptors, Frame, Part, RegionDescriptor};
use morphoseg_retrieval::index::SearchParams;
use morphoseg_retrieval::{IndexBuilder, Mode, Query, search};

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

fn synthetic(n: usize, seed: u64) -> Vec<Descriptors> {
    let mut random = Uniform(seed);
    let prototypes = |layout: &DescriptorLayout, random: &mut Uniform| -> Vec<Vec<f32>> {
        (0..64)
            .map(|_| (0..layout.len()).map(|_| random.next()).collect())
            .collect()
    };
    let objects = prototypes(&OBJECT_LAYOUT, &mut random);
    let regions = prototypes(&REGION_LAYOUT, &mut random);
    (0..n)
        .map(|i| {
            let class = i % 64;
            Descriptors {
                object_layout: OBJECT_LAYOUT,
                region_layout: REGION_LAYOUT,
                frame: frame(),
                object: histograms(&OBJECT_LAYOUT, &objects[class], &mut random),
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
                            &regions[(class + r as usize) % 64],
                            &mut random,
                        ),
                    })
                    .collect(),
                adjacency: (0..11).map(|r| [r, r + 1]).collect(),
            }
        })
        .collect()
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    let Ok(url) = std::env::var("MORPHOSEG_BENCH_DB") else {
        println!("scale: MORPHOSEG_BENCH_DB not set (tools/bench_pgvector.py sets it): skipped");
        return;
    };
    let sizes: Vec<usize> = std::env::var("MORPHOSEG_BENCH_OBJECTS")
        .unwrap_or_else(|_| "10000".into())
        .split(',')
        .map(|s| s.trim().parse().unwrap())
        .collect();
    for n in sizes {
        let started = Instant::now();
        let mut builder = IndexBuilder::new(String::new(), OBJECT_LAYOUT, REGION_LAYOUT);
        for (i, d) in synthetic(n, 7).iter().enumerate() {
            builder.add(format!("object{i}"), [0; 32], d).unwrap();
        }
        let (catalog, objects, regions) = builder.finish();
        let built = started.elapsed().as_secs_f64();
        let table = format!("bench{n}");
        let mut db = morphoseg_pgindex::Database::connect(&url, &table).unwrap();
        db.drop_tables().unwrap();
        let started = Instant::now();
        db.push(&catalog, &objects, &regions, &SearchParams::default())
            .unwrap();
        let pushed = started.elapsed().as_secs_f64();
        let bytes = db.size_in_bytes().unwrap();
        let file_bytes = catalog.entries.len() * 64 + objects.rows.len() + regions.blocks.len();
        println!(
            "scale: {n} objects × 12 regions: sections built in {built:.1} s, pushed in {pushed:.1} s; \
             {:.0} MB in the database, about {:.0} MB as a file",
            bytes as f64 / 1e6,
            file_bytes as f64 / 1e6
        );
        let queries = synthetic(50, 99);
        for mode in [Mode::Object, Mode::Regions] {
            let params = SearchParams::default();
            let (mut db_ms, mut file_ms, mut same) = (Vec::new(), Vec::new(), 0usize);
            for q in &queries {
                let query = Query {
                    descriptors: q,
                    regions: None,
                    mode,
                };
                let started = Instant::now();
                let (_, from_db) = db.search(&query, &params).unwrap();
                db_ms.push(started.elapsed().as_secs_f64() * 1e3);
                let started = Instant::now();
                let hits = search(&catalog, &objects, &query, &params, |e| {
                    let info = &catalog.entries[e];
                    let start = info.block_offset as usize;
                    Ok(regions.blocks[start..start + info.block_len as usize].to_vec())
                })
                .unwrap();
                file_ms.push(started.elapsed().as_secs_f64() * 1e3);
                let from_file: Vec<&str> = hits
                    .iter()
                    .map(|h| catalog.entries[h.entry].path.as_str())
                    .collect();
                let from_db: Vec<&str> = from_db.iter().map(|(p, _)| p.as_str()).collect();
                same += usize::from(from_file == from_db);
            }
            db_ms.sort_by(f64::total_cmp);
            file_ms.sort_by(f64::total_cmp);
            println!(
                "scale: {n} objects, {} queries: database p50 {:.1} ms p95 {:.1} ms; \
                 file index (in memory) p50 {:.1} ms p95 {:.1} ms; top 10 identical {same} of {}",
                mode.name(),
                percentile(&db_ms, 0.5),
                percentile(&db_ms, 0.95),
                percentile(&file_ms, 0.5),
                percentile(&file_ms, 0.95),
                queries.len()
            );
        }
        db.drop_tables().unwrap();
    }
}
