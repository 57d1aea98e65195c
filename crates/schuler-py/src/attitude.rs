//! Bindings of the core's attitude functions (`schuler::attitude::batch`). Every function takes
//! C-contiguous float64 rows — `(n, 3)` vectors, `(n, 4)` scalar-first quaternions, `(n, 9)`
//! row-major DCMs, `(n,)` Euler angles — calls one batched core function without the GIL and
//! returns new arrays. Reshaping to `(..., 3, 3)` and broadcasting live in `schuler.attitude`.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use schuler::attitude::batch;
use schuler::Result as CoreResult;

use crate::convert::{rows_to_py, slice1, slice2, to_py_err, vec_to_py};

type Unary = fn(&[f64], &mut [f64]) -> CoreResult<()>;
type Binary = fn(&[f64], &[f64], &mut [f64]) -> CoreResult<()>;
type Angles<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

fn unary<'py>(
    py: Python<'py>,
    arg: &str,
    a: &PyReadonlyArray2<'py, f64>,
    (win, wout): (usize, usize),
    f: Unary,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let s = slice2(arg, a, win)?;
    let n = s.len() / win;
    let out = py
        .detach(|| {
            let mut out = vec![0.0; n * wout];
            f(s, &mut out).map(|_| out)
        })
        .map_err(to_py_err)?;
    rows_to_py(py, out, wout)
}

fn binary<'py>(
    py: Python<'py>,
    (arg_a, a): (&str, &PyReadonlyArray2<'py, f64>),
    (arg_b, b): (&str, &PyReadonlyArray2<'py, f64>),
    (wa, wb, wout): (usize, usize, usize),
    f: Binary,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let sa = slice2(arg_a, a, wa)?;
    let sb = slice2(arg_b, b, wb)?;
    let n = sa.len() / wa;
    let out = py
        .detach(|| {
            let mut out = vec![0.0; n * wout];
            f(sa, sb, &mut out).map(|_| out)
        })
        .map_err(to_py_err)?;
    rows_to_py(py, out, wout)
}

type FromAngles = fn(&[f64], &[f64], &[f64], &mut [f64]) -> CoreResult<()>;
type ToAngles = fn(&[f64], &mut [f64], &mut [f64], &mut [f64]) -> CoreResult<()>;

fn from_angles<'py>(
    py: Python<'py>,
    roll: &PyReadonlyArray1<'py, f64>,
    pitch: &PyReadonlyArray1<'py, f64>,
    yaw: &PyReadonlyArray1<'py, f64>,
    wout: usize,
    f: FromAngles,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (r, p, y) = (
        slice1("roll", roll)?,
        slice1("pitch", pitch)?,
        slice1("yaw", yaw)?,
    );
    let out = py
        .detach(|| {
            let mut out = vec![0.0; r.len() * wout];
            f(r, p, y, &mut out).map(|_| out)
        })
        .map_err(to_py_err)?;
    rows_to_py(py, out, wout)
}

fn to_angles<'py>(
    py: Python<'py>,
    arg: &str,
    a: &PyReadonlyArray2<'py, f64>,
    win: usize,
    f: ToAngles,
) -> PyResult<Angles<'py>> {
    let s = slice2(arg, a, win)?;
    let n = s.len() / win;
    let (r, p, y) = py
        .detach(|| {
            let (mut r, mut p, mut y) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            f(s, &mut r, &mut p, &mut y).map(|_| (r, p, y))
        })
        .map_err(to_py_err)?;
    Ok((vec_to_py(py, r), vec_to_py(py, p), vec_to_py(py, y)))
}

/// Row-major DCMs c_nb = Rz(yaw) Ry(pitch) Rx(roll), (n, 9), of (n,) angles in rad.
#[pyfunction]
fn dcm_from_euler<'py>(
    py: Python<'py>,
    roll: PyReadonlyArray1<'py, f64>,
    pitch: PyReadonlyArray1<'py, f64>,
    yaw: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    from_angles(py, &roll, &pitch, &yaw, 9, batch::dcm_from_euler_batch)
}

/// Scalar-first quaternions q_nb (n, 4), q0 >= 0, of (n,) Z-Y-X angles in rad.
#[pyfunction]
fn quat_from_euler<'py>(
    py: Python<'py>,
    roll: PyReadonlyArray1<'py, f64>,
    pitch: PyReadonlyArray1<'py, f64>,
    yaw: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    from_angles(py, &roll, &pitch, &yaw, 4, batch::quat_from_euler_batch)
}

/// Z-Y-X angles (roll, pitch, yaw), each (n,), rad, of row-major DCMs c_nb (n, 9).
#[pyfunction]
fn euler_from_dcm<'py>(py: Python<'py>, c_nb: PyReadonlyArray2<'py, f64>) -> PyResult<Angles<'py>> {
    to_angles(py, "c_nb", &c_nb, 9, batch::euler_from_dcm_batch)
}

