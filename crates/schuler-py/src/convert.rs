//! Shared binding helpers: map core errors to Python exceptions and move row-major NumPy data
//! in and out. NumPy arrays arrive C-contiguous (the Python layer guarantees it), so a
//! `(n, 3)` array is read as a flat slice of `3n` values, row after row.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use schuler::Error;

/// The one mapping from core errors to Python: input errors are `ValueError`s; domain
/// failures are `RuntimeError`s the Python layer re-raises as `SchulerError` subclasses.
pub fn to_py_err(e: Error) -> PyErr {
    match e {
        Error::Shape { .. } | Error::NonFinite { .. } | Error::OutOfRange { .. } => {
            PyValueError::new_err(e.to_string())
        }
        Error::NoConvergence { .. } => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Borrows a C-contiguous float64 array as a flat slice, naming `arg` if it is not contiguous.
pub fn slice1<'a>(arg: &str, a: &'a PyReadonlyArray1<'_, f64>) -> PyResult<&'a [f64]> {
    c_slice(arg, a.as_slice().ok().filter(|_| a.is_c_contiguous()))
}

/// Borrows a C-contiguous `(n, width)` float64 array as a flat row-major slice.
pub fn slice2<'a>(arg: &str, a: &'a PyReadonlyArray2<'_, f64>, width: usize) -> PyResult<&'a [f64]> {
    let shape = a.shape();
    if shape[1] != width {
        return Err(PyValueError::new_err(format!(
            "`{arg}` must have shape (n, {width}), got ({}, {})",
            shape[0], shape[1]
        )));
    }
    // `as_slice` also accepts Fortran-ordered data, which would be read column by column.
    c_slice(arg, a.as_slice().ok().filter(|_| a.is_c_contiguous()))
}

fn c_slice<'a>(arg: &str, s: Option<&'a [f64]>) -> PyResult<&'a [f64]> {
    s.ok_or_else(|| PyValueError::new_err(format!("`{arg}` must be a C-contiguous float64 array")))
}

/// Returns a flat row-major buffer as an `(n, width)` NumPy array without copying twice.
pub fn rows_to_py<'py>(py: Python<'py>, data: Vec<f64>, width: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = data.len() / width;
    PyArray1::from_vec(py, data).reshape([n, width])
}

/// Returns a flat buffer as a 1-D NumPy array.
pub fn vec_to_py<'py>(py: Python<'py>, data: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, data)
}
