//! `morphoseg index build|add|merge|push|info`: a retrieval index of many meshes in one file.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Result, bail};
use morphoseg_descriptors::{OBJECT_LAYOUT, REGION_LAYOUT};
use morphoseg_mesh::descriptors::{DescriptorLayout, Part};
use morphoseg_retrieval::IndexBuilder;
use serde::Serialize;

use crate::Global;
use crate::commands::plural;
use morphoseg_pipeline::index::{DescribedMesh, IndexLock, IndexReader};
use morphoseg_pipeline::{PipelineParams, Report};

use crate::index_file::{mesh_paths, write_index};
use crate::progress;
use crate::staged::Staged;

/// Arguments of `morphoseg index`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: IndexCommand,
}

#[derive(Debug, clap::Subcommand)]
enum IndexCommand {
    /// Segment, describe and index meshes (in parallel) into a new index file.
    Build(Box<BuildArgs>),
    /// Add meshes to an index, processed with the index's own parameters.
    Add(AddArgs),
    /// Join index shards (built with the same parameters) into one index.
    Merge(MergeArgs),
    /// Write an index's objects into PostgreSQL with pgvector (HNSW), for `query --db`.
    Push(PushArgs),
    /// What an index holds: objects, regions, layouts, parameters, sizes.
    Info(InfoArgs),
}

/// The default of a segment option where segmentations feed retrieval (`index build`,
/// `retrieval-eval`): `RETRIEVAL_DEFAULTS`' value for it, the segmentation the retrieval
/// weights were fitted on.
pub fn retrieval_default(arg: clap::Arg) -> clap::Arg {
    let pinned = morphoseg_pipeline::index::RETRIEVAL_DEFAULTS
        .iter()
        .find(|(key, _)| arg.get_id() == *key);
    match pinned {
        Some((_, value)) => arg.default_value(*value),
        None => arg,
    }
}

/// Arguments of `morphoseg index build`.
#[derive(Debug, clap::Args)]
#[command(mut_args(retrieval_default))]
#[command(after_long_help = "\
Every mesh goes through the segment pipeline (with the segment options given here, cached in
--work when given) and the descriptor stage; the index stores the options, and `index add` and
`query` process their meshes with them. Two defaults differ from `segment`'s: --sharp and
--part-merge are 0, the segmentation the retrieval weights were fitted on (with segment's
--part-merge 2 --sharp 0.5 and the weights refit, fragments of four kinds find their source
first 79 % of the time on the shared labelled subset instead of 84 %, cross-validated; with
the thickness contrast, --merge-thickness 2, the cross-validated DCG drops from 0.876 to
0.853).

Each mesh is also stored as seen from --views directions spread over the sphere (12 by
default): per direction, the faces it sees, segmented and described like a query. A fragment
query's distance to an object is the least of its distances to the object and to each view,
which on the shared labelled subset takes fragments of four kinds from 84 % to 89 % source
first (the object weights), 91 % with the fragment weights that region-by-region queries use
(92 % cross-validated); whole-object queries do not use them. They make the build about 11×
slower and the index about 18× larger; `--views 0` stores none. `index add` uses the index's
own number.

A mesh that fails is reported and skipped; the index
holds the others and the exit code is 1. The index is written only when the command has
finished, so an interrupted or failed build never leaves a partial file under its name.")]
pub struct BuildArgs {
    /// Mesh files (OBJ, PLY, OFF, STL, optionally gzip-compressed).
    #[arg(value_name = "MESH")]
    meshes: Vec<PathBuf>,
    /// A file listing more meshes, one path a line (relative to the current directory;
    /// blank lines and lines starting with # are skipped).
    #[arg(long, value_name = "FILE")]
    list: Option<PathBuf>,
    /// The index file to write.
    #[arg(short, long, value_name = "INDEX")]
    output: PathBuf,
    /// Cache every stage's artifact here, per mesh.
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
    /// Also store each mesh seen from N directions spread over the sphere (its partial scans,
    /// each segmented and described): a fragment query's distance to an object is then the
    /// nearer of the object and its nearest view. 0 for none (against 12: a build about 11×
    /// faster and an index about 18× smaller; fragments find their source less often).
    #[arg(long, value_name = "N", default_value_t = morphoseg_pipeline::index::DEFAULT_VIEWS,
          value_parser = clap::value_parser!(u16).range(0..=64))]
    views: u16,
    #[command(flatten)]
    params: PipelineParams,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `morphoseg index add`.
