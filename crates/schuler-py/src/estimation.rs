//! Bindings of `schuler::estimation` (filter part: Kalman filter, batch run, RTS smoother, UD
//! filter, χ² quantile, measurement models). Matrices arrive as C-contiguous row-major NumPy
//! arrays and are converted explicitly (`DMatrix::from_row_slice`); results go back row-major.

use nalgebra::{DMatrix, DVector, Matrix3};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use schuler::attitude::Quat;
use schuler::estimation::kalman::{chi2::chi2_quantile, run, to_row_major, Accumulation, Feedback, KalmanFilter, MeasurementRecord, Options, Record, UpdateForm, UpdateOutcome};
use schuler::estimation::measurement::{AttitudeFix, HeadingFix, HeightFix, Measurement, MeasurementModel, PositionFix, VelocityFix, ZeroVelocity};
use schuler::estimation::rts::{smooth, Epoch, Smoothed};
use schuler::estimation::ud::UdFilter;
use schuler::strapdown::NavState;

use crate::convert::{rows_to_py, slice1, to_py_err, vec_to_py};

fn contiguous<'a>(arg: &str, s: Result<&'a [f64], numpy::AsSliceError>, c: bool) -> PyResult<&'a [f64]> {
    s.ok().filter(|_| c).ok_or_else(|| PyValueError::new_err(format!("`{arg}` must be a C-contiguous float64 array")))
}

/// A row-major NumPy matrix as a column-major nalgebra matrix.
fn mat(arg: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<DMatrix<f64>> {
    let s = a.shape();
    let (r, c) = (s[0], s[1]);
    Ok(DMatrix::from_row_slice(r, c, contiguous(arg, a.as_slice(), a.is_c_contiguous())?))
}

fn vector(arg: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<DVector<f64>> {
    Ok(DVector::from_column_slice(slice1(arg, a)?))
}

/// Flat row-major data of a (k, r, c) array and its shape.
fn slab<'a>(arg: &str, a: &'a PyReadonlyArray3<'_, f64>) -> PyResult<(&'a [f64], [usize; 3])> {
    let s = a.shape();
    Ok((contiguous(arg, a.as_slice(), a.is_c_contiguous())?, [s[0], s[1], s[2]]))
}

fn mat_to_py<'py>(py: Python<'py>, m: &DMatrix<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    rows_to_py(py, to_row_major(m), m.ncols())
}

fn blocks_to_py<'py>(py: Python<'py>, data: Vec<f64>, k: usize, r: usize, c: usize) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, data).reshape([k, r, c])?.into_any())
}

fn outcome_to_py<'py>(py: Python<'py>, o: UpdateOutcome) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("accepted", o.accepted)?;
    d.set_item("nis", o.nis)?;
    d.set_item("threshold", o.threshold)?;
    d.set_item("correction", o.correction.map(|c| vec_to_py(py, c.as_slice().to_vec())))?;
    Ok(d)
}

fn history_to_py<'py>(py: Python<'py>, h: &[Epoch]) -> PyResult<Bound<'py, PyDict>> {
    let k = h.len();
    let n = h.first().map_or(0, |e| e.x_post.len());
    let d = PyDict::new(py);
    d.set_item("t", vec_to_py(py, h.iter().map(|e| e.t).collect()))?;
    let eye = DMatrix::identity(n, n);
    let phi: Vec<f64> = h.iter().flat_map(|e| to_row_major(e.phi.as_ref().unwrap_or(&eye))).collect();
    d.set_item("phi", blocks_to_py(py, phi, k, n, n)?)?;
    d.set_item("x_prior", rows_to_py(py, h.iter().flat_map(|e| e.x_prior.iter().copied()).collect(), n.max(1))?)?;
    d.set_item("p_prior", blocks_to_py(py, h.iter().flat_map(|e| e.p_prior.iter().copied()).collect(), k, n, n)?)?;
    d.set_item("x_post", rows_to_py(py, h.iter().flat_map(|e| e.x_post.iter().copied()).collect(), n.max(1))?)?;
    d.set_item("p_post", blocks_to_py(py, h.iter().flat_map(|e| e.p_post.iter().copied()).collect(), k, n, n)?)?;
    Ok(d)
}