/// Z-Y-X angles (roll, pitch, yaw), each (n,), rad, of unit quaternions q_nb (n, 4).
#[pyfunction]
fn euler_from_quat<'py>(py: Python<'py>, q: PyReadonlyArray2<'py, f64>) -> PyResult<Angles<'py>> {
    to_angles(py, "q", &q, 4, batch::euler_from_quat_batch)
}

/// Quaternions (n, 4), q0 >= 0, of row-major DCMs (n, 9) (Shepperd's method).
#[pyfunction]
fn quat_from_dcm<'py>(
    py: Python<'py>,
    c: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    unary(py, "c", &c, (9, 4), batch::quat_from_dcm_batch)
}

/// Row-major DCMs (n, 9) of unit quaternions (n, 4): c v = q (x) v (x) q*.
#[pyfunction]
fn dcm_from_quat<'py>(
    py: Python<'py>,
    q: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    unary(py, "q", &q, (4, 9), batch::dcm_from_quat_batch)
}

/// Quaternions (n, 4) = exp(rv) of rotation vectors (n, 3), rad.
#[pyfunction]
fn quat_from_rotvec<'py>(
    py: Python<'py>,
    rv: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    unary(py, "rv", &rv, (3, 4), batch::quat_from_rotvec_batch)
}

/// Rotation vectors (n, 3), rad, angle <= pi, of unit quaternions (n, 4).
#[pyfunction]
fn rotvec_from_quat<'py>(
    py: Python<'py>,
    q: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    unary(py, "q", &q, (4, 3), batch::rotvec_from_quat_batch)
}

/// Row-major DCMs (n, 9) = exp([rv x]) of rotation vectors (n, 3), rad.
#[pyfunction]
fn dcm_from_rotvec<'py>(
    py: Python<'py>,
    rv: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    unary(py, "rv", &rv, (3, 9), batch::dcm_from_rotvec_batch)
}

/// Rotation vectors (n, 3), rad, angle <= pi, of row-major DCMs (n, 9).
#[pyfunction]
fn rotvec_from_dcm<'py>(
    py: Python<'py>,
    c: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    unary(py, "c", &c, (9, 3), batch::rotvec_from_dcm_batch)
}

/// Hamilton products p (x) q, (n, 4) each.
#[pyfunction]
fn quat_multiply<'py>(
    py: Python<'py>,
    p: PyReadonlyArray2<'py, f64>,
    q: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    binary(
        py,
        ("p", &p),
        ("q", &q),
        (4, 4, 4),
        batch::quat_multiply_batch,
    )
}

/// Conjugates [q0, -q1, -q2, -q3], (n, 4).
#[pyfunction]
fn quat_conjugate<'py>(
    py: Python<'py>,
    q: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    unary(py, "q", &q, (4, 4), batch::quat_conjugate_batch)
}

/// q / |q|, (n, 4); zero norm refused.
#[pyfunction]
fn quat_normalize<'py>(
    py: Python<'py>,
    q: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    unary(py, "q", &q, (4, 4), batch::quat_normalize_batch)
}

/// q (x) v (x) q*, (n, 3), of unit quaternions (n, 4) and vectors (n, 3).
#[pyfunction]
fn quat_rotate<'py>(
    py: Python<'py>,
    q: PyReadonlyArray2<'py, f64>,
    v: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    binary(
        py,
        ("q", &q),
        ("v", &v),
        (4, 3, 3),
        batch::quat_rotate_batch,
    )
}

/// Bortz rates rho_dot = omega + f_Bortz(rho, omega), (n, 3) rad/s.
#[pyfunction]
fn bortz_rate<'py>(
    py: Python<'py>,
    rho: PyReadonlyArray2<'py, f64>,
    omega: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    binary(
        py,
        ("rho", &rho),
        ("omega", &omega),
        (3, 3, 3),
        batch::bortz_rate_batch,
    )
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dcm_from_euler, m)?)?;
    m.add_function(wrap_pyfunction!(quat_from_euler, m)?)?;
    m.add_function(wrap_pyfunction!(euler_from_dcm, m)?)?;
    m.add_function(wrap_pyfunction!(euler_from_quat, m)?)?;
    m.add_function(wrap_pyfunction!(quat_from_dcm, m)?)?;
    m.add_function(wrap_pyfunction!(dcm_from_quat, m)?)?;
    m.add_function(wrap_pyfunction!(quat_from_rotvec, m)?)?;
    m.add_function(wrap_pyfunction!(rotvec_from_quat, m)?)?;
    m.add_function(wrap_pyfunction!(dcm_from_rotvec, m)?)?;
    m.add_function(wrap_pyfunction!(rotvec_from_dcm, m)?)?;
    m.add_function(wrap_pyfunction!(quat_multiply, m)?)?;
    m.add_function(wrap_pyfunction!(quat_conjugate, m)?)?;
    m.add_function(wrap_pyfunction!(quat_normalize, m)?)?;
    m.add_function(wrap_pyfunction!(quat_rotate, m)?)?;
    m.add_function(wrap_pyfunction!(bortz_rate, m)?)?;
    Ok(())
}
