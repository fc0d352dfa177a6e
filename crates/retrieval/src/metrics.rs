//! The Princeton Shape Benchmark's retrieval metrics, as its `psbTable` program defines them.
//!
//! For a query of class C (|C| counting the query), the other models are ranked by ascending
//! distance, ties by model index; the query itself is left out. With K = |C| − 1 relevant
//! models and G_i = 1 when the i-th result is relevant:
//!
//! - nearest neighbour NN = G_1;
//! - first tier FT = (G_1 + … + G_K) / K; second tier ST = (G_1 + … + G_2K) / K (2K at most
//!   N − 1; divided by K, so a perfect ranking scores 1);
//! - E-measure over the first 32 results: 2 / (1/P + 1/R) with P = hits/32, R = hits/K (0 when
//!   no hit);
//! - DCG = (G_1 + Σ_{r ≥ 2} G_r / log2 r) / (1 + Σ_{r=2..K} 1 / log2 r).
//!
//! Classes of at most two models pose no query (their models still rank as distractors).
//! Micro averages are over queries, macro averages over the classes' means.

/// Results counted by the E-measure.
pub const E_MEASURE_CUTOFF: usize = 32;
/// Classes of at most this many models pose no query.
pub const SMALLEST_QUERY_CLASS: usize = 2;

/// The five scores of one query, or their mean.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Scores {
    /// Nearest neighbour.
    pub nn: f64,
    /// First tier.
    pub ft: f64,
    /// Second tier.
    pub st: f64,
    /// E-measure.
    pub e: f64,
    /// Discounted cumulative gain, normalised.
    pub dcg: f64,
}

impl Scores {
    /// Scores of a ranking given as "is the r-th result relevant", with `relevant` relevant
    /// models in all.
    #[must_use]
    pub fn of_ranking(hits: &[bool], relevant: usize) -> Self {
        if relevant == 0 {
            return Self::default();
        }
        let k = relevant as f64;
        let count = |n: usize| hits.iter().take(n).filter(|h| **h).count() as f64;
        let st_cut = (2 * relevant).min(hits.len());
        let e_hits = count(E_MEASURE_CUTOFF);
        let (p, r) = (e_hits / E_MEASURE_CUTOFF as f64, e_hits / k);
        let gain = |rank: usize| {
            if rank == 1 {
                1.0
            } else {
                1.0 / (rank as f64).log2()
            }
        };
        let dcg: f64 = hits
            .iter()
            .enumerate()
            .filter(|(_, h)| **h)
            .map(|(i, _)| gain(i + 1))
            .sum();
        let ideal: f64 = (1..=relevant).map(gain).sum();
        Self {
            nn: count(1),
            ft: count(relevant) / k,
            st: count(st_cut) / k,
            e: if e_hits > 0.0 {
                2.0 / (1.0 / p + 1.0 / r)
            } else {
                0.0
            },
            dcg: dcg / ideal,
        }
    }

    fn mean(all: &[Self]) -> Self {
        let n = all.len().max(1) as f64;
        let sum = |f: fn(&Self) -> f64| all.iter().map(f).sum::<f64>() / n;
        Self {
            nn: sum(|s| s.nn),
            ft: sum(|s| s.ft),
            st: sum(|s| s.st),
            e: sum(|s| s.e),
            dcg: sum(|s| s.dcg),
        }
    }
}

/// Scores of a whole evaluation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Evaluation {
    /// Per query model (`None` for models of classes too small to pose queries).
    pub per_query: Vec<Option<Scores>>,
    /// Mean over queries.
    pub micro: Scores,
    /// Mean over classes of their means.
    pub macro_average: Scores,
    /// Per class (in class-number order) its mean, for classes that pose queries.
    pub per_class: Vec<(u32, Scores)>,
}

/// Leave-one-out evaluation of an `n × n` row-major distance matrix (row = query) whose
/// models have classes `classes`.
///
/// # Panics
///
/// When `distances` is not `n × n` for `n` classes.
#[must_use]
pub fn evaluate(distances: &[f32], classes: &[u32]) -> Evaluation {
    let all: Vec<usize> = (0..classes.len()).collect();
    evaluate_subset(distances, classes, &all, &all)
}

