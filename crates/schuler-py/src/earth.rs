//! Bindings of the core's earth geometry (radii, geodetic <-> ECEF, local frames and rates) on
//! the WGS84 ellipsoid. Each reads flat row-major float64 arrays, calls one batched core
//! function without the GIL and returns a NumPy array; 3×3 matrices come back as (n, 9) rows.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use schuler::earth::local_frames::{self as lf, LocalOp};
use schuler::earth::{Ellipsoid, WGS84_A, WGS84_GM, WGS84_INV_F, WGS84_OMEGA_IE};

use crate::convert::{rows_to_py, slice1, slice2, to_py_err, vec_to_py};

const E: Ellipsoid = Ellipsoid::WGS84;

/// Radii of curvature (n, 2) [r_M, r_T], m, at geodetic `lat` (n,) rad.
#[pyfunction]
fn radii<'py>(py: Python<'py>, lat: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let lat = slice1("lat", &lat)?;
    let mut out = vec![0.0; 2 * lat.len()];
    py.detach(|| E.radii_batch(lat, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 2)
}

/// [dφ/dt, dλ/dt, dh/dt] (n, 3) for `lat` (n,) rad, `alt` (n,) m and NED `v_n` (n, 3) m/s.
#[pyfunction]
fn latlon_rates<'py>(
    py: Python<'py>,
    lat: PyReadonlyArray1<'py, f64>,
    alt: PyReadonlyArray1<'py, f64>,
    v_n: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (lat, alt, v) = (slice1("lat", &lat)?, slice1("alt", &alt)?, slice2("v_n", &v_n, 3)?);
    let mut out = vec![0.0; 3 * lat.len()];
    py.detach(|| E.latlon_rates_batch(lat, alt, v, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// ECEF r_e (n, 3) m from rows [lat, lon, alt] (n, 3) rad, rad, m.
#[pyfunction]
fn lla_to_ecef<'py>(py: Python<'py>, lla: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let x = slice2("lla", &lla, 3)?;
    let mut out = vec![0.0; x.len()];
    py.detach(|| E.lla_to_ecef_batch(x, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// Rows [lat, lon, alt] (n, 3) from ECEF `r_e` (n, 3) m; exact, lon in (−π, π].
#[pyfunction]
fn ecef_to_lla<'py>(py: Python<'py>, r_e: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let x = slice2("r_e", &r_e, 3)?;
    let mut out = vec![0.0; x.len()];
    py.detach(|| E.ecef_to_lla_batch(x, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// Geocentric latitude (n,) rad at geodetic `lat` (n,) rad and height `alt` (n,) m.
#[pyfunction]
fn geocentric_latitude<'py>(
    py: Python<'py>,
    lat: PyReadonlyArray1<'py, f64>,
    alt: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (lat, alt) = (slice1("lat", &lat)?, slice1("alt", &alt)?);
    let mut out = vec![0.0; lat.len()];
    py.detach(|| E.geocentric_latitude_batch(lat, alt, &mut out)).map_err(to_py_err)?;
    Ok(vec_to_py(py, out))
}

/// c_ne (n, 9) row-major, v_n = c_ne · v_e, from rows [lat, lon] (n, 2) rad.
#[pyfunction]
fn dcm_ecef_to_ned<'py>(py: Python<'py>, lat_lon: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let x = slice2("lat_lon", &lat_lon, 2)?;
    let mut out = vec![0.0; 9 * (x.len() / 2)];
    py.detach(|| lf::dcm_ecef_to_ned_batch(x, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 9)
}

/// c_enu,e (n, 9) row-major, v_enu = c · v_e, from rows [lat, lon] (n, 2) rad.
#[pyfunction]
fn dcm_ecef_to_enu<'py>(py: Python<'py>, lat_lon: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let x = slice2("lat_lon", &lat_lon, 2)?;
    let mut out = vec![0.0; 9 * (x.len() / 2)];
    py.detach(|| lf::dcm_ecef_to_enu_batch(x, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 9)
}

/// c_ei (n, 9) row-major, v_e = c_ei · v_i, for times `t` (n,) s, θ = theta0 + ω_ie t.
#[pyfunction]
fn dcm_eci_to_ecef<'py>(py: Python<'py>, t: PyReadonlyArray1<'py, f64>, theta0: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let t = slice1("t", &t)?;
    let mut out = vec![0.0; 9 * t.len()];
    py.detach(|| lf::dcm_eci_to_ecef_batch(t, theta0, E.omega, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 9)
}

/// c_nw (n, 9) row-major, v_n = c_nw · v_w, for wander angles `alpha` (n,) rad.
#[pyfunction]
fn dcm_wander_to_ned<'py>(py: Python<'py>, alpha: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = slice1("alpha", &alpha)?;
    let mut out = vec![0.0; 9 * a.len()];
    py.detach(|| lf::dcm_wander_to_ned_batch(a, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 9)
}

/// Local tangent conversion `op` (e.g. "ecef_to_ned", "ned_to_lla") of `x` (n, 3) about
/// `origin` (1 or n, 3) rows [lat0, lon0, alt0].
#[pyfunction]
fn local_tangent<'py>(
    py: Python<'py>,
    op: &str,
    origin: PyReadonlyArray2<'py, f64>,
    x: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let op = match op {
        "ecef_to_ned" => LocalOp::EcefToNed,
        "ned_to_ecef" => LocalOp::NedToEcef,
        "ecef_to_enu" => LocalOp::EcefToEnu,
        "enu_to_ecef" => LocalOp::EnuToEcef,
        "lla_to_ned" => LocalOp::LlaToNed,
        "ned_to_lla" => LocalOp::NedToLla,
        "lla_to_enu" => LocalOp::LlaToEnu,
        "enu_to_lla" => LocalOp::EnuToLla,
        other => return Err(PyValueError::new_err(format!("`op` must name a local tangent conversion, got {other:?}"))),
    };
    let (o, x) = (slice2("origin", &origin, 3)?, slice2("x", &x, 3)?);
    let mut out = vec![0.0; x.len()];
    py.detach(|| E.local_tangent_batch(op, o, x, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// Earth rate w_ie_n (n, 3) rad/s at geodetic `lat` (n,) rad.
#[pyfunction]
fn earth_rate_n<'py>(py: Python<'py>, lat: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let lat = slice1("lat", &lat)?;
    let mut out = vec![0.0; 3 * lat.len()];
    py.detach(|| E.earth_rate_n_batch(lat, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// Transport rate w_en_n (n, 3) rad/s for `lat` (n,) rad, `alt` (n,) m, `v_n` (n, 3) m/s.
#[pyfunction]
fn transport_rate_n<'py>(
    py: Python<'py>,
    lat: PyReadonlyArray1<'py, f64>,
    alt: PyReadonlyArray1<'py, f64>,
    v_n: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (lat, alt, v) = (slice1("lat", &lat)?, slice1("alt", &alt)?, slice2("v_n", &v_n, 3)?);
    let mut out = vec![0.0; 3 * lat.len()];
    py.detach(|| E.transport_rate_n_batch(lat, alt, v, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

/// Wander-azimuth transport rate w_ew_w (n, 3) rad/s (vertical 0) for `lat`, `alt`, `alpha`
/// (n,) and the wander-frame velocity `v_w` (n, 3) m/s.
#[pyfunction]
fn transport_rate_w<'py>(
    py: Python<'py>,
    lat: PyReadonlyArray1<'py, f64>,
    alt: PyReadonlyArray1<'py, f64>,
    alpha: PyReadonlyArray1<'py, f64>,
    v_w: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (lat, alt) = (slice1("lat", &lat)?, slice1("alt", &alt)?);
    let (alpha, v) = (slice1("alpha", &alpha)?, slice2("v_w", &v_w, 3)?);
    let mut out = vec![0.0; 3 * lat.len()];
    py.detach(|| E.transport_rate_w_batch(lat, alt, alpha, v, &mut out)).map_err(to_py_err)?;
    rows_to_py(py, out, 3)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("WGS84_A", WGS84_A)?;
    m.add("WGS84_F", 1.0 / WGS84_INV_F)?;
    m.add("WGS84_GM", WGS84_GM)?;
    m.add("WGS84_OMEGA_IE", WGS84_OMEGA_IE)?;
    m.add_function(wrap_pyfunction!(radii, m)?)?;
    m.add_function(wrap_pyfunction!(latlon_rates, m)?)?;
    m.add_function(wrap_pyfunction!(lla_to_ecef, m)?)?;
    m.add_function(wrap_pyfunction!(ecef_to_lla, m)?)?;
    m.add_function(wrap_pyfunction!(geocentric_latitude, m)?)?;
    m.add_function(wrap_pyfunction!(dcm_ecef_to_ned, m)?)?;
    m.add_function(wrap_pyfunction!(dcm_ecef_to_enu, m)?)?;
    m.add_function(wrap_pyfunction!(dcm_eci_to_ecef, m)?)?;
    m.add_function(wrap_pyfunction!(dcm_wander_to_ned, m)?)?;
    m.add_function(wrap_pyfunction!(local_tangent, m)?)?;
    m.add_function(wrap_pyfunction!(earth_rate_n, m)?)?;
    m.add_function(wrap_pyfunction!(transport_rate_n, m)?)?;
    m.add_function(wrap_pyfunction!(transport_rate_w, m)?)?;
    Ok(())
}
