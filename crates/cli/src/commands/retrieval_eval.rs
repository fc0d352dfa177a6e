//! `morphoseg retrieval-eval`: leave-one-out retrieval scores on a labelled collection, per
//! descriptor and combined, for whole objects and for fragments, with optional
//! cross-validated fitting of the distance weights.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::descriptors::Descriptors;
use morphoseg_retrieval::ModeWeights;
use morphoseg_retrieval::evaluation::{
    Collection, CrossValidation, FragmentSet, Row, cross_validate, descriptor_rows,
};
use morphoseg_retrieval::fragments::{self, FragmentKind};
use morphoseg_retrieval::metrics::Scores;
use rayon::prelude::*;
use serde::Serialize;

use crate::Global;
use morphoseg_pipeline::index::{self, describe_run};
use morphoseg_pipeline::{PipelineParams, Run, Segmented, Warn};

use crate::commands::index::retrieval_default;
use crate::progress;

/// The name of the fragment set made of each model's largest human segments.
const HUMAN_SEGMENTS: &str = "human segments";

/// Arguments of `morphoseg retrieval-eval`.
#[derive(Debug, clap::Args)]
#[command(mut_args(retrieval_default))]
#[command(after_long_help = "\
LABELS is a tab-separated file with a header naming at least the columns `category` and
`off_file` (a mesh path relative to DIR), and optionally `model_id` and `seg_file` (a per-face
segmentation, as in the Princeton Segmentation Benchmark; needed for fragments). Every model is
segmented and described with the segment options given here (cached in --work), with `index
build`'s defaults (`segment`'s but --sharp 0 and --part-merge 0).

Whole objects: every model queries all the others (leave-one-out); NN, first and second tier,
E-measure and DCG as the Princeton Shape Benchmark defines them (micro averages; classes of
two models or fewer pose no query).

Fragments, four sets: each model's largest human segments by area, until they cover half of
its area and at most all segments but one; a region set (the largest regions of the model's
own segmentation, covering 30–70 % of its area); a planar break (the faces on one side of a
random plane, 30–70 % of the area); a partial scan (the faces seen from one random direction).
Each is cut out and queried like any query mesh (in memory; cached in --work by their
content); the region sets, breaks and scans are drawn from --fragment-seed and the model's row
in LABELS, so the same table and seed give the same fragments. `source first`: the model it
was cut from ranks first; `class first`: with the source left out, the first result has the
query's class. The table's fragment columns are the means over the four sets (each set
alike), which the weights are fitted on; the sets' own scores follow it.

--views N (12 by default, as `index build`) also cuts each model's partial scans from N
directions spread over the sphere (a Fibonacci lattice), each segmented and described like a
query; a fragment's distance to a model is then the least of its distances to the model and to
the model's views, as in an index built with --views N. --views 0 scores without them (about
10× faster; with --cross-validate, about 15×).

--cross-validate fits the weights of the distances on 4 of 5 folds (the k-th model of every
class in fold k) and scores the fifth with them, for each fold; the in-sample row fits on all.
The default weights are scored on the same held-out queries, and the fit is compared with them
fragment by fragment: the gain in source first and class first, with its paired standard error
(a default should change only for a gain beyond twice that).")]
pub struct Args {
    /// The collection's folder.
    #[arg(long, value_name = "DIR")]
    data: PathBuf,
    /// The label table (a path, or a file name inside DIR).
    #[arg(long, value_name = "TSV")]
    labels: PathBuf,
    /// Cache every stage here (the fragments' too).
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
    /// Score whole objects only.
    #[arg(long)]
    no_fragments: bool,
    /// The seed the region sets, planar breaks and partial scans are drawn from.
    #[arg(long, value_name = "N", default_value_t = 1)]
    fragment_seed: u64,
    /// Fit the distance weights by 5-fold cross-validation and report both.
    #[arg(long)]
    cross_validate: bool,
    /// Also describe each model as seen from N directions spread over the sphere (its
    /// partial scans from there, segmented like a query), and rank a fragment's models by the
    /// nearer of the model and its nearest view (0: no views).
    #[arg(long, value_name = "N", default_value_t = morphoseg_pipeline::index::DEFAULT_VIEWS,
          value_parser = clap::value_parser!(u16).range(0..=64))]
    views: u16,
    #[command(flatten)]
    params: PipelineParams,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    json: bool,
}

