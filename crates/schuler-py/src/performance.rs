//! Bindings of the core's INS performance metrics (`schuler::performance`): CEP, CEP over
//! Monte Carlo runs, horizontal errors, CEP rate and Table 3.2 grades. SI units; the GIL is
//! released around each core call.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use schuler::earth::Ellipsoid;
use schuler::performance::{self as perf, RateFit};

use crate::convert::{rows_to_py, slice1, slice2, to_py_err, vec_to_py};

/// Sample-median CEP (m) of the radii (n,) m.
#[pyfunction]
fn performance_cep(py: Python<'_>, radii: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
    let r = slice1("radii", &radii)?;
    py.detach(|| perf::cep(r)).map_err(to_py_err)
}

/// CEP(t) (n_times,) m: the median over runs of radii (n_runs, n_times) m.
#[pyfunction]
fn performance_cep_over_time<'py>(
    py: Python<'py>,
    radii: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let shape = radii.shape();
    let (n_runs, n_times) = (shape[0], shape[1]);
    let r = slice2("radii", &radii, n_times)?;
    let mut out = vec![0.0; n_times];
    py.detach(|| perf::cep_over_time(r, n_runs, &mut out))
        .map_err(to_py_err)?;
    Ok(vec_to_py(py, out))
}

/// Gaussian-approximation CEP of errors (n, 2) [north, east] m: (sigma_major, sigma_minor, cep), m.
#[pyfunction]
fn performance_cep_gaussian(
    py: Python<'_>,
    errors_ne: PyReadonlyArray2<'_, f64>,
) -> PyResult<(f64, f64, f64)> {
    let e = slice2("errors_ne", &errors_ne, 2)?;
    let g = py.detach(|| perf::cep_gaussian(e)).map_err(to_py_err)?;
    Ok((g.sigma_major, g.sigma_minor, g.cep))
}

/// CEP (m) of an isotropic 2-D Gaussian with per-axis sigma (m).
#[pyfunction]
fn performance_cep_isotropic(sigma: f64) -> PyResult<f64> {
    perf::cep_isotropic(sigma).map_err(to_py_err)
}

/// Exact CEP (n,) m of 2-D normals with principal sigmas (n,) m, sigma_major >= sigma_minor >= 0.
#[pyfunction]
fn performance_cep_normal<'py>(
    py: Python<'py>,
    sigma_major: PyReadonlyArray1<'py, f64>,
    sigma_minor: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (a, b) = (slice1("sigma_major", &sigma_major)?, slice1("sigma_minor", &sigma_minor)?);
    if a.len() != b.len() {
        return Err(PyValueError::new_err(format!("`sigma_major` and `sigma_minor` must have the same length, got {} and {}", a.len(), b.len())));
    }
    let out = py
        .detach(|| a.iter().zip(b).map(|(&s1, &s2)| perf::cep_normal(s1, s2)).collect::<schuler::Result<Vec<f64>>>())
        .map_err(to_py_err)?;
    Ok(vec_to_py(py, out))
}

/// Horizontal errors (n, 2) [north, east] m of lla (n, 3) against lla_true (n, 3) (rad, rad, m), WGS84.
#[pyfunction]
fn performance_horizontal_errors<'py>(
    py: Python<'py>,
    lla: PyReadonlyArray2<'py, f64>,
    lla_true: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = slice2("lla", &lla, 3)?;
    let b = slice2("lla_true", &lla_true, 3)?;
    let mut out = vec![0.0; 2 * (a.len() / 3)];
    py.detach(|| perf::horizontal_errors(&Ellipsoid::WGS84, a, b, &mut out))
        .map_err(to_py_err)?;
    rows_to_py(py, out, 2)
}

/// Least-squares CEP rate of cep (n,) m at t (n,) s: (rate m/s, offset m, rms residual m).
/// fit: "origin" (through the origin at t[0]) or "offset".
#[pyfunction]
fn performance_cep_rate(
    py: Python<'_>,
    t: PyReadonlyArray1<'_, f64>,
    cep: PyReadonlyArray1<'_, f64>,
    fit: &str,
) -> PyResult<(f64, f64, f64)> {
    let fit = match fit {
        "origin" => RateFit::ThroughOrigin,
        "offset" => RateFit::WithOffset,
        _ => {
            return Err(PyValueError::new_err(format!(
                "`fit` must be \"origin\" or \"offset\", got {fit:?}"
            )))
        }
    };
    let (t, c) = (slice1("t", &t)?, slice1("cep", &cep)?);
    let r = py.detach(|| perf::cep_rate(t, c, fit)).map_err(to_py_err)?;
    Ok((r.rate, r.offset, r.rms_residual))
}

/// Table 3.2 grade ("high", "medium", "low") of `value` of kind "cep_rate" (m/s),
/// "gyro_bias" (rad/s) or "accel_bias" (m/s^2).
#[pyfunction]
fn performance_classify(kind: &str, value: f64) -> PyResult<&'static str> {
    let g = match kind {
        "cep_rate" => perf::classify_cep_rate(value),
        "gyro_bias" => perf::classify_gyro_bias(value),
        "accel_bias" => perf::classify_accel_bias(value),
        _ => {
            return Err(PyValueError::new_err(format!(
                "`kind` must be \"cep_rate\", \"gyro_bias\" or \"accel_bias\", got {kind:?}"
            )))
        }
    };
    g.map(perf::Grade::name).map_err(to_py_err)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(performance_cep, m)?)?;
    m.add_function(wrap_pyfunction!(performance_cep_over_time, m)?)?;
    m.add_function(wrap_pyfunction!(performance_cep_gaussian, m)?)?;
    m.add_function(wrap_pyfunction!(performance_cep_isotropic, m)?)?;
    m.add_function(wrap_pyfunction!(performance_cep_normal, m)?)?;
    m.add_function(wrap_pyfunction!(performance_horizontal_errors, m)?)?;
    m.add_function(wrap_pyfunction!(performance_cep_rate, m)?)?;
    m.add_function(wrap_pyfunction!(performance_classify, m)?)?;
    m.add("PERFORMANCE_NMI", perf::NMI)?;
    m.add("PERFORMANCE_M_S_PER_NMI_H", perf::M_S_PER_NMI_H)?;
    Ok(())
}
