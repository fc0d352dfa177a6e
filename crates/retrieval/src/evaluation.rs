//! Retrieval scores on a labelled collection: every model queries the others (whole objects,
//! leave-one-out), fragments query the models they were cut from, per descriptor and combined,
//! and the distance weights fitted by coordinate search with 5-fold cross-validation.
//!
//! The caller describes the models and fragments (the pipeline) and prints the scores; this
//! module only compares descriptors: no files, no printing.

use morphoseg_mesh::descriptors::Descriptors;
use rayon::prelude::*;
use serde::Serialize;

use crate::distance::{Geometry, QueryRegions, RegionSetDistance, Ways, region_set};
use crate::encode::{Block, quantise};
use crate::index::{ModeWeights, SearchError, SearchParams, combine, query_parts, resolve_mode};
use crate::metrics::{Scores, evaluate_subset};
use crate::{Mode, Query, Weights};

/// Everything the scores need about one query or model, quantised as the index stores it.
struct Encoded {
    descriptors: Descriptors,
    row: Vec<u8>,
    block: Block,
    /// Per region of `block`, whether it touches the open boundary.
    cut: Vec<bool>,
}

impl Encoded {
    fn new(descriptors: Descriptors) -> Result<Self, SearchError> {
        let (block, cut) = query_parts(&descriptors, None)?;
        Ok(Self {
            row: quantise(&descriptors.object),
            block,
            cut,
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
    /// The ways they are matched: one way for distances read in regions mode alone.
    ways: Ways,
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
        weights: &ModeWeights,
        ways: Ways,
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
            ways,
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
        weights: &ModeWeights,
    ) {
        let n = models.len();
        // Each query's region sets with the weights of its own mode.
        let regions: Vec<QueryRegions> = queries
            .iter()
            .zip(&self.modes)
            .map(|(q, &mode)| {
                QueryRegions::with_cut(region, &q.block, &q.cut, weights.of(mode).cut)
            })
            .collect();
        self.sets = (0..queries.len() * n)
            .into_par_iter()
            .map(|i| {
                let (q, target) = (i / n, &models[i % n].block);
                let weights = weights.of(self.modes[q]);
                region_set(region, weights, &regions[q], target, self.ways)
            })
            .collect();
    }

    /// The query-by-model matrix for `weights`, each query in `mode` (`None`: its own; the
    /// region sets are those of its own mode's weights either way).
    fn matrix(&self, weights: &ModeWeights, mode: Option<Mode>) -> Vec<f32> {
        self.parts
            .iter()
            .zip(&self.sets)
            .enumerate()
            .map(|(i, (parts, set))| {
                let mode = mode.unwrap_or(self.modes[i / self.models]);
                combine(mode, weights.of(mode), parts, *set)
            })
            .collect()
    }
}

/// Scores of one configuration.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Row {
    /// Whole objects, leave-one-out (micro averages).
    pub whole: Scores,
    /// Share of fragments whose source ranks first, the mean over the fragment sets (each
    /// set alike; `None` without fragments).
    pub source_first: Option<f64>,
    /// Share of fragments whose first result other than the source has its class, the mean
    /// over the fragment sets.
    pub class_first: Option<f64>,
    /// Per fragment set, in the collection's order.
    pub sets: Vec<SetScores>,
}

/// The fragment scores of one set.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SetScores {
    /// The set's name.
    pub name: String,
    /// Fragments scored (those whose source is among the queries).
    pub fragments: usize,
    /// Share whose source ranks first.
    pub source_first: f64,
    /// Share whose first result other than the source has the source's class.
    pub class_first: f64,
}

/// Fragments of one kind, each with the index of the model it was cut from.
pub struct FragmentSet {
    /// Its name in reports.
    pub name: String,
    /// The fragments' descriptors, each with its source model.
    pub fragments: Vec<(usize, Descriptors)>,
}

/// A fragment set encoded, and its distances to the models.
struct EncodedSet {
    name: String,
    sources: Vec<usize>,
    encoded: Vec<Encoded>,
    distances: Distances,
    /// The same fragments against every model's views, when the collection has them.
    view_distances: Option<Distances>,
}

