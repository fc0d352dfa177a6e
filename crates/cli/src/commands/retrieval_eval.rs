//! `morphoseg retrieval-eval`: leave-one-out retrieval scores on a labelled collection, per
//! descriptor and combined, for whole objects and for fragments, with optional
//! cross-validated fitting of the distance weights.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use morphoseg_mesh::Mesh;
use morphoseg_mesh::descriptors::Descriptors;
use morphoseg_retrieval::distance::{Geometry, QueryRegions, RegionSetDistance, region_set};
use morphoseg_retrieval::encode::{Block, quantise};
use morphoseg_retrieval::index::{SearchParams, combine, query_block, resolve_mode};
use morphoseg_retrieval::metrics::{Scores, evaluate_subset};
use morphoseg_retrieval::{Mode, Query, Weights};
use rayon::prelude::*;
use serde::Serialize;

use crate::Global;
use morphoseg_pipeline::PipelineParams;
use morphoseg_pipeline::index::describe_mesh;

use crate::commands::index::retrieval_default;
use crate::progress;

/// Arguments of `morphoseg retrieval-eval`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("merge_thickness", retrieval_default))]
#[command(after_long_help = "\
LABELS is a tab-separated file with a header naming at least the columns `category` and
`off_file` (a mesh path relative to DIR), and optionally `model_id` and `seg_file` (a per-face
segmentation, as in the Princeton Segmentation Benchmark; needed for fragments). Every model is
segmented and described with the segment options given here (cached in --work), with `index
build`'s defaults (--merge-thickness 0).

Whole objects: every model queries all the others (leave-one-out); NN, first and second tier,
E-measure and DCG as the Princeton Shape Benchmark defines them (micro averages; classes of
two models or fewer pose no query).

Fragments: each model's largest human segments by area, until they cover half of its area and
at most all segments but one, are written as a mesh and queried as a file, like any query.
`source first`: the model it was cut from ranks first; `class first`: with the source left
out, the first result has the query's class.

--cross-validate fits the weights of the distances on 4 of 5 folds (the k-th model of every
class in fold k) and scores the fifth with them, for each fold; the in-sample row fits on all.")]
pub struct Args {
    /// The collection's folder.
    #[arg(long, value_name = "DIR")]
    data: PathBuf,
    /// The label table (a path, or a file name inside DIR).
    #[arg(long, value_name = "TSV")]
    labels: PathBuf,
    /// Cache every stage here (and the fragments' meshes).
    #[arg(long, value_name = "DIR")]
    work: Option<PathBuf>,
    /// Score whole objects only.
    #[arg(long)]
    no_fragments: bool,
    /// Fit the distance weights by 5-fold cross-validation and report both.
    #[arg(long)]
    cross_validate: bool,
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
fn fragment(mesh_path: &Path, segmentation: &Path) -> Result<Option<Mesh>> {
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
    let mut index = vec![u32::MAX; mesh.positions.len()];
    let mut part = Mesh::default();
    for (f, face) in mesh.faces.iter().enumerate() {
        if !chosen[labels[polygon(f)] as usize] {
            continue;
        }
        part.faces.push(face.map(|v| {
            if index[v as usize] == u32::MAX {
                index[v as usize] = part.positions.len() as u32;
                part.positions.push(mesh.positions[v as usize]);
            }
            index[v as usize]
        }));
    }
    Ok(Some(part))
}

/// Everything the scores need about one query or model, quantised as the index stores it.
struct Encoded {
    descriptors: Descriptors,
    row: Vec<u8>,
    block: Block,
}

impl Encoded {
    fn new(descriptors: Descriptors) -> Result<Self> {
        let block = query_block(&descriptors, None)?;
        Ok(Self {
            row: quantise(&descriptors.object),
            block,
            descriptors,
        })
    }
}

/// Distances of queries to models, by part and by region set, for one choice of region
/// weights.
struct Distances {
    /// Per query and model (row-major), the six part distances of the object descriptors.
    parts: Vec<[f32; 6]>,
    /// Per query and model, the region-set distances.
    sets: Vec<RegionSetDistance>,
    /// Each query's mode (auto resolved).
    modes: Vec<Mode>,
    models: usize,
}

impl Distances {
    fn new(
        queries: &[Encoded],
        models: &[Encoded],
        object: &Geometry,
        region: &Geometry,
        weights: &Weights,
    ) -> Self {
        let n = models.len();
        let prepared: Vec<_> = queries.iter().map(|q| object.prepare(&q.row)).collect();
        let parts = (0..queries.len() * n)
            .into_par_iter()
            .map(|i| object.parts(&prepared[i / n], &models[i % n].row))
            .collect();
        let mut distances = Self {
            parts,
            sets: Vec::new(),
            modes: queries
                .iter()
                .map(|q| {
                    let query = Query {
                        descriptors: &q.descriptors,
                        regions: None,
                        mode: Mode::Auto,
                    };
                    resolve_mode(&query, &SearchParams::default())
                })
                .collect(),
            models: n,
        };
        distances.update_sets(queries, models, region, weights);
        distances
    }

