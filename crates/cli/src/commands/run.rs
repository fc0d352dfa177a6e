//! `morphoseg run PIPELINE.toml`: one declared segmentation over many meshes, in parallel.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use morphoseg_io::Inputs;
use morphoseg_pipeline::{PipelineParams, Run, Segmented};

use crate::Global;
use crate::commands::render::PictureOptions;
use crate::outputs::write_coloured;
use crate::staged::Staged;

/// Arguments of `morphoseg run`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
A pipeline file (TOML) declares the meshes, the outputs and the segmentation parameters;
paths are relative to the file. Every key but `meshes` is optional:

  meshes = [\"scans/*.ply\", \"extra/vase.obj\"]   # files or glob patterns
  output = \"out\"                # <stem>.seg, and what `formats` asks for (default \"out\")
  work = \"work\"                 # stage cache shared by all meshes (default: none)
  formats = [\"seg\", \"ply\", \"json\", \"png\"]   # default [\"seg\", \"json\"]; also
                                # \"obj\", \"off\", \"glb\": the coloured mesh as segment -o

  [segment]                     # the options of `morphoseg segment`: same keys, same
  map = \"negk2c\"                #   rules, same defaults (`parameters` in a report)
  method = \"rusinkiewicz\"       # or \"quadric\", with rings = 6
  smooth = 2
  dihedral = 0.5
  attribute = \"volume\"
  regions = 8                   # or \"auto\" (the default, with auto_fraction = 0.05), \"all\"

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
}

/// What a run file's `formats` may name: the labels, the coloured mesh in each format
/// `segment -o` writes, the report, the picture.
const FORMATS: &[&str] = &["seg", "ply", "obj", "off", "glb", "json", "png"];

fn default_output() -> PathBuf {
    PathBuf::from("out")
}

fn default_formats() -> Vec<String> {
    vec!["seg".into(), "json".into()]
}

/// Reads a pipeline file: its keys, and the `[segment]` table through the parameter structs
/// (so every option has the same rule as on the command line). Errors name the line.
fn parse_pipeline(path: &Path, text: &str) -> Result<(Pipeline, PipelineParams)> {
    let line_of = |span: Option<std::ops::Range<usize>>| {
        span.map_or(1, |s| {
            text[..s.start.min(text.len())].matches('\n').count() + 1
        })
    };
    let at = |span, message: &str| {
        anyhow!(
            "{}: line {}: {}",
            path.display(),
            line_of(span),
            message.trim()
        )
    };
    let document = toml::de::DeTable::parse(text).map_err(|e| at(e.span(), e.message()))?;
    let document_span = document.span();
    let mut table = document.into_inner();
    let segment = table.remove("segment");
    let pipeline = Pipeline::deserialize(toml::de::Deserializer::from(toml::Spanned::new(
        document_span,
        table,
    )))
    .map_err(|e| at(e.span(), e.message()))?;
    let params = match segment {
        None => PipelineParams::default(),
        Some(value) => {
            let span = value.span();
            let toml::de::DeValue::Table(table) = value.into_inner() else {
                return Err(at(Some(span), "`segment` must be a table ([segment])"));
            };
            PipelineParams::from_table(table, span)
                .map_err(|e| at(e.span.clone(), &format!("[segment] {}", e.describe(text))))?
        }
    };
    if pipeline.meshes.is_empty() {
        bail!(
            "{}: `meshes` is empty: list the files or patterns to segment",
            path.display()
        );
    }
    if pipeline.formats.is_empty() {
        bail!(
            "{}: `formats` is empty: nothing would be written ({})",
            path.display(),
            FORMATS.join(", ")
        );
    }
    for format in &pipeline.formats {
        if !FORMATS.contains(&format.as_str()) {
            bail!(
                "{}: formats: unknown `{format}` ({})",
                path.display(),
                FORMATS.join(", ")
            );
        }
    }
    Ok((pipeline, params))
}

/// What segmenting one mesh gave.
#[derive(Serialize)]
pub struct MeshOutcome {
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
    inputs: &Arc<Inputs>,
    pipeline: &Pipeline,
    params: &PipelineParams,
    output: &Path,
    work: Option<&Path>,
    global: Global,
) -> Result<MeshOutcome> {
    let stem = stem_of(mesh);
    let path_of = |format: &str| {
        pipeline
            .formats
            .iter()
            .any(|f| f == format)
            .then(|| output.join(format!("{stem}.{format}")))
    };
    let outputs = MeshOutputs {
        seg: path_of("seg"),
        coloured: ["ply", "obj", "off", "glb"]
            .into_iter()
            .filter_map(path_of)
            .collect(),
        png: path_of("png"),
        report: path_of("json"),
    };
    let staged = Staged::of_inputs(Arc::clone(inputs));
    segment_one(mesh, staged, params, work, &outputs, "run", global)
}

/// What [`segment_one`] writes for one mesh.
#[derive(Debug, Default)]
pub struct MeshOutputs {
    /// The benchmark's `.seg`.
    pub seg: Option<PathBuf>,
    /// The mesh coloured by region, in each format named (.ply, .obj, .off, .glb).
    pub coloured: Vec<PathBuf>,
    /// A picture of the regions.
    pub png: Option<PathBuf>,
    /// The JSON report.
    pub report: Option<PathBuf>,
}

/// Segments `mesh` with `params` and writes `outputs` through `staged` (put in place together
/// when all are written): one mesh of `run` or of `batch` (`command`, in its report).
pub fn segment_one(
    mesh: &Path,
    mut staged: Staged,
    params: &PipelineParams,
    work: Option<&Path>,
    outputs: &MeshOutputs,
    command: &'static str,
    global: Global,
) -> Result<MeshOutcome> {
    let started = Instant::now();
    let MeshOutputs {
        seg,
        coloured,
        png,
        report,
    } = outputs;
    staged.work_folder(work);
    staged.text(seg.as_deref())?;
    for path in coloured {
        staged.mesh(Some(path), true)?;
    }
    staged.file(png.as_deref())?;
    staged.text(report.as_deref())?;
    let warn = |w: &str| global.warn(w);
    let mut run = Run::open(mesh, params, work, &warn)?;
    let result = Segmented::of(&mut run)?;
    for note in &run.notes {
        global.warn(note);
    }
    let per_input_face = result.per_input_face();
    if let Some(path) = seg {
        morphoseg_io::write_seg_to(staged.outputs(), path, &per_input_face)?;
    }
    if !coloured.is_empty() || png.is_some() {
        let labels = result.per_input_triangle();
        let polygons = crate::outputs::input_polygons(&result.input);
        for path in coloured {
            write_coloured(
                &mut staged,
                path,
                &result.input.in_file_order(),
                &labels,
                polygons,
                false,
            )?;
        }
        if let Some(path) = png {
            crate::commands::render::write_picture(
                &mut staged,
                path,
                &result.input.mesh,
                Some(&labels),
                PictureOptions {
                    views: 4,
                    size: (1600, 600),
                    up: crate::commands::render::UpAxis::Auto,
                },
            )?;
        }
    }
    let outcome = MeshOutcome {
        mesh: mesh.display().to_string(),
        faces: per_input_face.len(),
        regions: result.regions(),
        cached_stages: run.reused_stages(),
        milliseconds: started.elapsed().as_secs_f64() * 1e3,
    };
    if let Some(path) = report {
        let mut report = result.report(command, &run, None);
        report.finish(started);
        staged.line(path, &report.to_json())?;
    }
    staged.finish()?;
    Ok(outcome)
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    let text = std::fs::read_to_string(&args.pipeline)
        .with_context(|| format!("cannot read {}", args.pipeline.display()))?;
    let (pipeline, params) = parse_pipeline(&args.pipeline, &text)?;
    super::warn_ignored(&params, global);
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
    morphoseg_io::remove_stale_temporaries(&output);
    // Every output is checked against every mesh: the meshes are looked up once.
    let inputs: Vec<&Path> = meshes.iter().map(PathBuf::as_path).collect();
    let inputs = Arc::new(Inputs::new(&inputs));
    let work = pipeline.work.as_ref().map(|w| base.join(w));

    let progress = crate::progress::bar(meshes.len() as u64, "segmenting", global);
    let outcomes: Vec<(PathBuf, Result<MeshOutcome>)> = meshes
        .par_iter()
        .map(|mesh| {
            let r = run_one(
                mesh,
                &inputs,
                &pipeline,
                &params,
                &output,
                work.as_deref(),
                global,
            );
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
        crate::outln!("{}", serde_json::to_string_pretty(&summary)?)?;
    } else {
        let faces: usize = summary.results.iter().map(|r| r.faces).sum();
        crate::outln!(
            "{} of {} meshes segmented ({} faces) into {} in {:.1} s",
            summary.succeeded,
            summary.meshes,
            faces,
            output.display(),
            summary.seconds
        )?;
        for (mesh, error) in &summary.failed {
            crate::outln!("failed: {mesh}: {error}")?;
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
