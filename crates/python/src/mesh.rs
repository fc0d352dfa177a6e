//! Meshes in Python: the `Mesh` class over the pipeline's mesh artifact (triangles with the
//! map back to the file's polygons), `load`, `save`, `info`, and what a function accepts as
//! a mesh (a `Mesh`, a path, or anything with `.vertices` and `.faces`, like a
//! `trimesh.Trimesh`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use morphoseg_artifact::MeshArtifact;
use morphoseg_io::{FaceLabels, WriteOptions};
use morphoseg_mesh::provenance::{FaceProvenance, NO_FACE, VertexOrder};
use morphoseg_pipeline::info::{MeshInfo, load_mesh};
use morphoseg_pipeline::{Error, PipelineParams, Run, Warn};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

use crate::convert::{array_rows, py_of, rows_f64, rows_ids, vector};
use crate::without_gil;

/// A triangle mesh: `vertices` (n, 3) float64 and `faces` (m, 3) int64, with the polygon of
/// the file each triangle comes from. Made from arrays (copied once into the mesh) or by
/// `load`; immutable.
#[pyclass(frozen, module = "morphoseg")]
pub struct Mesh {
    pub inner: Arc<MeshArtifact>,
    /// The file it was loaded from, or `"mesh"`: for messages.
    pub name: String,
}

#[pymethods]
impl Mesh {
    /// A mesh of `vertices` (n, 3) float64 or float32 and triangles `faces` (m, 3) of int32,
    /// int64, uint32 or uint64 vertex ids; each triangle is its own polygon.
    #[new]
    fn new(vertices: &Bound<'_, PyAny>, faces: &Bound<'_, PyAny>) -> PyResult<Self> {
        let positions = rows_f64("vertices", vertices)?;
        let faces = rows_ids::<3>("faces", faces, positions.len())?;
        Ok(Self::of_arrays(positions, faces))
    }

    /// The vertex positions, (n, 3) float64, in the file's order (a new array each time).
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let positions = &self.inner.mesh.positions;
        let positions = self.inner.vertex_order.per_file_vertex(positions);
        array_rows(py, positions.into_owned())
    }

    /// The triangles, (m, 3) int64 vertex ids (a new array each time).
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let rows = self
            .inner
            .vertex_order
            .file_faces(&self.inner.mesh.faces)
            .iter()
            .map(|f| f.map(i64::from))
            .collect();
        array_rows(py, rows)
    }

    /// Number of polygons of the file (of triangles for a mesh made from arrays): what
    /// `segment`'s labels and `.seg` files count.
    #[getter]
    fn polygons(&self) -> usize {
        self.inner.provenance.input_faces as usize
    }

    /// The polygon each triangle comes from, (m,) int64 (-1 for a triangle of no polygon,
    /// such as one that fills a hole).
    #[getter]
    fn polygon_of_face<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let provenance = &self.inner.provenance;
        PyArray1::from_vec(
            py,
            (0..self.inner.mesh.faces.len())
                .map(|f| match provenance.input_of(f) {
                    NO_FACE => -1,
                    p => i64::from(p),
                })
                .collect(),
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Mesh({} vertices, {} faces, {} polygons)",
            self.inner.mesh.positions.len(),
            self.inner.mesh.faces.len(),
            self.inner.provenance.input_faces
        )
    }
}

impl Mesh {
    pub fn of_arrays(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Self {
        let provenance = FaceProvenance::identity(faces.len());
        Self {
            inner: Arc::new(MeshArtifact {
                mesh: morphoseg_mesh::Mesh { positions, faces },
                provenance,
                welded_vertices: 0,
                vertex_order: VertexOrder::default(),
            }),
            name: "mesh".into(),
        }
    }

    pub fn of_artifact(inner: MeshArtifact, name: String) -> Self {
        Self {
            inner: Arc::new(inner),
            name,
        }
    }
}

/// What a function was given as its mesh.
pub enum Input {
    /// A file (a mesh or an artifact), read by the pipeline as the CLI reads it.
    File(PathBuf),
    /// A mesh in memory.
    Mesh(Arc<MeshArtifact>, PathBuf),
}

impl Input {
    /// A `Mesh`, a path (`str` or `os.PathLike`), or an object with `.vertices` and `.faces`.
    pub fn of(object: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(mesh) = object.cast::<Mesh>() {
            let mesh = mesh.get();
            return Ok(Self::Mesh(
                Arc::clone(&mesh.inner),
                PathBuf::from(&mesh.name),
            ));
        }
        if let Some(path) = path_of(object)? {
            return Ok(Self::File(path));
        }
        if object.hasattr("vertices")? && object.hasattr("faces")? {
            let mesh = Mesh::new(&object.getattr("vertices")?, &object.getattr("faces")?)?;
            return Ok(Self::Mesh(mesh.inner, PathBuf::from("mesh")));
        }
        Err(PyTypeError::new_err(format!(
            "expected a morphoseg.Mesh, a path or an object with .vertices and .faces, got {}",
            object.get_type().name()?
        )))
    }

    /// The name in messages.
    pub fn name(&self) -> &Path {
        match self {
            Self::File(path) | Self::Mesh(_, path) => path,
        }
    }

