//! Bindings of the core's gravity functions: WGS84 normal gravity (exact), J2 gravitation and
//! gravity, centrifugal acceleration. Each reads flat float64 arrays, calls one batched core
//! function without the GIL and returns a NumPy array.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use schuler::earth::gravitation::{centrifugal_acceleration_batch, J2Gravity};
use schuler::earth::normal_gravity::NormalGravity;

use crate::convert::{rows_to_py, slice1, slice2, to_py_err, vec_to_py};

/// WGS84 normal gravity in NED (n, 3), m/s², down positive, gravitation + centrifugal, at
/// geodetic `lat` (n,) rad and ellipsoidal height `alt` (n,) m.
#[pyfunction]
fn normal_gravity_n<'py>(
    py: Python<'py>,
    lat: PyReadonlyArray1<'py, f64>,
    alt: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (lat, alt) = (slice1("lat", &lat)?, slice1("alt", &alt)?);
    let mut out = vec![0.0; 3 * lat.len()];
    py.detach(|| NormalGravity::wgs84().gravity_n_batch(lat, alt, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// Somigliana normal gravity magnitude on the WGS84 ellipsoid (n,), m/s², at `lat` (n,) rad.
#[pyfunction]
fn normal_gravity_surface<'py>(py: Python<'py>, lat: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let lat = slice1("lat", &lat)?;
    let mut out = vec![0.0; lat.len()];
    py.detach(|| NormalGravity::wgs84().surface_gravity_batch(lat, &mut out)).map_err(to_py_err)?;
    Ok(vec_to_py(py, out))
}

/// Exact WGS84 normal gravitation (no centrifugal) in ECEF (n, 3), m/s², at `r_e` (n, 3) m.
#[pyfunction]
fn normal_gravitation_e<'py>(py: Python<'py>, r_e: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let r = slice2("r_e", &r_e, 3)?;
    let mut out = vec![0.0; r.len()];
    py.detach(|| NormalGravity::wgs84().gravitation_e_batch(r, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// WGS84 J2 gravitation (no centrifugal) in ECEF (n, 3), m/s², at `r_e` (n, 3) m.
#[pyfunction]
fn j2_gravitation_e<'py>(py: Python<'py>, r_e: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let r = slice2("r_e", &r_e, 3)?;
    let mut out = vec![0.0; r.len()];
    py.detach(|| J2Gravity::WGS84.gravitation_e_batch(r, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// WGS84 J2 gravity (gravitation + centrifugal) in ECEF (n, 3), m/s², at `r_e` (n, 3) m.
#[pyfunction]
fn j2_gravity_e<'py>(py: Python<'py>, r_e: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let r = slice2("r_e", &r_e, 3)?;
    let mut out = vec![0.0; r.len()];
    py.detach(|| J2Gravity::WGS84.gravity_e_batch(r, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// Centrifugal acceleration −ω×(ω×r) (n, 3), m/s², for `omega` (n, 3) rad/s and `r` (n, 3) m.
#[pyfunction]
fn centrifugal_acceleration<'py>(
    py: Python<'py>,
    omega: PyReadonlyArray2<'py, f64>,
    r: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (w, p) = (slice2("omega", &omega, 3)?, slice2("r", &r, 3)?);
    let mut out = vec![0.0; w.len()];
    py.detach(|| centrifugal_acceleration_batch(w, p, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// Derived constants of the WGS84 normal field: gamma_e, gamma_p (m/s²), k, m, j2, j4, j6
/// (dimensionless), u0 (m²/s²).
#[pyfunction]
fn normal_gravity_constants(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let ng = NormalGravity::wgs84();
    let d = PyDict::new(py);
    for (k, v) in [
        ("gamma_e", ng.gamma_e()),
        ("gamma_p", ng.gamma_p()),
        ("k", ng.k()),
        ("m", ng.m()),
        ("j2", ng.j2()),
        ("j4", ng.j2n(2)),
        ("j6", ng.j2n(3)),
        ("u0", ng.u0()),
    ] {
        d.set_item(k, v)?;
    }
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(normal_gravity_n, m)?)?;
    m.add_function(wrap_pyfunction!(normal_gravity_surface, m)?)?;
    m.add_function(wrap_pyfunction!(normal_gravitation_e, m)?)?;
    m.add_function(wrap_pyfunction!(j2_gravitation_e, m)?)?;
    m.add_function(wrap_pyfunction!(j2_gravity_e, m)?)?;
    m.add_function(wrap_pyfunction!(centrifugal_acceleration, m)?)?;
    m.add_function(wrap_pyfunction!(normal_gravity_constants, m)?)?;
    Ok(())
}