fn smoothed_to_py<'py>(py: Python<'py>, s: Smoothed) -> PyResult<Bound<'py, PyDict>> {
    let k = s.t.len();
    let n = s.x.first().map_or(0, |x| x.len());
    let d = PyDict::new(py);
    d.set_item("t", vec_to_py(py, s.t))?;
    d.set_item("x", rows_to_py(py, s.x.iter().flat_map(|x| x.iter().copied()).collect(), n.max(1))?)?;
    d.set_item("p", blocks_to_py(py, s.p.iter().flat_map(|p| p.iter().copied()).collect(), k, n, n)?)?; // symmetric
    Ok(d)
}

fn parse_feedback(s: &str) -> PyResult<Feedback> {
    match s {
        "open" => Ok(Feedback::Open),
        "closed" => Ok(Feedback::Closed),
        _ => Err(PyValueError::new_err(format!("`feedback` must be 'open' or 'closed', got {s:?}"))),
    }
}

fn parse_form(s: &str) -> PyResult<UpdateForm> {
    match s {
        "joseph" => Ok(UpdateForm::Joseph),
        "plain" => Ok(UpdateForm::Plain),
        _ => Err(PyValueError::new_err(format!("`form` must be 'joseph' or 'plain', got {s:?}"))),
    }
}

fn parse_accumulation(s: &str) -> PyResult<Accumulation> {
    match s {
        "none" => Ok(Accumulation::None),
        "simpson" => Ok(Accumulation::Simpson),
        _ => Err(PyValueError::new_err(format!("`accumulate` must be 'none' or 'simpson', got {s:?}"))),
    }
}

/// The Kalman filter of `schuler::estimation::kalman`.
#[pyclass(name = "_KalmanFilter", module = "schuler._core")]
pub struct PyKalmanFilter {
    kf: KalmanFilter,
}

#[pymethods]
impl PyKalmanFilter {
    #[new]
    #[pyo3(signature = (t0, x0, p0, *, feedback, gate_probability, history, form))]
    fn new(t0: f64, x0: PyReadonlyArray1<'_, f64>, p0: PyReadonlyArray2<'_, f64>, feedback: &str, gate_probability: Option<f64>, history: bool, form: &str) -> PyResult<Self> {
        let opts = Options { feedback: parse_feedback(feedback)?, gate_probability, history, form: parse_form(form)? };
        let kf = KalmanFilter::new(t0, vector("x0", &x0)?, mat("p0", &p0)?, opts).map_err(to_py_err)?;
        Ok(PyKalmanFilter { kf })
    }

    #[pyo3(signature = (phi, q_d, t))]
    fn predict(&mut self, phi: PyReadonlyArray2<'_, f64>, q_d: PyReadonlyArray2<'_, f64>, t: Option<f64>) -> PyResult<()> {
        let n = self.kf.n();
        for (arg, a) in [("phi", &phi), ("q_d", &q_d)] {
            if a.shape() != [n, n] {
                return Err(PyValueError::new_err(format!("`{arg}` must have shape ({n}, {n}), got {:?}", a.shape())));
            }
        }
        let (p, q) = (contiguous("phi", phi.as_slice(), phi.is_c_contiguous())?, contiguous("q_d", q_d.as_slice(), q_d.is_c_contiguous())?);
        let t = t.unwrap_or(self.kf.t());
        self.kf.predict_to(t, p, q).map_err(to_py_err)
    }

    fn update<'py>(&mut self, py: Python<'py>, t: f64, z: PyReadonlyArray1<'_, f64>, h: PyReadonlyArray2<'_, f64>, r: PyReadonlyArray2<'_, f64>, label: &str) -> PyResult<Bound<'py, PyDict>> {
        let o = self.kf.update(t, &vector("z", &z)?, &mat("h", &h)?, &mat("r", &r)?, label).map_err(to_py_err)?;
        outcome_to_py(py, o)
    }

    fn update_sequential<'py>(&mut self, py: Python<'py>, t: f64, z: PyReadonlyArray1<'_, f64>, h: PyReadonlyArray2<'_, f64>, r_diag: PyReadonlyArray1<'_, f64>, label: &str) -> PyResult<Bound<'py, PyDict>> {
        let o = self.kf.update_sequential(t, &vector("z", &z)?, &mat("h", &h)?, slice1("r_diag", &r_diag)?, label).map_err(to_py_err)?;
        outcome_to_py(py, o)
    }