impl Row {
    /// What the fit maximises: the mean of DCG, NN and (with fragments) both fragment shares.
    #[must_use]
    pub fn objective(&self) -> f64 {
        let fragments = self.source_first.unwrap_or(0.0) + self.class_first.unwrap_or(0.0);
        (self.whole.dcg + self.whole.nn + fragments)
            / if self.source_first.is_some() {
                4.0
            } else {
                2.0
            }
    }
}

/// Fragment scores from [`fragment_outcomes`]: the share whose source ranks first, the share
/// whose first result other than the source has the source's class, and how many were scored.
fn fragment_scores(outcomes: &[Outcome]) -> (f64, f64, usize) {
    let share = |hit: fn(&Outcome) -> bool| {
        outcomes.iter().filter(|o| hit(o)).count() as f64 / outcomes.len().max(1) as f64
    };
    (
        share(|o| o.source_first),
        share(|o| o.class_first),
        outcomes.len(),
    )
}

/// What one fragment query found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Outcome {
    /// Its source ranked first.
    source_first: bool,
    /// The first result other than the source has the source's class.
    class_first: bool,
}

/// For each fragment query whose source model is in `queries`, in order, whether its source
/// ranks first among `database`, and whether its first result other than the source has the
/// source's class.
fn fragment_outcomes(
    matrix: &[f32],
    n: usize,
    sources: &[usize],
    classes: &[u32],
    queries: &[usize],
    database: &[usize],
) -> Vec<Outcome> {
    let mut outcomes = Vec::new();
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
        outcomes.push(Outcome {
            source_first: best(None) == Some(source),
            class_first: best(Some(source)).is_some_and(|m| classes[m] == classes[source]),
        });
    }
    outcomes
}

/// Two weightings compared on the same queries, each query right or wrong under each: how
/// many the second gets right that the first does not (`gained`) and the reverse (`lost`),
/// the difference in the share right, and its standard error (of the mean of the per-query
/// differences, +1, 0 or −1). Paired, so it is far smaller than the two shares' own errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PairedGain {
    /// Queries compared.
    pub queries: usize,
    /// Right with the second weighting only.
    pub gained: usize,
    /// Right with the first only.
    pub lost: usize,
    /// The second's share right minus the first's.
    pub gain: f64,
    /// The standard error of `gain`.
    pub standard_error: f64,
}

impl PairedGain {
    /// The comparison of `(first right, second right)` pairs.
    #[must_use]
    pub fn of(pairs: impl IntoIterator<Item = (bool, bool)>) -> Self {
        let (mut queries, mut gained, mut lost) = (0usize, 0usize, 0usize);
        for (first, second) in pairs {
            queries += 1;
            gained += usize::from(second && !first);
            lost += usize::from(first && !second);
        }
        let n = queries as f64;
        let gain = (gained as f64 - lost as f64) / n.max(1.0);
        // Σ (d − mean)² = Σ d² − n·mean², with d² = 1 for each changed query.
        let squares = (gained + lost) as f64 - n * gain * gain;
        let standard_error = if queries > 1 {
            (squares.max(0.0) / (n - 1.0) / n).sqrt()
        } else {
            0.0
        };
        Self {
            queries,
            gained,
            lost,
            gain,
            standard_error,
        }
    }
}

/// The mean of `value` over the sets that scored fragments; `None` when none did.
fn mean_over_sets(sets: &[SetScores], value: impl Fn(&SetScores) -> f64) -> Option<f64> {
    let scored: Vec<f64> = sets.iter().filter(|s| s.fragments > 0).map(value).collect();
    (!scored.is_empty()).then(|| scored.iter().sum::<f64>() / scored.len() as f64)
}

/// A labelled collection's descriptors and their distances, ready to score.
pub struct Collection {
    classes: Vec<u32>,
    whole: Distances,
    fragment_sets: Vec<EncodedSet>,
    encoded_models: Vec<Encoded>,
    region: Geometry,
    /// Each view's model, and the views encoded.
    view_models: Vec<usize>,
    encoded_views: Vec<Encoded>,
}

