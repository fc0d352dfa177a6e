//! `morphoseg query INDEX QUERY...`: the indexed objects nearest to each query mesh.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use morphoseg_retrieval::index::SearchParams;
use morphoseg_retrieval::{Mode, Query};
use serde::Serialize;

use crate::Global;
use crate::commands::printable;
use crate::commands::view::{self, Shown};
use crate::staged::Staged;
use morphoseg_pipeline::index::{IndexReader, describe_run};
use morphoseg_pipeline::{PipelineParams, Segmented};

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
    /// Write a page showing the query beside its first results (at most 8), segmented as the
    /// index was (see `morphoseg view`); one query only.
    #[arg(long, value_name = "PAGE.html")]
    html: Option<PathBuf>,
    /// With --html: the axis the page's cameras keep up (auto: each mesh's longest side).
    #[arg(long, value_enum, default_value_t, requires = "html")]
    up: crate::commands::render::UpAxis,
}

/// Results a query page shows beside the query: one browser WebGL context each, and browsers
/// allow about 16.
const PAGE_RESULTS: usize = 8;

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
    if let Some(page) = &args.html {
        view::check_page_name(page)?;
        if queries.len() != 1 {
            anyhow::bail!(
                "--html shows one query and its results, and {} queries were given",
                queries.len()
            );
        }
    }
    let inputs: Vec<&Path> = queries.iter().map(PathBuf::as_path).collect();
    let mut staged = Staged::new(&inputs);
    staged.work_folder(args.work.as_deref());
    staged.file(args.html.as_deref())?;
    let params = match &mut source {
        Source::File(reader) => reader.params()?,
        Source::Database(db) => morphoseg_pipeline::index::stored_params(&db.pipeline()?)?,
    };
    let mut all = Vec::with_capacity(queries.len());
    let mut query_shown = None;
    for path in &queries {
        let stages = crate::progress::Stages::new(path, global);
        let mut run = stages.open(path, &params, args.work.as_deref())?;
        let (descriptors, _) = describe_run(&mut run)?;
        if args.html.is_some() {
            let result = Segmented::of(&mut run)?;
            query_shown = Some(Shown {
                title: format!("query: {}", view::file_name(path)),
                labels: result.per_input_triangle(),
                mesh: result.input,
            });
        }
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
    if let (Some(page), Some(query)) = (&args.html, query_shown) {
        let summaries = write_query_page(
            &mut staged,
            page,
            query,
            &all[0].results,
            &params,
            args,
            global,
        )?;
        staged.finish()?;
        // Standard output holds the results.
        if !global.quiet {
            crate::staged::eprint_line(&view::summary_line(page, &summaries));
        }
    }
    print_results(&all, args.json)
}

fn print_results(all: &[QueryResults], json: bool) -> Result<()> {
    if json {
        crate::outln!("{}", serde_json::to_string_pretty(all)?)?;
    } else {
        for q in all {
            crate::outln!("{} ({} mode)", printable(&q.query), q.mode)?;
            for r in &q.results {
                crate::outln!("{:>4}  {:>9.4}  {}", r.rank, r.distance, printable(&r.path))?;
            }
        }
    }
    Ok(())
}

/// Stages the page of `query` beside its first [`PAGE_RESULTS`] results, each segmented as the
/// index was.
fn write_query_page(
    staged: &mut Staged,
    page: &Path,
    query: Shown,
    results: &[Result1],
    params: &PipelineParams,
    args: &Args,
    global: Global,
) -> Result<Vec<morphoseg_view::PanelSummary>> {
    let mut shown = vec![query];
    for r in results.iter().take(PAGE_RESULTS) {
        let path = Path::new(&r.path);
        let (mesh, labels) = view::segmented(path, params, args.work.as_deref(), global)
            .with_context(|| format!("cannot show result {} on {}", r.rank, page.display()))?;
        shown.push(Shown {
            title: format!("{}. {} · {:.4}", r.rank, view::file_name(path), r.distance),
            mesh,
            labels,
        });
    }
    let options = morphoseg_view::PageOptions {
        title: String::new(),
        max_faces: view::PAGE_MAX_FACES,
        up: args.up.index(),
    };
    view::write_view(staged, page, &shown, options)
}
