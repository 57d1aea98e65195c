//! Bindings of the core's Allan-variance functions (`schuler::allan`). Arrays are float64 /
//! int64, C-contiguous, row-major; every call releases the GIL around the core computation.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use schuler::allan::{self, Deviation, Grid, NoiseCoefficients};

use crate::convert::{rows_to_py, slice1, to_py_err, vec_to_py};

/// Averaging factors from an int64 array, refusing m < 1.
fn factors(m: &PyReadonlyArray1<'_, i64>) -> PyResult<Vec<usize>> {
    let s = m
        .as_slice()
        .map_err(|_| PyValueError::new_err("`taus` factors must be a C-contiguous int64 array"))?;
    s.iter()
        .map(|&v| usize::try_from(v).map_err(|_| PyValueError::new_err(format!("`taus` must be positive multiples of dt, got factor {v}"))))
        .collect()
}

/// A C-contiguous (n, k) array as (flat slice, k).
fn rows<'a>(arg: &str, a: &'a PyReadonlyArray2<'_, f64>) -> PyResult<(&'a [f64], usize)> {
    let k = a.shape()[1];
    let s = a
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("`{arg}` must be a C-contiguous float64 array")))?;
    Ok((s, k))
}

/// Deviation `kind` ("adev", "mdev", "hdev") of rate rows (n, k) sampled every `dt` s at
/// factors `m`: (len(m), k) in the rate's units.
#[pyfunction]
fn allan_dev<'py>(
    py: Python<'py>,
    kind: &str,
    rate: PyReadonlyArray2<'py, f64>,
    dt: f64,
    m: PyReadonlyArray1<'py, i64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let kind = Deviation::from_name("kind", kind).map_err(to_py_err)?;
    let (y, k) = rows("rate", &rate)?;
    let m = factors(&m)?;
    let out = py.detach(|| allan::deviation_from_rate(kind, y, k, dt, &m)).map_err(to_py_err)?;
    rows_to_py(py, out, k)
}

/// Deviation `kind` of phase rows (n, k) (rad, m/s or s) sampled every `dt` s at factors `m`:
/// (len(m), k) in phase units per second.
#[pyfunction]
fn allan_dev_phase<'py>(
    py: Python<'py>,
    kind: &str,
    phase: PyReadonlyArray2<'py, f64>,
    dt: f64,
    m: PyReadonlyArray1<'py, i64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let kind = Deviation::from_name("kind", kind).map_err(to_py_err)?;
    let (x, k) = rows("phase", &phase)?;
    let m = factors(&m)?;
    let out = py.detach(|| allan::deviation_from_phase_rows(kind, x, k, dt, &m)).map_err(to_py_err)?;
    rows_to_py(py, out, k)
}

/// Default averaging factors for `n_phase` phase points: octave if `per_decade == 0`, else
/// about `per_decade` log-spaced values per decade, up to the largest usable factor.
#[pyfunction]
fn allan_m_grid<'py>(py: Python<'py>, kind: &str, n_phase: usize, per_decade: usize) -> PyResult<Bound<'py, PyArray1<i64>>> {
    let kind = Deviation::from_name("kind", kind).map_err(to_py_err)?;
    let grid = if per_decade == 0 { Grid::Octave } else { Grid::PerDecade(per_decade) };
    let m = allan::m_grid(kind, n_phase, grid).map_err(to_py_err)?;
    Ok(PyArray1::from_vec(py, m.into_iter().map(|v| v as i64).collect()))
}

/// Equivalent degrees of freedom of `kind` at factors `m` for noise exponents `alpha` (one per
/// factor) and `n_phase` phase points: Greenhall–Riley, or SP1065's formula for `"totdev"`.
#[pyfunction]
fn allan_edf<'py>(
    py: Python<'py>,
    kind: &str,
    alpha: PyReadonlyArray1<'py, i64>,
    m: PyReadonlyArray1<'py, i64>,
    n_phase: usize,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let kind = Deviation::from_name("kind", kind).map_err(to_py_err)?;
    let (a, m) = (alpha_vec(&alpha)?, factors(&m)?);
    if a.len() != m.len() {
        return Err(PyValueError::new_err(format!("`alpha` must have the length of the factors ({}), got {}", m.len(), a.len())));
    }
    let edf = |a: i32, m: usize| if kind == Deviation::Total { allan::edf_total(a, m, n_phase) } else { allan::edf_greenhall(kind, a, m, n_phase) };
    let out: schuler::Result<Vec<f64>> = py.detach(|| a.iter().zip(&m).map(|(&a, &m)| edf(a, m)).collect());
    Ok(vec_to_py(py, out.map_err(to_py_err)?))
}

