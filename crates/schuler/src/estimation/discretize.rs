//! Discretization of `ẋ = F x + G w`, `E[w(t) w(s)ᵀ] = Q δ(t − s)`, over an interval `Δt` on
//! which `F` and `Qc = G Q Gᵀ` are constant: `x_{k+1} = Φ x_k + w_k`, `E[w_k w_kᵀ] = Q_d`,
//!
//! `Φ = exp(F Δt)`, `Q_d = ∫_0^Δt exp(F s) Qc exp(Fᵀ s) ds`.
//!
//! * [`van_loan`]: exact (to rounding) through one matrix exponential of the 2n×2n block
//!   matrix `A = [[−F, Qc], [0, Fᵀ]] Δt` (Van Loan 1978): `exp(A) = [[·, B12], [0, B22]]`,
//!   `Φ = B22ᵀ`, `Q_d = Φ B12`. The exponential is nalgebra's `Matrix::exp` (scaling and
//!   squaring with a Padé approximant, Higham 2005) on the dynamic matrix.
//! * [`series`]: `Φ ≈ I + FΔt + F²Δt²/2`, `Q_d ≈ Qc Δt + (F Qc + Qc Fᵀ) Δt²/2`; local errors
//!   `O(|FΔt|³)` in Φ and `O(|F|² Δt³ |Qc|)` in `Q_d` (the `Δt³` term of the series is
//!   `(F²Qc + 2 F Qc Fᵀ + Qc F²ᵀ) Δt³/6`).

use nalgebra::DMatrix;

use crate::{Error, Result};

fn check(f: &DMatrix<f64>, qc: &DMatrix<f64>, dt: f64) -> Result<usize> {
    let n = f.nrows();
    if f.ncols() != n {
        return Err(Error::Shape { arg: "f", expected: "a square matrix".into(), got: format!("{}×{}", f.nrows(), f.ncols()) });
    }
    if qc.nrows() != n || qc.ncols() != n {
        return Err(Error::Shape { arg: "qc", expected: format!("shape {n}×{n}"), got: format!("{}×{}", qc.nrows(), qc.ncols()) });
    }
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(Error::OutOfRange { arg: "dt", message: format!("must be finite and >= 0 (s), got {dt}") });
    }
    crate::error::check_finite("f", f.as_slice())?;
    crate::error::check_finite("qc", qc.as_slice())?;
    Ok(n)
}

/// Exact `(Φ, Q_d)` by Van Loan's method. `Q_d` is returned symmetrized (`½(Q + Qᵀ)`).
pub fn van_loan(f: &DMatrix<f64>, qc: &DMatrix<f64>, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = check(f, qc, dt)?;
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, 0), (n, n)).copy_from(&(-f * dt));
    a.view_mut((0, n), (n, n)).copy_from(&(qc * dt));
    a.view_mut((n, n), (n, n)).copy_from(&(f.transpose() * dt));
    let b = a.exp();
    let phi = b.view((n, n), (n, n)).transpose();
    let q = &phi * b.view((0, n), (n, n));
    let q = 0.5 * (&q + q.transpose());
    Ok((phi, q))
}

/// `Φ = exp(F Δt)` alone (nalgebra's scaling and squaring).
pub fn transition(f: &DMatrix<f64>, dt: f64) -> Result<DMatrix<f64>> {
    let z = DMatrix::zeros(f.nrows(), f.nrows());
    check(f, &z, dt)?;
    Ok((f * dt).exp())
}