    /// Batch run (GIL released); see `schuler.estimation.run_filter`.
    #[pyo3(signature = (t, phi_seq, qd_seq, meas_epoch, z, h, r, *, sequential, accumulate, labels))]
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t: PyReadonlyArray1<'_, f64>,
        phi_seq: PyReadonlyArray3<'_, f64>,
        qd_seq: PyReadonlyArray3<'_, f64>,
        meas_epoch: Vec<usize>,
        z: PyReadonlyArray2<'_, f64>,
        h: PyReadonlyArray3<'_, f64>,
        r: PyReadonlyArray3<'_, f64>,
        sequential: bool,
        accumulate: &str,
        labels: Vec<String>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.kf.n();
        let (phi, ps) = slab("phi_seq", &phi_seq)?;
        let (qd, qs) = slab("qd_seq", &qd_seq)?;
        if ps[1..] != [n, n] || qs[1..] != [n, n] {
            return Err(PyValueError::new_err(format!("`phi_seq` and `qd_seq` must have shape (N, {n}, {n}), got {ps:?} and {qs:?}")));
        }
        let m_count = meas_epoch.len();
        let zs = z.shape();
        let m = zs[1];
        let z = contiguous("z", z.as_slice(), z.is_c_contiguous())?;
        let (hh, hs) = slab("h", &h)?;
        let (rr, rs) = slab("r", &r)?;
        if zs[0] != m_count || hs != [m_count, m, n] || rs != [m_count, m, m] || labels.len() != m_count {
            return Err(PyValueError::new_err(format!(
                "with {m_count} measurement epochs `z` must have shape ({m_count}, m), `h` ({m_count}, m, {n}), `r` ({m_count}, m, m) and `labels` {m_count} names, got {zs:?}, {hs:?}, {rs:?}, {}",
                labels.len()
            )));
        }
        let measurements = (0..m_count)
            .map(|j| MeasurementRecord { epoch: meas_epoch[j], z: &z[j * m..(j + 1) * m], h: &hh[j * m * n..(j + 1) * m * n], r: &rr[j * m * m..(j + 1) * m * m], label: &labels[j] })
            .collect();
        let rec = Record { t: slice1("t", &t)?, phi, q_d: qd, measurements, sequential, accumulation: parse_accumulation(accumulate)? };
        let kf = &mut self.kf;
        let out = py.detach(|| run(kf, &rec)).map_err(to_py_err)?;
        let k = out.epoch.len();
        let d = PyDict::new(py);
        d.set_item("epoch", out.epoch)?;
        d.set_item("x_post", rows_to_py(py, out.x_post, n)?)?;
        d.set_item("p_post", blocks_to_py(py, out.p_post, k, n, n)?)?;
        d.set_item("corrections", rows_to_py(py, out.corrections, n)?)?;
        Ok(d)
    }

    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.kf.x().as_slice().to_vec())
    }
    #[getter(P)]
    fn p<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, self.kf.p())
    }
    #[getter]
    fn t(&self) -> f64 {
        self.kf.t()
    }
    #[getter]
    fn n(&self) -> usize {
        self.kf.n()
    }

    /// NIS of every update: dict of `t`, `nis`, `dof`, `accepted` arrays and `label` list.
    fn nis<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.kf.nis();
        let d = PyDict::new(py);
        d.set_item("t", vec_to_py(py, r.iter().map(|e| e.t).collect()))?;
        d.set_item("nis", vec_to_py(py, r.iter().map(|e| e.nis).collect()))?;
        d.set_item("dof", r.iter().map(|e| e.dof).collect::<Vec<_>>())?;
        d.set_item("accepted", r.iter().map(|e| e.accepted).collect::<Vec<_>>())?;
        d.set_item("label", r.iter().map(|e| e.label.clone()).collect::<Vec<_>>())?;
        Ok(d)
    }

    /// Measurements refused by the gate: list of dicts (t, nis, threshold, label, index).
    fn rejected<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for e in self.kf.rejected() {
            let d = PyDict::new(py);
            d.set_item("t", e.t)?;
            d.set_item("nis", e.nis)?;
            d.set_item("threshold", e.threshold)?;
            d.set_item("label", &e.label)?;
            d.set_item("index", e.index)?;
            l.append(d)?;
        }
        Ok(l)
    }

    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        history_to_py(py, self.kf.history())
    }

    /// RTS smoothing of the stored history (GIL released).
    fn smooth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let h = self.kf.history();
        let s = py.detach(|| smooth(h)).map_err(to_py_err)?;
        smoothed_to_py(py, s)
    }
}

