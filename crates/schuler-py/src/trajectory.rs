//! Bindings of the reference-trajectory generator (`schuler::trajectory`). The Python layer
//! passes a trajectory as plain arrays (start, segments, oscillations); generation runs without
//! the GIL and returns a dict of NumPy arrays.

use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use schuler::earth::normal_gravity::NormalGravity;
use schuler::earth::Ellipsoid;
use schuler::trajectory::scenarios::figure8_segments;
use schuler::trajectory::{generate_with, EcefTrajectory, GenOptions, Generator, ImuRecord, Oscillation, RowChunk, Segment, Start, Trajectory};

use crate::convert::{rows_to_py, slice1, slice2, to_py_err, vec_to_py};

/// The analytic trajectory of the array layout of `schuler.trajectory.Trajectory._arrays`
/// (also used by the covariance binding).
pub(crate) fn build(start: &[f64], segments: &[f64], oscillations: &[f64], earth_rate: Option<f64>) -> PyResult<Trajectory> {
    if start.len() != 10 {
        return Err(PyValueError::new_err(format!(
            "`start` must have shape (10,) [t0, lat, lon, alt, speed, heading, flight_path, roll_offset, pitch_offset, yaw_offset], got ({},)",
            start.len()
        )));
    }
    let s = Start {
        t0: start[0],
        lat: start[1],
        lon: start[2],
        alt: start[3],
        speed: start[4],
        heading: start[5],
        flight_path: start[6],
        roll_offset: start[7],
        pitch_offset: start[8],
        yaw_offset: start[9],
    };
    let segs: Vec<Segment> = segments
        .chunks_exact(5)
        .map(|r| Segment { duration: r[0], transition: r[1], accel: r[2], turn_rate: r[3], flight_path: r[4] })
        .collect();
    let mut osc = Vec::with_capacity(oscillations.len() / 5);
    for (k, r) in oscillations.chunks_exact(5).enumerate() {
        let axis = r[1];
        if !(axis == 0.0 || axis == 1.0 || axis == 2.0) {
            return Err(PyValueError::new_err(format!("`oscillations` row {k}: axis must be 0, 1 or 2, got {axis}")));
        }
        let axis = axis as usize;
        let (amplitude, freq_hz, phase) = (r[2], r[3], r[4]);
        let kind = r[0];
        osc.push(if kind == 0.0 {
            Oscillation::Euler { axis, amplitude, freq_hz, phase }
        } else if kind == 1.0 {
            Oscillation::Coning { half_angle: amplitude, freq_hz, phase }
        } else if kind == 2.0 {
            Oscillation::Linear { axis, amplitude, freq_hz, phase }
        } else {
            return Err(PyValueError::new_err(format!("`oscillations` row {k}: kind must be 0 (euler), 1 (coning) or 2 (linear), got {kind}")));
        });
    }
    let gravity = match earth_rate {
        None => *NormalGravity::wgs84(),
        Some(omega) => NormalGravity::new(Ellipsoid { omega, ..Ellipsoid::WGS84 }).map_err(to_py_err)?,
    };
    Trajectory::with_gravity(s, &segs, &osc, gravity).map_err(to_py_err)
}

/// Generates `n` intervals of `dt` s (each split in `subsamples`) of the trajectory given by
/// `start` (10,), `segments` (m, 5) and `oscillations` (k, 5); see `schuler.trajectory`.
/// `earth_rate` (rad/s) replaces the WGS84 rotation rate (tests only). Returns a dict of arrays.
#[pyfunction]
#[pyo3(signature = (start, segments, oscillations, dt, n, subsamples=1, nodes=8, max_step=None, earth_rate=None))]
#[allow(clippy::too_many_arguments)]
fn trajectory_generate<'py>(
    py: Python<'py>,
    start: PyReadonlyArray1<'py, f64>,
    segments: PyReadonlyArray2<'py, f64>,
    oscillations: PyReadonlyArray2<'py, f64>,
    dt: f64,
    n: usize,
    subsamples: usize,
    nodes: usize,
    max_step: Option<f64>,
    earth_rate: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let tr = build(slice1("start", &start)?, slice2("segments", &segments, 5)?, slice2("oscillations", &oscillations, 5)?, earth_rate)?;
    let opts = GenOptions { nodes, max_step, adaptive: nodes <= 8 };
    let rec = py.detach(|| generate_with(&tr, dt, n, subsamples, opts)).map_err(to_py_err)?;
    let d = record_dict(py, rec)?;
    d.set_item("max_step", opts.max_step.unwrap_or(tr.max_step()))?;
    d.set_item("g0", tr.g0())?;
    Ok(d)
}

