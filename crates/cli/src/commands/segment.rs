//! `morphoseg segment`: mesh → curvature → edge map → component tree + filter → watershed →
//! per-face regions, with outputs people open (coloured PLY, OBJ groups, benchmark .seg, JSON).

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use morphoseg_core::io::{self, MeshFormat, WriteOptions, write_atomically};
use morphoseg_core::maps::CurvatureMap;
use morphoseg_core::mesh::{norm, sub};
use serde::Serialize;

use crate::Global;
use crate::commands::graph::parse_map;
use crate::pipeline::{RegionCount, SegmentParams, Segmented, StageTimings, segment};
use crate::stages::{AttributeName, CurvatureOptions};

/// Defaults measured on the Princeton benchmark subset (see the README's table).
pub const DEFAULT_MAP: &str = "negk2c";
pub const DEFAULT_SMOOTH: u32 = 2;
pub const DEFAULT_DIHEDRAL: f64 = 0.5;
pub const DEFAULT_AUTO: f64 = 0.05;

/// Arguments of `morphoseg segment`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
Curvature is estimated per vertex, averaged over the two ends of every mesh edge (after
--smooth passes of one-ring averaging), made scale-free by the mesh's characteristic length
sqrt(area / 4π), and mapped to an edge weight (plus --dihedral × (1 − cos θ) on concave
edges). The component tree of that edge map ranks its minima by --attribute (face areas for
area and volume); the N most significant are kept and the watershed cut gives one region per
kept minimum. Plateaus and equal weights are broken by edge order (mesh edges sorted by
their vertex ids), so results are deterministic.

--auto (the default without --regions) keeps the minima whose extinction value is at least
--auto-fraction of the largest one below the survivor.

Open boundaries are fine; every connected component gets at least one region; a
non-manifold mesh is refused (repair it first). Outputs: -o OUT.ply (face colours,
`quality` and `label`), .obj (a group and material per region) or .off (face colours);
--seg OUT.seg (the benchmark's format: one label per input face); --report R.json.
With --work DIR every stage's artifact is cached there; re-running recomputes only the
stages whose inputs or parameters changed.")]
pub struct Args {
    /// Mesh file (.obj, .ply, .off, .stl).
    mesh: PathBuf,
    #[command(flatten)]
    pipeline: PipelineOptions,
    /// Exactly N regions (all minima when there are fewer).
    #[arg(long, value_name = "N", conflicts_with = "auto",
          value_parser = clap::value_parser!(u32).range(1..))]
    regions: Option<u32>,
    /// Choose the number of regions from the tree (the default without --regions).
    #[arg(long)]
    auto: bool,
    /// Write the mesh with its regions (.ply, .obj or .off).
    #[arg(short, long, value_name = "OUT")]
    output: Option<PathBuf>,
    /// Write the labels as a benchmark .seg file.
    #[arg(long, value_name = "FILE")]
    seg: Option<PathBuf>,
    /// Write a JSON report.
    #[arg(long, value_name = "R")]
    report: Option<PathBuf>,
    /// Write a picture of the regions (PNG; see `morphoseg render` for --views and --size).
    #[arg(long, value_name = "OUT.png")]
    png: Option<PathBuf>,
    #[command(flatten)]
    picture: crate::commands::render::PictureOptions,
    /// Keep every stage's artifact here and reuse it when nothing it depends on changed.
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
}

/// Everything but the region count and the outputs: shared with `morphoseg psb`.
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct PipelineOptions {
    /// Edge map: h, k, d, hinv, m, si, c, or on the minimal curvature k2inv, negk2, negk2c.
    #[arg(long, value_parser = parse_map, default_value = DEFAULT_MAP)]
    pub map: CurvatureMap,
    #[command(flatten)]
    pub curvature: CurvatureOptions,
    /// Passes of one-ring curvature averaging before the edge average.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_SMOOTH)]
    pub smooth: u32,
    /// Weight of the concave dihedral term (0 turns it off).
    #[arg(long, value_name = "W", default_value_t = DEFAULT_DIHEDRAL)]
    pub dihedral: f64,
    /// What ranks the minima.
    #[arg(long, value_enum, default_value_t = AttributeName::Volume)]
    pub attribute: AttributeName,
    /// The extinction fraction of the automatic region count.
    #[arg(long, value_name = "F", default_value_t = DEFAULT_AUTO)]
    pub auto_fraction: f64,
}

impl PipelineOptions {
    pub fn params(&self, regions: Option<u32>) -> SegmentParams {
        SegmentParams {
            curvature: self.curvature,
            map: self.map,
            smooth: self.smooth,
            dihedral: self.dihedral,
            attribute: self.attribute,
            regions: match regions {
                Some(n) => RegionCount::Exact(n),
                None => RegionCount::Auto(self.auto_fraction),
            },
        }
    }
}

#[derive(Serialize)]
struct Report<'a> {
    file: String,
    parameters: Parameters,
    faces: usize,
    minima_before_filtering: u32,
    regions: u32,
    cached_stages: &'a [&'static str],
    timings_ms: Timings,
    region_stats: Vec<RegionStats>,
}

#[derive(Serialize)]
struct Parameters {
    method: String,
    map: &'static str,
    smooth: u32,
    dihedral: f64,
    attribute: &'static str,
    regions: Option<u32>,
    auto_fraction: Option<f64>,
}