    /// A run of this input.
    pub fn run<'a>(
        &'a self,
        params: &'a PipelineParams,
        work: Option<&Path>,
        warn: Warn<'a>,
    ) -> morphoseg_pipeline::Result<Run<'a>> {
        let mut run = match self {
            Self::File(path) => Run::open(path, params, work, warn)?,
            Self::Mesh(mesh, name) => Run::of_mesh(name, Arc::clone(mesh), params, work, warn)?,
        };
        run.set_interrupt(&crate::interrupted);
        Ok(run)
    }

    /// The mesh itself (read when a file).
    pub fn mesh(&self, warn: Warn<'_>) -> morphoseg_pipeline::Result<Arc<MeshArtifact>> {
        match self {
            Self::Mesh(mesh, _) => Ok(Arc::clone(mesh)),
            Self::File(path) => Ok(Arc::new(load_mesh(path, warn)?.mesh)),
        }
    }
}

/// `object` as a path, when it is a `str` or an `os.PathLike`.
pub fn path_of(object: &Bound<'_, PyAny>) -> PyResult<Option<PathBuf>> {
    if object.is_instance_of::<pyo3::types::PyString>() || object.hasattr("__fspath__")? {
        let fspath = object.py().import("os")?.getattr("fspath")?;
        let text: PathBuf = fspath.call1((object,))?.extract()?;
        return Ok(Some(text));
    }
    Ok(None)
}

/// `what` as a path, which it must be.
pub fn required_path(object: &Bound<'_, PyAny>, what: &str) -> PyResult<PathBuf> {
    path_of(object)?.ok_or_else(|| {
        PyTypeError::new_err(format!("{what}: expected a path (str or os.PathLike)"))
    })
}

/// An optional path argument (`None` or absent: no path).
pub fn optional_path(object: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<PathBuf>> {
    object
        .filter(|o| !o.is_none())
        .map(|o| required_path(o, what))
        .transpose()
}

/// Reads a mesh file (OBJ, PLY, OFF, STL, optionally gzip-compressed) or a mesh artifact,
/// keeping the order of its vertices and polygons.
#[pyfunction]
pub fn load(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<Mesh> {
    let path = required_path(path, "path")?;
    let name = path.display().to_string();
    let loaded = without_gil(py, |warn| load_mesh(&path, warn))?;
    Ok(Mesh::of_artifact(loaded.mesh, name))
}

/// Writes `mesh` to `path` (.ply, .obj, .off, .stl by its extension). With `labels` (one per
/// polygon, or one per triangle), faces are coloured by label as `segment` colours them:
/// face colours and a `label` property in PLY, a group and material per label in OBJ.
#[pyfunction]
#[pyo3(signature = (mesh, path, labels=None))]
pub fn save(
    py: Python<'_>,
    mesh: &Bound<'_, PyAny>,
    path: &Bound<'_, PyAny>,
    labels: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let path = required_path(path, "path")?;
    let input = Input::of(mesh)?;
    let labels = labels
        .map(|l| vector::<i64>("labels", l, "int64"))
        .transpose()?;
    without_gil(py, |warn| {
        let mesh = input.mesh(warn)?;
        let per_triangle = labels
            .map(|labels| triangle_labels(&mesh, &labels))
            .transpose()?;
        let face_labels = per_triangle.as_deref().map(|labels| FaceLabels {
            labels,
            colour: &morphoseg_render::palette::label_colour,
        });
        let options = WriteOptions {
            face_labels,
            ascii: false,
            vertex_colours: false,
            polygon_of_face: None,
        };
        morphoseg_io::write_mesh(&path, &mesh.in_file_order(), &options)?;
        Ok(())
    })
}

/// One label per triangle of `mesh` from one per polygon or one per triangle.
pub fn triangle_labels(
    mesh: &MeshArtifact,
    labels: &[i64],
) -> morphoseg_pipeline::Result<Vec<u32>> {
    let (polygons, triangles) = (mesh.provenance.input_faces as usize, mesh.mesh.faces.len());
    if let Some((i, l)) = labels
        .iter()
        .enumerate()
        .find(|(_, l)| !(0..i64::from(u32::MAX)).contains(*l))
    {
        return Err(Error::parameters(format!(
            "labels: label {i} is {l}, not in 0..{}",
            u32::MAX
        )));
    }
    let labels: Vec<u32> = labels.iter().map(|&l| l as u32).collect();
    if labels.len() == polygons {
        Ok(mesh.provenance.per_working_face(&labels, u32::MAX))
    } else if labels.len() == triangles {
        Ok(labels)
    } else {
        Err(Error::parameters(format!(
            "labels: {} labels for a mesh of {polygons} polygons and {triangles} triangles",
            labels.len()
        )))
    }
}

/// Counts, defects and shape of a mesh (the keys of `morphoseg info --json`).
#[pyfunction]
pub fn info<'py>(py: Python<'py>, mesh: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let input = Input::of(mesh)?;
    let report = without_gil(py, |warn| match &input {
        Input::File(path) => {
            let loaded = load_mesh(path, warn)?;
            Ok(MeshInfo::of(
                path.display().to_string(),
                &loaded.mesh,
                loaded.source,
                None,
            ))
        }
        Input::Mesh(mesh, name) => Ok(MeshInfo::of(name.display().to_string(), mesh, None, None)),
    })?;
    py_of(py, &report)
}