/// One labelled model.
struct Model {
    id: String,
    class: u32,
    mesh: PathBuf,
    segmentation: Option<PathBuf>,
}

/// Reads the label table.
fn read_labels(path: &Path, data: &Path) -> Result<(Vec<Model>, Vec<String>)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the label table {}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!("{}: empty label table", path.display());
    };
    let columns: Vec<&str> = header.split('\t').map(str::trim).collect();
    let column = |name: &str| columns.iter().position(|c| *c == name);
    let (Some(category), Some(mesh)) = (column("category"), column("off_file")) else {
        bail!(
            "{}: the header must name the columns `category` and `off_file` (found: {})",
            path.display(),
            columns.join(", ")
        );
    };
    let (id, segmentation) = (column("model_id"), column("seg_file"));
    let mut classes: Vec<String> = Vec::new();
    let mut models = Vec::new();
    for (number, line) in lines {
        let fields: Vec<&str> = line.split('\t').map(str::trim).collect();
        let field = |i: usize| {
            fields
                .get(i)
                .copied()
                .filter(|f| !f.is_empty())
                .with_context(|| {
                    format!(
                        "{}: line {}: column {} is missing",
                        path.display(),
                        number + 1,
                        columns[i]
                    )
                })
        };
        let name = field(category)?;
        let class = classes.iter().position(|c| c == name).unwrap_or_else(|| {
            classes.push(name.to_owned());
            classes.len() - 1
        }) as u32;
        let mesh_path = data.join(field(mesh)?);
        models.push(Model {
            id: id.map_or_else(
                || Ok(mesh_path.display().to_string()),
                |i| field(i).map(str::to_owned),
            )?,
            class,
            mesh: mesh_path,
            segmentation: segmentation
                .and_then(|i| fields.get(i).filter(|f| !f.is_empty()))
                .map(|f| data.join(f)),
        });
    }
    if models.len() < 2 {
        bail!("{}: fewer than two models", path.display());
    }
    Ok((models, classes))
}

/// The part of a model that its largest human segments make up: segments by decreasing
/// area (ties by label) until they cover half of the area, at most all segments but one.
/// `None` for a model of a single segment.
fn fragment(mesh_path: &Path, segmentation: &Path) -> Result<Option<(Mesh, f64)>> {
    let loaded = morphoseg_io::read_mesh(mesh_path)?;
    let labels = morphoseg_io::read_seg(segmentation, Some(loaded.polygon_count))?;
    let mesh = &loaded.mesh;
    let polygon = |f: usize| loaded.polygon_of_face.get(f).map_or(f, |&p| p as usize);
    let segments = labels.iter().max().map_or(0, |&m| m as usize + 1);
    let mut area = vec![0.0; segments];
    for f in 0..mesh.faces.len() {
        area[labels[polygon(f)] as usize] += mesh.face_area(f);
    }
    let mut order: Vec<usize> = (0..segments).filter(|&s| area[s] > 0.0).collect();
    if order.len() < 2 {
        return Ok(None);
    }
    order.sort_by(|&a, &b| area[b].total_cmp(&area[a]).then(a.cmp(&b)));
    let total: f64 = area.iter().sum();
    let mut chosen = vec![false; segments];
    let mut covered = 0.0;
    for &s in order.iter().take(order.len() - 1) {
        chosen[s] = true;
        covered += area[s];
        if covered >= 0.5 * total {
            break;
        }
    }
    let part = fragments::Fragment {
        faces: (0..mesh.faces.len() as u32)
            .filter(|&f| chosen[labels[polygon(f as usize)] as usize])
            .collect(),
        area_share: covered / total,
    };
    Ok(Some((part.mesh(mesh), part.area_share)))
}

/// A fragment's descriptors ([`index::describe_part`] with this command's parameters and work
/// folder), `name` its name in messages.
fn describe_part(name: &Path, part: Mesh, args: &Args, warn: Warn<'_>) -> Result<Descriptors> {
    Ok(index::describe_part(
        name,
        part,
        &args.params,
        args.work.as_deref(),
        warn,
    )?)
}