/// NIST SP1065 Table 5 EDF of the overlapping ADEV at factors `m` for exponents `alpha`.
#[pyfunction]
fn allan_edf_simple<'py>(
    py: Python<'py>,
    alpha: PyReadonlyArray1<'py, i64>,
    m: PyReadonlyArray1<'py, i64>,
    n_phase: usize,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (a, m) = (alpha_vec(&alpha)?, factors(&m)?);
    if a.len() != m.len() {
        return Err(PyValueError::new_err(format!("`alpha` must have the length of the factors ({}), got {}", m.len(), a.len())));
    }
    let out: schuler::Result<Vec<f64>> = a.iter().zip(&m).map(|(&a, &m)| allan::edf_simple(a, m, n_phase)).collect();
    Ok(vec_to_py(py, out.map_err(to_py_err)?))
}

fn alpha_vec(a: &PyReadonlyArray1<'_, i64>) -> PyResult<Vec<i32>> {
    let s = a.as_slice().map_err(|_| PyValueError::new_err("`alpha` must be a C-contiguous int64 array"))?;
    s.iter()
        .map(|&v| i32::try_from(v).map_err(|_| PyValueError::new_err(format!("`alpha` out of range: {v}"))))
        .collect()
}

/// Fit of σ² = 3Q²/τ² + N²/τ + (2ln2/π)B² + K²τ/3 + R²τ²/2 on the log of the Allan variance
/// to (`taus` s, `adev`); `edf` sets the log errors (or None); `enabled` 5 flags (Q, N, B, K,
/// R); `z` standard uncertainties for the intervals. Returns (coefficients [Q, N, B, K, R] SI,
/// interval lows, interval highs, chi2 against the EDF errors, dof, model error ε of ln σ²
/// (NaN without `edf`)).
#[pyfunction]
#[pyo3(signature = (taus, adev, edf, enabled, z))]
#[allow(clippy::type_complexity)]
fn allan_fit<'py>(
    py: Python<'py>,
    taus: PyReadonlyArray1<'py, f64>,
    adev: PyReadonlyArray1<'py, f64>,
    edf: Option<PyReadonlyArray1<'py, f64>>,
    enabled: [bool; 5],
    z: f64,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, f64, usize, f64)> {
    let (t, a) = (slice1("taus", &taus)?, slice1("adev", &adev)?);
    let e = match &edf {
        Some(e) => Some(slice1("edf", e)?),
        None => None,
    };
    if !(z.is_finite() && z >= 0.0) {
        return Err(PyValueError::new_err(format!("`z` must be a finite number >= 0, got {z}")));
    }
    let fit = py.detach(|| allan::fit_noise_model(t, a, e, enabled)).map_err(to_py_err)?;
    let iv = fit.intervals(z);
    Ok((
        vec_to_py(py, fit.coefficients.to_array().to_vec()),
        vec_to_py(py, iv.iter().map(|v| v.0).collect()),
        vec_to_py(py, iv.iter().map(|v| v.1).collect()),
        fit.chi2,
        fit.dof,
        fit.model_error,
    ))
}

/// Slope-line readings [Q, N, B, K, R] SI from (`taus` s, `adev`); NaN where no segment of the
/// curve has the term's slope (±0.15) or the minimum is at an end.
#[pyfunction]
fn allan_slope_method<'py>(py: Python<'py>, taus: PyReadonlyArray1<'py, f64>, adev: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (t, a) = (slice1("taus", &taus)?, slice1("adev", &adev)?);
    let c = allan::slope_method(t, a).map_err(to_py_err)?;
    Ok(vec_to_py(py, c.to_array().to_vec()))
}

/// Per-term ADEV asymptotes and their root-sum-square, (len(taus), 6), for coefficients
/// `coefs` = [Q, N, B, K, R] SI.
#[pyfunction]
fn allan_asymptotes<'py>(py: Python<'py>, coefs: PyReadonlyArray1<'py, f64>, taus: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let c = slice1("coefs", &coefs)?;
    if c.len() != 5 {
        return Err(PyValueError::new_err(format!("`coefs` must have shape (5,), got ({},)", c.len())));
    }
    let t = slice1("taus", &taus)?;
    let nc = NoiseCoefficients { quantization: c[0], random_walk: c[1], bias_instability: c[2], rate_random_walk: c[3], rate_ramp: c[4] };
    rows_to_py(py, nc.asymptotes(t), 6)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(allan_dev, m)?)?;
    m.add_function(wrap_pyfunction!(allan_dev_phase, m)?)?;
    m.add_function(wrap_pyfunction!(allan_m_grid, m)?)?;
    m.add_function(wrap_pyfunction!(allan_edf, m)?)?;
    m.add_function(wrap_pyfunction!(allan_edf_simple, m)?)?;
    m.add_function(wrap_pyfunction!(allan_fit, m)?)?;
    m.add_function(wrap_pyfunction!(allan_slope_method, m)?)?;
    m.add_function(wrap_pyfunction!(allan_asymptotes, m)?)?;
    Ok(())
}