/// [`evaluate`] with only the models `queries` posing queries, each against the models
/// `database` (a query in the database is left out of its own ranking); `per_query` has an
/// entry for every model, `None` for those that posed none.
///
/// # Panics
///
/// When `distances` is not `n × n` for `n` classes.
#[must_use]
pub fn evaluate_subset(
    distances: &[f32],
    classes: &[u32],
    queries: &[usize],
    database: &[usize],
) -> Evaluation {
    let n = classes.len();
    assert_eq!(
        distances.len(),
        n * n,
        "a square matrix of the models' distances"
    );
    let class_size = |c: u32| database.iter().filter(|&&m| classes[m] == c).count();
    let mut per_query: Vec<Option<Scores>> = vec![None; n];
    for &q in queries {
        let size = class_size(classes[q]) + usize::from(!database.contains(&q));
        if size <= SMALLEST_QUERY_CLASS {
            continue;
        }
        let row = &distances[q * n..(q + 1) * n];
        let mut order: Vec<usize> = database.iter().copied().filter(|&m| m != q).collect();
        order.sort_by(|&a, &b| row[a].total_cmp(&row[b]).then(a.cmp(&b)));
        let hits: Vec<bool> = order.iter().map(|&m| classes[m] == classes[q]).collect();
        per_query[q] = Some(Scores::of_ranking(&hits, size - 1));
    }
    let scored: Vec<Scores> = per_query.iter().flatten().copied().collect();
    let mut class_ids: Vec<u32> = classes.to_vec();
    class_ids.sort_unstable();
    class_ids.dedup();
    let per_class: Vec<(u32, Scores)> = class_ids
        .into_iter()
        .filter_map(|c| {
            let of_class: Vec<Scores> = (0..n)
                .filter(|&m| classes[m] == c)
                .filter_map(|m| per_query[m])
                .collect();
            (!of_class.is_empty()).then(|| (c, Scores::mean(&of_class)))
        })
        .collect();
    let class_means: Vec<Scores> = per_class.iter().map(|(_, s)| *s).collect();
    Evaluation {
        micro: Scores::mean(&scored),
        macro_average: Scores::mean(&class_means),
        per_class,
        per_query,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_checked_ranking() {
        // K = 2 relevant; results: relevant, irrelevant, relevant, irrelevant.
        let s = Scores::of_ranking(&[true, false, true, false], 2);
        assert_eq!(s.nn, 1.0);
        assert_eq!(s.ft, 0.5);
        assert_eq!(s.st, 1.0);
        // P = 2/32, R = 1: E = 2 / (16 + 1).
        assert!((s.e - 2.0 / 17.0).abs() < 1e-12);
        // DCG = (1 + 1/log2 3) / (1 + 1/log2 2).
        assert!((s.dcg - f64::midpoint(1.0, 1.0 / 3f64.log2())).abs() < 1e-12);
        let perfect = Scores::of_ranking(&[true, true, false], 2);
        assert_eq!((perfect.ft, perfect.st, perfect.dcg), (1.0, 1.0, 1.0));
    }

    #[test]
    fn a_six_model_matrix_with_ties_broken_by_index() {
        // Classes 0,0,0,1,1,2: class 2 has one model and class 1 two: neither poses a query.
        let classes = [0, 0, 0, 1, 1, 2];
        let n = classes.len();
        let mut d = vec![1.0f32; n * n];
        // Model 0 is near model 3 (wrong class) first, then ties everywhere.
        d[3] = 0.1;
        // Model 1: near 0 and 2.
        d[n] = 0.1;
        d[n + 2] = 0.2;
        // Model 2: all tied: ranking by index 0, 1, 3, 4, 5 → perfect.
        let eval = evaluate(&d, &classes);
        assert!(eval.per_query[3].is_none() && eval.per_query[5].is_none());
        let q0 = eval.per_query[0].unwrap();
        // Ranking 3, 1, 2, 4, 5.
        assert_eq!((q0.nn, q0.ft, q0.st), (0.0, 0.5, 1.0));
        let q1 = eval.per_query[1].unwrap();
        assert_eq!((q1.nn, q1.ft, q1.dcg), (1.0, 1.0, 1.0));
        let q2 = eval.per_query[2].unwrap();
        assert_eq!(q2.dcg, 1.0);
        assert!((eval.micro.nn - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(eval.per_class.len(), 1);
        assert_eq!(eval.per_class[0].1, eval.micro);
    }

    #[test]
    fn random_rankings_score_about_k_over_n_minus_one_in_the_first_tier() {
        // 10 classes of 10, distances from a fixed pseudo-random sequence.
        let classes: Vec<u32> = (0..100).map(|m| m / 10).collect();
        let mut state = 12345u64;
        let d: Vec<f32> = (0..100 * 100)
            .map(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1);
                (state >> 40) as f32
            })
            .collect();
        let ft = evaluate(&d, &classes).micro.ft;
        assert!((ft - 9.0 / 99.0).abs() < 0.04, "{ft}");
    }
}