    fn update_sets(
        &mut self,
        queries: &[Encoded],
        models: &[Encoded],
        region: &Geometry,
        weights: &Weights,
    ) {
        let n = models.len();
        let regions: Vec<QueryRegions> = queries
            .iter()
            .map(|q| QueryRegions::new(region, &q.block, None))
            .collect();
        self.sets = (0..queries.len() * n)
            .into_par_iter()
            .map(|i| region_set(region, weights, &regions[i / n], &models[i % n].block))
            .collect();
    }

    /// The query-by-model matrix for `weights`, each query in `mode` (`None`: its own).
    fn matrix(&self, weights: &Weights, mode: Option<Mode>) -> Vec<f32> {
        self.parts
            .iter()
            .zip(&self.sets)
            .enumerate()
            .map(|(i, (parts, set))| {
                let mode = mode.unwrap_or(self.modes[i / self.models]);
                combine(mode, weights, parts, *set)
            })
            .collect()
    }
}

/// Scores of one configuration.
#[derive(Clone, Copy, Debug, Default, Serialize)]
struct Row {
    whole: Scores,
    source_first: Option<f64>,
    class_first: Option<f64>,
}

impl Row {
    fn objective(&self) -> f64 {
        let fragments = self.source_first.unwrap_or(0.0) + self.class_first.unwrap_or(0.0);
        (self.whole.dcg + self.whole.nn + fragments)
            / if self.source_first.is_some() {
                4.0
            } else {
                2.0
            }
    }
}

/// Fragment scores: for each fragment query in `queries` (its source model's index), the
/// share whose source ranks first among `database`, and the share whose first result other
/// than the source has the source's class.
fn fragment_scores(
    matrix: &[f32],
    n: usize,
    sources: &[usize],
    classes: &[u32],
    queries: &[usize],
    database: &[usize],
) -> (f64, f64) {
    let (mut source_first, mut class_first, mut count) = (0usize, 0usize, 0usize);
    for (f, &source) in sources.iter().enumerate() {
        if !queries.contains(&source) {
            continue;
        }
        let row = &matrix[f * n..(f + 1) * n];
        let best = |exclude: Option<usize>| {
            database
                .iter()
                .copied()
                .filter(|&m| Some(m) != exclude)
                .min_by(|&a, &b| row[a].total_cmp(&row[b]).then(a.cmp(&b)))
        };
        count += 1;
        source_first += usize::from(best(None) == Some(source));
        class_first +=
            usize::from(best(Some(source)).is_some_and(|m| classes[m] == classes[source]));
    }
    let share = |k: usize| k as f64 / count.max(1) as f64;
    (share(source_first), share(class_first))
}

/// The collection's distances for scoring.
struct Collection {
    classes: Vec<u32>,
    whole: Distances,
    fragments: Option<(Distances, Vec<usize>)>,
    encoded_models: Vec<Encoded>,
    encoded_fragments: Vec<Encoded>,
    region: Geometry,
}

impl Collection {
    /// Encodes everything and computes the distances for the default weights.
    fn new(
        models: &[Model],
        described: Vec<Descriptors>,
        fragments: Vec<(usize, Descriptors)>,
    ) -> Result<Self> {
        let (object_layout, region_layout) =
            (described[0].object_layout, described[0].region_layout);
        let object = Geometry::new(&object_layout);
        let region = Geometry::new(&region_layout);
        let encoded_models: Vec<Encoded> = described
            .into_iter()
            .map(Encoded::new)
            .collect::<Result<_>>()?;
        let sources: Vec<usize> = fragments.iter().map(|(i, _)| *i).collect();
        let encoded_fragments: Vec<Encoded> = fragments
            .into_iter()
            .map(|(_, d)| Encoded::new(d))
            .collect::<Result<_>>()?;
        let defaults = Weights::default();
        let whole = Distances::new(
            &encoded_models,
            &encoded_models,
            &object,
            &region,
            &defaults,
        );
        let fragments = (!encoded_fragments.is_empty()).then(|| {
            let d = Distances::new(
                &encoded_fragments,
                &encoded_models,
                &object,
                &region,
                &defaults,
            );
            (d, sources)
        });
        Ok(Self {
            classes: models.iter().map(|m| m.class).collect(),
            whole,
            fragments,
            encoded_models,
            encoded_fragments,
            region,
        })
    }

