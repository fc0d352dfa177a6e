//! `morphoseg psb`: segment every model of a Princeton Segmentation Benchmark folder and score
//! it against the human segmentations, per category and overall, with the None and Every
//! baselines.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use morphoseg_eval::{Evaluator, Metrics, mean_metrics};
use rayon::prelude::*;
use serde::Serialize;

use crate::Global;
use morphoseg_comptree::CutParams;
use morphoseg_pipeline::{PipelineParams, Run, Segmented, StageId, describe_value};

/// The benchmark's categories, 20 model ids each (Spring, 261–280, is not part of it).
const CATEGORIES: [&str; 20] = [
    "Human",
    "Cup",
    "Glasses",
    "Airplane",
    "Ant",
    "Chair",
    "Octopus",
    "Table",
    "Teddy",
    "Hand",
    "Plier",
    "Fish",
    "Bird",
    "Spring",
    "Armadillo",
    "Bust",
    "Mech",
    "Bearing",
    "Vase",
    "Fourleg",
];

/// How the number of regions is chosen per model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum KRule {
    /// The benchmark's ByModel rule: the mode of the human segment counts, ties to the value
    /// nearest their median.
    Bymodel,
    /// `segment --auto`.
    Auto,
}

/// Arguments of `morphoseg psb`.
#[derive(Debug, clap::Args)]
#[command(after_long_help = "\
DIR has the benchmark's layout: DIR/off/<N>.off and DIR/seg/Benchmark/<N>/*.seg. Every
model with human segmentations is segmented (in parallel) and compared with each of them;
per-model scores are means over the humans (Cut Discrepancy over the comparisons where it is
defined), category and overall scores plain means over models, as the benchmark's scripts
compute them. All metrics are errors: lower is better.")]
pub struct Args {
    /// Benchmark data folder (containing off/ and seg/Benchmark/).
    #[arg(long, value_name = "DIR")]
    data: PathBuf,
    /// Number of regions per model.
    #[arg(long, value_enum, default_value_t = KRule::Bymodel)]
    k: KRule,
    #[command(flatten)]
    params: PipelineParams,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Serialize)]
struct ModelResult {
    model: u32,
    category: &'static str,
    faces: usize,
    humans: usize,
    k: Option<u32>,
    regions: u32,
    seconds: f64,
    ours: Metrics,
    none: Metrics,
    every: Metrics,
}

#[derive(Serialize)]
struct Summary {
    parameters: String,
    models: usize,
    overall: Rows,
    categories: Vec<(String, Rows)>,
    per_model: Vec<ModelResult>,
    seconds: f64,
}

#[derive(Serialize)]
struct Rows {
    ours: Metrics,
    none: Metrics,
    every: Metrics,
}

/// The ByModel k: the most frequent human segment count, ties to the one nearest the median.
pub fn by_model_k(counts: &[u32]) -> Option<u32> {
    let mut sorted = counts.to_vec();
    sorted.sort_unstable();
    let median = match sorted.len() {
        0 => return None,
        n if n % 2 == 1 => f64::from(sorted[n / 2]),
        n => 0.5 * (f64::from(sorted[n / 2 - 1]) + f64::from(sorted[n / 2])),
    };
    let mut best: Option<(usize, f64, u32)> = None;
    for &value in &sorted {
        let frequency = sorted.iter().filter(|&&c| c == value).count();
        let distance = (f64::from(value) - median).abs();
        let better = match best {
            None => true,
            Some((f, d, _)) => frequency > f || (frequency == f && distance < d),
        };
        if better {
            best = Some((frequency, distance, value));
        }
    }
    best.map(|(_, _, value)| value)
}

/// The human segmentations of a model, in file-name order, with their files.
fn human_segmentations(dir: &Path) -> Result<Vec<(PathBuf, Vec<u32>)>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "seg"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let labels = morphoseg_io::read_seg(&p, None)?;
            Ok((p, labels))
        })
        .collect()
}

