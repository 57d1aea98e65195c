//! Bindings of `schuler::estimation` (estimation part; in progress, issue 9).

use pyo3::prelude::*;

pub fn register(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