    fn score(
        &self,
        weights: &Weights,
        fragment_mode: Option<Mode>,
        queries: &[usize],
        database: &[usize],
    ) -> Row {
        let n = self.classes.len();
        let whole = self.whole.matrix(weights, None);
        let eval = evaluate_subset(&whole, &self.classes, queries, database);
        let (source_first, class_first) = match &self.fragments {
            Some((distances, sources)) => {
                let matrix = distances.matrix(weights, fragment_mode);
                let (s, c) = fragment_scores(&matrix, n, sources, &self.classes, queries, database);
                (Some(s), Some(c))
            }
            None => (None, None),
        };
        Row {
            whole: eval.micro,
            source_first,
            class_first,
        }
    }

    fn set_region_weights(&mut self, weights: &Weights) {
        self.whole.update_sets(
            &self.encoded_models,
            &self.encoded_models,
            &self.region,
            weights,
        );
        if let Some((distances, _)) = &mut self.fragments {
            distances.update_sets(
                &self.encoded_fragments,
                &self.encoded_models,
                &self.region,
                weights,
            );
        }
    }

    /// Coordinate search for the weights with the best objective on `queries` against
    /// `database`, from [`starting_weights`] (never from the defaults, which were fitted on
    /// all the data): each weight in turn tries a few values, twice over.
    fn fit(&mut self, queries: &[usize], database: &[usize]) -> Weights {
        const VALUES: [f32; 7] = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
        const UNMATCHED: [f32; 4] = [1.0, 2.0, 4.0, 8.0];
        let mut best = starting_weights();
        self.set_region_weights(&best);
        let mut best_score = self.score(&best, None, queries, database).objective();
        for _round in 0..2 {
            for knob in 0..KNOBS {
                let values: &[f32] = if knob == KNOBS - 1 {
                    &UNMATCHED
                } else {
                    &VALUES
                };
                let regional = regional(knob);
                for &value in values {
                    let mut trial = best.clone();
                    *knob_of(&mut trial, knob) = value;
                    if trial == best {
                        continue;
                    }
                    if regional {
                        self.set_region_weights(&trial);
                    }
                    let score = self.score(&trial, None, queries, database).objective();
                    if score > best_score + 1e-9 {
                        (best, best_score) = (trial, score);
                    }
                }
                if regional {
                    self.set_region_weights(&best);
                }
            }
        }
        best
    }
}

/// Where a fit starts: every part weighed alike, no partial-query parts, the region set
/// and the area term at weight 1, no layout term.
fn starting_weights() -> Weights {
    Weights {
        object: [1.0; 6],
        partial: [0.0; 6],
        region: [1.0; 6],
        region_set: 1.0,
        area: 1.0,
        layout: 0.0,
        unmatched: 4.0,
    }
}

/// Weights the fit can change.
const KNOBS: usize = 22;

/// The `knob`-th weight: object parts 0–5, partial-query parts 6–11, region parts 12–17,
/// region-set weight 18, area 19, layout 20, unmatched 21.
fn knob_of(weights: &mut Weights, knob: usize) -> &mut f32 {
    match knob {
        0..6 => &mut weights.object[knob],
        6..12 => &mut weights.partial[knob - 6],
        12..18 => &mut weights.region[knob - 12],
        18 => &mut weights.region_set,
        19 => &mut weights.area,
        20 => &mut weights.layout,
        _ => &mut weights.unmatched,
    }
}

/// Whether changing the knob changes the region-set distances.
fn regional(knob: usize) -> bool {
    (12..18).contains(&knob) || knob >= 19
}

#[derive(Serialize)]
struct Report {
    models: usize,
    classes: usize,
    fragments: usize,
    rows: Vec<(String, Row)>,
    per_class: Vec<(String, Scores)>,
    cross_validation: Option<CrossValidation>,
    seconds: f64,
}

#[derive(Serialize)]
struct CrossValidation {
    folds: Vec<(Vec<f32>, Row)>,
    held_out: Row,
    in_sample: Row,
    in_sample_weights: Vec<f32>,
}

fn weights_vector(weights: &Weights) -> Vec<f32> {
    let mut w = weights.clone();
    (0..KNOBS).map(|k| *knob_of(&mut w, k)).collect()
}

/// Runs `morphoseg retrieval-eval`.
pub fn run(args: &Args, global: Global) -> Result<()> {
    let started = Instant::now();
    args.params.check().map_err(anyhow::Error::msg)?;
    let labels = if args.labels.exists() {
        args.labels.clone()
    } else {
        args.data.join(&args.labels)
    };
    let (models, class_names) = read_labels(&labels, &args.data)?;
    let described = describe_models(&models, args, global)?;
    let fragments = if args.no_fragments {
        Vec::new()
    } else {
        describe_fragments(&models, args, global)?
    };
    let mut collection = Collection::new(&models, described, fragments)?;
    let all: Vec<usize> = (0..models.len()).collect();
    let rows = descriptor_rows(&collection, &all);
    let combined = collection.whole.matrix(&Weights::default(), None);
    let per_class: Vec<(String, Scores)> =
        evaluate_subset(&combined, &collection.classes, &all, &all)
            .per_class
            .into_iter()
            .map(|(c, s)| (class_names[c as usize].clone(), s))
            .collect();
    let cross_validation = args
        .cross_validate
        .then(|| cross_validate(&mut collection, class_names.len()));
    let report = Report {
        models: models.len(),
        classes: class_names.len(),
        fragments: collection.encoded_fragments.len(),
        rows,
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

/// Every model through the pipeline, in parallel, with a progress bar.
fn describe_models(models: &[Model], args: &Args, global: Global) -> Result<Vec<Descriptors>> {
    let warn = |message: &str| global.warn(message);
    let bar = progress::bar(models.len() as u64, "describing", global);
    let described = models
        .par_iter()
        .map(|m| {
            let result = describe_mesh(&m.mesh, &args.params, args.work.as_deref(), &warn)
                .map(|(d, _)| d)
                .map_err(anyhow::Error::from);
            bar.inc(1);
            result
        })
        .collect::<Result<_>>();
    bar.finish_and_clear();
    described
}

/// Every model's fragment, written as a mesh and put through the pipeline like any query
/// file (in the work directory's `fragments/` when there is one, else in a temporary folder
/// removed afterwards), with the model it came from.
fn describe_fragments(
    models: &[Model],
    args: &Args,
    global: Global,
) -> Result<Vec<(usize, Descriptors)>> {
    let work = args.work.as_deref();
    let warn = |message: &str| global.warn(message);
    let dir = match work {
        Some(dir) => dir.join("fragments"),
        None => std::env::temp_dir().join(format!("morphoseg-fragments-{}", std::process::id())),
    };
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let bar = progress::bar(models.len() as u64, "fragments", global);
    let results: Vec<Result<Option<(usize, Descriptors)>>> = models
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            let result = (|| {
                let Some(seg) = &m.segmentation else {
                    return Ok(None);
                };
                let Some(part) = fragment(&m.mesh, seg)? else {
                    return Ok(None);
                };
                let name: String =
                    m.id.chars()
                        .map(|c| if c.is_alphanumeric() { c } else { '_' })
                        .collect();
                let path = dir.join(format!("{name}.fragment.off"));
                crate::index_file::write_scratch_mesh(&path, &part)?;
                let (d, _) = describe_mesh(&path, &args.params, work, &warn)?;
                Ok(Some((i, d)))
            })();
            bar.inc(1);
            result
        })
        .collect();
    bar.finish_and_clear();
    if work.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    results.into_iter().filter_map(Result::transpose).collect()
}

/// One row per descriptor alone (fragments queried with it as a global descriptor), the
/// global ones together, the regions alone, and the default combination.
fn descriptor_rows(collection: &Collection, all: &[usize]) -> Vec<(String, Row)> {
    let defaults = Weights::default();
    let only = |parts: &[usize]| Weights {
        object: std::array::from_fn(|p| if parts.contains(&p) { 1.0 } else { 0.0 }),
        region_set: 0.0,
        ..defaults.clone()
    };
    let configurations: Vec<(&str, Weights, Option<Mode>)> = vec![
        ("cords", only(&[0, 1, 2]), Some(Mode::Object)),
        ("egi", only(&[3]), Some(Mode::Object)),
        ("shape index", only(&[4]), Some(Mode::Object)),
        ("d2", only(&[5]), Some(Mode::Object)),
        (
            "global (all four)",
            Weights {
                region_set: 0.0,
                ..defaults.clone()
            },
            Some(Mode::Object),
        ),
        (
            "regions",
            Weights {
                object: [0.0; 6],
                partial: [0.0; 6],
                ..defaults.clone()
            },
            None,
        ),
        ("combined (default)", defaults.clone(), None),
    ];
    configurations
        .iter()
        .map(|(name, weights, mode)| {
            (
                (*name).to_owned(),
                collection.score(weights, *mode, all, all),
            )
        })
        .collect()
}

/// Five folds (the k-th model of every class in fold k): weights fitted on four, scored on
/// the fifth's queries against all models; then the fit on everything, scored in sample.
fn cross_validate(collection: &mut Collection, classes: usize) -> CrossValidation {
    const FOLDS: usize = 5;
    let n = collection.classes.len();
    let all: Vec<usize> = (0..n).collect();
    let mut rank_in_class = vec![0usize; n];
    let mut seen = vec![0usize; classes];
    for (i, &class) in collection.classes.iter().enumerate() {
        rank_in_class[i] = seen[class as usize];
        seen[class as usize] += 1;
    }
    let mut held_out_rows = Vec::new();
    let mut folds = Vec::new();
    for fold in 0..FOLDS {
        let (test, train): (Vec<usize>, Vec<usize>) =
            all.iter().partition(|&&i| rank_in_class[i] % FOLDS == fold);
        let weights = collection.fit(&train, &train);
        collection.set_region_weights(&weights);
        let row = collection.score(&weights, None, &test, &all);
        held_out_rows.push((test.len(), row));
        folds.push((weights_vector(&weights), row));
    }
    let total: usize = held_out_rows.iter().map(|(k, _)| k).sum();
    let mean = |f: &dyn Fn(&Row) -> f64| {
        held_out_rows
            .iter()
            .map(|(k, r)| *k as f64 * f(r))
            .sum::<f64>()
            / total.max(1) as f64
    };
    let with_fragments = collection.fragments.is_some();
    let held_out = Row {
        whole: Scores {
            nn: mean(&|r| r.whole.nn),
            ft: mean(&|r| r.whole.ft),
            st: mean(&|r| r.whole.st),
            e: mean(&|r| r.whole.e),
            dcg: mean(&|r| r.whole.dcg),
        },
        source_first: with_fragments.then(|| mean(&|r| r.source_first.unwrap_or(0.0))),
        class_first: with_fragments.then(|| mean(&|r| r.class_first.unwrap_or(0.0))),
    };
    let weights = collection.fit(&all, &all);
    collection.set_region_weights(&weights);
    let in_sample = collection.score(&weights, None, &all, &all);
    collection.set_region_weights(&Weights::default());
    CrossValidation {
        folds,
        held_out,
        in_sample,
        in_sample_weights: weights_vector(&weights),
    }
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
        line("fitted, in-sample", &cv.in_sample)?;
        line("fitted, 5-fold held out", &cv.held_out)?;
        crate::outln!(
            "in-sample weights (object 6, partial 6, region 6, region set, area, layout, unmatched): {:?}",
            cv.in_sample_weights
        )?;
        for (k, (weights, _)) in cv.folds.iter().enumerate() {
            crate::outln!("fold {k} weights: {weights:?}")?;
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
