//! The metric definitions (see the crate documentation and `guides/segmentation-benchmark.md`).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use morphoseg_mesh::Mesh;
use morphoseg_mesh::graph::sortable_bits;
use morphoseg_mesh::mesh::{norm, sub};
use morphoseg_mesh::topology::EdgeTable;
use morphoseg_mesh::union_find::UnionFind;
use rustc_hash::FxHashMap;
use serde::Serialize;

/// Why two segmentations cannot be compared.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// A segmentation does not have one label per face.
    #[error("{what} has {found} labels for {faces} faces")]
    LabelCount {
        /// Which segmentation.
        what: String,
        /// Mesh faces.
        faces: usize,
        /// Labels given.
        found: usize,
    },
    /// Nothing to compare against.
    #[error("no reference segmentation")]
    NoTruth,
    /// The mesh has no faces or no area.
    #[error("the mesh has no area")]
    EmptyMesh,
}

/// The metrics of one comparison, or a mean over several.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// Cut Discrepancy (`None` when a side has no cut, or no comparison had one).
    pub cut_discrepancy: Option<f64>,
    /// Hamming distance (Rm + Rf) / 2.
    pub hamming: f64,
    /// Missing rate (over-segmentation drives it up).
    pub hamming_rm: f64,
    /// False-alarm rate (under-segmentation drives it up).
    pub hamming_rf: f64,
    /// 1 − Rand Index.
    pub rand_index: f64,
    /// Global Consistency Error, area version.
    pub gce: f64,
    /// Local Consistency Error, area version.
    pub lce: f64,
}

/// A comparison's metrics and the number of segments of each side (after splitting).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The metrics.
    pub metrics: Metrics,
    /// Segments of the evaluated segmentation.
    pub segments: u32,
    /// Segments of the reference.
    pub reference_segments: u32,
}

/// Splits every label into its face-connected components (faces sharing an edge) and numbers
/// the pieces by first face: the benchmark's `segPreprocess`.
#[must_use]
pub fn split_into_components(table: &EdgeTable, labels: &[u32]) -> (Vec<u32>, u32) {
    let mut sets = UnionFind::new(labels.len());
    for e in 0..table.len() {
        let sides = table.sides(e);
        if sides.len() == 2 {
            let (f, g) = (sides[0] / 3, sides[1] / 3);
            if labels[f as usize] == labels[g as usize] {
                sets.union(f, g);
            }
        }
    }
    let mut id_of_root = vec![u32::MAX; labels.len()];
    let mut next = 0u32;
    let split = (0..labels.len() as u32)
        .map(|f| {
            let root = sets.find(f) as usize;
            if id_of_root[root] == u32::MAX {
                id_of_root[root] = next;
                next += 1;
            }
            id_of_root[root]
        })
        .collect();
    (split, next)
}

/// What comparisons need of a mesh (edge table, face areas, vertex graph, average radius),
/// computed once and shared by every comparison on that mesh.
pub struct Evaluator {
    table: EdgeTable,
    areas: Vec<f64>,
    total_area: f64,
    /// Vertex adjacency with Euclidean edge lengths, CSR.
    offsets: Vec<u32>,
    neighbours: Vec<(u32, f64)>,
    average_radius: f64,
}

impl Evaluator {
    /// Prepares comparisons on `mesh`.
    pub fn new(mesh: &Mesh) -> Result<Self, EvalError> {
        let table = EdgeTable::new(mesh);
        let areas: Vec<f64> = (0..mesh.faces.len()).map(|f| mesh.face_area(f)).collect();
        let total_area: f64 = areas.iter().sum();
        if mesh.faces.is_empty() || total_area <= 0.0 {
            return Err(EvalError::EmptyMesh);
        }
        let v = mesh.positions.len();
        let mut offsets = vec![0u32; v + 1];
        for &[a, b] in &table.edges {
            offsets[a as usize + 1] += 1;
            offsets[b as usize + 1] += 1;
        }
        for i in 0..v {
            offsets[i + 1] += offsets[i];
        }
        let mut cursor = offsets.clone();
        let mut neighbours = vec![(0u32, 0.0); 2 * table.edges.len()];
        for &[a, b] in &table.edges {
            let length = norm(sub(mesh.positions[a as usize], mesh.positions[b as usize]));
            neighbours[cursor[a as usize] as usize] = (b, length);
            cursor[a as usize] += 1;
            neighbours[cursor[b as usize] as usize] = (a, length);
            cursor[b as usize] += 1;
        }
        // R3Mesh::AverageRadius: area-weighted mean distance of face centroids to the
        // area-weighted centroid.
        let centroid_of = |f: usize| -> [f64; 3] {
            let t = mesh.triangle(f);
            std::array::from_fn(|i| (t[0][i] + t[1][i] + t[2][i]) / 3.0)
        };
        let mut centre = [0.0; 3];
        for (f, &a) in areas.iter().enumerate() {
            let c = centroid_of(f);
            for i in 0..3 {
                centre[i] += a * c[i];
            }
        }
        let centre = centre.map(|c| c / total_area);
        let average_radius = areas
            .iter()
            .enumerate()
            .map(|(f, &a)| a * norm(sub(centroid_of(f), centre)))
            .sum::<f64>()
            / total_area;
        Ok(Self {
            table,
            areas,
            total_area,
            offsets,
            neighbours,
            average_radius,
        })
    }

