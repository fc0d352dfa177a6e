//! `morphoseg query INDEX QUERY...`: the indexed objects nearest to each query mesh.

use std::path::PathBuf;

use anyhow::Result;
use morphoseg_retrieval::index::SearchParams;
use morphoseg_retrieval::{Mode, Query};
use serde::Serialize;

use crate::Global;
use crate::commands::printable;
use morphoseg_pipeline::index::{IndexReader, describe_mesh};

/// How to compare.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// `regions` for an open query (a fragment, a partial scan) or with --regions, else
    /// `object`.
    #[default]
    Auto,
    /// Whole object against whole object.
    Object,
    /// The query's regions matched into each object's.
    Regions,
}

/// Arguments of `morphoseg query`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Each query mesh is segmented and described with the parameters the index was built with
(cached in --work when given). Distances: `object` adds the weighted distance of the whole-
object histograms and the symmetric region-set distance; `regions` assigns the query's regions
one to one to each object's at the least area-weighted cost, so a part finds the whole it came
from. Results are best first, ties in index order.

With --db URL the candidates come from the database's HNSW indexes (`index push`: four times
--candidates per EGI flip) and are ranked by the same exact distances; the results equal the
file index's whenever those rows include the file search's own candidates (95 of 95 rankings on
the labelled subset; on large collections the HNSW recall decides).")]
pub struct Args {
    /// The index file (left out with --db: the first path is then a query).
    index: PathBuf,
    /// Query meshes.
    #[arg(value_name = "QUERY", required_unless_present = "db")]
    queries: Vec<PathBuf>,
    /// Search the index pushed into this PostgreSQL database (`index push`) instead of a file.
    #[arg(long, value_name = "URL")]
    db: Option<String>,
    /// With --db: the prefix of the index's tables.
    #[arg(
        long,
        value_name = "NAME",
        default_value = "morphoseg",
        requires = "db"
    )]
    table: String,
    /// Results per query.
    #[arg(short, long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    k: u32,
    /// How to compare.
    #[arg(long, value_enum, default_value_t)]
    mode: ModeArg,
    /// Objects re-ranked with their regions after the first pass over the object rows (at
    /// least -k): fewer is faster, more finds what the first pass ranks low.
    #[arg(long, value_name = "N", default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..))]
    candidates: u32,
    /// Match only these region labels of the query (as in its `.seg`), comma-separated.
    #[arg(long, value_name = "L,L,...", value_delimiter = ',')]
    regions: Option<Vec<u32>>,
    /// Cache the query meshes' stages here.
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
    /// Print a JSON array, one object per query.
    #[arg(long)]
    json: bool,
}

/// Where the indexed objects are.
enum Source {
    File(IndexReader),
    Database(morphoseg_pgindex::Database),
}

#[derive(Serialize)]
struct Result1 {
    rank: usize,
    path: String,
    distance: f32,
}

#[derive(Serialize)]
struct QueryResults {
    query: String,
    mode: &'static str,
    results: Vec<Result1>,
}

/// Runs `morphoseg query`.
pub fn run(args: &Args, global: Global) -> Result<()> {
    let mode = match args.mode {
        ModeArg::Auto => Mode::Auto,
        ModeArg::Object => Mode::Object,
        ModeArg::Regions => Mode::Regions,
    };
    // With --db, the first positional path is a query too.
    let (mut source, queries) = match &args.db {
        Some(url) => {
            let mut queries = vec![args.index.clone()];
            queries.extend(args.queries.iter().cloned());
            let db = morphoseg_pgindex::Database::connect(url, &args.table)?;
            (Source::Database(db), queries)
        }
        None => (
            Source::File(IndexReader::open(&args.index)?),
            args.queries.clone(),
        ),
    };
    let params = match &mut source {
        Source::File(reader) => reader.params()?,
        Source::Database(db) => morphoseg_pipeline::index::stored_params(&db.pipeline()?)?,
    };
    let warn = |message: &str| global.warn(message);
    let mut all = Vec::with_capacity(queries.len());
    for path in &queries {
        let (descriptors, _) = describe_mesh(path, &params, args.work.as_deref(), &warn)?;
        let query = Query {
            descriptors: &descriptors,
            regions: args.regions.as_deref(),
            mode,
        };
        let search = SearchParams {
            k: args.k as usize,
            candidates: args.candidates as usize,
            ..SearchParams::default()
        };
        let (resolved, found) = match &mut source {
            Source::File(reader) => reader.query_with(&query, &search, path)?,
            Source::Database(db) => db
                .search(&query, &search)
                .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?,
        };
        all.push(QueryResults {
            query: path.display().to_string(),
            mode: resolved.name(),
            results: found
                .into_iter()
                .enumerate()
                .map(|(i, (path, distance))| Result1 {
                    rank: i + 1,
                    path,
                    distance,
                })
                .collect(),
        });
    }
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&all)?)?;
    } else {
        for q in &all {
            crate::outln!("{} ({} mode)", printable(&q.query), q.mode)?;
            for r in &q.results {
                crate::outln!("{:>4}  {:>9.4}  {}", r.rank, r.distance, printable(&r.path))?;
            }
        }
    }
    Ok(())
}