#[derive(Serialize)]
struct Report {
    command: &'static str,
    parameters: serde_json::Value,
    models: usize,
    classes: usize,
    fragments: usize,
    rows: Vec<(String, Row)>,
    fragment_kinds: Vec<KindRow>,
    per_class: Vec<(String, Scores)>,
    cross_validation: Option<CrossValidation>,
    seconds: f64,
}

/// The scores of one kind of fragment (default weights).
#[derive(Serialize)]
struct KindRow {
    kind: String,
    fragments: usize,
    mean_area_share: Option<f64>,
    source_first: Option<f64>,
    class_first: Option<f64>,
}

/// Runs `morphoseg retrieval-eval`.
pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    args.params.check()?;
    super::warn_ignored(&args.params, global);
    let labels = if args.labels.exists() {
        args.labels.clone()
    } else {
        args.data.join(&args.labels)
    };
    let (models, class_names) = read_labels(&labels, &args.data)?;
    let described = describe_models(&models, args, global)?;
    let (descriptors, segmented): (Vec<Descriptors>, Vec<Option<Segmented>>) =
        described.into_iter().unzip();
    let mut sets = Vec::new();
    let mut area_shares = Vec::new();
    if !args.no_fragments {
        let (fragments, mean_area_share) = describe_fragments(&models, args, global)?;
        area_shares.push((HUMAN_SEGMENTS, mean_area_share));
        sets.push(FragmentSet {
            name: HUMAN_SEGMENTS.into(),
            fragments,
        });
        for kind in FragmentKind::ALL {
            let (fragments, mean_area_share) =
                describe_kind(&models, &segmented, kind, args, global)?;
            area_shares.push((kind.name(), mean_area_share));
            sets.push(FragmentSet {
                name: kind.name().into(),
                fragments,
            });
        }
    }
    let classes = models.iter().map(|m| m.class).collect();
    let mut collection = Collection::new(classes, descriptors, sets)?;
    if args.views > 0 && !args.no_fragments {
        let views = describe_views(&models, &segmented, args.views, args, global)?;
        collection.set_views(views)?;
    }
    let rows = descriptor_rows(&collection);
    let all: Vec<usize> = (0..collection.len()).collect();
    let defaults = collection.score(&ModeWeights::default(), None, &all, &all);
    let fragment_kinds = defaults
        .sets
        .iter()
        .map(|set| {
            let mean_area_share = area_shares
                .iter()
                .find(|(name, _)| *name == set.name)
                .map(|(_, share)| *share);
            KindRow {
                kind: set.name.clone(),
                fragments: set.fragments,
                mean_area_share: mean_area_share.filter(|_| set.fragments > 0),
                source_first: (set.fragments > 0).then_some(set.source_first),
                class_first: (set.fragments > 0).then_some(set.class_first),
            }
        })
        .collect();
    let per_class: Vec<(String, Scores)> = collection
        .per_class()
        .into_iter()
        .map(|(c, s)| (class_names[c as usize].clone(), s))
        .collect();
    let cross_validation = args
        .cross_validate
        .then(|| cross_validate(&mut collection, class_names.len()));
    let report = Report {
        command: "retrieval-eval",
        parameters: args.params.to_json(),
        models: models.len(),
        classes: class_names.len(),
        fragments: collection.fragments(),
        rows,
        fragment_kinds,
        per_class,
        cross_validation,
        seconds: started.elapsed().as_secs_f64(),
    };
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        print_report(&report)?;
    }
    Ok(())
}

/// Every model through the pipeline, in parallel, with a progress bar: its descriptors, and
/// (unless fragments are off) its input mesh and segmentation, for cutting fragments.
fn describe_models(
    models: &[Model],
    args: &Args,
    global: Global,
) -> Result<Vec<(Descriptors, Option<Segmented>)>> {
    let warn = |message: &str| global.warn(message);
    let bar = progress::bar(models.len() as u64, "describing", global);
    let described = models
        .par_iter()
        .map(|m| {
            let result = (|| {
                let mut run = Run::open(&m.mesh, &args.params, args.work.as_deref(), &warn)?;
                let (descriptors, _) = describe_run(&mut run)?;
                let segmented = if args.no_fragments {
                    None
                } else {
                    Some(Segmented::of(&mut run)?)
                };
                Ok((descriptors, segmented))
            })();
            bar.inc(1);
            result
        })
        .collect::<Result<_>>();
    bar.finish_and_clear();
    described
}

