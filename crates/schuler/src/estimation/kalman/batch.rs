//! A filter run over a whole record: N predictions (Φ_k, Q_d,k) and measurements attached to
//! epochs, in one call (the Python `run_filter`, run without the GIL). The streaming calls
//! ([`KalmanFilter::predict_to`], [`KalmanFilter::update`]) in the same order give the same
//! numbers (tested).
//!
//! [`Accumulation::Simpson`] multiplies the transitions between measurement epochs,
//! `Φ_acc = Φ_2 Φ_1` (`Φ_1`, `Φ_2` the products over the first and second half of the
//! interval), sums `Q̄ = Σ Q_d,k` and predicts once per measurement epoch with Simpson's rule
//! for `∫ Φ(T, τ) Q_c Φ(T, τ)ᵀ dτ`:
//! `Q_acc ≈ (Q̄ + 4 Φ_2 Q̄ Φ_2ᵀ + Φ_acc Q̄ Φ_accᵀ) / 6` (positive semi-definite; exact when
//! `Φ(T, τ)` is linear in τ and the noise rate constant, e.g. constant velocity; the
//! trapezoidal `½ (Q̄ + Φ_acc Q̄ Φ_accᵀ)` is 50 % off in position there). The state is the
//! per-epoch run's only up to the gain's dependence on P; see `docs/kalman.md` for the P
//! error on the benchmark model. Only the epochs with measurements (and the last) are stored
//! in the history.

use nalgebra::{DMatrix, DVector};

use super::{Feedback, KalmanFilter};
use crate::error::{check_finite, Error, Result};

/// How predictions between measurement epochs are done.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accumulation {
    /// One covariance prediction per epoch (exact).
    None,
    /// Transition products between measurement epochs, Simpson's rule for Q.
    Simpson,
}

/// A measurement applied after prediction `epoch` (0 = at the initial time, k = after the
/// k-th prediction, at `t[k − 1]`). `h` row-major (m, n), `r` row-major (m, m); with
/// `sequential`, only the diagonal of `r` is used (scalar updates).
#[derive(Debug, Clone, Copy)]
pub struct MeasurementRecord<'a> {
    pub epoch: usize,
    pub z: &'a [f64],
    pub h: &'a [f64],
    pub r: &'a [f64],
    pub label: &'a str,
}

/// A whole record: `t` (N,) the time at the end of each prediction, `phi` N row-major (n, n)
/// blocks, `q_d` N blocks or a single one used for every epoch.
#[derive(Debug, Clone)]
pub struct Record<'a> {
    pub t: &'a [f64],
    pub phi: &'a [f64],
    pub q_d: &'a [f64],
    pub measurements: Vec<MeasurementRecord<'a>>,
    pub sequential: bool,
    pub accumulation: Accumulation,
}

/// State and covariance after each measurement epoch's update(s), and the closed-loop
/// corrections (zeros in open loop). `p_post` row-major (n, n) blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    pub epoch: Vec<usize>,
    pub x_post: Vec<f64>,
    pub p_post: Vec<f64>,
    pub corrections: Vec<f64>,
}

fn check_record(f: &KalmanFilter, rec: &Record) -> Result<()> {
    let n = f.n();
    let nn = n * n;
    let big_n = rec.t.len();
    check_finite("t", rec.t)?;
    if rec.phi.len() != big_n * nn {
        return Err(Error::Shape { arg: "phi_seq", expected: format!("shape ({big_n}, {n}, {n}) (len(t), n, n)"), got: format!("{} values", rec.phi.len()) });
    }
    if rec.q_d.len() != big_n * nn && rec.q_d.len() != nn {
        return Err(Error::Shape { arg: "qd_seq", expected: format!("shape ({big_n}, {n}, {n}) or ({n}, {n})"), got: format!("{} values", rec.q_d.len()) });
    }
    check_finite("phi_seq", rec.phi)?;
    check_finite("qd_seq", rec.q_d)?;
    let mut prev = f.t();
    for (k, &t) in rec.t.iter().enumerate() {
        if t < prev {
            return Err(Error::OutOfRange { arg: "t", message: format!("times must not decrease, t[{k}] = {t} s after {prev} s") });
        }
        prev = t;
    }
    let mut last = 0;
    for (j, m) in rec.measurements.iter().enumerate() {
        if m.epoch > big_n || m.epoch < last {
            return Err(Error::OutOfRange { arg: "meas_epoch", message: format!("must be non-decreasing in [0, {big_n}], got {} at index {j}", m.epoch) });
        }
        last = m.epoch;
        // refused up front, so a bad measurement cannot stop the run half-way
        check_finite("z", m.z)?;
        check_finite("h", m.h)?;
        check_finite("r", m.r)?;
        let dim = m.z.len();
        if m.h.len() != dim * n || m.r.len() != dim * dim {
            return Err(Error::Shape { arg: "h, r", expected: format!("({dim}, {n}) and ({dim}, {dim}) for measurement {j}"), got: format!("{} and {} values", m.h.len(), m.r.len()) });
        }
    }
    Ok(())
}

/// Closed loop: the sum of the corrections returned so far, propagated like the error they
/// removed (`s ← Φ s`, `s += correction`), and a buffer.
struct Applied(Option<DVector<f64>>, DVector<f64>);