impl Collection {
    /// Encodes every model (`classes[i]` is model `i`'s class) and every set's fragments as
    /// the index stores them, and computes the distances for the default weights.
    /// `described` must not be empty.
    pub fn new(
        classes: Vec<u32>,
        described: Vec<Descriptors>,
        fragment_sets: Vec<FragmentSet>,
    ) -> Result<Self, SearchError> {
        let (object_layout, region_layout) =
            (described[0].object_layout, described[0].region_layout);
        let object = Geometry::new(&object_layout);
        let region = Geometry::new(&region_layout);
        let encoded_models: Vec<Encoded> = described
            .into_iter()
            .map(Encoded::new)
            .collect::<Result<_, _>>()?;
        let defaults = ModeWeights::default();
        let whole = Distances::new(
            &encoded_models,
            &encoded_models,
            &object,
            &region,
            &defaults,
            Ways::Both,
        );
        let fragment_sets = fragment_sets
            .into_iter()
            .map(|set| {
                let sources: Vec<usize> = set.fragments.iter().map(|(i, _)| *i).collect();
                let encoded: Vec<Encoded> = set
                    .fragments
                    .into_iter()
                    .map(|(_, d)| Encoded::new(d))
                    .collect::<Result<_, _>>()?;
                // Both ways: a fragment may be compared as a whole object.
                let distances = Distances::new(
                    &encoded,
                    &encoded_models,
                    &object,
                    &region,
                    &defaults,
                    Ways::Both,
                );
                Ok(EncodedSet {
                    name: set.name,
                    sources,
                    encoded,
                    distances,
                    view_distances: None,
                })
            })
            .collect::<Result<_, SearchError>>()?;
        Ok(Self {
            classes,
            whole,
            fragment_sets,
            encoded_models,
            region,
            view_models: Vec::new(),
            encoded_views: Vec::new(),
        })
    }

    /// Adds views of the models (each with the model it shows, such as its partial scans
    /// from a few directions): a fragment's distance to a model is then the least of its
    /// distances to the model and to the model's views. Whole-object queries ignore them.
    /// Their distances are computed for the default weights, as [`Collection::new`]'s are.
    pub fn set_views(&mut self, views: Vec<(usize, Descriptors)>) -> Result<(), SearchError> {
        let models = &self.encoded_models[0].descriptors;
        for (model, view) in &views {
            if *model >= self.len() {
                return Err(SearchError::Inconsistent(format!(
                    "a view of model {model}, of {}",
                    self.len()
                )));
            }
            for (expected, found) in [
                (models.object_layout, view.object_layout),
                (models.region_layout, view.region_layout),
            ] {
                if found != expected {
                    return Err(SearchError::Layout { expected, found });
                }
            }
        }
        let object = Geometry::new(&models.object_layout);
        self.view_models = views.iter().map(|(m, _)| *m).collect();
        self.encoded_views = views
            .into_iter()
            .map(|(_, d)| Encoded::new(d))
            .collect::<Result<_, _>>()?;
        let defaults = ModeWeights::default();
        for set in &mut self.fragment_sets {
            set.view_distances = Some(Distances::new(
                &set.encoded,
                &self.encoded_views,
                &object,
                &self.region,
                &defaults,
                // Views count only for fragments compared region by region (`score`).
                Ways::QueryToObject,
            ));
        }
        Ok(())
    }

    /// Models in the collection.
    #[must_use]
    pub fn len(&self) -> usize {
        self.classes.len()
    }