/// One fragment of `kind` per model (where one exists), described like any query, with the
/// model it came from; and the mean share of the area they keep.
fn describe_kind(
    models: &[Model],
    segmented: &[Option<Segmented>],
    kind: FragmentKind,
    args: &Args,
    global: Global,
) -> Result<(Vec<(usize, Descriptors)>, f64)> {
    let warn = |message: &str| global.warn(message);
    let bar = progress::bar(models.len() as u64, kind.name(), global);
    let results: Vec<Result<Option<(usize, Descriptors, f64)>>> = segmented
        .par_iter()
        .enumerate()
        .map(|(i, model)| {
            let result = (|| {
                let Some(model) = model else { return Ok(None) };
                let labels = model.per_input_triangle();
                // The i-th row's seed: the same table and seed give the same fragments.
                let seed = args
                    .fragment_seed
                    .wrapping_add((i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
                let Some(fragment) = fragments::cut(kind, &model.input.mesh, &labels, seed) else {
                    return Ok(None);
                };
                let name = PathBuf::from(format!("{}.{}.fragment", models[i].id, kind.name()));
                let part = fragment.mesh(&model.input.mesh);
                let descriptors = describe_part(&name, part, args, &warn)?;
                Ok(Some((i, descriptors, fragment.area_share)))
            })();
            bar.inc(1);
            result
        })
        .collect();
    bar.finish_and_clear();
    with_mean_share(results)
}

/// Each model's views from `count` directions ([`index::describe_views`], as an index stores
/// them), with the model each shows.
fn describe_views(
    models: &[Model],
    segmented: &[Option<Segmented>],
    count: u16,
    args: &Args,
    global: Global,
) -> Result<Vec<(usize, Descriptors)>> {
    let warn = |message: &str| global.warn(message);
    let bar = progress::bar((models.len() * usize::from(count)) as u64, "views", global);
    let per_model: Vec<Result<Vec<Descriptors>>> = segmented
        .par_iter()
        .zip(models)
        .map(|(segmented, model)| {
            let Some(segmented) = segmented else {
                return Ok(Vec::new());
            };
            let name = PathBuf::from(&model.id);
            let mesh = &segmented.input.mesh;
            let params = &args.params;
            let work = args.work.as_deref();
            let done = || bar.inc(1);
            Ok(index::describe_views(
                &name, mesh, count, params, work, &warn, &done,
            )?)
        })
        .collect();
    bar.finish_and_clear();
    let mut views = Vec::new();
    for (i, model) in per_model.into_iter().enumerate() {
        views.extend(model?.into_iter().map(|view| (i, view)));
    }
    Ok(views)
}

/// Every model's fragment of its largest human segments, described ([`describe_part`]), with
/// the model it came from; and the mean share of the area they keep.
fn describe_fragments(
    models: &[Model],
    args: &Args,
    global: Global,
) -> Result<(Vec<(usize, Descriptors)>, f64)> {
    let warn = |message: &str| global.warn(message);
    let bar = progress::bar(models.len() as u64, "fragments", global);
    let results: Vec<Result<Option<(usize, Descriptors, f64)>>> = models
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            let result = (|| {
                let Some(seg) = &m.segmentation else {
                    return Ok(None);
                };
                let Some((part, area_share)) = fragment(&m.mesh, seg)? else {
                    return Ok(None);
                };
                let name = PathBuf::from(format!("{}.fragment", m.id));
                let descriptors = describe_part(&name, part, args, &warn)?;
                Ok(Some((i, descriptors, area_share)))
            })();
            bar.inc(1);
            result
        })
        .collect();
    bar.finish_and_clear();
    with_mean_share(results)
}

