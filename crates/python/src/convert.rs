//! Conversions at the boundary: numpy arrays to the pipeline's flat arrays and back, Python
//! values to JSON and back, and keyword arguments to [`PipelineParams`] by the stages' own
//! declarations.

use morphoseg_pipeline::{PipelineParams, StageId};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// `what` as rows of three `f64`: a float64 array is read in place, float32 converted in the
/// same pass, anything else through `numpy.asarray(…, dtype=float64)`. Every value must be
/// finite.
pub fn rows_f64(what: &str, object: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 3]>> {
    let rows = if let Ok(array) = object.extract::<PyReadonlyArray2<'_, f64>>() {
        rows_of(what, &array, |x| x)?
    } else if let Ok(array) = object.extract::<PyReadonlyArray2<'_, f32>>() {
        rows_of(what, &array, f64::from)?
    } else {
        let numpy = object.py().import("numpy")?;
        let converted = numpy
            .call_method1("asarray", (object, numpy.getattr("float64")?))
            .map_err(|e| PyTypeError::new_err(format!("{what}: not an array of numbers ({e})")))?;
        let array = converted
            .extract::<PyReadonlyArray2<'_, f64>>()
            .map_err(|_| shape_error(what, &converted))?;
        rows_of(what, &array, |x| x)?
    };
    if let Some((row, value)) = rows
        .iter()
        .enumerate()
        .find_map(|(i, r)| r.iter().find(|x| !x.is_finite()).map(|x| (i, *x)))
    {
        return Err(PyValueError::new_err(format!(
            "{what}: row {row} has a coordinate that is not finite ({value})"
        )));
    }
    Ok(rows)
}

/// `what` as rows of `N` vertex ids below `vertices`: int32, int64, uint32 and uint64 arrays
/// are read in place; other integer arrays through `numpy.asarray`; floats are refused.
pub fn rows_ids<const N: usize>(
    what: &str,
    object: &Bound<'_, PyAny>,
    vertices: usize,
) -> PyResult<Vec<[u32; N]>> {
    let check = |row: usize, value: i128| -> PyResult<u32> {
        if value < 0 || value >= vertices as i128 {
            Err(PyValueError::new_err(format!(
                "{what}: row {row} refers to vertex {value}, but there are {vertices} vertices"
            )))
        } else {
            Ok(value as u32)
        }
    };
    macro_rules! try_type {
        ($t:ty) => {
            if let Ok(array) = object.extract::<PyReadonlyArray2<'_, $t>>() {
                return read_ids(what, &array, |row, x| check(row, i128::from(x)));
            }
        };
    }
    try_type!(i64);
    try_type!(i32);
    try_type!(u32);
    try_type!(u64);
    let numpy = object.py().import("numpy")?;
    let converted = numpy
        .call_method1("asarray", (object,))
        .map_err(|e| PyTypeError::new_err(format!("{what}: not an array ({e})")))?;
    let kind: String = converted.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "i" && kind != "u" {
        return Err(PyTypeError::new_err(format!(
            "{what}: vertex ids must be integers (got dtype {})",
            converted.getattr("dtype")?.str()?
        )));
    }
    let converted = converted.call_method1("astype", (numpy.getattr("int64")?,))?;
    let array = converted
        .extract::<PyReadonlyArray2<'_, i64>>()
        .map_err(|_| shape_error(what, &converted))?;
    read_ids(what, &array, |row, x| check(row, i128::from(x)))
}

fn shape_error(what: &str, array: &Bound<'_, PyAny>) -> PyErr {
    let shape = array
        .getattr("shape")
        .and_then(|s| s.str().map(|s| s.to_string()))
        .unwrap_or_default();
    PyValueError::new_err(format!("{what}: expected a 2-D array, got shape {shape}"))
}

