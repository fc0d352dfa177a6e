//! The pipeline's stages as Python functions: `repair`, `curvature`, `segment` (with its
//! `Segmentation` result), `graph_watershed` on any graph, `describe` and `evaluate`. Each
//! builds its parameters from the stages' declarations, runs the pipeline without the GIL
//! and hands numpy arrays back.

use std::sync::Arc;
use std::time::Instant;

use morphoseg_artifact::{CurvatureArtifact, MeshArtifact};
use morphoseg_eval::{Evaluator, mean_metrics};
use morphoseg_mesh::graph::EdgeWeightedGraph;
use morphoseg_mesh::provenance::NO_FACE;
use morphoseg_mesh::tree::Segmentation as Labels;
use morphoseg_pipeline::graph_cut::{GRAPH_STAGES, graph_watershed as cut_graph};
use morphoseg_pipeline::{Error, PipelineParams, Segmented, StageId, describe_segmentation, stage};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{array_labels, array_rows, params_of, py_of_json, rows_ids, vector};
use crate::mesh::{Input, Mesh, optional_path, triangle_labels};
use crate::without_gil;

/// `Some(json)` of an optional keyword given by name in a signature.
fn named(
    key: &'static str,
    value: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<(&'static str, serde_json::Value)>> {
    Ok(match value {
        Some(v) if !v.is_none() => vec![(key, crate::convert::json_of(v)?)],
        _ => Vec::new(),
    })
}

/// Repairs a mesh (`method`: "auto", "local", "voxel" or "none"; the other keywords are the
/// repair's parameters, as `morphoseg repair` takes them). Returns the repaired mesh and, for
/// each of its faces, the input polygon it comes from (int64, -1 for a face that fills a
/// hole): the same as `morphoseg repair --face-map`.
#[pyfunction]
#[pyo3(signature = (mesh, method="auto", **params))]
pub fn repair<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, PyAny>,
    method: &str,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Mesh, Bound<'py, PyArray1<i64>>)> {
    let params = params_of(
        "repair",
        &StageId::Repair.with_ancestors(),
        params,
        &[("repair", method.into())],
    )?;
    let input = Input::of(mesh)?;
    let name = input.name().display().to_string();
    let working: MeshArtifact = without_gil(py, |warn| {
        let mut run = input.run(&params, None, warn)?;
        let load = run.output::<stage::Load>()?;
        let repair = run.output::<stage::Repair>()?;
        Ok(repair.working(&load).clone())
    })?;
    let face_map = (0..working.mesh.faces.len())
        .map(|f| match working.provenance.input_of(f) {
            NO_FACE => -1,
            p => i64::from(p),
        })
        .collect();
    Ok((
        Mesh::of_artifact(working, name),
        PyArray1::from_vec(py, face_map),
    ))
}

/// Principal curvatures and directions per vertex of the (repaired) mesh.
#[pyclass(frozen, module = "morphoseg")]
pub struct Curvature {
    /// Maximal principal curvature per vertex, (n,) float64.
    #[pyo3(get)]
    kmax: Py<PyAny>,
    /// Minimal principal curvature per vertex, (n,) float64.
    #[pyo3(get)]
    kmin: Py<PyAny>,
    /// Unit direction of kmax per vertex, (n, 3) float64 (zero where undefined).
    #[pyo3(get)]
    dir_max: Py<PyAny>,
    /// Unit direction of kmin per vertex, (n, 3) float64.
    #[pyo3(get)]
    dir_min: Py<PyAny>,
    /// Unit vertex normal the estimator used, (n, 3) float64.
    #[pyo3(get)]
    normals: Py<PyAny>,
    /// The estimator and its parameters, in words.
    #[pyo3(get)]
    method: String,
    /// The mesh whose vertices these are (the input when the repair changed nothing).
    #[pyo3(get)]
    mesh: Py<Mesh>,
}

#[pymethods]
impl Curvature {
    fn __repr__(&self) -> String {
        format!(
            "Curvature({} vertices, {})",
            self.mesh.get().inner.mesh.positions.len(),
            self.method
        )
    }
}

impl Curvature {
    /// The field of `mesh` (the working mesh), per vertex as `mesh` shows them.
    fn of(py: Python<'_>, curvature: &CurvatureArtifact, mesh: Mesh) -> PyResult<Self> {
        let field = mesh.inner.vertex_order.file_curvature(&curvature.field);
        Ok(Self {
            kmax: PyArray1::from_slice(py, &field.kmax).into_any().unbind(),
            kmin: PyArray1::from_slice(py, &field.kmin).into_any().unbind(),
            dir_max: array_rows(py, field.dir_max.clone())?.into_any().unbind(),
            dir_min: array_rows(py, field.dir_min.clone())?.into_any().unbind(),
            normals: array_rows(py, field.normals.clone())?.into_any().unbind(),
            method: curvature.method.clone(),
            mesh: Py::new(py, mesh)?,
        })
    }
}