/// RTS smoother over history arrays (`t` (N,), `phi` (N, n, n), row 0 unused, `x_*` (N, n),
/// `p_*` (N, n, n)).
#[pyfunction]
fn estimation_rts_smooth<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'_, f64>,
    phi: PyReadonlyArray3<'_, f64>,
    x_prior: PyReadonlyArray2<'_, f64>,
    p_prior: PyReadonlyArray3<'_, f64>,
    x_post: PyReadonlyArray2<'_, f64>,
    p_post: PyReadonlyArray3<'_, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = slice1("t", &t)?;
    let k = t.len();
    let n = x_post.shape()[1];
    let (ph, ps) = slab("phi", &phi)?;
    let (pp, pps) = slab("p_prior", &p_prior)?;
    let (pq, pqs) = slab("p_post", &p_post)?;
    let want = [k, n, n];
    if ps != want || pps != want || pqs != want || x_prior.shape() != [k, n] || x_post.shape() != [k, n] {
        return Err(PyValueError::new_err(format!("history arrays must have shapes t ({k},), phi/p_prior/p_post ({k}, {n}, {n}), x_prior/x_post ({k}, {n})")));
    }
    let xp = contiguous("x_prior", x_prior.as_slice(), x_prior.is_c_contiguous())?;
    let xq = contiguous("x_post", x_post.as_slice(), x_post.is_c_contiguous())?;
    let nn = n * n;
    let s = py
        .detach(|| {
            let h: Vec<Epoch> = (0..k)
                .map(|i| Epoch {
                    t: t[i],
                    phi: (i > 0).then(|| DMatrix::from_row_slice(n, n, &ph[i * nn..(i + 1) * nn])),
                    x_prior: DVector::from_column_slice(&xp[i * n..(i + 1) * n]),
                    p_prior: DMatrix::from_row_slice(n, n, &pp[i * nn..(i + 1) * nn]),
                    x_post: DVector::from_column_slice(&xq[i * n..(i + 1) * n]),
                    p_post: DMatrix::from_row_slice(n, n, &pq[i * nn..(i + 1) * nn]),
                })
                .collect();
            smooth(&h)
        })
        .map_err(to_py_err)?;
    smoothed_to_py(py, s)
}

/// The UD filter of `schuler::estimation::ud`.
#[pyclass(name = "_UdFilter", module = "schuler._core")]
pub struct PyUdFilter {
    ud: UdFilter,
}

#[pymethods]
impl PyUdFilter {
    #[new]
    fn new(t0: f64, x0: PyReadonlyArray1<'_, f64>, p0: PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        Ok(PyUdFilter { ud: UdFilter::new(t0, vector("x0", &x0)?, &mat("p0", &p0)?).map_err(to_py_err)? })
    }
    fn predict(&mut self, phi: PyReadonlyArray2<'_, f64>, q_d: PyReadonlyArray2<'_, f64>, t: f64) -> PyResult<()> {
        let (p, q) = (mat("phi", &phi)?, mat("q_d", &q_d)?);
        self.ud.predict_to(t, &to_row_major(&p), &to_row_major(&q)).map_err(to_py_err)
    }
    fn update(&mut self, t: f64, z: PyReadonlyArray1<'_, f64>, h: PyReadonlyArray2<'_, f64>, r: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        self.ud.update(t, &vector("z", &z)?, &mat("h", &h)?, &mat("r", &r)?).map_err(to_py_err)
    }
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.ud.x().as_slice().to_vec())
    }
    #[getter(P)]
    fn p<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, &self.ud.p())
    }
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        mat_to_py(py, self.ud.u())
    }
    #[getter]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_to_py(py, self.ud.d().as_slice().to_vec())
    }
    #[getter]
    fn t(&self) -> f64 {
        self.ud.t()
    }
}

#[pyfunction]
fn estimation_chi2_quantile(probability: f64, dof: usize) -> PyResult<f64> {
    chi2_quantile(probability, dof).map_err(to_py_err)
}

fn three(arg: &str, a: &[f64]) -> PyResult<[f64; 3]> {
    a.try_into().map_err(|_| PyValueError::new_err(format!("`{arg}` must have shape (3,), got ({},)", a.len())))
}