fn rows_of<T: numpy::Element + Copy>(
    what: &str,
    array: &PyReadonlyArray2<'_, T>,
    to_f64: impl Fn(T) -> f64,
) -> PyResult<Vec<[f64; 3]>> {
    let shape = array.shape();
    if shape[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape (n, 3), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    let view = array.as_array();
    Ok(view
        .rows()
        .into_iter()
        .map(|r| [to_f64(r[0]), to_f64(r[1]), to_f64(r[2])])
        .collect())
}

fn read_ids<T: numpy::Element + Copy, const N: usize>(
    what: &str,
    array: &PyReadonlyArray2<'_, T>,
    id: impl Fn(usize, T) -> PyResult<u32>,
) -> PyResult<Vec<[u32; N]>> {
    let shape = array.shape();
    if shape[1] != N {
        return Err(PyValueError::new_err(format!(
            "{what}: expected shape (n, {N}), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    array
        .as_array()
        .rows()
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            let mut row = [0u32; N];
            for (slot, &x) in row.iter_mut().zip(r.iter()) {
                *slot = id(i, x)?;
            }
            Ok(row)
        })
        .collect()
}

/// A 1-D array of anything numpy converts to `T` (a copy only where the dtype or layout
/// differs).
pub fn vector<T: numpy::Element + Copy>(
    what: &str,
    object: &Bound<'_, PyAny>,
    dtype: &str,
) -> PyResult<Vec<T>> {
    let numpy = object.py().import("numpy")?;
    let converted = numpy
        .call_method1("ascontiguousarray", (object, numpy.getattr(dtype)?))
        .map_err(|e| PyTypeError::new_err(format!("{what}: not an array of {dtype} ({e})")))?;
    let array = converted
        .cast::<PyArray1<T>>()
        .map_err(|_| PyValueError::new_err(format!("{what}: expected a 1-D array")))?;
    let read = array.readonly();
    read.as_slice()
        .map(<[T]>::to_vec)
        .map_err(|e| PyRuntimeError::new_err(format!("{what}: {e}")))
}

/// Rows of three as an `(n, 3)` array (the rows' memory becomes the array's: no copy).
pub fn array_rows<T: numpy::Element>(
    py: Python<'_>,
    rows: Vec<[T; 3]>,
) -> PyResult<Bound<'_, PyArray2<T>>> {
    let n = rows.len();
    let flat = rows.into_flattened();
    let array =
        Array2::from_shape_vec((n, 3), flat).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(PyArray2::from_owned_array(py, array))
}

/// Labels as an int64 array.
pub fn array_labels<'py>(py: Python<'py>, labels: &[u32]) -> Bound<'py, PyArray1<i64>> {
    PyArray1::from_vec(py, labels.iter().map(|&l| i64::from(l)).collect())
}

/// A Python value as JSON (what keyword arguments and dictionaries hold).
pub fn json_of(object: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if object.is_none() {
        Ok(Value::Null)
    } else if let Ok(b) = object.cast::<PyBool>() {
        Ok(Value::Bool(b.is_true()))
    } else if object.is_instance_of::<PyInt>() {
        let i: i64 = object.extract()?;
        Ok(Value::from(i))
    } else if object.is_instance_of::<PyFloat>() {
        let x: f64 = object.extract()?;
        serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| PyValueError::new_err(format!("{x} is not a finite number")))
    } else if let Ok(s) = object.cast::<PyString>() {
        Ok(Value::String(s.extract::<String>()?))
    } else if object.is_instance_of::<PyList>() || object.is_instance_of::<PyTuple>() {
        object
            .try_iter()?
            .map(|item| json_of(&item?))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Array)
    } else if let Ok(d) = object.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            map.insert(k.str()?.to_string(), json_of(&v)?);
        }
        Ok(Value::Object(map))
    } else if let Ok(x) = object.call_method0("item") {
        // A numpy scalar (np.int64(4), np.float32(0.5)).
        json_of(&x)
    } else {
        Err(PyTypeError::new_err(format!(
            "cannot use a {} here",
            object.get_type().name()?
        )))
    }
}

/// JSON as plain Python values (dict, list, str, int, float, bool, None).
pub fn py_of_json<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(py_of_json(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, py_of_json(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// Any serializable report as a Python dict.
pub fn py_of<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py_of_json(py, &json)
}

/// The parameters of `function`, which runs `stages`: its keyword arguments (the pipeline's
/// keys; `None` means the default), then `defaults` for the keys not given. A key of no stage
/// `function` runs is a `TypeError`; a value outside its rule a `ValueError` with the CLI's
/// message.
pub fn params_of(
    function: &str,
    stages: &[StageId],
    kwargs: Option<&Bound<'_, PyDict>>,
    defaults: &[(&str, serde_json::Value)],
) -> PyResult<PipelineParams> {
    let mut object = serde_json::Map::new();
    if let Some(kwargs) = kwargs {
        for (key, value) in kwargs.iter() {
            let key: String = key.extract()?;
            let runs = PipelineParams::stage_of_key(&key).is_some_and(|s| stages.contains(&s));
            if !runs {
                let keys: Vec<&str> = stages
                    .iter()
                    .flat_map(|s| s.param_keys().iter().copied())
                    .collect();
                return Err(PyTypeError::new_err(format!(
                    "{function}() got an unexpected keyword argument '{key}' (its parameters: {})",
                    keys.join(", ")
                )));
            }
            if !value.is_none() {
                let value = json_of(&value).map_err(|e| {
                    PyErr::from_type(
                        e.get_type(value.py()),
                        format!("{key}: {}", e.value(value.py())),
                    )
                })?;
                object.insert(key, value);
            }
        }
    }
    for (key, value) in defaults {
        object
            .entry((*key).to_owned())
            .or_insert_with(|| value.clone());
    }
    PipelineParams::from_json(&object).map_err(|e| PyValueError::new_err(e.message))
}