/// Principal curvatures of a mesh (`method`: "rusinkiewicz" or "quadric"; the other
/// keywords are the repair's and the curvature's parameters). The field is of the repaired
/// mesh (`Curvature.mesh`), which is the input itself when it needed no repair.
#[pyfunction]
#[pyo3(signature = (mesh, method=None, **params))]
pub fn curvature(
    py: Python<'_>,
    mesh: &Bound<'_, PyAny>,
    method: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Curvature> {
    let params = params_of(
        "curvature",
        &StageId::Curvature.with_ancestors(),
        params,
        &named("method", method)?,
    )?;
    let input = Input::of(mesh)?;
    let name = input.name().display().to_string();
    let (field, working) = without_gil(py, |warn| {
        let mut run = input.run(&params, None, warn)?;
        let field = run.output::<stage::Curvature>()?;
        let load = run.output::<stage::Load>()?;
        let repair = run.output::<stage::Repair>()?;
        Ok((field, repair.working(&load).clone()))
    })?;
    Curvature::of(py, &field, Mesh::of_artifact(working, name))
}

/// A segmentation: labels per polygon of the input, the report, and the stages' outputs.
#[pyclass(frozen, module = "morphoseg")]
pub struct Segmentation {
    /// One label per polygon of the input (what `morphoseg segment --seg` writes), int64.
    #[pyo3(get)]
    labels: Py<PyAny>,
    /// One label per triangle of `mesh`, int64.
    #[pyo3(get)]
    triangle_labels: Py<PyAny>,
    /// Number of regions.
    #[pyo3(get)]
    regions: u32,
    /// The report (the schema of `morphoseg segment --report`), as a dict.
    #[pyo3(get)]
    report: Py<PyAny>,
    /// The input mesh.
    #[pyo3(get)]
    mesh: Py<Mesh>,
    /// The mesh the stages ran on (after the repair), with its map to the input's polygons.
    #[pyo3(get)]
    working_mesh: Py<Mesh>,
    /// One label per face of `working_mesh`, int64.
    #[pyo3(get)]
    working_labels: Py<PyAny>,
    /// The curvature field of `working_mesh` (`None` when the run read the cut from its cache
    /// and did not need it).
    #[pyo3(get)]
    curvature: Option<Py<Curvature>>,
    /// The dual graph the watershed cut: `(edges (E, 2) int64 face pairs, weights (E,)
    /// float64)` (`None` when the run did not need it).
    #[pyo3(get)]
    graph: Option<Py<PyAny>>,
}

#[pymethods]
impl Segmentation {
    fn __repr__(&self) -> String {
        format!("Segmentation({} regions)", self.regions)
    }
}

/// What `segment` computed without the GIL.
struct Segmented1 {
    labels: Vec<u32>,
    triangle_labels: Vec<u32>,
    working_labels: Vec<u32>,
    regions: u32,
    report: serde_json::Value,
    input: Arc<MeshArtifact>,
    working: MeshArtifact,
    curvature: Option<Arc<CurvatureArtifact>>,
    graph: Option<Arc<morphoseg_mesh::graph::DualGraph>>,
}

/// Segments a mesh (a `Mesh`, a path, or a `trimesh.Trimesh`) into regions with the whole
/// pipeline, as `morphoseg segment` does: the same parameters (keywords named as a pipeline
/// file's `[segment]` keys), the same labels. With `cache_dir` every stage's artifact is kept
/// there and reused when nothing it depends on changed.
#[pyfunction]
#[pyo3(signature = (mesh, *, regions=None, cache_dir=None, **params))]
pub fn segment(
    py: Python<'_>,
    mesh: &Bound<'_, PyAny>,
    regions: Option<&Bound<'_, PyAny>>,
    cache_dir: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<Segmentation> {
    let started = Instant::now();
    let params = params_of("segment", StageId::ALL, params, &named("regions", regions)?)?;
    let work = optional_path(cache_dir, "cache_dir")?;
    let input = Input::of(mesh)?;
    let name = input.name().display().to_string();
    let done = without_gil(py, |warn| {
        let mut run = input.run(&params, work.as_deref(), warn)?;
        let result = Segmented::of(&mut run)?;
        let hierarchy = run.output::<stage::Hierarchy>()?;
        for note in &run.notes {
            warn(note);
        }
        let mut report = result.report("segment", &run, Some(&hierarchy));
        report.finish(started);
        let report = serde_json::to_value(&report).map_err(|e| Error::input(e.to_string()))?;
        Ok(Segmented1 {
            labels: result.per_input_face(),
            triangle_labels: result.per_input_triangle(),
            working_labels: result.segmentation.segmentation.labels.clone(),
            regions: result.regions(),
            report,
            input: Arc::clone(&result.input),
            working: result.working().clone(),
            curvature: run.peek::<stage::Curvature>(),
            graph: run.peek::<stage::Graph>(),
        })
    })?;
    let working = Py::new(py, Mesh::of_artifact(done.working, name.clone()))?;
    let curvature = done
        .curvature
        .map(|c| {
            let mesh = Mesh {
                inner: Arc::clone(&working.get().inner),
                name: name.clone(),
            };
            Py::new(py, Curvature::of(py, &c, mesh)?)
        })
        .transpose()?;
    let graph = done
        .graph
        .map(|g| -> PyResult<Py<PyAny>> {
            let edges: Vec<[i64; 2]> = g.graph.edges.iter().map(|e| e.map(i64::from)).collect();
            let edges =
                numpy::ndarray::Array2::from_shape_vec((edges.len(), 2), edges.into_flattened())
                    .map_err(|e| PyValueError::new_err(e.to_string()))?;
            let edges = PyArray2::from_owned_array(py, edges);
            let weights = PyArray1::from_slice(py, &g.graph.weights);
            Ok((edges, weights).into_pyobject(py)?.into_any().unbind())
        })
        .transpose()?;
    Ok(Segmentation {
        labels: array_labels(py, &done.labels).into_any().unbind(),
        triangle_labels: array_labels(py, &done.triangle_labels).into_any().unbind(),
        regions: done.regions,
        report: py_of_json(py, &done.report)?.unbind(),
        mesh: Py::new(
            py,
            Mesh {
                inner: done.input,
                name,
            },
        )?,
        working_mesh: working,
        working_labels: array_labels(py, &done.working_labels).into_any().unbind(),
        curvature,
        graph,
    })
}

/// The watershed cut of any edge-weighted graph: `edges` (E, 2) vertex ids, `weights` (E,)
/// finite; `vertices` defaults to the largest id + 1. Without `regions` or `threshold` every
/// minimum of the map is a region (Higra's `labelisation_watershed`); with them the component
/// tree keeps the most significant minima by `attribute` ("area", "volume", "height"; vertex
/// area 1) and the cut has that many regions. Returns one label per vertex, int64, numbered
/// by first vertex.
#[pyfunction]
#[pyo3(signature = (edges, weights, *, vertices=None, **params))]
pub fn graph_watershed<'py>(
    py: Python<'py>,
    edges: &Bound<'py, PyAny>,
    weights: &Bound<'py, PyAny>,
    vertices: Option<u32>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let params = params_of("graph_watershed", GRAPH_STAGES, params, &[])?;
    let bound = vertices.map_or(u32::MAX as usize, |v| v as usize);
    let edges = rows_ids::<2>("edges", edges, bound)?;
    let weights = vector::<f64>("weights", weights, "float64")?;
    if let Some(i) = weights.iter().position(|w| !w.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "weights: edge {i} has a weight that is not finite ({})",
            weights[i]
        )));
    }
    let vertex_count = vertices.unwrap_or_else(|| {
        edges
            .iter()
            .flatten()
            .max()
            .map_or(0, |&m| m.saturating_add(1))
    });
    let labels = without_gil(py, |_| {
        let graph = EdgeWeightedGraph::from_edges(vertex_count, edges, weights)
            .map_err(|e| Error::parameters(format!("graph: {e}")))?;
        Ok(cut_graph(&graph, &params, false, "graph")?.labels)
    })?;
    Ok(array_labels(py, &labels))
}