fn run_model(data: &Path, model: u32, args: &Args, global: Global) -> Result<ModelResult> {
    let started = Instant::now();
    let mesh_path = data.join("off").join(format!("{model}.off"));
    let truths = human_segmentations(&data.join(format!("seg/Benchmark/{model}")))?;
    let counts: Vec<u32> = truths
        .iter()
        .map(|(_, t)| {
            let mut labels = t.clone();
            labels.sort_unstable();
            labels.dedup();
            labels.len() as u32
        })
        .collect();
    let k = match args.k {
        KRule::Bymodel => by_model_k(&counts),
        KRule::Auto => None,
    };
    let params = match k {
        Some(k) => PipelineParams {
            cut: CutParams::exact(k),
            ..args.params.clone()
        },
        None => args.params.clone(),
    };
    let warn = |w: &str| global.warn(w);
    let mut run = Run::open(&mesh_path, &params, None, &warn)?;
    let result = Segmented::of(&mut run)?;
    let labels = result.per_input_face();
    let faces = labels.len();
    if let Some((path, t)) = truths.iter().find(|(_, t)| t.len() != faces) {
        bail!("{}: {} labels for {faces} faces", path.display(), t.len());
    }
    let truths: Vec<Vec<u32>> = truths
        .into_iter()
        .map(|(_, t)| result.input.provenance.per_working_face(&t, u32::MAX))
        .collect();
    let labels = result.input.provenance.per_working_face(&labels, u32::MAX);
    let evaluator = Evaluator::new(&result.input.mesh)?;
    let triangles = result.input.mesh.faces.len();
    let ours = evaluator.evaluate(&labels, &truths)?;
    let none = evaluator.evaluate(&vec![0; triangles], &truths)?;
    let every = evaluator.evaluate(&(0..triangles as u32).collect::<Vec<_>>(), &truths)?;
    Ok(ModelResult {
        model,
        category: CATEGORIES[((model - 1) / 20) as usize % 20],
        faces,
        humans: truths.len(),
        k,
        regions: result.regions(),
        seconds: started.elapsed().as_secs_f64(),
        ours,
        none,
        every,
    })
}

fn rows(results: &[&ModelResult]) -> Rows {
    let collect = |f: fn(&ModelResult) -> Metrics| -> Metrics {
        mean_metrics(&results.iter().map(|r| f(r)).collect::<Vec<_>>())
    };
    Rows {
        ours: collect(|r| r.ours),
        none: collect(|r| r.none),
        every: collect(|r| r.every),
    }
}

fn format_row(name: &str, m: &Metrics) -> String {
    let cd = m
        .cut_discrepancy
        .map_or_else(|| "–".to_owned(), |c| format!("{c:.3}"));
    format!(
        "| {name} | {:.3} | {:.3} ({:.3} / {:.3}) | {cd} | {:.3} | {:.3} |",
        m.rand_index, m.hamming, m.hamming_rm, m.hamming_rf, m.gce, m.lce
    )
}

pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    if args.k == KRule::Bymodel
        && (args.params.cut.regions.is_some() || args.params.cut.threshold.is_some())
    {
        bail!(
            "--k bymodel sets the region count of every model: leave out --regions and --threshold, or use --k auto"
        );
    }
    args.params.check().map_err(anyhow::Error::msg)?;
    super::warn_ignored(&args.params, global);
    let models = benchmark_models(&args.data, global)?;
    let progress = crate::progress::bar(models.len() as u64, "segmenting and scoring", global);
    let results: Vec<ModelResult> = models
        .par_iter()
        .map(|&model| {
            let r = run_model(&args.data, model, args, global)
                .with_context(|| format!("model {model}"));
            progress.inc(1);
            r
        })
        .collect::<Result<_>>()?;
    progress.finish_and_clear();

    let all: Vec<&ModelResult> = results.iter().collect();
    let overall = rows(&all);
    let mut categories = Vec::new();
    for name in CATEGORIES {
        let members: Vec<&ModelResult> = results.iter().filter(|r| r.category == name).collect();
        if !members.is_empty() {
            categories.push((name.to_owned(), rows(&members)));
        }
    }
    let mut parameters = args.params.to_json();
    if let (KRule::Bymodel, Some(map)) = (args.k, parameters.as_object_mut()) {
        for key in StageId::Cut.param_keys() {
            map.remove(*key);
        }
    }
    let parameters = format!(
        "{} k={}",
        describe_value(&parameters),
        match args.k {
            KRule::Bymodel => "bymodel",
            KRule::Auto => "auto",
        }
    );
    let summary = Summary {
        parameters,
        models: results.len(),
        overall,
        categories,
        per_model: results,
        seconds: started.elapsed().as_secs_f64(),
    };
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&summary)?)?;
        return Ok(());
    }
    crate::outln!(
        "{} models, {}, {:.1} s",
        summary.models,
        summary.parameters,
        summary.seconds
    )?;
    crate::outln!()?;
    crate::outln!("| rows | Rand Index error | Hamming (Rm / Rf) | Cut Discrepancy | GCE | LCE |")?;
    crate::outln!("|---|---|---|---|---|---|")?;
    crate::outln!("{}", format_row("**morphoseg**", &summary.overall.ours))?;
    crate::outln!("{}", format_row("None (1 segment)", &summary.overall.none))?;
    crate::outln!(
        "{}",
        format_row("Every (1 face each)", &summary.overall.every)
    )?;
    crate::outln!()?;
    crate::outln!(
        "| category | Rand Index error | Hamming (Rm / Rf) | Cut Discrepancy | GCE | LCE |"
    )?;
    crate::outln!("|---|---|---|---|---|---|")?;
    for (name, rows) in &summary.categories {
        crate::outln!("{}", format_row(name, &rows.ours))?;
    }
    Ok(())
}

/// The benchmark's model numbers in `data` that have both a mesh and human segmentations.
fn benchmark_models(data: &Path, global: Global) -> Result<Vec<u32>> {
    let off = data.join("off");
    let mut models: Vec<u32> = std::fs::read_dir(&off)
        .with_context(|| {
            format!(
                "{}: no off/ folder (expected DIR/off/<N>.off)",
                data.display()
            )
        })?
        .filter_map(Result::ok)
        .filter_map(|e| {
            let path = e.path();
            let id: u32 = path.file_stem()?.to_str()?.parse().ok()?;
            (path.extension()? == "off").then_some(id)
        })
        .filter(|id| (1..=400).contains(id) && !(261..=280).contains(id))
        .filter(|id| data.join(format!("seg/Benchmark/{id}")).is_dir())
        .collect();
    models.sort_unstable();
    warn_about_orphans(data, &models, global);
    if models.is_empty() {
        bail!(
            "{}: no benchmark models (DIR/off/<N>.off with DIR/seg/Benchmark/<N>/)",
            data.display()
        );
    }
    Ok(models)
}

/// Warns about human segmentations (`seg/Benchmark/<N>`) whose mesh is missing.
fn warn_about_orphans(data: &Path, models: &[u32], global: Global) {
    let mut orphans: Vec<u32> = std::fs::read_dir(data.join("seg/Benchmark"))
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
        .filter(|id| (1..=400).contains(id) && !(261..=280).contains(id))
        .filter(|id| models.binary_search(id).is_err())
        .collect();
    orphans.sort_unstable();
    if !orphans.is_empty() {
        global.warn(&format!(
            "{}: human segmentations without a mesh (no off/<N>.off), skipped: {}",
            data.join("seg/Benchmark").display(),
            orphans
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::by_model_k;

    #[test]
    fn by_model_rule() {
        assert_eq!(by_model_k(&[3, 5, 5, 7]), Some(5));
        // Two modes (4 and 8), median 6 → equal distance: the first (smaller) stays.
        assert_eq!(by_model_k(&[4, 4, 8, 8]), Some(4));
        // Modes 2 and 9, median of [2,2,6,9,9,10] = 7.5: 9 is nearer.
        assert_eq!(by_model_k(&[2, 2, 6, 9, 9, 10]), Some(9));
        assert_eq!(by_model_k(&[]), None);
    }
}
