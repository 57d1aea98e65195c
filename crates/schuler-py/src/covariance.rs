//! Bindings of `schuler::estimation` (covariance part; in progress, issue 9).

use pyo3::prelude::*;

pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