impl Applied {
    fn propagate(&mut self, phi: &[f64]) {
        if let Some(s) = self.0.as_mut() {
            let n = s.len();
            for i in 0..n {
                self.1[i] = phi[i * n..(i + 1) * n].iter().zip(s.iter()).map(|(a, b)| a * b).sum();
            }
            std::mem::swap(s, &mut self.1);
        }
    }
}

/// Runs `f` over `rec`. The measurements of a record are residuals of the navigation solution
/// without feedback (it is computed before the run); in closed loop each is taken relative to
/// the corrected navigator, `z − H s` with `s` the propagated sum of the corrections returned so
/// far, so `corrections` are what a closed-loop navigator would have been given (their
/// propagated sum equals the open-loop estimate, tested).
pub fn run(f: &mut KalmanFilter, rec: &Record) -> Result<RunOutput> {
    check_record(f, rec)?;
    let n = f.n();
    let nn = n * n;
    let q_at = |k: usize| if rec.q_d.len() == nn { rec.q_d } else { &rec.q_d[k * nn..(k + 1) * nn] };
    let mut out = RunOutput { epoch: Vec::new(), x_post: Vec::new(), p_post: Vec::new(), corrections: Vec::new() };
    let mut mi = 0;
    let mut acc_t = DMatrix::<f64>::identity(n, n);
    let mut acc1_t = DMatrix::<f64>::identity(n, n);
    let mut acc2_t = DMatrix::<f64>::identity(n, n);
    let (mut mid, mut target_k) = (0usize, 0usize);
    let zero = vec![0.0; nn];
    let mut q_sum = DMatrix::<f64>::zeros(n, n);
    let mut q_eff = DMatrix::<f64>::zeros(n, n);
    let mut pending = 0usize;
    let mut fed = Applied((f.options().feedback == Feedback::Closed).then(|| DVector::zeros(n)), DVector::zeros(n));
    let mut scratch = super::Scratch::new(n);
    for k in 0..=rec.t.len() {
        if k > 0 {
            let (phi, q) = (&rec.phi[(k - 1) * nn..k * nn], q_at(k - 1));
            let t = rec.t[k - 1];
            match rec.accumulation {
                Accumulation::None => {
                    f.predict_unchecked(t, phi, q);
                    fed.propagate(phi);
                }
                Accumulation::Simpson => {
                    if pending == 0 {
                        let target = rec.measurements.get(mi).map_or(rec.t.len(), |m| m.epoch);
                        mid = (target + 1 - k) / 2;
                        target_k = target;
                    }
                    pending += 1;
                    let acc = if pending <= mid { &mut acc1_t } else { &mut acc2_t };
                    super::accumulate_transition(acc, phi, &mut scratch);
                    for (s, v) in q_sum.as_mut_slice().iter_mut().zip(q) {
                        *s += v;
                    }
                    if k == target_k {
                        if pending == 1 {
                            f.predict_unchecked(t, phi, q);
                            fed.propagate(phi);
                        } else {
                            // (Φ_2 Φ_1)ᵀ = Φ_1ᵀ Φ_2ᵀ
                            acc1_t.mul_to(&acc2_t, &mut acc_t);
                            // acc_t column-major = Φ_acc row-major
                            let mut q_end = q_sum.clone();
                            super::propagate_covariance(&mut q_end, acc_t.as_slice(), &zero, &mut scratch);
                            let mut q_mid = q_sum.clone();
                            super::propagate_covariance(&mut q_mid, acc2_t.as_slice(), &zero, &mut scratch);
                            q_eff.copy_from(&q_sum);
                            q_eff += q_mid * 4.0 + q_end;
                            q_eff /= 6.0;
                            let phi_acc = acc_t.as_slice().to_vec();
                            f.predict_unchecked(t, &phi_acc, q_eff.as_slice()); // symmetric: either layout
                            fed.propagate(&phi_acc);
                        }
                        acc1_t.fill_with_identity();
                        acc2_t.fill_with_identity();
                        q_sum.fill(0.0);
                        pending = 0;
                    }
                }
            }
        }
        let mut applied = false;
        let mut corr = DVector::zeros(n);
        while mi < rec.measurements.len() && rec.measurements[mi].epoch == k {
            let m = &rec.measurements[mi];
            let t = if k == 0 { f.t() } else { rec.t[k - 1] };
            let dim = m.z.len();
            let h = DMatrix::from_row_slice(dim, n, m.h);
            // closed loop: the residual of the corrected navigator
            let z = match &fed.0 {
                Some(s) => DVector::from_column_slice(m.z) - &h * s,
                None => DVector::from_column_slice(m.z),
            };
            let o = if rec.sequential {
                let rd: Vec<f64> = (0..dim).map(|i| m.r[i * dim + i]).collect();
                f.update_sequential(t, &z, &h, &rd, m.label)?
            } else {
                let r = DMatrix::from_row_slice(dim, dim, m.r);
                f.update(t, &z, &h, &r, m.label)?
            };
            if let Some(c) = o.correction {
                corr += &c;
                if let Some(s) = fed.0.as_mut() {
                    *s += c;
                }
            }
            applied = true;
            mi += 1;
        }
        if applied {
            out.epoch.push(k);
            out.x_post.extend_from_slice(f.x().as_slice());
            out.p_post.extend_from_slice(f.p().as_slice()); // symmetric
            out.corrections.extend_from_slice(corr.as_slice());
        }
    }
    Ok(out)
}

