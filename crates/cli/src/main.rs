//! The `morphoseg` command-line tool: one subcommand per pipeline stage, file IO policy, reports.
//!
//! This is the only crate that prints, parses arguments or uses `anyhow`; the library crates
//! return typed errors and this binary reports each once (`error: …` on stderr, exit code 1;
//! a value outside its option's rule, such as `--resolution 0`, is bad input too; a malformed
//! command line — unknown subcommand or option, missing argument — exits with 2).

mod commands;
mod index_file;
mod outputs;
mod progress;
mod staged;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

/// The stages allocate and free arrays of tens of megabytes in turn; glibc's malloc hands each
/// back to the kernel and faults fresh zeroed pages in for the next (a sixth of a cached re-run
/// at 1.31M faces), where mimalloc keeps and reuses them.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Segment triangle meshes into regions with mathematical morphology.
///
/// Reads OBJ, PLY (ASCII and binary), OFF and STL, keeping the file's vertex and face order.
/// Stages exchange versioned artifacts (`.art`) so each can be rerun or cached.
#[derive(Debug, Parser)]
#[command(
    name = "morphoseg",
    version,
    propagate_version = true,
    max_term_width = 100
)]
struct Cli {
    /// Worker threads (default: all cores; at most four per core). Results do not depend on it.
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    /// Print no warnings, only errors and requested output.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Counts and defects of a mesh: edges, boundary and non-manifold edges and vertices,
    /// components, orientation, Euler characteristic, genus, area, bounding box.
    Info(commands::info::Args),
    /// Convert a mesh between OBJ, PLY, OFF and STL, or into a mesh artifact (`.art`).
    Convert(commands::convert::Args),
    /// Repair a defective mesh into a 2-manifold (local: keeps its faces; voxel: rebuilds a
    /// closed surface), with a map back to its faces.
    Repair(commands::repair::Args),
    /// Per-vertex principal curvatures and directions (Rusinkiewicz or quadric fit), as an
    /// artifact and/or TSV.
    Curvature(commands::curvature::Args),
    /// The dual graph (one node per face, one edge per interior mesh edge) weighted by a
    /// curvature map, as an artifact and/or `u v w` TSV.
    Graph(commands::graph::Args),
    /// Component tree of a mesh's dual graph, its minima ranked by area, depth or volume.
    Tree(commands::tree::Args),
    /// Watershed cut of a mesh's component tree into N regions (or automatically): labels per
    /// face.
    Watershed(commands::watershed::Args),
    /// Tree, filter and watershed of any graph given as a `u v w` edge list; labels per vertex.
    GraphWatershed(commands::graph_watershed::Args),
    /// The whole pipeline: a mesh in, regions out (coloured mesh, .seg, JSON report), with an
    /// optional stage cache.
    Segment(commands::segment::Args),
    /// Segment every model of a Princeton Segmentation Benchmark folder and score it against
    /// the human segmentations (Rand Index, Hamming, Cut Discrepancy, GCE, LCE).
    Psb(commands::psb::Args),
    /// A segmentation against human ones: Cut Discrepancy, Hamming (Rm, Rf), Rand Index, GCE,
    /// LCE as the Princeton benchmark computes them.
    Eval(commands::eval::Args),
    /// A PNG of a mesh and its regions from several sides, drawn in software.
    Render(commands::render::Args),
    /// One self-contained HTML page showing segmented meshes in a browser: orbit, zoom, a
    /// region's id, area and faces on hover or click.
    View(commands::view::Args),
    /// Run a declared pipeline (TOML) over many meshes in parallel, with one progress bar and a
    /// summary.
    Run(commands::run::Args),
    /// Segment meshes named by JSON lines on standard input, one JSON line out for each: the
    /// map step of Spark, Ray or Dask.
    Batch(commands::batch::Args),
    /// Build, extend or inspect a retrieval index: many meshes segmented and described, in
    /// one file.
    Index(commands::index::Args),
    /// The indexed objects nearest to query meshes: whole objects, fragments, chosen regions.
    Query(commands::query::Args),
    /// Retrieval scores on a labelled collection (NN, FT, ST, E, DCG; fragments), per
    /// descriptor and combined, with optional cross-validated weights.
    RetrievalEval(commands::retrieval_eval::Args),
}