/// Shape descriptors of a mesh segmented by `labels` (one per polygon, or per triangle), as
/// the index stores them: the whole object's histograms and each region's, in their own
/// frames, with area shares and adjacency. The mesh is described as it is (no repair: the
/// labels are of its faces); the keywords are the curvature's and the descriptors' parameters.
#[pyfunction]
#[pyo3(signature = (mesh, labels, **params))]
pub fn describe<'py>(
    py: Python<'py>,
    mesh: &Bound<'py, PyAny>,
    labels: &Bound<'py, PyAny>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    // No repair: the labels are of the given faces.
    let params = params_of(
        "describe",
        &[StageId::Curvature, StageId::Describe],
        params,
        &[("repair", "none".into())],
    )?;
    let labels = vector::<i64>("labels", labels, "int64")?;
    let input = Input::of(mesh)?;
    let descriptors = without_gil(py, |warn| {
        let mut run = input.run(&params, None, warn)?;
        let load = run.output::<stage::Load>()?;
        let curvature = run.output::<stage::Curvature>()?;
        let labels = triangle_labels(&load, &labels)?;
        let region_count = labels.iter().max().map_or(0, |&m| m + 1);
        describe_segmentation(
            input.name(),
            &load.mesh,
            &curvature.field,
            &Labels {
                labels,
                region_count,
            },
            &params.describe,
        )
    })?;
    let out = PyDict::new(py);
    out.set_item("object", PyArray1::from_slice(py, &descriptors.object))?;
    out.set_item("area", descriptors.area)?;
    out.set_item("boundary_fraction", descriptors.boundary_fraction)?;
    let regions = PyList::empty(py);
    for region in &descriptors.regions {
        let r = PyDict::new(py);
        r.set_item("label", region.label)?;
        r.set_item("area_fraction", region.area_fraction)?;
        r.set_item("boundary_edges", region.boundary_edges)?;
        r.set_item("shape", PyArray1::from_slice(py, &region.shape))?;
        regions.append(r)?;
    }
    out.set_item("regions", regions)?;
    let adjacency: Vec<[i64; 2]> = descriptors
        .adjacency
        .iter()
        .map(|p| {
            [
                i64::from(descriptors.regions[p[0] as usize].label),
                i64::from(descriptors.regions[p[1] as usize].label),
            ]
        })
        .collect();
    out.set_item("adjacency", PyList::new(py, adjacency)?)?;
    Ok(out.into_any())
}