/// Second-order series `(Φ, Q_d)` (see the module notes).
pub fn series(f: &DMatrix<f64>, qc: &DMatrix<f64>, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let n = check(f, qc, dt)?;
    let fdt = f * dt;
    let phi = DMatrix::identity(n, n) + &fdt + 0.5 * &fdt * &fdt;
    let fq = &fdt * qc;
    let q = qc * dt + 0.5 * dt * (&fq + fq.transpose());
    Ok((phi, q))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Double integrator ẍ = w, PSD q: Φ = [[1, T], [0, 1]], Q_d = q [[T³/3, T²/2], [T²/2, T]].
    #[test]
    fn double_integrator_closed_form() {
        let f = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let q = 0.3;
        let qc = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, q]);
        let t = 2.5;
        let (phi, qd) = van_loan(&f, &qc, t).unwrap();
        let want_q = [q * t * t * t / 3.0, q * t * t / 2.0, q * t * t / 2.0, q * t];
        assert!((phi[(0, 1)] - t).abs() < 1e-14 && (phi[(0, 0)] - 1.0).abs() < 1e-14 && phi[(1, 0)].abs() < 1e-14);
        for (k, w) in want_q.iter().enumerate() {
            assert!((qd[(k / 2, k % 2)] - w).abs() < 1e-13 * w.abs().max(1.0), "{k}: {} vs {w}", qd[(k / 2, k % 2)]);
        }
        // the series form is exact in Φ (F² = 0) but misses the T³/3 term of Q_d
        let (phi_s, qd_s) = series(&f, &qc, t).unwrap();
        assert!((&phi_s - &phi).amax() < 1e-15);
        assert!((qd_s[(0, 0)] - 0.0).abs() < 1e-15 && (qd_s[(0, 1)] - q * t * t / 2.0).abs() < 1e-14);
    }

    /// Gauss–Markov ẋ = −x/τ + w, PSD 2σ²/τ: Φ = e^{−T/τ}, Q_d = σ²(1 − e^{−2T/τ}).
    #[test]
    fn gauss_markov_closed_form() {
        let (sigma, tau, t) = (0.7, 30.0, 12.0);
        let f = DMatrix::from_element(1, 1, -1.0 / tau);
        let qc = DMatrix::from_element(1, 1, 2.0 * sigma * sigma / tau);
        let (phi, qd) = van_loan(&f, &qc, t).unwrap();
        assert!((phi[(0, 0)] - (-t / tau).exp()).abs() < 1e-15);
        assert!((qd[(0, 0)] - sigma * sigma * (1.0 - (-2.0 * t / tau).exp())).abs() < 1e-14);
    }

    /// Undamped oscillator (the Schuler loop): Φ a rotation by ωT; Q_d from the closed form
    /// `q ∫ [sin²(ωs)/ω², ...]`.
    #[test]
    fn oscillator_series_converges_to_van_loan() {
        let w = 1.24e-3;
        let f = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, 0.0]);
        let qc = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 1e-6]);
        let t = 600.0;
        let (phi, qd) = van_loan(&f, &qc, t).unwrap();
        assert!((phi[(0, 0)] - (w * t).cos()).abs() < 1e-13);
        assert!((phi[(0, 1)] - (w * t).sin() / w).abs() < 1e-9);
        let q11 = 1e-6 / (w * w) * (t / 2.0 - (2.0 * w * t).sin() / (4.0 * w));
        assert!((qd[(0, 0)] - q11).abs() < 1e-10 * q11, "{} vs {q11}", qd[(0, 0)]);
        // series on 1 s steps composed 600 times approaches the exact result
        let (phi1, q1) = series(&f, &qc, 1.0).unwrap();
        let mut p = DMatrix::zeros(2, 2);
        let mut ph = DMatrix::identity(2, 2);
        for _ in 0..600 {
            p = &phi1 * p * phi1.transpose() + &q1;
            ph = &phi1 * ph;
        }
        assert!((&ph - &phi).amax() < 1e-6 * 800.0);
        assert!(((p[(0, 0)] - q11) / q11).abs() < 2e-3, "{} vs {q11}", p[(0, 0)]);
    }

    #[test]
    fn shapes_refused() {
        let f = DMatrix::zeros(2, 3);
        assert!(van_loan(&f, &DMatrix::zeros(2, 2), 1.0).is_err());
        assert!(series(&DMatrix::zeros(2, 2), &DMatrix::zeros(3, 3), 1.0).is_err());
        assert!(series(&DMatrix::zeros(2, 2), &DMatrix::zeros(2, 2), -1.0).is_err());
    }
}
