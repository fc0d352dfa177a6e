//! `morphoseg tree`: the component tree of a graph, its minima ranked by an attribute, and the
//! filtered map that keeps the most significant ones.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use morphoseg_core::artifact::{self, DualGraph, TreeArtifact};
use serde::Serialize;

use crate::Global;
use crate::stages::{FilterOptions, StageKey, tree_params};

/// Arguments of `morphoseg tree`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
The component tree (min-tree) of the graph's edge map is built by Kruskal and union-find:
each node is a connected component of the edges at or below its level. Every minimum of the
map gets an extinction value for the attribute (its area, depth or volume when it meets a more
significant basin); --regions N keeps the N largest, --threshold T those of at least T (ties:
the minimum formed first in edge order wins). Areas are the mesh's face areas.

The artifact holds the tree and the filtered map F′ (removed branches raised to the level
where they meet a kept one): `morphoseg watershed tree.art` cuts it into exactly the kept
regions.")]
pub struct Args {
    /// Graph artifact (from `morphoseg graph`).
    graph: PathBuf,
    #[command(flatten)]
    filter: FilterOptions,
    /// Write the tree artifact here.
    #[arg(short, long, value_name = "FILE")]
    output: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Summary {
    file: String,
    attribute: &'static str,
    vertices: u32,
    edges: usize,
    tree_nodes: usize,
    components: u32,
    minima: usize,
    kept_minima: u32,
    timings_ms: Timings,
}

#[derive(Serialize)]
struct Timings {
    load: f64,
    tree: f64,
    write: f64,
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    let (header, dual) = artifact::read::<DualGraph>(&args.graph)
        .with_context(|| "`morphoseg tree` reads the graph artifact of `morphoseg graph`")?;
    let load = started.elapsed();
    let params = args.filter.params();
    let computed = Instant::now();
    let filtered = morphoseg_comptree::component_tree(&dual.graph, Some(&dual.face_areas), &params)
        .with_context(|| format!("{}: component tree", args.graph.display()))?;
    let tree_time = computed.elapsed();
    for warning in args.filter.warnings(&filtered) {
        global.warn(&warning);
    }
    let written = Instant::now();
    let key = StageKey {
        input: header.input_digest,
        params: header.params_digest,
    }
    .then(&tree_params(args.filter));
    let summary = Summary {
        file: args.graph.display().to_string(),
        attribute: params.attribute.name(),
        vertices: dual.graph.vertex_count,
        edges: dual.graph.edges.len(),
        tree_nodes: filtered.tree.len(),
        components: filtered.components,
        minima: filtered.minima.len(),
        kept_minima: filtered.kept,
        timings_ms: Timings {
            load: ms(load),
            tree: ms(tree_time),
            write: 0.0,
        },
    };
    let art = TreeArtifact {
        graph: dual.graph,
        vertex_areas: dual.face_areas,
        tree: filtered.tree,
        attribute: params.attribute.name().to_owned(),
        minima: filtered.minima.len() as u32,
        kept_minima: filtered.kept,
        filtered_weights: filtered.filtered_weights,
    };
    artifact::write(&args.output, &art, key.input, key.params)?;
    let summary = Summary {
        timings_ms: Timings {
            write: ms(written.elapsed()),
            ..summary.timings_ms
        },
        ..summary
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: {} minima, {} kept by {} ({} tree nodes, {} components), {:.0} ms",
            summary.file,
            summary.minima,
            summary.kept_minima,
            summary.attribute,
            summary.tree_nodes,
            summary.components,
            summary.timings_ms.tree
        );
    }
    Ok(())
}

pub fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}
