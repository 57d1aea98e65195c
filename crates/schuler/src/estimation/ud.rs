//! The UD-factorized Kalman filter: `P = U D Uᵀ` with `U` unit upper triangular and `D`
//! diagonal, for long or badly conditioned runs.
//!
//! * measurement update: Bierman's scalar update (Bierman, *Factorization Methods for Discrete
//!   Sequential Estimation*, 1977, §V.3), one scalar of `z` at a time; a full `R` is first
//!   decorrelated with its Cholesky factor (`z' = L⁻¹ z`, `H' = L⁻¹ H`, `R' = I`);
//! * time update: Thornton's modified weighted Gram–Schmidt (MWGS) orthogonalization of
//!   `W = [Φ U | U_q]` with weights `diag(D, D_q)`, `Q_d = U_q D_q U_qᵀ` (Thornton & Bierman
//!   1977; Grewal & Andrews, *Kalman Filtering*, §6.6).
//!
//! `D` stays non-negative by construction, so `P` stays positive semi-definite where the
//! covariance forms (`(I − KH)P` and even Joseph's) lose definiteness in float64: see the
//! conditioning test (a precise measurement, `R = δ² I` with `δ = 1e-8`, of a poorly
//! determined state, the example of Dyer & McReynolds / Grewal & Andrews) in
//! `tests/estimation_filter.rs`. On well-conditioned problems it gives the numbers of
//! [`crate::estimation::kalman::KalmanFilter`] (to 1e-10 relative, tested).

use nalgebra::{DMatrix, DVector};

use crate::error::{check_finite, Error, Result};
use crate::estimation::kalman::{check_covariance, check_flat, check_measurement, check_square, check_symmetric, symmetrize};

/// `P = U D Uᵀ` of a symmetric positive semi-definite `p` (pivots ≤ 0 are set to 0 with a
/// zero column of `U` above the diagonal).
pub fn ud_factor(p: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let n = p.nrows();
    let mut u = DMatrix::identity(n, n);
    let mut d = DVector::zeros(n);
    let mut a = p.clone();
    for j in (0..n).rev() {
        let dj = a[(j, j)];
        if dj > 0.0 {
            d[j] = dj;
            for i in 0..j {
                u[(i, j)] = a[(i, j)] / dj;
            }
            for k in 0..j {
                for i in 0..=k {
                    a[(i, k)] -= u[(i, j)] * dj * u[(k, j)];
                }
            }
        }
    }
    (u, d)
}

/// The UD filter.
#[derive(Debug, Clone)]
pub struct UdFilter {
    x: DVector<f64>,
    u: DMatrix<f64>,
    d: DVector<f64>,
    t: f64,
    w: Vec<f64>,
}

impl UdFilter {
    /// A filter at `t0` with `x0` (n,) and `p0` (n, n) symmetric positive definite.
    pub fn new(t0: f64, x0: DVector<f64>, p0: &DMatrix<f64>) -> Result<UdFilter> {
        check_finite("t0", &[t0])?;
        let n = x0.len();
        if n == 0 {
            return Err(Error::Shape { arg: "x0", expected: "at least one state".into(), got: "length 0".into() });
        }
        check_finite("x0", x0.as_slice())?;
        check_covariance("p0", p0, n)?;
        let mut p = p0.clone();
        symmetrize(&mut p);
        let (u, d) = ud_factor(&p);
        Ok(UdFilter { x: x0, u, d, t: t0, w: Vec::new() })
    }

    pub fn n(&self) -> usize {
        self.x.len()
    }
    pub fn x(&self) -> &DVector<f64> {
        &self.x
    }
    pub fn t(&self) -> f64 {
        self.t
    }
    /// The unit upper-triangular factor.
    pub fn u(&self) -> &DMatrix<f64> {
        &self.u
    }
    /// The diagonal factor (non-negative).
    pub fn d(&self) -> &DVector<f64> {
        &self.d
    }
    /// `P = U D Uᵀ`.
    pub fn p(&self) -> DMatrix<f64> {
        let ud = &self.u * DMatrix::from_diagonal(&self.d);
        ud * self.u.transpose()
    }