#[derive(Serialize)]
struct Timings {
    #[serde(flatten)]
    stages: StageTimings,
    write: f64,
    total: f64,
}

#[derive(Serialize)]
struct RegionStats {
    label: u32,
    faces: usize,
    area: f64,
    centroid: [f64; 3],
    boundary_length: f64,
    /// Mean edge-map value over the dual edges inside the region (null without any).
    mean_map_value: Option<f64>,
}

fn region_stats(result: &Segmented) -> Vec<RegionStats> {
    let k = result.regions as usize;
    let mesh = &result.mesh;
    let mut stats: Vec<RegionStats> = (0..k as u32)
        .map(|label| RegionStats {
            label,
            faces: 0,
            area: 0.0,
            centroid: [0.0; 3],
            boundary_length: 0.0,
            mean_map_value: None,
        })
        .collect();
    for (f, &label) in result.labels.iter().enumerate() {
        let s = &mut stats[label as usize];
        let a = result.graph.face_areas[f];
        let t = mesh.triangle(f);
        s.faces += 1;
        s.area += a;
        for i in 0..3 {
            s.centroid[i] += a * (t[0][i] + t[1][i] + t[2][i]) / 3.0;
        }
    }
    let (mut sums, mut counts) = (vec![0.0; k], vec![0usize; k]);
    for (e, &[f, g]) in result.graph.graph.edges.iter().enumerate() {
        let (lf, lg) = (result.labels[f as usize], result.labels[g as usize]);
        if lf == lg {
            sums[lf as usize] += result.graph.graph.weights[e];
            counts[lf as usize] += 1;
        } else {
            let [a, b] = result.graph.mesh_edges[e];
            let length = norm(sub(mesh.positions[a as usize], mesh.positions[b as usize]));
            stats[lf as usize].boundary_length += length;
            stats[lg as usize].boundary_length += length;
        }
    }
    for (i, s) in stats.iter_mut().enumerate() {
        if s.area > 0.0 {
            s.centroid = s.centroid.map(|c| c / s.area);
        }
        s.mean_map_value = (counts[i] > 0).then(|| sums[i] / counts[i] as f64);
    }
    stats
}

/// Labels per input face: per polygon (its first triangle's label) when polygons were split.
pub fn labels_per_input_face(result: &Segmented) -> Vec<u32> {
    if result.polygon_of_face.is_empty() {
        return result.labels.clone();
    }
    let mut per_polygon = Vec::new();
    for (&polygon, &label) in result.polygon_of_face.iter().zip(&result.labels) {
        if polygon as usize == per_polygon.len() {
            per_polygon.push(label);
        }
    }
    per_polygon
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    if args.output.is_none() && args.seg.is_none() && args.report.is_none() && args.png.is_none() {
        bail!(
            "nothing to write: give -o OUT.ply|.obj|.off, --seg OUT.seg, --png OUT.png and/or --report R.json"
        );
    }
    let format = args
        .output
        .as_deref()
        .map(|o| {
            MeshFormat::from_extension(o)
                .filter(|f| *f != MeshFormat::Stl)
                .with_context(|| {
                    format!(
                        "{}: unknown output extension (use .ply, .obj or .off)",
                        o.display()
                    )
                })
        })
        .transpose()?;
    let warn = |w: &str| global.warn(w);
    let need_geometry = args.output.is_some() || args.png.is_some() || args.report.is_some();
    let result = segment(
        &args.mesh,
        &args.pipeline.params(args.regions),
        args.work.as_deref(),
        need_geometry,
        &warn,
    )?;
    for note in &result.notes {
        global.warn(note);
    }
    let written = Instant::now();
    if let (Some(path), Some(_)) = (&args.output, format) {
        let options = WriteOptions {
            face_labels: Some(&result.labels),
            ascii: false,
        };
        io::write_mesh(path, &result.mesh, &options)?;
    }
    if let Some(path) = &args.seg {
        io::write_seg(path, &labels_per_input_face(&result))?;
    }
    if let Some(path) = &args.png {
        crate::commands::render::write_picture(
            path,
            &result.mesh,
            Some(&result.labels),
            args.picture,
        )?;
    }
    let write = written.elapsed().as_secs_f64() * 1e3;
    if let Some(path) = &args.report {
        let report = Report {
            file: args.mesh.display().to_string(),
            parameters: Parameters {
                method: args.pipeline.curvature.describe(),
                map: args.pipeline.map.name(),
                smooth: args.pipeline.smooth,
                dihedral: args.pipeline.dihedral,
                attribute: args.pipeline.attribute.attribute().name(),
                regions: args.regions,
                auto_fraction: args
                    .regions
                    .is_none()
                    .then_some(args.pipeline.auto_fraction),
            },
            faces: result.mesh.faces.len(),
            minima_before_filtering: result.minima,
            regions: result.regions,
            cached_stages: &result.cached,
            timings_ms: Timings {
                stages: result.timings,
                write,
                total: started.elapsed().as_secs_f64() * 1e3,
            },
            region_stats: region_stats(&result),
        };
        let text = serde_json::to_string_pretty(&report)?;
        write_atomically(path, |w| writeln!(w, "{text}"))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
