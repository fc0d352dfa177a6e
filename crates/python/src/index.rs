//! Retrieval from Python: `Index.build`, `Index.open` and `Index.query`, over the pipeline's
//! index files (the same files `morphoseg index` and `query` read and write).

use std::path::PathBuf;
use std::sync::Mutex;

use morphoseg_descriptors::{OBJECT_LAYOUT, REGION_LAYOUT};
use morphoseg_pipeline::index::{
    DEFAULT_VIEWS, IndexReader, RETRIEVAL_DEFAULTS, describe_all, describe_run, write_index_file,
};
use morphoseg_pipeline::{Error, PipelineParams, StageId};
use morphoseg_retrieval::{IndexBuilder, Mode, Query};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{params_of, py_of_json};
use crate::mesh::{Input, optional_path, required_path};
use crate::without_gil;

/// A retrieval index file: many meshes' descriptors, queried by mesh.
#[pyclass(frozen, module = "morphoseg")]
pub struct Index {
    reader: Mutex<IndexReader>,
    params: PipelineParams,
    path: PathBuf,
}

fn paths_of(objects: &Bound<'_, PyAny>) -> PyResult<Vec<PathBuf>> {
    objects
        .try_iter()?
        .enumerate()
        .map(|(i, o)| required_path(&o?, &format!("paths[{i}]")))
        .collect()
}

impl Index {
    fn open_path(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let (reader, params) = without_gil(py, |_| {
            let reader = IndexReader::open(&path)?;
            let params = reader.params()?;
            Ok((reader, params))
        })?;
        Ok(Self {
            reader: Mutex::new(reader),
            params,
            path,
        })
    }

    fn reader(&self) -> PyResult<std::sync::MutexGuard<'_, IndexReader>> {
        self.reader
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the index was poisoned by an earlier failure"))
    }
}

#[pymethods]
impl Index {
    /// Opens an index file (made by `Index.build` or `morphoseg index build`).
    #[staticmethod]
    fn open(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::open_path(py, required_path(path, "path")?)
    }

    /// Segments and describes every mesh of `paths` (in parallel; cached in `cache_dir` when
    /// given) and writes the index to `path`, as `morphoseg index build` does (the keywords
    /// are the pipeline's parameters; `sharp` and `part_merge` default to 0 here too), each
    /// mesh with its partial scans from `views` directions (`None`: `index build`'s default,
    /// 12; at most 64; 0 for none), as `index build --views`. A mesh that fails raises, naming it, and nothing is
    /// written.
    #[staticmethod]
    #[pyo3(signature = (paths, path, *, cache_dir=None, views=None, **params))]
    fn build(
        py: Python<'_>,
        paths: &Bound<'_, PyAny>,
        path: &Bound<'_, PyAny>,
        cache_dir: Option<&Bound<'_, PyAny>>,
        views: Option<u16>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let views = views.unwrap_or(DEFAULT_VIEWS);
        if usize::from(views) > morphoseg_retrieval::encode::MAX_VIEWS {
            return Err(PyValueError::new_err(format!(
                "views: {views} is more than {}",
                morphoseg_retrieval::encode::MAX_VIEWS
            )));
        }
        let pinned = RETRIEVAL_DEFAULTS
            .iter()
            .map(|&(key, value)| Ok((key, serde_json::from_str(value)?)))
            .collect::<Result<Vec<_>, serde_json::Error>>()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let params = params_of("Index.build", StageId::ALL, params, &pinned)?;
        let meshes = paths_of(paths)?;
        let path = required_path(path, "path")?;
        let work = optional_path(cache_dir, "cache_dir")?;
        if meshes.is_empty() {
            return Err(PyValueError::new_err("paths: no mesh given"));
        }
        without_gil(py, |warn| {
            let described = describe_all(&meshes, &params, views, work.as_deref(), warn, &|| ());
            let mut builder =
                IndexBuilder::new(params.to_toml(), OBJECT_LAYOUT, REGION_LAYOUT, views);
            for (mesh, result) in meshes.iter().zip(described) {
                result?.add_to(&mut builder, &mesh.display().to_string())?;
            }
            let inputs: Vec<&std::path::Path> = meshes.iter().map(PathBuf::as_path).collect();
            write_index_file(&path, &inputs, builder)?;
            Ok(())
        })?;
        Self::open_path(py, path)
    }

    /// The `k` indexed objects nearest to `mesh` (a `Mesh`, a path or a `trimesh.Trimesh`),
    /// best first: a list of `(rank, path, distance)`. `mode`: "auto" (regions for an open
    /// query or with `regions`, else object), "object" or "regions"; `regions` restricts the
    /// query to some of its region labels. The query is segmented and described with the
    /// index's own parameters.
    #[pyo3(signature = (mesh, k=10, mode="auto", regions=None, cache_dir=None))]
    fn query(
        &self,
        py: Python<'_>,
        mesh: &Bound<'_, PyAny>,
        k: usize,
        mode: &str,
        regions: Option<&Bound<'_, PyAny>>,
        cache_dir: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Vec<(usize, String, f32)>> {
        let mode = Mode::from_name(mode).ok_or_else(|| {
            PyValueError::new_err(format!(
                "mode: {mode:?} is not one of \"auto\", \"object\", \"regions\""
            ))
        })?;
        if k == 0 {
            return Err(PyValueError::new_err("k: must be at least 1"));
        }
        let work = optional_path(cache_dir, "cache_dir")?;
        let regions: Option<Vec<u32>> = regions.map(PyAnyMethods::extract).transpose()?;
        let input = Input::of(mesh)?;
        let found = without_gil(py, |warn| {
            let (descriptors, _) =
                describe_run(&mut input.run(&self.params, work.as_deref(), warn)?)?;
            let query = Query {
                descriptors: &descriptors,
                regions: regions.as_deref(),
                mode,
            };
            let mut reader = self
                .reader
                .lock()
                .map_err(|_| Error::input("the index was poisoned by an earlier failure"))?;
            Ok(reader.query(&query, k, input.name())?.1)
        })?;
        Ok(found
            .into_iter()
            .enumerate()
            .map(|(i, (path, distance))| (i + 1, path, distance))
            .collect())
    }

    /// The indexed meshes' paths, in index order.
    #[getter]
    fn paths(&self) -> PyResult<Vec<String>> {
        Ok(self
            .reader()?
            .catalog
            .entries
            .iter()
            .map(|e| e.path.clone())
            .collect())
    }

    /// The pipeline parameters its meshes were processed with (a flat dict).
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py_of_json(py, &self.params.to_json())
    }

    /// The index file.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    fn __len__(&self) -> PyResult<usize> {
        Ok(self.reader()?.catalog.entries.len())
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "Index('{}', {} objects)",
            self.path.display(),
            self.__len__()?
        ))
    }
}
