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
--candidates, at most 1,000, by the histogram parts without the EGI) and are ranked by the same
exact distances; the results equal the file index's whenever those rows include the file
search's own candidates (95 of 95 rankings on the labelled subset; on large collections the
HNSW recall decides: 37 of 50 top-10 lists at 10^6 synthetic objects).")]
#[command(group = clap::ArgGroup::new("shown").args(["html", "png"]).multiple(true))]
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
    /// Write a picture of the query beside its first results (at most 5), segmented as the
    /// index was, one view each, left to right; one query only.
    #[arg(long, value_name = "PICTURE.png")]
    png: Option<PathBuf>,
    /// With --html or --png: the axis drawn upright (auto: each mesh's longest side).
    #[arg(long, value_enum, default_value_t, requires = "shown")]
    up: crate::commands::render::UpAxis,
}

/// Results a query picture shows beside the query, and the side of each one's square (px).
const PICTURE_RESULTS: usize = 5;
const PICTURE_TILE: u32 = 320;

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
    check_shown(args, queries.len())?;
    let inputs: Vec<&Path> = queries.iter().map(PathBuf::as_path).collect();
    let mut staged = Staged::new(&inputs);
    staged.work_folder(args.work.as_deref());
    staged.file(args.html.as_deref())?;
    staged.file(args.png.as_deref())?;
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
        if args.html.is_some() || args.png.is_some() {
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
    if let Some(query) = query_shown {
        write_shown(staged, query, &all[0].results, &params, args, global)?;
    }
    print_results(&all, args.json)
}

/// Refuses a page or a picture that cannot be written, before any work.
fn check_shown(args: &Args, queries: usize) -> Result<()> {
    if let Some(page) = &args.html {
        view::check_page_name(page)?;
    }
    if let Some(picture) = &args.png
        && !picture
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        anyhow::bail!("{}: --png writes a PNG file (.png)", picture.display());
    }
    for (option, given) in [
        ("--html", args.html.is_some()),
        ("--png", args.png.is_some()),
    ] {
        if given && queries != 1 {
            anyhow::bail!(
                "{option} shows one query and its results, and {queries} queries were given"
            );
        }
    }
    Ok(())
}

/// Stages the page and the picture of `query` beside its first results, then the whole
/// command's outputs, and says what was written on standard error (standard output holds the
/// results).
fn write_shown(
    mut staged: Staged,
    query: Shown,
    results: &[Result1],
    params: &PipelineParams,
    args: &Args,
    global: Global,
) -> Result<()> {
    let most = if args.html.is_some() {
        PAGE_RESULTS
    } else {
        PICTURE_RESULTS
    };
    let shown = shown_results(query, results, most, params, args, global)?;
    let mut lines = Vec::new();
    if let Some(picture) = &args.png {
        write_query_picture(
            &mut staged,
            picture,
            &shown[..=PICTURE_RESULTS.min(shown.len() - 1)],
            args,
        )?;
        lines.push(format!(
            "wrote {} (the query and {})",
            picture.display(),
            super::plural(
                shown.len().min(PICTURE_RESULTS + 1) - 1,
                "result",
                "results"
            )
        ));
    }
    if let Some(page) = &args.html {
        let options = morphoseg_view::PageOptions {
            title: String::new(),
            max_faces: view::PAGE_MAX_FACES,
            up: args.up.index(),
        };
        let summaries = view::write_view(&mut staged, page, &shown, options)?;
        lines.push(view::summary_line(page, &summaries));
    }
    staged.finish()?;
    // Standard output holds the results.
    if !global.quiet {
        for line in &lines {
            crate::staged::eprint_line(line);
        }
    }
    Ok(())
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

/// `query` and its first `most` results, each segmented as the index was.
fn shown_results(
    query: Shown,
    results: &[Result1],
    most: usize,
    params: &PipelineParams,
    args: &Args,
    global: Global,
) -> Result<Vec<Shown>> {
    let mut shown = vec![query];
    for r in results.iter().take(most) {
        let path = Path::new(&r.path);
        let (mesh, labels) = view::segmented(path, params, args.work.as_deref(), global)
            .with_context(|| format!("cannot show result {} ({})", r.rank, path.display()))?;
        shown.push(Shown {
            title: format!("{}. {} · {:.4}", r.rank, view::file_name(path), r.distance),
            mesh,
            labels,
        });
    }
    Ok(shown)
}

/// Stages a picture of `shown` side by side, one square view each.
fn write_query_picture(
    staged: &mut Staged,
    picture: &Path,
    shown: &[Shown],
    args: &Args,
) -> Result<()> {
    let options = morphoseg_render::RenderOptions {
        width: PICTURE_TILE,
        height: PICTURE_TILE,
        views: 1,
        up: args.up.index(),
    };
    let tiles = shown
        .iter()
        .map(|s| {
            morphoseg_render::render(&s.mesh.mesh, Some(&s.labels), &options)
                .with_context(|| format!("cannot draw {} on {}", s.title, picture.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    let image = morphoseg_render::Image::side_by_side(&tiles);
    staged.write(picture, |w| crate::commands::render::write_png(w, &image))
}
