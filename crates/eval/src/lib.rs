//! Segmentation quality against human segmentations: the metrics of the Princeton 3D Mesh
//! Segmentation Benchmark (Chen, Golovinskiy, Funkhouser 2009), as its evaluation code
//! (`segEval`, `EvaluationMethods.h`) computes them, which is how its published numbers were
//! made:
//!
//! - both segmentations are first split into face-connected components, renumbered by first
//!   face;
//! - Rand Index error over face pairs (no areas; exact pair count C(N, 2));
//! - Hamming distance with missing rate Rm and false-alarm rate Rf, area-weighted;
//! - Global and Local Consistency Error, area ratios weighted by face count, 0 when either side
//!   has 1 or N segments;
//! - Cut Discrepancy: the graph-geodesic distances from each cut vertex to the other cut, summed
//!   over both cuts and divided by their mean size and by the mesh's average radius; undefined
//!   when a side has no cut.
//!
//! Every value is an error: 0 is identical, lower is better. [`evaluate`] averages over several
//! truths as the benchmark does. A pure function of a mesh and labels: no IO, no other stage.

mod metrics;

pub use metrics::{
    Comparison, EvalError, Evaluator, Metrics, compare, evaluate, mean_metrics,
    split_into_components,
};