    /// Endpoints of the edges with two faces of different labels.
    fn cut_vertices(&self, labels: &[u32]) -> Vec<bool> {
        let mut cut = vec![false; self.offsets.len() - 1];
        for e in 0..self.table.len() {
            let sides = self.table.sides(e);
            if sides.len() == 2
                && labels[(sides[0] / 3) as usize] != labels[(sides[1] / 3) as usize]
            {
                let [a, b] = self.table.edges[e];
                cut[a as usize] = true;
                cut[b as usize] = true;
            }
        }
        cut
    }

    /// Shortest path along mesh edges from every vertex to the nearest source.
    fn distances_from(&self, sources: &[bool]) -> Vec<f64> {
        let mut distance = vec![f64::INFINITY; sources.len()];
        let mut queue = BinaryHeap::new();
        for (v, &s) in sources.iter().enumerate() {
            if s {
                distance[v] = 0.0;
                queue.push(Reverse((sortable_bits(0.0), v as u32)));
            }
        }
        while let Some(Reverse((key, v))) = queue.pop() {
            let d = distance[v as usize];
            if sortable_bits(d) != key {
                continue;
            }
            let range = self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize;
            for &(w, length) in &self.neighbours[range] {
                let candidate = d + length;
                if candidate < distance[w as usize] {
                    distance[w as usize] = candidate;
                    queue.push(Reverse((sortable_bits(candidate), w)));
                }
            }
        }
        distance
    }
}

/// Compares an evaluated segmentation `ours` with a reference `truth` (labels per face).
pub fn compare(mesh: &Mesh, ours: &[u32], truth: &[u32]) -> Result<Comparison, EvalError> {
    Evaluator::new(mesh)?.compare(ours, truth)
}

fn check_len(what: &str, labels: &[u32], faces: usize) -> Result<(), EvalError> {
    if labels.len() == faces {
        Ok(())
    } else {
        Err(EvalError::LabelCount {
            what: what.to_owned(),
            faces,
            found: labels.len(),
        })
    }
}