/// The described fragments (errors first), and the mean share of the area they keep.
fn with_mean_share(
    results: Vec<Result<Option<(usize, Descriptors, f64)>>>,
) -> Result<(Vec<(usize, Descriptors)>, f64)> {
    let cut: Vec<(usize, Descriptors, f64)> = results
        .into_iter()
        .filter_map(Result::transpose)
        .collect::<Result<_>>()?;
    let mean = cut.iter().map(|(_, _, a)| a).sum::<f64>() / cut.len().max(1) as f64;
    Ok((cut.into_iter().map(|(i, d, _)| (i, d)).collect(), mean))
}

fn print_report(report: &Report) -> Result<()> {
    let percent =
        |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |v| format!("{:.1} %", 100.0 * v));
    crate::outln!(
        "{} models, {} classes, {} fragments ({:.1} s)",
        report.models,
        report.classes,
        report.fragments,
        report.seconds
    )?;
    crate::outln!(
        "{:<22} {:>6} {:>6} {:>6} {:>6} {:>6}  {:>12} {:>12}",
        "",
        "NN",
        "FT",
        "ST",
        "E",
        "DCG",
        "source first",
        "class first"
    )?;
    let line = |name: &str, r: &Row| {
        crate::outln!(
            "{name:<22} {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3}  {:>12} {:>12}",
            r.whole.nn,
            r.whole.ft,
            r.whole.st,
            r.whole.e,
            r.whole.dcg,
            percent(r.source_first),
            percent(r.class_first)
        )
    };
    for (name, row) in &report.rows {
        line(name, row)?;
    }
    if let Some(cv) = &report.cross_validation {
        print_cross_validation(cv, &line, &percent)?;
    }
    if !report.fragment_kinds.is_empty() {
        crate::outln!("\nfragments by kind (combined, default weights):")?;
        for k in &report.fragment_kinds {
            crate::outln!(
                "{:<22} {:>4} fragments, {:>7} of the area on average  {:>12} {:>12}",
                k.kind,
                k.fragments,
                percent(k.mean_area_share),
                percent(k.source_first),
                percent(k.class_first)
            )?;
        }
    }
    crate::outln!("\nper class (combined, default weights):")?;
    for (name, s) in &report.per_class {
        crate::outln!(
            "{name:<22} {:>6.3} {:>6.3} {:>6.3} {:>6.3} {:>6.3}",
            s.nn,
            s.ft,
            s.st,
            s.e,
            s.dcg
        )?;
    }
    Ok(())
}

/// The `--cross-validate` part of the report: the fitted rows, the defaults on the same
/// held-out queries and the paired gains, each set, and every fold's weights.
fn print_cross_validation(
    cv: &CrossValidation,
    line: &dyn Fn(&str, &Row) -> Result<()>,
    percent: &dyn Fn(Option<f64>) -> String,
) -> Result<()> {
    line("fitted, in-sample", &cv.in_sample)?;
    line("fitted, 5-fold held out", &cv.held_out)?;
    line("defaults, the same", &cv.defaults_held_out)?;
    for (name, gain) in [
        ("source first", &cv.source_first_gain),
        ("class first", &cv.class_first_gain),
    ] {
        crate::outln!(
            "  held out, fitted against the defaults, {name}: {:+.1} points (gained {}, lost {} of {}; paired standard error {:.1})",
            100.0 * gain.gain,
            gain.gained,
            gain.lost,
            gain.queries,
            100.0 * gain.standard_error
        )?;
    }
    for (name, row) in [("in-sample", &cv.in_sample), ("held out", &cv.held_out)] {
        for set in &row.sets {
            crate::outln!(
                "  {name}, {:<26} {:>4} fragments {:>12} {:>12}",
                set.name,
                set.fragments,
                percent(Some(set.source_first)),
                percent(Some(set.class_first))
            )?;
        }
    }
    let list = |weights: &[f32]| {
        weights
            .iter()
            .map(|w| format!("{w:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    crate::outln!(
        "in-sample weights (object 6, partial 6, region 6, region set, area, layout, unmatched, cut): {}",
        list(&cv.in_sample_weights)
    )?;
    for (k, (weights, _)) in cv.folds.iter().enumerate() {
        crate::outln!("fold {k} weights: {}", list(weights))?;
    }
    Ok(())
}