/// `(z, H, R)` as NumPy arrays.
type Zhr<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// Measurement model `kind` at the estimated state (`lla` (3,) rad, rad, m; `v_n` (3,); `q_nb`
/// (4,) scalar first); `value` the measurement (position lla (3,), velocity (3,), attitude
/// c_nb (9,) row-major, heading (1,), height (1,), zupt (0,)); returns (z, H, R).
#[pyfunction]
#[pyo3(signature = (kind, lla, v_n, q_nb, value, sigma, lever_arm_b, w_ib_b, n_states))]
#[allow(clippy::too_many_arguments)]
fn estimation_measurement<'py>(
    py: Python<'py>,
    kind: &str,
    lla: PyReadonlyArray1<'_, f64>,
    v_n: PyReadonlyArray1<'_, f64>,
    q_nb: PyReadonlyArray1<'_, f64>,
    value: PyReadonlyArray1<'_, f64>,
    sigma: PyReadonlyArray1<'_, f64>,
    lever_arm_b: PyReadonlyArray1<'_, f64>,
    w_ib_b: PyReadonlyArray1<'_, f64>,
    n_states: usize,
) -> PyResult<Zhr<'py>> {
    let lla = three("lla", slice1("lla", &lla)?)?;
    let q = slice1("q_nb", &q_nb)?;
    if q.len() != 4 {
        return Err(PyValueError::new_err(format!("`q_nb` must have shape (4,), got ({},)", q.len())));
    }
    let nav = NavState { lat: lla[0], lon: lla[1], alt: lla[2], v_n: three("v_n", slice1("v_n", &v_n)?)?, q_nb: Quat::new(q[0], q[1], q[2], q[3]) };
    let value = slice1("value", &value)?;
    let sigma = slice1("sigma", &sigma)?;
    let lever = three("lever_arm_b", slice1("lever_arm_b", &lever_arm_b)?)?;
    let w = three("w_ib_b", slice1("w_ib_b", &w_ib_b)?)?;
    let need = |arg: &str, a: &[f64], k: usize| -> PyResult<()> {
        if a.len() == k {
            Ok(())
        } else {
            Err(PyValueError::new_err(format!("`{arg}` must have shape ({k},) for a {kind} measurement, got ({},)", a.len())))
        }
    };
    let m: Measurement = match kind {
        "position" | "velocity" | "attitude" | "zupt" => {
            need("sigma", sigma, 3)?;
            let s = [sigma[0], sigma[1], sigma[2]];
            match kind {
                "position" => {
                    need("value", value, 3)?;
                    PositionFix { lat: value[0], lon: value[1], alt: value[2], sigma: s, lever_arm_b: lever }.evaluate(&nav, n_states)
                }
                "velocity" => {
                    need("value", value, 3)?;
                    VelocityFix { v_n: [value[0], value[1], value[2]], sigma: s, lever_arm_b: lever, w_ib_b: w }.evaluate(&nav, n_states)
                }
                "attitude" => {
                    need("value", value, 9)?;
                    AttitudeFix { c_nb: Matrix3::from_row_slice(value), sigma: s }.evaluate(&nav, n_states)
                }
                _ => ZeroVelocity { sigma: s }.evaluate(&nav, n_states),
            }
        }
        "heading" | "height" => {
            need("sigma", sigma, 1)?;
            need("value", value, 1)?;
            if kind == "heading" {
                HeadingFix { yaw: value[0], sigma: sigma[0] }.evaluate(&nav, n_states)
            } else {
                HeightFix { alt: value[0], sigma: sigma[0] }.evaluate(&nav, n_states)
            }
        }
        _ => return Err(PyValueError::new_err(format!("`kind` must be one of position, velocity, attitude, zupt, heading, height, got {kind:?}"))),
    }
    .map_err(to_py_err)?;
    Ok((vec_to_py(py, m.z.as_slice().to_vec()), mat_to_py(py, &m.h)?, mat_to_py(py, &m.r)?))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyKalmanFilter>()?;
    m.add_class::<PyUdFilter>()?;
    m.add_function(wrap_pyfunction!(estimation_rts_smooth, m)?)?;
    m.add_function(wrap_pyfunction!(estimation_chi2_quantile, m)?)?;
    m.add_function(wrap_pyfunction!(estimation_measurement, m)?)?;
    Ok(())
}