/// The arrays of an [`ImuRecord`] as a dict (`dt`, `t`, `lat`, `lon`, `alt`, and rows).
fn record_dict(py: Python<'_>, rec: ImuRecord) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("dt", rec.dt)?;
    for (key, v) in [("t", rec.t), ("lat", rec.lat), ("lon", rec.lon), ("alt", rec.alt)] {
        d.set_item(key, vec_to_py(py, v))?;
    }
    for (key, v, w) in [
        ("v_n", rec.v_n, 3),
        ("q_nb", rec.q_nb, 4),
        ("euler", rec.euler, 3),
        ("w_ib_b", rec.w_ib_b, 3),
        ("f_ib_b", rec.f_ib_b, 3),
        ("theta_b", rec.theta_b, 3),
        ("dv_b", rec.dv_b, 3),
        ("theta_sub", rec.theta_sub, 3),
        ("dv_sub", rec.dv_sub, 3),
    ] {
        d.set_item(key, rows_to_py(py, v, w)?)?;
    }
    Ok(d)
}

/// Truth at the times `t` (m,) s (each integrated from the start): a dict with `lat`, `lon`,
/// `alt` (m,), `v_n`, `w_ib_b`, `f_ib_b`, `euler` (m, 3) and `q_nb` (m, 4).
#[pyfunction]
#[pyo3(signature = (start, segments, oscillations, t, earth_rate=None))]
fn trajectory_state<'py>(
    py: Python<'py>,
    start: PyReadonlyArray1<'py, f64>,
    segments: PyReadonlyArray2<'py, f64>,
    oscillations: PyReadonlyArray2<'py, f64>,
    t: PyReadonlyArray1<'py, f64>,
    earth_rate: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let tr = build(slice1("start", &start)?, slice2("segments", &segments, 5)?, slice2("oscillations", &oscillations, 5)?, earth_rate)?;
    let t = slice1("t", &t)?;
    let states = py.detach(|| t.iter().map(|&ti| tr.state(ti)).collect::<schuler::Result<Vec<_>>>()).map_err(to_py_err)?;
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&schuler::trajectory::TruthSample) -> f64| states.iter().map(f).collect::<Vec<f64>>();
    let rows = |f: &dyn Fn(&schuler::trajectory::TruthSample) -> Vec<f64>| states.iter().flat_map(f).collect::<Vec<f64>>();
    d.set_item("lat", vec_to_py(py, col(&|s| s.lat)))?;
    d.set_item("lon", vec_to_py(py, col(&|s| s.lon)))?;
    d.set_item("alt", vec_to_py(py, col(&|s| s.alt)))?;
    d.set_item("v_n", rows_to_py(py, rows(&|s| s.v_n.to_vec()), 3)?)?;
    d.set_item("q_nb", rows_to_py(py, rows(&|s| s.q_nb.to_vec()), 4)?)?;
    d.set_item("euler", rows_to_py(py, rows(&|s| vec![s.euler.roll, s.euler.pitch, s.euler.yaw]), 3)?)?;
    d.set_item("w_ib_b", rows_to_py(py, rows(&|s| s.w_ib_b.to_vec()), 3)?)?;
    d.set_item("f_ib_b", rows_to_py(py, rows(&|s| s.f_ib_b.to_vec()), 3)?)?;
    Ok(d)
}

/// Segments (m, 5) of a closed figure-8 (see `schuler::trajectory::scenarios::figure8_segments`).
#[pyfunction]
fn trajectory_figure8_segments<'py>(py: Python<'py>, speed: f64, turn_rate: f64, transition: f64, laps: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let segs = figure8_segments(speed, turn_rate, transition, laps).map_err(to_py_err)?;
    let flat: Vec<f64> = segs.iter().flat_map(|s| [s.duration, s.transition, s.accel, s.turn_rate, s.flight_path]).collect();
    rows_to_py(py, flat, 5)
}

