//! `morphoseg query INDEX QUERY...`: the indexed objects nearest to each query mesh.

use std::path::PathBuf;

use anyhow::Result;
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
from. Results are best first, ties in index order.")]
pub struct Args {
    /// The index.
    index: PathBuf,
    /// Query meshes.
    #[arg(value_name = "QUERY", required = true)]
    queries: Vec<PathBuf>,
    /// Results per query.
    #[arg(short, long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    k: u32,
    /// How to compare.
    #[arg(long, value_enum, default_value_t)]
    mode: ModeArg,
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
    let mut reader = IndexReader::open(&args.index)?;
    let params = reader.params()?;
    let mode = match args.mode {
        ModeArg::Auto => Mode::Auto,
        ModeArg::Object => Mode::Object,
        ModeArg::Regions => Mode::Regions,
    };
    let warn = |message: &str| global.warn(message);
    let mut all = Vec::with_capacity(args.queries.len());
    for path in &args.queries {
        let (descriptors, _) = describe_mesh(path, &params, args.work.as_deref(), &warn)?;
        let query = Query {
            descriptors: &descriptors,
            regions: args.regions.as_deref(),
            mode,
        };
        let (resolved, found) = reader.query(&query, args.k as usize, path)?;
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
