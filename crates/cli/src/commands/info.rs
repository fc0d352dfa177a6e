//! `morphoseg info`: counts and defects of a mesh, as a table or JSON.

use std::path::PathBuf;

use anyhow::Result;
use morphoseg_pipeline::info::{MeshInfo, load_mesh};

use crate::Global;

/// Arguments of `morphoseg info`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Mesh file (.obj, .ply, .off, .stl) or mesh artifact (.art).
    mesh: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Add wall-clock timings of reading, parsing and analysis (`timings_ms`).
    #[arg(long)]
    timings: bool,
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let loaded = load_mesh(&args.mesh, &|w| global.warn(w))?;
    let report = MeshInfo::of(
        args.mesh.display().to_string(),
        &loaded.mesh,
        loaded.source,
        args.timings
            .then_some((loaded.read_time, loaded.parse_time)),
    );
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        print_table(&report)?;
    }
    Ok(())
}

fn print_table(r: &MeshInfo) -> Result<()> {
    let t = &r.topology;
    let source = match (r.format, r.encoding) {
        (Some(format), Some(encoding)) => format!("{format}, {}", encoding.name()),
        _ => "mesh artifact".into(),
    };
    let yes_no = |b: bool| if b { "yes" } else { "no" };
    let point = |p: Option<[f64; 3]>| {
        p.map_or_else(
            || "-".into(),
            |p| format!("{:.6} {:.6} {:.6}", p[0], p[1], p[2]),
        )
    };
    let mut rows: Vec<(&str, String)> = vec![
        ("file", format!("{} ({source})", r.file)),
        ("vertices", t.vertices.to_string()),
        ("faces", t.faces.to_string()),
        ("polygons in file", r.polygons.to_string()),
        ("edges", t.edges.to_string()),
        ("boundary edges", t.boundary_edges.to_string()),
        ("non-manifold edges", t.nonmanifold_edges.to_string()),
        ("non-manifold vertices", t.nonmanifold_vertices.to_string()),
        ("components", t.components.to_string()),
        ("degenerate faces", t.degenerate_faces.to_string()),
        ("duplicate faces", t.duplicate_faces.to_string()),
        ("unreferenced vertices", t.unreferenced_vertices.to_string()),
        ("welded vertices (STL)", r.welded_vertices.to_string()),
        ("inconsistent edges", t.inconsistent_edges.to_string()),
        ("oriented", yes_no(t.oriented).into()),
        ("closed", yes_no(t.closed).into()),
        ("manifold", yes_no(t.manifold).into()),
        ("euler characteristic", t.euler.to_string()),
        (
            "genus",
            t.genus
                .map_or_else(|| "- (not a closed manifold)".into(), |g| g.to_string()),
        ),
        ("area", format!("{:.6}", t.area)),
        ("bbox min", point(t.bbox_min)),
        ("bbox max", point(t.bbox_max)),
    ];
    if let Some(t) = &r.timings_ms {
        rows.push((
            "time (ms)",
            format!(
                "read {:.1}, parse {:.1}, analyze {:.1}",
                t.read, t.parse, t.analyze
            ),
        ));
    }
    let width = rows.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
    for (key, value) in rows {
        crate::outln!("{key:<width$}  {value}")?;
    }
    Ok(())
}