    /// True without models.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.classes.is_empty()
    }

    /// Fragments in the collection, all sets together.
    #[must_use]
    pub fn fragments(&self) -> usize {
        self.fragment_sets.iter().map(|s| s.encoded.len()).sum()
    }

    /// Per-class scores of whole objects with the default weights (all models query all).
    #[must_use]
    pub fn per_class(&self) -> Vec<(u32, Scores)> {
        let all: Vec<usize> = (0..self.len()).collect();
        let combined = self.whole.matrix(&ModeWeights::default(), None);
        evaluate_subset(&combined, &self.classes, &all, &all).per_class
    }

    /// The scores of `weights` for the queries `queries` against the models `database`
    /// (fragments compared in `fragment_mode`, or each in its own).
    #[must_use]
    pub fn score(
        &self,
        weights: &ModeWeights,
        fragment_mode: Option<Mode>,
        queries: &[usize],
        database: &[usize],
    ) -> Row {
        let n = self.classes.len();
        let whole = self.whole.matrix(weights, None);
        let eval = evaluate_subset(&whole, &self.classes, queries, database);
        let sets: Vec<SetScores> = self
            .fragment_sets
            .iter()
            .map(|set| {
                let matrix = self.set_matrix(set, weights, fragment_mode);
                let (source_first, class_first, fragments) = fragment_scores(&fragment_outcomes(
                    &matrix,
                    n,
                    &set.sources,
                    &self.classes,
                    queries,
                    database,
                ));
                SetScores {
                    name: set.name.clone(),
                    fragments,
                    source_first,
                    class_first,
                }
            })
            .collect();
        Row {
            whole: eval.micro,
            source_first: mean_over_sets(&sets, |s| s.source_first),
            class_first: mean_over_sets(&sets, |s| s.class_first),
            sets,
        }
    }

    /// One fragment set's query-by-model matrix for `weights` (each query in `fragment_mode`,
    /// or its own), a model's distance being the least to it and to its views.
    fn set_matrix(
        &self,
        set: &EncodedSet,
        weights: &ModeWeights,
        fragment_mode: Option<Mode>,
    ) -> Vec<f32> {
        let n = self.classes.len();
        let mut matrix = set.distances.matrix(weights, fragment_mode);
        if let Some(views) = &set.view_distances {
            let to_views = views.matrix(weights, fragment_mode);
            let v = self.view_models.len();
            for q in 0..set.encoded.len() {
                // As the index's search: only a query compared region by region looks at
                // views.
                if fragment_mode.unwrap_or(views.modes[q]) != Mode::Regions {
                    continue;
                }
                for (k, &m) in self.view_models.iter().enumerate() {
                    let at = &mut matrix[q * n + m];
                    *at = at.min(to_views[q * v + k]);
                }
            }
        }
        matrix
    }

    /// The outcome of every fragment (all sets, in order) whose source is in `queries`, with
    /// `weights` (the region-set distances must be those of `weights`).
    fn outcomes(
        &self,
        weights: &ModeWeights,
        queries: &[usize],
        database: &[usize],
    ) -> Vec<Outcome> {
        let n = self.classes.len();
        self.fragment_sets
            .iter()
            .flat_map(|set| {
                let matrix = self.set_matrix(set, weights, None);
                fragment_outcomes(&matrix, n, &set.sources, &self.classes, queries, database)
            })
            .collect()
    }

    fn set_region_weights(&mut self, weights: &ModeWeights) {
        self.whole.update_sets(
            &self.encoded_models,
            &self.encoded_models,
            &self.region,
            weights,
        );
        for set in &mut self.fragment_sets {
            set.distances
                .update_sets(&set.encoded, &self.encoded_models, &self.region, weights);
            if let Some(views) = &mut set.view_distances {
                views.update_sets(&set.encoded, &self.encoded_views, &self.region, weights);
            }
        }
    }

    /// Coordinate search for the weights with the best objective on `queries` against
    /// `database`, from [`starting_weights`] (never from the defaults, which were fitted on
    /// all the data): each weight in turn tries a few values, twice over.
    pub fn fit(&mut self, queries: &[usize], database: &[usize]) -> Weights {
        const VALUES: [f32; 7] = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
        const UNMATCHED: [f32; 4] = [1.0, 2.0, 4.0, 8.0];
        let mut best = starting_weights();
        self.set_region_weights(&ModeWeights::same(best.clone()));
        let mut best_score = self
            .score(&ModeWeights::same(best.clone()), None, queries, database)
            .objective();
        for _round in 0..2 {
            for knob in 0..KNOBS {
                let values: &[f32] = if knob == UNMATCHED_KNOB {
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
                    let trial_weights = ModeWeights::same(trial.clone());
                    if regional {
                        self.set_region_weights(&trial_weights);
                    }
                    let score = self
                        .score(&trial_weights, None, queries, database)
                        .objective();
                    if score > best_score + 1e-9 {
                        (best, best_score) = (trial, score);
                    }
                }
                if regional {
                    self.set_region_weights(&ModeWeights::same(best.clone()));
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
        cut: 1.0,
    }
}

/// Weights the fit can change.
const KNOBS: usize = 23;

/// The knob of [`Weights::unmatched`], which tries its own values.
const UNMATCHED_KNOB: usize = 21;

/// The `knob`-th weight: object parts 0–5, partial-query parts 6–11, region parts 12–17,
/// region-set weight 18, area 19, layout 20, unmatched 21, cut regions 22.
fn knob_of(weights: &mut Weights, knob: usize) -> &mut f32 {
    match knob {
        0..6 => &mut weights.object[knob],
        6..12 => &mut weights.partial[knob - 6],
        12..18 => &mut weights.region[knob - 12],
        18 => &mut weights.region_set,
        19 => &mut weights.area,
        20 => &mut weights.layout,
        UNMATCHED_KNOB => &mut weights.unmatched,
        _ => &mut weights.cut,
    }
}

/// Whether changing the knob changes the region-set distances.
fn regional(knob: usize) -> bool {
    (12..18).contains(&knob) || knob >= 19
}

/// What [`cross_validate`] measured.
#[derive(Serialize)]
pub struct CrossValidation {
    /// Per fold, the weights fitted on the other four and the fold's scores with them.
    pub folds: Vec<(Vec<f32>, Row)>,
    /// The five folds' held-out scores, weighted by their query counts.
    pub held_out: Row,
    /// The default weights on the same held-out queries, pooled alike (the defaults were
    /// fitted on every model, so this flatters them: a fair bar for the fit to clear).
    pub defaults_held_out: Row,
    /// The fitted weights against the defaults, fragment by fragment over all the held-out
    /// fragments: source first.
    pub source_first_gain: PairedGain,
    /// The same for the class of the first other result.
    pub class_first_gain: PairedGain,
    /// The fit on every model, scored in sample.
    pub in_sample: Row,
    /// That fit's weights ([`weights_vector`]).
    pub in_sample_weights: Vec<f32>,
}

/// The weights the fit can change, in [`knob_of`]'s order: object parts 0–5, partial-query
/// parts 6–11, region parts 12–17, region-set weight 18, area 19, layout 20, unmatched 21,
/// cut regions 22.
#[must_use]
pub fn weights_vector(weights: &Weights) -> Vec<f32> {
    let mut w = weights.clone();
    (0..KNOBS).map(|k| *knob_of(&mut w, k)).collect()
}

/// One row per descriptor alone (fragments queried with it as a global descriptor), the
/// global ones together, the regions alone, and the default combination.
#[must_use]
pub fn descriptor_rows(collection: &Collection) -> Vec<(String, Row)> {
    let all: Vec<usize> = (0..collection.len()).collect();
    let all = all.as_slice();
    // Each row changes weights that the region sets do not read, in both modes' defaults alike,
    // so the collection's region sets (those of the defaults) stay right for every row.
    let defaults = ModeWeights::default();
    let vary = |change: &dyn Fn(&mut Weights)| {
        let mut weights = defaults.clone();
        change(&mut weights.object);
        change(&mut weights.regions);
        weights
    };
    let only = |parts: &[usize]| {
        vary(&|w: &mut Weights| {
            w.object = std::array::from_fn(|p| if parts.contains(&p) { 1.0 } else { 0.0 });
            w.region_set = 0.0;
        })
    };
    let configurations: Vec<(&str, ModeWeights, Option<Mode>)> = vec![
        ("cords", only(&[0, 1, 2]), Some(Mode::Object)),
        ("egi", only(&[3]), Some(Mode::Object)),
        ("shape index", only(&[4]), Some(Mode::Object)),
        ("d2", only(&[5]), Some(Mode::Object)),
        (
            "global (all four)",
            vary(&|w: &mut Weights| w.region_set = 0.0),
            Some(Mode::Object),
        ),
        (
            "regions",
            vary(&|w: &mut Weights| {
                w.object = [0.0; 6];
                w.partial = [0.0; 6];
            }),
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
/// `classes` is the number of classes.
pub fn cross_validate(collection: &mut Collection, classes: usize) -> CrossValidation {
    const FOLDS: usize = 5;
    let n = collection.classes.len();
    let all: Vec<usize> = (0..n).collect();
    let mut rank_in_class = vec![0usize; n];
    let mut seen = vec![0usize; classes];
    for (i, &class) in collection.classes.iter().enumerate() {
        rank_in_class[i] = seen[class as usize];
        seen[class as usize] += 1;
    }
    let defaults = ModeWeights::default();
    let (mut fitted_rows, mut default_rows, mut folds) = (Vec::new(), Vec::new(), Vec::new());
    let mut pairs: Vec<(Outcome, Outcome)> = Vec::new();
    for fold in 0..FOLDS {
        let (test, train): (Vec<usize>, Vec<usize>) =
            all.iter().partition(|&&i| rank_in_class[i] % FOLDS == fold);
        let weights = collection.fit(&train, &train);
        let fitted_weights = ModeWeights::same(weights.clone());
        collection.set_region_weights(&fitted_weights);
        let row = collection.score(&fitted_weights, None, &test, &all);
        let fitted = collection.outcomes(&fitted_weights, &test, &all);
        collection.set_region_weights(&defaults);
        default_rows.push((test.len(), collection.score(&defaults, None, &test, &all)));
        pairs.extend(
            collection
                .outcomes(&defaults, &test, &all)
                .into_iter()
                .zip(fitted),
        );
        fitted_rows.push((test.len(), row.clone()));
        folds.push((weights_vector(&weights), row));
    }
    let gain =
        |hit: fn(&Outcome) -> bool| PairedGain::of(pairs.iter().map(|(d, f)| (hit(d), hit(f))));
    let weights = collection.fit(&all, &all);
    let fitted_weights = ModeWeights::same(weights.clone());
    collection.set_region_weights(&fitted_weights);
    let in_sample = collection.score(&fitted_weights, None, &all, &all);
    collection.set_region_weights(&defaults);
    CrossValidation {
        folds,
        held_out: pooled(&fitted_rows, collection),
        defaults_held_out: pooled(&default_rows, collection),
        source_first_gain: gain(|o| o.source_first),
        class_first_gain: gain(|o| o.class_first),
        in_sample,
        in_sample_weights: weights_vector(&weights),
    }
}

/// The folds' held-out rows (each with its query count) as one: whole-object scores weighted
/// by the queries, each fragment set's shares by the fragments it scored.
fn pooled(rows: &[(usize, Row)], collection: &Collection) -> Row {
    let total: usize = rows.iter().map(|(k, _)| k).sum();
    let mean = |f: &dyn Fn(&Row) -> f64| {
        rows.iter().map(|(k, r)| *k as f64 * f(r)).sum::<f64>() / total.max(1) as f64
    };
    let sets: Vec<SetScores> = (0..collection.fragment_sets.len())
        .map(|k| {
            let scored = |r: &Row| r.sets[k].fragments as f64;
            let count: f64 = rows.iter().map(|(_, r)| scored(r)).sum();
            let pooled = |f: &dyn Fn(&SetScores) -> f64| {
                rows.iter()
                    .map(|(_, r)| scored(r) * f(&r.sets[k]))
                    .sum::<f64>()
                    / count.max(1.0)
            };
            SetScores {
                name: collection.fragment_sets[k].name.clone(),
                fragments: count as usize,
                source_first: pooled(&|s| s.source_first),
                class_first: pooled(&|s| s.class_first),
            }
        })
        .collect();
    Row {
        whole: Scores {
            nn: mean(&|r| r.whole.nn),
            ft: mean(&|r| r.whole.ft),
            st: mean(&|r| r.whole.st),
            e: mean(&|r| r.whole.e),
            dcg: mean(&|r| r.whole.dcg),
        },
        source_first: mean_over_sets(&sets, |s| s.source_first),
        class_first: mean_over_sets(&sets, |s| s.class_first),
        sets,
    }
}

#[cfg(test)]
mod tests;