/// Options every command sees.
#[derive(Clone, Copy, Debug)]
pub struct Global {
    /// Suppress warnings.
    pub quiet: bool,
}

impl Global {
    /// Prints a warning on stderr unless `--quiet`.
    pub fn warn(self, message: &str) {
        if !self.quiet {
            staged::eprint_line(&format!("warning: {message}"));
        }
    }
}

/// Past a file size limit (`ulimit -f`) the kernel kills a writer with SIGXFSZ, leaving its
/// temporary behind and saying nothing; with the signal caught, the write fails with EFBIG
/// instead, which is reported in one line with the temporary removed.
fn survive_file_size_limit() {
    #[cfg(unix)]
    {
        let caught = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let _unregistered = signal_hook::flag::register(signal_hook::consts::SIGXFSZ, caught);
    }
}

fn main() -> ExitCode {
    survive_file_size_limit();
    let matches = match Cli::command().try_get_matches() {
        Ok(matches) => matches,
        Err(error) if error.kind() == clap::error::ErrorKind::ValueValidation => {
            // One line, like every other bad input: clap's hint to try --help is for usage.
            let text = error.render().to_string();
            staged::eprint_line(text.lines().next().unwrap_or("error: invalid value"));
            return ExitCode::FAILURE;
        }
        Err(error) => error.exit(),
    };
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(error) => error.exit(),
    };
    let sub_matches = matches
        .subcommand()
        .map_or_else(clap::ArgMatches::default, |(_, m)| m.clone());
    let threads = cli.threads.map(|asked| {
        // Results do not depend on the count, but thousands of workers on a few cores spend
        // their time stealing from each other (2,000 took 36 s on a 2-core machine for what
        // takes 0.1 s): more than four per core is no use.
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        let most = 4 * cores;
        if asked > most && !cli.quiet {
            staged::eprint_line(&format!(
                "warning: --threads {asked}: using {most} (four per core of this machine's {cores})"
            ));
        }
        asked.min(most)
    });
    if let Some(threads) = threads
        && let Err(error) = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global()
    {
        staged::eprint_line(&format!("error: cannot start {threads} threads: {error}"));
        return ExitCode::FAILURE;
    }
    let global = Global { quiet: cli.quiet };
    let result = match cli.command {
        Command::Info(args) => commands::info::run(&args, global),
        Command::Convert(args) => commands::convert::run(&args, global),
        Command::Repair(args) => commands::repair::run(&args, global),
        Command::Curvature(args) => commands::curvature::run(&args, global, &sub_matches),
        Command::Graph(args) => commands::graph::run(&args, global, &sub_matches),
        Command::Tree(args) => commands::tree::run(&args, global, &sub_matches),
        Command::Watershed(args) => commands::watershed::run(&args, global, &sub_matches),
        Command::GraphWatershed(args) => commands::graph_watershed::run(&args, global),
        Command::Segment(args) => commands::segment::run(&args, global),
        Command::Psb(args) => commands::psb::run(&args, global),
        Command::Eval(args) => commands::eval::run(&args, global),
        Command::Render(args) => commands::render::run(&args, global),
        Command::View(args) => commands::view::run(&args, global),
        Command::Run(args) => commands::run::run(&args, global),
        Command::Batch(args) => commands::batch::run(&args, global),
        Command::Index(args) => commands::index::run(&args, global),
        Command::Query(args) => commands::query::run(&args, global),
        Command::RetrievalEval(args) => commands::retrieval_eval::run(&args, global),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            staged::eprint_line(&format!("error: {error:#}"));
            ExitCode::FAILURE
        }
    }
}
