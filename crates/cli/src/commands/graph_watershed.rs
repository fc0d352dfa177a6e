//! `morphoseg graph-watershed`: the whole tree + filter + watershed pipeline on any graph given
//! as an edge list.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use morphoseg_io::read_edge_list;
use morphoseg_pipeline::cli::GraphOptions;
use morphoseg_pipeline::graph_cut::graph_watershed;
use morphoseg_pipeline::{Report, ms};

use crate::Global;
use crate::staged::Staged;

/// Arguments of `morphoseg graph-watershed`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
EDGES has one edge per line: `u v w` (0-based vertex ids, a finite weight), separated by
spaces or tabs; `#` starts a comment. Parallel edges are allowed, self-loops are not. Without
--regions or --threshold every minimum of the map is a region (the plain watershed cut); with
them, the component tree keeps the most significant minima by --attribute (vertex area 1) and
the cut has exactly that many regions. Every connected component is at least one region.

OUT gets one label per vertex per line (0..k-1, numbered by first vertex). The report
(--report) is JSON with the counts and `timings_ms` per step (read, tree, watershed, write).")]
pub struct Args {
    /// Edge list (`u v w` per line).
    edges: PathBuf,
    /// Number of vertices (default: largest id + 1).
    #[arg(long, value_name = "N")]
    vertices: Option<u32>,
    #[command(flatten)]
    options: GraphOptions,
    /// Write one label per vertex here.
    #[arg(long, value_name = "OUT")]
    labels: PathBuf,
    /// Write a JSON report here.
    #[arg(long, value_name = "R")]
    report: Option<PathBuf>,
    /// Write the component tree here: one `parent altitude` line per node (leaves first, root
    /// last and its own parent).
    #[arg(long, value_name = "FILE")]
    export_tree: Option<PathBuf>,
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    let params = &args.options.params;
    params.check()?;
    let mut staged = Staged::new(&[&args.edges]);
    staged.text(Some(&args.labels))?;
    staged.text(args.report.as_deref())?;
    staged.text(args.export_tree.as_deref())?;
    let graph = read_edge_list(&args.edges, args.vertices)?;
    let read = started.elapsed();
    let what = args.edges.display().to_string();
    let cut = graph_watershed(&graph, params, args.export_tree.is_some(), &what)?;
    if let Some(warning) = &cut.warning {
        global.warn(warning);
    }
    let write_started = Instant::now();
    morphoseg_io::write_seg_to(staged.outputs(), &args.labels, &cut.labels)?;
    if let (Some(path), Some(tree)) = (&args.export_tree, &cut.tree) {
        staged.write(path, |w| {
            for (parent, altitude) in tree.tree.parents.iter().zip(&tree.tree.altitudes) {
                writeln!(w, "{parent} {altitude}")?;
            }
            Ok(())
        })?;
    }
    if let Some(path) = &args.report {
        let mut report = Report::of_steps(
            "graph-watershed",
            args.edges.display().to_string(),
            params,
            GraphOptions::STAGES,
        );
        report.count("vertices", graph.vertex_count);
        report.count("edges", graph.edges.len());
        if let Some(tree) = &cut.tree {
            report.count("components", tree.components);
        }
        report.count("minima", cut.minima);
        report.count("regions", cut.regions);
        report.time("read", ms(read));
        report.time("tree", cut.tree_ms);
        report.time("watershed", cut.cut_ms);
        report.time("write", ms(write_started.elapsed()));
        report.finish(started);
        staged.line(path, &report.to_json())?;
    }
    staged.finish()
}