/// `n` intervals of `dt` s (each split in `subsamples`) of the ECEF-formulated circling over a
/// pole (`schuler::trajectory::EcefTrajectory::polar_circling`): a dict of arrays with the
/// keys of `trajectory_generate` plus `r_e`, `v_e` (n+1, 3) and `q_eb` (n+1, 4).
#[pyfunction]
#[pyo3(signature = (north, radius, period, lon_rate, alt, roll_amplitude, dt, n, subsamples=1))]
#[allow(clippy::too_many_arguments)]
fn trajectory_polar_circling<'py>(
    py: Python<'py>,
    north: bool,
    radius: f64,
    period: f64,
    lon_rate: f64,
    alt: f64,
    roll_amplitude: f64,
    dt: f64,
    n: usize,
    subsamples: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let tr = EcefTrajectory::polar_circling(north, radius, period, lon_rate, alt, roll_amplitude).map_err(to_py_err)?;
    let rec = py.detach(|| tr.record(dt, n, subsamples)).map_err(to_py_err)?;
    let d = record_dict(py, rec.imu)?;
    for (key, v, w) in [("r_e", rec.r_e, 3), ("v_e", rec.v_e, 3), ("q_eb", rec.q_eb, 4)] {
        d.set_item(key, rows_to_py(py, v, w)?)?;
    }
    Ok(d)
}

/// Streaming generator (core `Generator::next_rows`): each `next_rows(m)` call returns the
/// next `m` file rows of one record (row 0 the start with zero increments), continuing the
/// integration exactly, so chunks concatenate to the one-call record.
#[pyclass(name = "_TrajectoryStream", module = "schuler._core")]
struct PyTrajectoryStream {
    inner: Generator<'static>,
    buf: RowChunk,
}

#[pymethods]
impl PyTrajectoryStream {
    #[new]
    #[pyo3(signature = (start, segments, oscillations, dt, subsamples=1, nodes=8, max_step=None, earth_rate=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        start: PyReadonlyArray1<'_, f64>,
        segments: PyReadonlyArray2<'_, f64>,
        oscillations: PyReadonlyArray2<'_, f64>,
        dt: f64,
        subsamples: usize,
        nodes: usize,
        max_step: Option<f64>,
        earth_rate: Option<f64>,
    ) -> PyResult<Self> {
        let tr = build(slice1("start", &start)?, slice2("segments", &segments, 5)?, slice2("oscillations", &oscillations, 5)?, earth_rate)?;
        let opts = GenOptions { nodes, max_step, adaptive: nodes <= 8 };
        Ok(PyTrajectoryStream { inner: Generator::owned(tr, dt, subsamples, opts).map_err(to_py_err)?, buf: RowChunk::default() })
    }

    /// The next `m` rows: a dict with `t`, `lat`, `lon`, `alt` (m,), `v_n`, `euler`, `w_ib_b`,
    /// `f_ib_b`, `theta_b`, `dv_b` (m, 3), `q_nb` (m, 4), `theta_sub`, `dv_sub` (m·k, 3).
    fn next_rows<'py>(&mut self, py: Python<'py>, m: usize) -> PyResult<Bound<'py, PyDict>> {
        let (gen, buf) = (&mut self.inner, &mut self.buf);
        py.detach(|| gen.next_rows(m, buf)).map_err(to_py_err)?;
        let b = &self.buf;
        let d = PyDict::new(py);
        for (key, v) in [("t", &b.t), ("lat", &b.lat), ("lon", &b.lon), ("alt", &b.alt)] {
            d.set_item(key, vec_to_py(py, v.clone()))?;
        }
        for (key, v, w) in [
            ("v_n", &b.v_n, 3),
            ("q_nb", &b.q_nb, 4),
            ("euler", &b.euler, 3),
            ("w_ib_b", &b.w_ib_b, 3),
            ("f_ib_b", &b.f_ib_b, 3),
            ("theta_b", &b.theta_b, 3),
            ("dv_b", &b.dv_b, 3),
            ("theta_sub", &b.theta_sub, 3),
            ("dv_sub", &b.dv_sub, 3),
        ] {
            d.set_item(key, rows_to_py(py, v.clone(), w)?)?;
        }
        Ok(d)
    }

    /// Rows emitted so far.
    #[getter]
    fn rows(&self) -> u64 {
        self.inner.rows()
    }
    /// Sample interval, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    /// Longest quadrature step, s.
    #[getter]
    fn max_step(&self) -> f64 {
        self.inner.max_step()
    }
    /// Gravity magnitude used in the coordinated-turn bank angle, m/s².
    #[getter]
    fn g0(&self) -> f64 {
        self.inner.trajectory().g0()
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrajectoryStream>()?;
    m.add_function(wrap_pyfunction!(trajectory_polar_circling, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_generate, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_figure8_segments, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory_state, m)?)?;
    Ok(())
}
