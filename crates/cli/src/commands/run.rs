//! `morphoseg run PIPELINE.toml`: one declared segmentation over many meshes, in parallel.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use morphoseg_core::io::{self, WriteOptions};
use morphoseg_core::maps::CurvatureMap;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Global;
use crate::commands::render::PictureOptions;
use crate::commands::segment::{
    DEFAULT_AUTO, DEFAULT_DIHEDRAL, DEFAULT_MAP, DEFAULT_SMOOTH, labels_per_input_face,
};
use crate::pipeline::{RegionCount, SegmentParams, segment};
use crate::stages::{AttributeName, CurvatureOptions, MethodName};

/// Arguments of `morphoseg run`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
A pipeline file (TOML) declares the meshes, the outputs and the segmentation parameters;
paths are relative to the file. Every key but `meshes` is optional:

  meshes = [\"scans/*.ply\", \"extra/vase.obj\"]   # files or glob patterns
  output = \"out\"                # <stem>.seg, and what `formats` asks for (default \"out\")
  work = \"work\"                 # stage cache shared by all meshes (default: none)
  formats = [\"seg\", \"ply\", \"json\", \"png\"]   # default [\"seg\", \"json\"]

  [segment]                     # the options of `morphoseg segment`, same defaults
  map = \"negk2c\"
  method = \"rusinkiewicz\"       # or \"quadric\", with rings = 6
  smooth = 2
  dihedral = 0.5
  attribute = \"volume\"
  regions = 8                   # or \"auto\" (the default), with auto_fraction = 0.05

Meshes run in parallel (--threads), each in bounded memory; one failing mesh does not stop
the others: the summary lists failures and the exit code is 1 if there were any.")]
pub struct Args {
    /// The pipeline file.
    pipeline: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Pipeline {
    meshes: Vec<String>,
    #[serde(default = "default_output")]
    output: PathBuf,
    work: Option<PathBuf>,
    #[serde(default = "default_formats")]
    formats: Vec<String>,
    #[serde(default)]
    segment: SegmentSection,
}

fn default_output() -> PathBuf {
    PathBuf::from("out")
}

fn default_formats() -> Vec<String> {
    vec!["seg".into(), "json".into()]
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentSection {
    map: Option<String>,
    method: Option<String>,
    rings: Option<u32>,
    smooth: Option<u32>,
    dihedral: Option<f64>,
    attribute: Option<String>,
    regions: Option<toml::Value>,
    auto_fraction: Option<f64>,
}

impl SegmentSection {
    fn params(&self) -> Result<SegmentParams> {
        let map_name = self.map.as_deref().unwrap_or(DEFAULT_MAP);
        let map = CurvatureMap::from_name(map_name)
            .with_context(|| format!("[segment] map = \"{map_name}\": unknown map"))?;
        let method = match self.method.as_deref().unwrap_or("rusinkiewicz") {
            "rusinkiewicz" => MethodName::Rusinkiewicz,
            "quadric" => MethodName::Quadric,
            other => bail!("[segment] method = \"{other}\": use \"rusinkiewicz\" or \"quadric\""),
        };
        let attribute = match self.attribute.as_deref().unwrap_or("volume") {
            "area" => AttributeName::Area,
            "depth" => AttributeName::Depth,
            "volume" => AttributeName::Volume,
            other => bail!("[segment] attribute = \"{other}\": use area, depth or volume"),
        };
        let auto = RegionCount::Auto(self.auto_fraction.unwrap_or(DEFAULT_AUTO));
        let regions = match &self.regions {
            None => auto,
            Some(toml::Value::String(s)) if s == "auto" => auto,
            Some(toml::Value::Integer(n)) if (1..=i64::from(u32::MAX)).contains(n) => {
                RegionCount::Exact(*n as u32)
            }
            Some(other) => bail!("[segment] regions = {other}: a positive integer or \"auto\""),
        };
        Ok(SegmentParams {
            curvature: CurvatureOptions {
                method,
                rings: self
                    .rings
                    .unwrap_or(morphoseg_curvature::DEFAULT_QUADRIC_RINGS)
                    .max(1),
            },
            map,
            smooth: self.smooth.unwrap_or(DEFAULT_SMOOTH),
            dihedral: self.dihedral.unwrap_or(DEFAULT_DIHEDRAL),
            attribute,
            regions,
        })
    }
}

#[derive(Serialize)]
struct MeshOutcome {
    mesh: String,
    faces: usize,
    regions: u32,
    cached_stages: Vec<&'static str>,
    milliseconds: f64,
}

#[derive(Serialize)]
struct Summary {
    meshes: usize,
    succeeded: usize,
    failed: Vec<(String, String)>,
    seconds: f64,
    results: Vec<MeshOutcome>,
}

/// Expands the `meshes` entries (files or glob patterns, relative to `base`), sorted, without
/// duplicates.
fn expand(base: &Path, patterns: &[String]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for pattern in patterns {
        let full = base.join(pattern);
        let text = full.to_string_lossy();
        let matches: Vec<PathBuf> = glob::glob(&text)
            .with_context(|| format!("meshes: `{pattern}` is not a valid pattern"))?
            .filter_map(Result::ok)
            .filter(|p| p.is_file())
            .collect();
        if matches.is_empty() {
            bail!(
                "meshes: `{pattern}` matches no file (relative to {})",
                base.display()
            );
        }
        files.extend(matches);
    }
    files.sort();
    files.dedup();
    let mut stems: Vec<(String, &PathBuf)> = files.iter().map(|f| (stem_of(f), f)).collect();
    stems.sort();
    if let Some(w) = stems.windows(2).find(|w| w[0].0 == w[1].0) {
        bail!(
            "{} and {} would write the same outputs ({}.*): rename one",
            w[0].1.display(),
            w[1].1.display(),
            w[0].0
        );
    }
    Ok(files)
}

fn stem_of(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "mesh".into(), |s| s.to_string_lossy().into_owned())
}

fn run_one(
    mesh: &Path,
    pipeline: &Pipeline,
    params: &SegmentParams,
    output: &Path,
    work: Option<&Path>,
    global: Global,
) -> Result<MeshOutcome> {
    let started = Instant::now();
    let wants = |format: &str| pipeline.formats.iter().any(|f| f == format);
    let need_geometry = wants("ply") || wants("png") || wants("json");
    let result = segment(mesh, params, work, need_geometry, &|w: &str| global.warn(w))?;
    let stem = stem_of(mesh);
    if wants("seg") {
        io::write_seg(
            &output.join(format!("{stem}.seg")),
            &labels_per_input_face(&result),
        )?;
    }
    if wants("ply") {
        let options = WriteOptions {
            face_labels: Some(&result.labels),
            ascii: false,
        };
        io::write_mesh(&output.join(format!("{stem}.ply")), &result.mesh, &options)?;
    }
    if wants("png") {
        crate::commands::render::write_picture(
            &output.join(format!("{stem}.png")),
            &result.mesh,
            Some(&result.labels),
            PictureOptions {
                views: 4,
                size: (1600, 600),
            },
        )?;
    }
    let outcome = MeshOutcome {
        mesh: mesh.display().to_string(),
        faces: result.labels.len(),
        regions: result.regions,
        cached_stages: result.cached,
        milliseconds: started.elapsed().as_secs_f64() * 1e3,
    };
    if wants("json") {
        let text = serde_json::to_string_pretty(&outcome)?;
        io::write_atomically(&output.join(format!("{stem}.json")), |w| {
            std::io::Write::write_all(w, text.as_bytes())
        })
        .with_context(|| format!("cannot write {stem}.json"))?;
    }
    Ok(outcome)
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    let text = std::fs::read_to_string(&args.pipeline)
        .with_context(|| format!("cannot read {}", args.pipeline.display()))?;
    let pipeline: Pipeline = toml::from_str(&text).map_err(|e| {
        let line = e.span().map_or(0, |span| {
            text[..span.start.min(text.len())].matches('\n').count() + 1
        });
        anyhow::anyhow!(
            "{}: line {line}: {}",
            args.pipeline.display(),
            e.message().trim()
        )
    })?;
    for format in &pipeline.formats {
        if !["seg", "ply", "json", "png"].contains(&format.as_str()) {
            bail!(
                "{}: formats: unknown `{format}` (seg, ply, json, png)",
                args.pipeline.display()
            );
        }
    }
    let params = pipeline
        .segment
        .params()
        .with_context(|| format!("{}", args.pipeline.display()))?;
    let base = args
        .pipeline
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let meshes =
        expand(&base, &pipeline.meshes).with_context(|| format!("{}", args.pipeline.display()))?;
    let output = base.join(&pipeline.output);
    std::fs::create_dir_all(&output)
        .with_context(|| format!("cannot create {}", output.display()))?;
    let work = pipeline.work.as_ref().map(|w| base.join(w));

    let progress = crate::progress::bar(meshes.len() as u64, "segmenting", global);
    let outcomes: Vec<(PathBuf, Result<MeshOutcome>)> = meshes
        .par_iter()
        .map(|mesh| {
            let r = run_one(mesh, &pipeline, &params, &output, work.as_deref(), global);
            progress.inc(1);
            (mesh.clone(), r)
        })
        .collect();
    progress.finish_and_clear();
    let mut results = Vec::new();
    let mut failed = Vec::new();
    for (mesh, outcome) in outcomes {
        match outcome {
            Ok(o) => results.push(o),
            Err(e) => failed.push((mesh.display().to_string(), format!("{e:#}"))),
        }
    }
    let summary = Summary {
        meshes: meshes.len(),
        succeeded: results.len(),
        failed,
        seconds: started.elapsed().as_secs_f64(),
        results,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let faces: usize = summary.results.iter().map(|r| r.faces).sum();
        println!(
            "{} of {} meshes segmented ({} faces) into {} in {:.1} s",
            summary.succeeded,
            summary.meshes,
            faces,
            output.display(),
            summary.seconds
        );
        for (mesh, error) in &summary.failed {
            println!("failed: {mesh}: {error}");
        }
    }
    if summary.failed.is_empty() {
        Ok(())
    } else {
        bail!(
            "{} of {} meshes failed",
            summary.failed.len(),
            summary.meshes
        )
    }
}