    /// Thornton time update to time `t` (≥ filter time) with row-major `phi`, `q_d` (n·n).
    pub fn predict_to(&mut self, t: f64, phi: &[f64], q_d: &[f64]) -> Result<()> {
        let n = self.n();
        check_finite("t", &[t])?;
        if t < self.t {
            return Err(Error::OutOfRange { arg: "t", message: format!("time {t} s is earlier than the filter time {} s", self.t) });
        }
        check_flat("phi", phi, n)?;
        check_flat("q_d", q_d, n)?;
        let phi_m = DMatrix::from_row_slice(n, n, phi);
        let q = DMatrix::from_row_slice(n, n, q_d);
        check_symmetric("q_d", &q)?;
        self.x = &phi_m * &self.x;
        let diagonal = (0..n).all(|j| (0..n).all(|i| i == j || q[(i, j)] == 0.0));
        let (uq, dq) = if diagonal { (DMatrix::identity(n, n), q.diagonal()) } else { ud_factor(&q) };
        let pu = &phi_m * &self.u;
        // W (n × 2n), row-major; weights [D, D_q]
        let m = 2 * n;
        self.w.clear();
        self.w.resize(n * m, 0.0);
        for i in 0..n {
            for j in 0..n {
                self.w[i * m + j] = pu[(i, j)];
                self.w[i * m + n + j] = uq[(i, j)];
            }
        }
        let dw: Vec<f64> = self.d.iter().chain(dq.iter()).copied().collect();
        let mut u = DMatrix::identity(n, n);
        let mut d = DVector::zeros(n);
        for k in (0..n).rev() {
            let (head, tail) = self.w.split_at_mut(k * m);
            let wk = &tail[..m];
            let sigma: f64 = wk.iter().zip(&dw).map(|(a, b)| a * a * b).sum();
            d[k] = sigma.max(0.0);
            if sigma > 0.0 {
                for i in 0..k {
                    let wi = &mut head[i * m..(i + 1) * m];
                    let s = wi.iter().zip(wk).zip(&dw).map(|((a, b), c)| a * b * c).sum::<f64>() / sigma;
                    u[(i, k)] = s;
                    for (a, b) in wi.iter_mut().zip(wk) {
                        *a -= s * b;
                    }
                }
            }
        }
        self.u = u;
        self.d = d;
        self.t = t;
        Ok(())
    }

    #[allow(clippy::needless_range_loop)] // the recursion reads as in Bierman's text
    /// Bierman's update with one scalar `z = h x + v`, `v ~ N(0, r)`, r > 0 (no checks).
    fn scalar(&mut self, z: f64, h: &[f64], r: f64) {
        let n = self.n();
        // f = Uᵀ hᵀ, v = D f
        let mut f = vec![0.0; n];
        for j in 0..n {
            f[j] = (0..=j).map(|i| self.u[(i, j)] * h[i]).sum();
        }
        let v: Vec<f64> = (0..n).map(|j| self.d[j] * f[j]).collect();
        let mut b = vec![0.0; n];
        let mut alpha = r + v[0] * f[0];
        self.d[0] *= r / alpha;
        b[0] = v[0];
        for j in 1..n {
            let beta = alpha;
            alpha += v[j] * f[j];
            let lambda = -f[j] / beta;
            self.d[j] *= beta / alpha;
            b[j] = v[j];
            for i in 0..j {
                let uij = self.u[(i, j)];
                self.u[(i, j)] = uij + b[i] * lambda;
                b[i] += uij * v[j];
            }
        }
        let innov = z - h.iter().zip(self.x.iter()).map(|(a, b)| a * b).sum::<f64>();
        for i in 0..n {
            self.x[i] += b[i] / alpha * innov;
        }
    }

    /// Measurement update with `z` (m,), `h` (m, n), `r` (m, m) symmetric positive definite, at
    /// time `t` (≥ the filter time). A non-diagonal `r` is decorrelated first.
    pub fn update(&mut self, t: f64, z: &DVector<f64>, h: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<()> {
        let n = self.n();
        check_finite("t", &[t])?;
        if t < self.t {
            return Err(Error::OutOfRange { arg: "t", message: format!("time {t} s is earlier than the filter time {} s", self.t) });
        }
        let m = check_measurement(n, z, h)?;
        check_square("r", r, m)?;
        check_symmetric("r", r)?;
        let diagonal = (0..m).all(|j| (0..m).all(|i| i == j || r[(i, j)] == 0.0));
        let (z, h, rd) = if diagonal {
            if let Some(i) = (0..m).find(|&i| r[(i, i)] <= 0.0) {
                return Err(Error::OutOfRange { arg: "r", message: format!("variances must be positive, got {} at index {i}", r[(i, i)]) });
            }
            (z.clone(), h.clone(), r.diagonal())
        } else {
            let l = r.clone().cholesky().ok_or_else(|| Error::OutOfRange { arg: "r", message: "must be positive definite (Cholesky factorization failed)".into() })?.l();
            let zl = l.solve_lower_triangular(z).expect("Cholesky factor is invertible");
            let hl = l.solve_lower_triangular(h).expect("Cholesky factor is invertible");
            (zl, hl, DVector::from_element(m, 1.0))
        };
        let mut row = vec![0.0; n];
        for j in 0..m {
            for i in 0..n {
                row[i] = h[(j, i)];
            }
            self.scalar(z[j], &row, rd[j]);
        }
        self.t = t;
        Ok(())
    }
}