fn compare_with(data: &Evaluator, ours: &[u32], truth: &[u32]) -> Result<Comparison, EvalError> {
    let n = data.areas.len();
    check_len("the evaluated segmentation", ours, n)?;
    check_len("the reference segmentation", truth, n)?;
    let (s1, k1) = split_into_components(&data.table, ours);
    let (s2, k2) = split_into_components(&data.table, truth);

    // Contingency table: face counts and areas per (i, j), and the marginals.
    let mut joint: FxHashMap<(u32, u32), (f64, f64)> = FxHashMap::default();
    let (mut count1, mut count2) = (vec![0.0; k1 as usize], vec![0.0; k2 as usize]);
    let (mut area1, mut area2) = (vec![0.0; k1 as usize], vec![0.0; k2 as usize]);
    for f in 0..n {
        let (i, j, a) = (s1[f], s2[f], data.areas[f]);
        let cell = joint.entry((i, j)).or_insert((0.0, 0.0));
        cell.0 += 1.0;
        cell.1 += a;
        count1[i as usize] += 1.0;
        count2[j as usize] += 1.0;
        area1[i as usize] += a;
        area2[j as usize] += a;
    }
    let nf = n as f64;
    let pairs = |x: f64| x * (x - 1.0) / 2.0;

    // Rand Index error: fraction of face pairs on which the two disagree.
    let together1: f64 = count1.iter().map(|&c| pairs(c)).sum();
    let together2: f64 = count2.iter().map(|&c| pairs(c)).sum();
    let together_both: f64 = joint.values().map(|&(c, _)| pairs(c)).sum();
    let rand_index = if n > 1 {
        (together1 + together2 - 2.0 * together_both) / pairs(nf)
    } else {
        0.0
    };

    // Hamming: for each segment of one side, the area outside its best match on the other.
    let (mut best_for_2, mut best_for_1) = (vec![0.0f64; k2 as usize], vec![0.0f64; k1 as usize]);
    for (&(i, j), &(_, a)) in &joint {
        best_for_2[j as usize] = best_for_2[j as usize].max(a);
        best_for_1[i as usize] = best_for_1[i as usize].max(a);
    }
    let total = data.total_area;
    // Clamped: the difference of two equal sums can round to −1e-16.
    let hamming_rm = ((total - best_for_2.iter().sum::<f64>()) / total).max(0.0);
    let hamming_rf = ((total - best_for_1.iter().sum::<f64>()) / total).max(0.0);

    // Consistency errors (area ratios, face-count weights); 0 for 1 or N segments.
    let degenerate = |k: u32| k == 1 || k as usize == n;
    let (gce, lce) = if degenerate(k1) || degenerate(k2) {
        (0.0, 0.0)
    } else {
        let (mut e12, mut e21, mut local) = (0.0, 0.0, 0.0);
        for (&(i, j), &(c, a)) in &joint {
            let r12 = 1.0 - a / area1[i as usize];
            let r21 = 1.0 - a / area2[j as usize];
            e12 += c * r12;
            e21 += c * r21;
            local += c * r12.min(r21);
        }
        (e12.min(e21) / nf, local / nf)
    };

    // Cut Discrepancy: the distances of each side's cut vertices to the other cut, summed over
    // both sides and divided by the mean cut size (|C1| + |C2|) / 2 — twice the pooled mean.
    // This is the convention of the subset's reference values (`reference_metrics.json`, all
    // 38 models, human pairs and Every, agree to 1e-12 with it and are exactly twice the
    // pooled mean); the guide's reading of `segEval` gives the pooled mean.
    let cut1 = data.cut_vertices(&s1);
    let cut2 = data.cut_vertices(&s2);
    let cut_discrepancy = if cut1.iter().any(|&c| c) && cut2.iter().any(|&c| c) {
        let d1 = data.distances_from(&cut1);
        let d2 = data.distances_from(&cut2);
        let (mut sum, mut count) = (0.0, 0usize);
        for v in 0..cut1.len() {
            // Vertices the other cut cannot reach (another component) are left out.
            if cut2[v] && d1[v].is_finite() {
                sum += d1[v];
                count += 1;
            }
            if cut1[v] && d2[v].is_finite() {
                sum += d2[v];
                count += 1;
            }
        }
        (count > 0 && data.average_radius > 0.0)
            .then(|| sum / (0.5 * count as f64) / data.average_radius)
    } else {
        None
    };
    Ok(Comparison {
        metrics: Metrics {
            cut_discrepancy,
            hamming: 0.5 * (hamming_rm + hamming_rf),
            hamming_rm,
            hamming_rf,
            rand_index,
            gce,
            lce,
        },
        segments: k1,
        reference_segments: k2,
    })
}

/// The benchmark's per-model score: `ours` against each truth, averaged (Cut Discrepancy over
/// the comparisons where it is defined).
pub fn evaluate(mesh: &Mesh, ours: &[u32], truths: &[Vec<u32>]) -> Result<Metrics, EvalError> {
    Evaluator::new(mesh)?.evaluate(ours, truths)
}

impl Evaluator {
    /// [`compare`] on the prepared mesh.
    pub fn compare(&self, ours: &[u32], truth: &[u32]) -> Result<Comparison, EvalError> {
        compare_with(self, ours, truth)
    }

    /// [`evaluate`] on the prepared mesh.
    pub fn evaluate(&self, ours: &[u32], truths: &[Vec<u32>]) -> Result<Metrics, EvalError> {
        if truths.is_empty() {
            return Err(EvalError::NoTruth);
        }
        let comparisons = truths
            .iter()
            .map(|truth| compare_with(self, ours, truth).map(|c| c.metrics))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(mean_metrics(&comparisons))
    }
}

/// Plain mean of several metric sets; Cut Discrepancy over those that have one.
#[must_use]
pub fn mean_metrics(all: &[Metrics]) -> Metrics {
    let n = all.len().max(1) as f64;
    let mean = |f: fn(&Metrics) -> f64| all.iter().map(f).sum::<f64>() / n;
    let defined: Vec<f64> = all.iter().filter_map(|m| m.cut_discrepancy).collect();
    Metrics {
        cut_discrepancy: (!defined.is_empty())
            .then(|| defined.iter().sum::<f64>() / defined.len() as f64),
        hamming: mean(|m| m.hamming),
        hamming_rm: mean(|m| m.hamming_rm),
        hamming_rf: mean(|m| m.hamming_rf),
        rand_index: mean(|m| m.rand_index),
        gce: mean(|m| m.gce),
        lce: mean(|m| m.lce),
    }
}
