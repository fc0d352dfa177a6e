//! `morphoseg graph`: the dual graph of a mesh weighted by a curvature map.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use morphoseg_core::artifact::{self, DualGraph};
use morphoseg_core::io::write_atomically;
use morphoseg_core::maps::CurvatureMap;
use morphoseg_graph::{GraphParams, dual_graph};
use serde::Serialize;

use crate::Global;
use crate::stages::{CurvatureOptions, graph_params, load_curvature};

/// Arguments of `morphoseg graph`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Node i of the graph is face i of the mesh; each mesh edge shared by exactly two faces is one
edge, weighted by the map of the curvatures averaged over the mesh edge's two endpoints.
Curvatures are first multiplied by the mesh's characteristic length sqrt(area / 4π), so the
weights do not change when the mesh is scaled. Boundary edges have no dual edge; a
non-manifold edge (three or more faces) is an error.

Maps: h = (k1+k2)/2, k = k1·k2, d = sqrt(k1²+k2²), hinv = π/2 − arctan(H) (the method's
map: high on concave creases), m = max(k1², k2²), si = shape index, c = curvedness.

The TSV (--export-tsv) starts with a `#` comment line, then one `u v w` row per edge (tab
separated): the input format of `morphoseg graph-watershed`.")]
pub struct Args {
    /// Mesh file or mesh artifact (curvature is computed), or a curvature artifact.
    input: PathBuf,
    /// Curvature map of each edge.
    #[arg(long, value_parser = parse_map, default_value = "hinv")]
    map: CurvatureMap,
    #[command(flatten)]
    curvature: CurvatureOptions,
    /// Write the graph artifact here.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Write one `u v w` row per edge here.
    #[arg(long, value_name = "FILE")]
    export_tsv: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

pub fn parse_map(name: &str) -> Result<CurvatureMap, String> {
    CurvatureMap::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = CurvatureMap::ALL.iter().map(|m| m.name()).collect();
        format!("unknown map `{name}` (one of {})", names.join(", "))
    })
}

#[derive(Serialize)]
struct Summary {
    file: String,
    map: &'static str,
    curvature: String,
    vertices: u32,
    edges: usize,
    weight_min: f64,
    weight_max: f64,
    timings_ms: Timings,
}

#[derive(Serialize)]
struct Timings {
    load: f64,
    curvature: f64,
    graph: f64,
}

pub fn run(args: &Args, global: Global, matches: &clap::ArgMatches) -> Result<()> {
    let options_given = crate::stages::curvature_options_given(matches);
    let curvature = load_curvature(&args.input, args.curvature, options_given, |w| {
        global.warn(w);
    })?;
    let started = std::time::Instant::now();
    let art = &curvature.artifact;
    let mut dual = dual_graph(
        &art.mesh,
        &art.field,
        &GraphParams {
            map: args.map,
            ..GraphParams::default()
        },
    )
    .with_context(|| format!("{}: dual graph", args.input.display()))?;
    dual.polygon_of_face.clone_from(&art.polygon_of_face);
    let graph_time = started.elapsed();
    let key = curvature.key.then(&graph_params(args.map));
    if let Some(path) = &args.output {
        artifact::write(path, &dual, key.input, key.params)?;
    }
    if let Some(path) = &args.export_tsv {
        write_tsv(path, &dual).with_context(|| format!("cannot write {}", path.display()))?;
    }
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let weights = &dual.graph.weights;
    let summary = Summary {
        file: args.input.display().to_string(),
        map: args.map.name(),
        curvature: art.method.clone(),
        vertices: dual.graph.vertex_count,
        edges: weights.len(),
        weight_min: weights.iter().copied().fold(f64::INFINITY, f64::min),
        weight_max: weights.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        timings_ms: Timings {
            load: ms(curvature.load_time),
            curvature: ms(curvature.compute_time),
            graph: ms(graph_time),
        },
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "{}: {} nodes, {} edges, map {} on {} curvature, weights in [{:.6e}, {:.6e}], {:.0} ms",
            summary.file,
            summary.vertices,
            summary.edges,
            summary.map,
            summary.curvature,
            summary.weight_min,
            summary.weight_max,
            summary.timings_ms.graph
        );
    }
    Ok(())
}

fn write_tsv(path: &std::path::Path, dual: &DualGraph) -> std::io::Result<()> {
    let graph = &dual.graph;
    write_atomically(path, |w| {
        writeln!(w, "# u\tv\tw ({} vertices)", graph.vertex_count)?;
        for (&[u, v], weight) in graph.edges.iter().zip(&graph.weights) {
            writeln!(w, "{u}\t{v}\t{weight}")?;
        }
        Ok(())
    })
}