/// The Princeton benchmark's metrics of `labels` (one per polygon of `mesh`) against one or
/// more human segmentations (`human_labels`: one array, or a list of arrays), as `morphoseg
/// eval --json` reports them: each truth's metrics and their mean. All are errors (0 =
/// identical).
#[pyfunction]
pub fn evaluate<'py>(
    py: Python<'py>,
    labels: &Bound<'py, PyAny>,
    human_labels: &Bound<'py, PyAny>,
    mesh: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let ours = vector::<i64>("labels", labels, "int64")?;
    let many = (human_labels.is_instance_of::<PyList>()
        || human_labels.is_instance_of::<pyo3::types::PyTuple>())
        && human_labels
            .get_item(0)
            .is_ok_and(|first| first.hasattr("__len__").unwrap_or(false));
    let truths: Vec<Vec<i64>> = if many {
        human_labels
            .try_iter()?
            .enumerate()
            .map(|(i, t)| vector::<i64>(&format!("human_labels[{i}]"), &t?, "int64"))
            .collect::<PyResult<_>>()?
    } else {
        vec![vector::<i64>("human_labels", human_labels, "int64")?]
    };
    let input = Input::of(mesh)?;
    let report = without_gil(py, |warn| {
        let mesh = input.mesh(warn)?;
        let per_triangle = |what: &str, labels: &[i64]| {
            if labels.len() != mesh.provenance.input_faces as usize {
                return Err(Error::parameters(format!(
                    "{what}: {} labels for a mesh of {} polygons",
                    labels.len(),
                    mesh.provenance.input_faces
                )));
            }
            triangle_labels(&mesh, labels).map_err(|e| e.context(what))
        };
        let ours = per_triangle("labels", &ours)?;
        let evaluator = Evaluator::new(&mesh.mesh)
            .map_err(|e| Error::input(format!("{}: {e}", input.name().display())))?;
        let mut all = Vec::new();
        let mut segments = 0;
        let mut per_truth = Vec::new();
        for (i, truth) in truths.iter().enumerate() {
            let truth = per_triangle(&format!("human_labels[{i}]"), truth)?;
            let c = evaluator
                .compare(&ours, &truth)
                .map_err(|e| Error::input(format!("human_labels[{i}]: {e}")))?;
            segments = c.segments;
            all.push(c.metrics);
            per_truth.push(serde_json::json!({
                "segments": c.reference_segments,
                "metrics": c.metrics,
            }));
        }
        Ok(serde_json::json!({
            "segments": segments,
            "truths": per_truth,
            "mean": mean_metrics(&all),
        }))
    })?;
    py_of_json(py, &report)
}

/// The pipeline's parameters with their defaults, as one flat dict (the keys every function
/// takes as keywords; the same as a pipeline file's `[segment]` table).
#[pyfunction]
pub fn defaults(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    py_of_json(py, &PipelineParams::default().to_json())
}
