use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::convert::{rows_to_py, slice2};

/// Doubles an (n, 3) array (binding smoke test: row-major layout survives the round trip).
#[pyfunction]
fn _double_rows<'py>(py: Python<'py>, x: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = slice2("x", &x, 3)?;
    let out: Vec<f64> = py.detach(|| s.iter().map(|v| 2.0 * v).collect());
    rows_to_py(py, out, 3)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_double_rows, m)?)?;
    Ok(())
}