#[derive(Debug, clap::Args)]
pub struct AddArgs {
    /// The index to extend (replaced atomically when the command has finished).
    index: PathBuf,
    /// Mesh files to add.
    #[arg(value_name = "MESH")]
    meshes: Vec<PathBuf>,
    /// A file listing more meshes, one path a line.
    #[arg(long, value_name = "FILE")]
    list: Option<PathBuf>,
    /// Cache every stage's artifact here, per mesh.
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `morphoseg index merge`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
The merged index holds the shards' objects in the order given, and is byte for byte the
index that `index build` over the same meshes in the same order writes: build shards in
parallel (one job per shard, on one machine or many), then merge them. Shards must have been
built with the same effective parameters (the first difference is named) and descriptor
layouts. An object whose path an earlier shard already holds is skipped with a warning (an
index holds a path once, as `index add` keeps it). No shard is ever overwritten.")]
pub struct MergeArgs {
    /// The index shards, in order.
    #[arg(value_name = "SHARD", required = true)]
    shards: Vec<PathBuf>,
    /// The index file to write.
    #[arg(short, long, value_name = "INDEX")]
    output: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `morphoseg index push`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Writes every object of INDEX into TABLE_objects (created with its HNSW indexes on first use,
with TABLE_meta holding the index's parameters): the catalogue entry, the quantised row and
region block, and two ranking vectors (the row's histogram parts, without the EGI, scaled by
the square roots of the object and the regions mode's weights, compared by L2). The rows go in
by one binary COPY; the HNSW indexes are built once, after the first push's rows (on 2 cores
under a minute for 10⁵ objects, 13 minutes for 10⁶). Objects whose path is in the table
already are skipped, so shards can be pushed one after another; an index of other parameters,
layouts or weights is refused. One transaction: all or nothing. `query --db URL` then takes
its candidates from the database and ranks them exactly as the file index does.

URL is a libpq URL or key=value string, e.g. postgresql://user@host/db or host=/tmp/pg
dbname=postgres; the database needs the pgvector extension (CREATE EXTENSION vector is run).")]
pub struct PushArgs {
    /// The index file.
    index: PathBuf,
    /// The database.
    #[arg(long, value_name = "URL")]
    db: String,
    /// Prefix of the tables.
    #[arg(long, value_name = "NAME", default_value = "morphoseg")]
    table: String,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

/// Arguments of `morphoseg index info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// The index.
    index: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

/// Runs `morphoseg index …`.
pub fn run(args: &Args, global: Global) -> Result<()> {
    match &args.command {
        IndexCommand::Build(a) => build(a, global),
        IndexCommand::Add(a) => add(a, global),
        IndexCommand::Merge(a) => merge(a, global),
        IndexCommand::Push(a) => push(a, global),
        IndexCommand::Info(a) => info(a),
    }
}

#[derive(Serialize)]
struct Failure {
    path: String,
    error: String,
}

/// What `index build` and `index add` did.
struct Summary {
    command: &'static str,
    index: String,
    parameters: serde_json::Value,
    objects: usize,
    added: usize,
    failed: Vec<Failure>,
    bytes: u64,
    started: Instant,
}

type Described = morphoseg_pipeline::Result<DescribedMesh>;

/// Describes every mesh with its views in parallel (results in input order), with one
/// progress bar.
fn describe_all(
    paths: &[PathBuf],
    params: &PipelineParams,
    views: u16,
    work: Option<&Path>,
    global: Global,
) -> Vec<Described> {
    let bar = progress::bar(paths.len() as u64, "describing", global);
    let warn = |message: &str| global.warn(message);
    let results =
        morphoseg_pipeline::index::describe_all(paths, params, views, work, &warn, &|| {
            bar.inc(1);
        });
    bar.finish_and_clear();
    results
}

/// Adds what was described to `builder`; returns the failures (reported on stderr as they are
/// found, in input order).
fn add_described(
    builder: &mut IndexBuilder,
    paths: &[PathBuf],
    described: Vec<Described>,
) -> Vec<Failure> {
    let mut failures = Vec::new();
    for (path, result) in paths.iter().zip(described) {
        let shown = path.display().to_string();
        let outcome = result
            .and_then(|described| described.add_to(builder, &shown))
            .map_err(anyhow::Error::from);
        if let Err(error) = outcome {
            // Printed even with --quiet: a skipped mesh changes the exit code. (A single mesh's
            // error is the command's own.)
            if paths.len() > 1 {
                crate::staged::eprint_line(&format!("error: {error:#}"));
            }
            failures.push(Failure {
                path: shown,
                error: format!("{error:#}"),
            });
        }
    }
    failures
}

/// The outputs of an index command: `output`, which none of the meshes may be.
fn index_output(output: &Path, meshes: &[PathBuf], work: Option<&Path>) -> Result<Staged> {
    let inputs: Vec<&Path> = meshes.iter().map(PathBuf::as_path).collect();
    let mut staged = Staged::new(&inputs);
    staged.work_folder(work);
    staged.file(Some(output))?;
    Ok(staged)
}

fn report(summary: &Summary, json: bool, global: Global) -> Result<()> {
    if json {
        let mut report = Report {
            command: summary.command,
            file: summary.index.clone(),
            parameters: summary.parameters.clone(),
            warnings: summary
                .failed
                .iter()
                .map(|f| format!("{}: {}", f.path, f.error))
                .collect(),
            ..Report::default()
        };
        report.count("objects", summary.objects);
        report.count("added", summary.added);
        report.count("failed", summary.failed.len());
        report.count("bytes", summary.bytes);
        report.detail("failed", &summary.failed);
        report.finish(summary.started);
        crate::outln!("{}", report.to_json())?;
    } else if !global.quiet {
        let failed = if summary.failed.is_empty() {
            String::new()
        } else {
            format!(", {} failed", summary.failed.len())
        };
        crate::outln!(
            "{}: {} ({} added{failed}), {}, {:.1} s",
            summary.index,
            plural(summary.objects, "object", "objects"),
            summary.added,
            human_bytes(summary.bytes),
            summary.started.elapsed().as_secs_f64()
        )?;
    }
    if summary.failed.is_empty() {
        Ok(())
    } else {
        bail!(
            "{} of {} meshes failed (the index holds the others)",
            summary.failed.len(),
            summary.added + summary.failed.len()
        )
    }
}

/// `42 kB`, `3.1 MB`.
fn human_bytes(bytes: u64) -> String {
    match bytes {
        b if b < 1_000 => format!("{b} bytes"),
        b if b < 1_000_000 => format!("{:.0} kB", b as f64 / 1e3),
        b => format!("{:.1} MB", b as f64 / 1e6),
    }
}

fn build(args: &BuildArgs, global: Global) -> Result<()> {
    let started = Instant::now();
    args.params.check()?;
    super::warn_ignored(&args.params, global);
    let paths = mesh_paths(&args.meshes, args.list.as_deref())?;
    let mut staged = index_output(&args.output, &paths, args.work.as_deref())?;
    let described = describe_all(
        &paths,
        &args.params,
        args.views,
        args.work.as_deref(),
        global,
    );
    let mut builder = IndexBuilder::new(
        args.params.to_toml(),
        OBJECT_LAYOUT,
        REGION_LAYOUT,
        args.views,
    );
    let failed = add_described(&mut builder, &paths, described);
    if let [only] = &failed[..]
        && paths.len() == 1
    {
        bail!("{}", only.error);
    }
    if builder.is_empty() {
        bail!(
            "no mesh could be indexed ({} failed); nothing written",
            failed.len()
        );
    }
    let objects = builder.len();
    let bytes = write_index(&mut staged, &args.output, builder)?;
    staged.finish()?;
    report(
        &Summary {
            command: "index build",
            index: args.output.display().to_string(),
            parameters: args.params.to_json(),
            objects,
            added: objects,
            failed,
            bytes,
            started,
        },
        args.json,
        global,
    )
}

fn add(args: &AddArgs, global: Global) -> Result<()> {
    let started = Instant::now();
    let known_paths = |reader: &IndexReader| -> std::collections::BTreeSet<String> {
        reader
            .catalog
            .entries
            .iter()
            .map(|e| e.path.clone())
            .collect()
    };
    let reader = IndexReader::open(&args.index)?;
    let params = reader.params()?;
    let views = reader.catalog.views;
    let asked = mesh_paths(&args.meshes, args.list.as_deref())?;
    let mut staged = index_output(&args.index, &asked, args.work.as_deref())?;
    let known = known_paths(&reader);
    drop(reader);
    let mut paths = asked.clone();
    paths.retain(|p| !known.contains(&p.display().to_string()));
    // The meshes are described without the hold, which is taken for the read, extend and
    // replace only: concurrent adds run side by side and none loses another's objects.
    let described = describe_all(&paths, &params, views, args.work.as_deref(), global);
    let _hold = IndexLock::acquire(&args.index)?;
    let reader = IndexReader::open(&args.index)?;
    if reader.params()? != params || reader.catalog.views != views {
        bail!(
            "{}: the index was rebuilt with other parameters while these meshes were described; run the command again",
            args.index.display()
        );
    }
    let known = known_paths(&reader);
    let mut builder = reader.into_builder()?;
    let before = builder.len();
    for path in &asked {
        let shown = path.display().to_string();
        if known.contains(&shown) {
            global.warn(&format!("{shown}: already in the index; skipped"));
        }
    }
    let (paths, described): (Vec<PathBuf>, Vec<_>) = paths
        .into_iter()
        .zip(described)
        .filter(|(p, _)| !known.contains(&p.display().to_string()))
        .unzip();
    let failed = add_described(&mut builder, &paths, described);
    if let [only] = &failed[..]
        && paths.len() == 1
    {
        bail!("{}", only.error);
    }
    let objects = builder.len();
    let bytes = write_index(&mut staged, &args.index, builder)?;
    staged.finish()?;
    report(
        &Summary {
            command: "index add",
            index: args.index.display().to_string(),
            parameters: params.to_json(),
            objects,
            added: objects - before,
            failed,
            bytes,
            started,
        },
        args.json,
        global,
    )
}

fn merge(args: &MergeArgs, global: Global) -> Result<()> {
    let started = Instant::now();
    let mut staged = index_output(&args.output, &args.shards, None)?;
    let merged = morphoseg_pipeline::index::merge_indexes(&args.shards)?;
    for path in &merged.duplicates {
        global.warn(&format!("{path}: already in an earlier shard; skipped"));
    }
    let objects = merged.builder.len();
    let bytes = write_index(&mut staged, &args.output, merged.builder)?;
    staged.finish()?;
    report(
        &Summary {
            command: "index merge",
            index: args.output.display().to_string(),
            parameters: merged.params.to_json(),
            objects,
            added: objects,
            failed: Vec::new(),
            bytes,
            started,
        },
        args.json,
        global,
    )
}

fn push(args: &PushArgs, global: Global) -> Result<()> {
    let started = Instant::now();
    let (catalog, objects, regions) = IndexReader::open(&args.index)?.into_builder()?.finish();
    let mut db = morphoseg_pgindex::Database::connect(&args.db, &args.table)?;
    let line = progress::spinner(
        format!(
            "pushing {} (a first push also builds the HNSW indexes: 13 minutes for 10⁶ objects on 2 cores)",
            plural(catalog.entries.len(), "object", "objects")
        ),
        global,
    );
    let pushed = db.push(
        &catalog,
        &objects,
        &regions,
        &morphoseg_retrieval::index::SearchParams::default(),
    );
    line.finish_and_clear();
    let pushed = pushed?;
    if args.json {
        let summary = serde_json::json!({
            "command": "index push",
            "index": args.index.display().to_string(),
            "table": args.table,
            "counts": {"added": pushed.added, "skipped": pushed.skipped, "objects": pushed.objects},
            "milliseconds": started.elapsed().as_secs_f64() * 1e3,
        });
        crate::outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else if !global.quiet {
        crate::outln!(
            "{} → table {}: {} added, {} already there, {} in all, {:.1} s",
            args.index.display(),
            args.table,
            pushed.added,
            pushed.skipped,
            plural(pushed.objects, "object", "objects"),
            started.elapsed().as_secs_f64()
        )?;
    }
    Ok(())
}

#[derive(Serialize)]
struct Info {
    index: String,
    objects: usize,
    regions: u64,
    mean_regions: f64,
    /// Directions each object was seen from, and the views stored in all.
    view_directions: u16,
    views: u64,
    open_objects: usize,
    object_bytes: usize,
    /// The region table: the objects' blocks, and their views (which only fragment queries
    /// read).
    region_bytes: u64,
    view_bytes: u64,
    file_bytes: u64,
    /// Bins per histogram part, and the EGI sphere's level.
    object_layout: serde_json::Map<String, serde_json::Value>,
    region_layout: serde_json::Map<String, serde_json::Value>,
    pipeline: serde_json::Value,
}

/// Bins per part by the parts' report names, and the EGI sphere's subdivision level.
fn layout_json(layout: DescriptorLayout) -> serde_json::Map<String, serde_json::Value> {
    let mut map: serde_json::Map<String, serde_json::Value> = Part::ALL
        .iter()
        .map(|&p| (p.name().to_owned(), layout.bins(p).into()))
        .collect();
    map.insert("egi_level".to_owned(), layout.egi_level.into());
    map
}

/// `cords-alpha 16, …, egi 162 (level 2), …`.
fn layout_text(layout: DescriptorLayout) -> String {
    Part::ALL
        .iter()
        .map(|&p| match p {
            Part::Egi => format!("egi {} (level {})", layout.bins(p), layout.egi_level),
            _ => format!("{} {}", p.name(), layout.bins(p)),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn info(args: &InfoArgs) -> Result<()> {
    let reader = IndexReader::open(&args.index)?;
    let catalog = &reader.catalog;
    let params = reader.params()?;
    let regions: u64 = catalog.entries.iter().map(|e| u64::from(e.regions)).sum();
    let objects = catalog.entries.len();
    let info = Info {
        index: args.index.display().to_string(),
        objects,
        regions,
        mean_regions: regions as f64 / objects.max(1) as f64,
        view_directions: catalog.views,
        views: catalog.entries.iter().map(|e| u64::from(e.views)).sum(),
        open_objects: catalog
            .entries
            .iter()
            .filter(|e| e.boundary_fraction > 0.0)
            .count(),
        object_bytes: reader.objects.rows.len(),
        region_bytes: catalog.entries.iter().map(|e| u64::from(e.block_len)).sum(),
        view_bytes: catalog.entries.iter().map(|e| u64::from(e.views_len)).sum(),
        file_bytes: std::fs::metadata(&args.index).map_or(0, |m| m.len()),
        object_layout: layout_json(catalog.object_layout),
        region_layout: layout_json(catalog.region_layout),
        pipeline: params.to_json(),
    };
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&info)?)?;
    } else {
        crate::outln!("index         {}", info.index)?;
        crate::outln!(
            "objects       {} ({} open)",
            info.objects,
            info.open_objects
        )?;
        crate::outln!(
            "regions       {} ({:.1} per object)",
            info.regions,
            info.mean_regions
        )?;
        crate::outln!(
            "views         {} ({} directions per object)",
            info.views,
            info.view_directions
        )?;
        crate::outln!(
            "size          {} in all: {} object rows, {} region blocks, {} views",
            human_bytes(info.file_bytes),
            human_bytes(info.object_bytes as u64),
            human_bytes(info.region_bytes),
            human_bytes(info.view_bytes)
        )?;
        crate::outln!("object bins   {}", layout_text(catalog.object_layout))?;
        crate::outln!("region bins   {}", layout_text(catalog.region_layout))?;
        crate::outln!(
            "pipeline      {}",
            morphoseg_pipeline::describe_value(&info.pipeline)
        )?;
    }
    Ok(())
}
