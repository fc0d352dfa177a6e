//! The `morphoseg` Python package's native module (`morphoseg._native`): numpy arrays in and
//! out of the pipeline library, nothing else. Every stage is the pipeline's (no second
//! implementation here); this crate converts arrays and keyword arguments, releases the GIL
//! around every computation, turns the pipeline's errors into Python exceptions and keeps
//! panics on this side. It depends on the pipeline and the libraries below it, never on the CLI.

mod convert;
mod index;
mod mesh;
mod stages;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;

use morphoseg_pipeline::{Error, ErrorKind};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// The Python exception of a pipeline error: its one-line message, raised as the kind says.
fn py_error(error: Error) -> PyErr {
    match error.kind {
        ErrorKind::Io => PyOSError::new_err(error.message),
        ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(error.message),
        ErrorKind::Parameters | ErrorKind::Input | ErrorKind::Stage => {
            PyValueError::new_err(error.message)
        }
    }
}

/// Asks Python whether Ctrl-C was pressed (signals are seen on the main thread only), between
/// two stages of a run.
fn interrupted() -> morphoseg_pipeline::Result<()> {
    #[allow(clippy::redundant_closure_for_method_calls)]
    // the method's lifetime is not general enough
    Python::attach(|py| py.check_signals())
        .map_err(|_| Error::new(ErrorKind::Interrupted, "interrupted"))
}

/// Runs `work` without the GIL (other Python threads go on meanwhile), with a place for its
/// warnings, which are then issued as Python `RuntimeWarning`s. A panic becomes a
/// `RuntimeError`: it never unwinds into the interpreter.
fn without_gil<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&(dyn Fn(&str) + Sync)) -> morphoseg_pipeline::Result<T> + Send,
) -> PyResult<T> {
    let warnings = Mutex::new(Vec::<String>::new());
    let result = py.detach(|| {
        let warn = |message: &str| {
            if let Ok(mut w) = warnings.lock() {
                w.push(message.to_owned());
            }
        };
        catch_unwind(AssertUnwindSafe(|| work(&warn)))
    });
    let warnings = warnings.into_inner().unwrap_or_default();
    if !warnings.is_empty() {
        let warn = py.import("warnings")?.getattr("warn")?;
        let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        for message in warnings {
            warn.call1((message, &category))?;
        }
    }
    match result {
        Ok(result) => result.map_err(py_error),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| panic.downcast_ref::<&str>().copied())
                .unwrap_or("a panic");
            Err(PyRuntimeError::new_err(format!(
                "morphoseg internal error ({what}); please report it"
            )))
        }
    }
}

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<mesh::Mesh>()?;
    m.add_class::<stages::Curvature>()?;
    m.add_class::<stages::Segmentation>()?;
    m.add_class::<index::Index>()?;
    m.add_function(wrap_pyfunction!(mesh::load, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::save, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::info, m)?)?;
    m.add_function(wrap_pyfunction!(stages::repair, m)?)?;
    m.add_function(wrap_pyfunction!(stages::curvature, m)?)?;
    m.add_function(wrap_pyfunction!(stages::segment, m)?)?;
    m.add_function(wrap_pyfunction!(stages::graph_watershed, m)?)?;
    m.add_function(wrap_pyfunction!(stages::describe, m)?)?;
    m.add_function(wrap_pyfunction!(stages::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(stages::defaults, m)?)?;
    Ok(())
}
