//! Noise identification from an Allan-deviation curve (IEEE Std 952-1997 Annex C).
//!
//! For rate samples in units `U` (rad/s for a gyro, m/s² for an accelerometer) the Allan
//! variance of the five standard terms is
//!
//! ```text
//! σ²(τ) = 3Q²/τ² + N²/τ + (2 ln2/π)·B² + K²·τ/3 + R²·τ²/2
//! ```
//!
//! | term | symbol, unit | rate PSD (two-sided) | ADEV slope | read at |
//! |---|---|---|---|---|
//! | quantization | Q [U·s] | (2πf)²·Q²·dt | −1 | τ = √3 s |
//! | angle/velocity random walk | N [U·√s] | N² | −½ | τ = 1 s |
//! | bias instability | B [U] | B²/(2πf), f < f0 | 0 | min = 0.6643 B |
//! | rate random walk | K [U/√s] | K²/(2πf)² | +½ | τ = 3 s |
//! | rate ramp | R [U/s] | — (y = R·t) | +1 | τ = √2 s |
//!
//! Each coefficient was re-derived: white rate of two-sided PSD N² averaged over τ has
//! variance N²/τ, and AVAR = ½E[(ȳ₂−ȳ₁)²] = N²/τ; a rate random walk y = K·W(t) gives K²τ/3;
//! a ramp gives ȳ₂−ȳ₁ = Rτ, so R²τ²/2; flicker rate of one-sided PSD h₋₁/f has AVAR
//! 2 ln2·h₋₁ and IEEE 952's two-sided B²/(2πf) is h₋₁ = B²/π, so (2 ln2/π)B²; angle
//! quantization, a white error of rms Q added to the phase, gives E[(e₂−2e₁+e₀)²]/(2τ²) =
//! 6Q²/(2τ²) = 3Q²/τ² (a quantizer of step q has Q = q/√12).

use nalgebra::{DMatrix, DVector};

use crate::error::{check_finite, Error, Result};

/// Exponents p of τ in the five model terms σ² = c·τ^p: Q, N, B, K, R.
pub const TERM_EXPONENTS: [i32; 5] = [-2, -1, 0, 1, 2];

/// `σ²/coef²` factors of the five terms at τ = 1 s: 3, 1, 2 ln2/π, 1/3, 1/2.
pub fn term_factors() -> [f64; 5] {
    [3.0, 1.0, 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI, 1.0 / 3.0, 0.5]
}

/// The five noise coefficients, in the SI units of the rate `U` (see the module table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseCoefficients {
    /// Quantization Q [U·s] (rad for a gyro, m/s for an accelerometer).
    pub quantization: f64,
    /// Angle / velocity random walk N [U·√s] (rad/√s, m/s/√s).
    pub random_walk: f64,
    /// Bias instability B [U] (rad/s, m/s²).
    pub bias_instability: f64,
    /// Rate random walk K [U/√s] (rad/s/√s, m/s²/√s).
    pub rate_random_walk: f64,
    /// Rate ramp R [U/s] (rad/s², m/s³).
    pub rate_ramp: f64,
}

impl NoiseCoefficients {
    /// The coefficients as an array in the order Q, N, B, K, R.
    pub fn to_array(&self) -> [f64; 5] {
        [self.quantization, self.random_walk, self.bias_instability, self.rate_random_walk, self.rate_ramp]
    }

    /// Builds the coefficients from the variance weights `c_j` of σ² = Σ c_j τ^{p_j}.
    fn from_variance_weights(c: [f64; 5]) -> Self {
        let f = term_factors();
        let v: Vec<f64> = c.iter().zip(f).map(|(c, f)| (c / f).sqrt()).collect();
        Self { quantization: v[0], random_walk: v[1], bias_instability: v[2], rate_random_walk: v[3], rate_ramp: v[4] }
    }

    /// Per-term Allan deviations `σ_j(τ) = coef_j·sqrt(f_j·τ^{p_j})` and their root-sum-square,
    /// row-major `(taus.len(), 6)` in the units of the rate; a NaN coefficient gives NaN.
    pub fn asymptotes(&self, taus: &[f64]) -> Vec<f64> {
        let f = term_factors();
        let c = self.to_array();
        let mut out = Vec::with_capacity(taus.len() * 6);
        for &t in taus {
            let mut total = 0.0;
            for j in 0..5 {
                let var = c[j] * c[j] * f[j] * t.powi(TERM_EXPONENTS[j]);
                out.push(var.sqrt());
                if var.is_finite() {
                    total += var;
                }
            }
            out.push(total.sqrt());
        }
        out
    }
}

/// Checks a `(taus, adev)` curve: same length ≥ 2, finite, strictly positive.
fn check_curve(taus: &[f64], adev: &[f64]) -> Result<()> {
    if taus.len() != adev.len() || taus.len() < 2 {
        return Err(Error::Shape {
            arg: "adev",
            expected: format!("the length of `taus` ({}), at least 2", taus.len()),
            got: format!("length {}", adev.len()),
        });
    }
    check_finite("taus", taus)?;
    check_finite("adev", adev)?;
    for (arg, v) in [("taus", taus), ("adev", adev)] {
        if let Some(bad) = v.iter().find(|&&x| x <= 0.0) {
            return Err(Error::OutOfRange { arg, message: format!("must be > 0, got {bad}") });
        }
    }
    Ok(())
}

/// Least squares on the chosen columns of `a` (column-scaled, SVD); `None` if rank-deficient.
fn lstsq(a: &DMatrix<f64>, b: &DVector<f64>, cols: &[usize]) -> Option<Vec<f64>> {
    let mut sub = DMatrix::zeros(a.nrows(), cols.len());
    let mut scale = vec![0.0; cols.len()];
    for (k, &j) in cols.iter().enumerate() {
        let col = a.column(j);
        scale[k] = col.norm();
        if scale[k] == 0.0 {
            return None;
        }
        sub.set_column(k, &(col / scale[k]));
    }
    let svd = sub.svd(true, true);
    let sol = svd.solve(b, 1e-12).ok()?;
    Some(sol.iter().zip(&scale).map(|(v, s)| v / s).collect())
}

/// Weighted nonnegative least-squares fit of the five-term model to an ADEV curve.
///
/// Minimises Σ_i ((σ²_i − Σ_j c_j τ_i^{p_j}) / u_i)² over c_j ≥ 0, where the standard
/// uncertainty of the Allan variance is u_i = σ²_i·sqrt(2/edf_i) (chi-squared with edf_i
/// degrees of freedom), or u_i = σ²_i (relative weighting) when `edf` is `None`. Terms with
/// `enabled[j] == false` are held at zero. The NNLS optimum is found exactly by trying every
/// support set (2⁵ = 32 small solves) and keeping the best one whose coefficients are all
/// positive; the fit is then repeated three times with the weights taken from the fitted
/// model instead of the observed points. `taus` in s, `adev` in the rate units `U`; returns the coefficients in SI.
pub fn fit_noise_model(taus: &[f64], adev: &[f64], edf: Option<&[f64]>, enabled: [bool; 5]) -> Result<NoiseCoefficients> {
    check_curve(taus, adev)?;
    if let Some(e) = edf {
        if e.len() != taus.len() {
            return Err(Error::Shape { arg: "edf", expected: format!("length {}", taus.len()), got: format!("length {}", e.len()) });
        }
        check_finite("edf", e)?;
        if let Some(bad) = e.iter().find(|&&x| x <= 0.0) {
            return Err(Error::OutOfRange { arg: "edf", message: format!("must be > 0, got {bad}") });
        }
    }
    let mut c = nnls_exhaustive(taus, adev, edf, enabled, None);
    // Weights from the observed σ² favour low points (a downward bias); refit with weights
    // from the model curve, which does not depend on each point's own scatter.
    for _ in 0..3 {
        let model: Vec<f64> = taus.iter().map(|&t| (0..5).map(|j| c[j] * t.powi(TERM_EXPONENTS[j])).sum()).collect();
        if model.iter().any(|&v| v.is_nan() || v <= 0.0) {
            break;
        }
        c = nnls_exhaustive(taus, adev, edf, enabled, Some(&model));
    }
    Ok(NoiseCoefficients::from_variance_weights(c))
}

/// Exact NNLS over all support sets; `model` (σ² per tau) sets the weights if given, else the
/// observed σ² does. Returns the variance weights c_j of σ² = Σ c_j τ^{p_j}.
fn nnls_exhaustive(taus: &[f64], adev: &[f64], edf: Option<&[f64]>, enabled: [bool; 5], model: Option<&[f64]>) -> [f64; 5] {
    let n = taus.len();
    let mut a = DMatrix::zeros(n, 5);
    let mut b = DVector::zeros(n);
    for i in 0..n {
        let var = adev[i] * adev[i];
        let scale = model.map_or(var, |m| m[i]);
        let u = match edf {
            Some(e) => scale * (2.0 / e[i]).sqrt(),
            None => scale,
        };
        b[i] = var / u;
        for j in 0..5 {
            a[(i, j)] = taus[i].powi(TERM_EXPONENTS[j]) / u;
        }
    }
    let mut best = ([0.0; 5], b.norm_squared());
    for mask in 1u32..32 {
        let cols: Vec<usize> = (0..5).filter(|&j| mask & (1 << j) != 0).collect();
        if cols.iter().any(|&j| !enabled[j]) {
            continue;
        }
        let Some(sol) = lstsq(&a, &b, &cols) else { continue };
        if sol.iter().any(|&v| v.is_nan() || v <= 0.0) {
            continue;
        }
        let mut c = [0.0; 5];
        for (k, &j) in cols.iter().enumerate() {
            c[j] = sol[k];
        }
        let resid = (&a * DVector::from_row_slice(&c) - &b).norm_squared();
        if resid < best.1 {
            best = (c, resid);
        }
    }
    best.0
}

/// Slope-line method: each coefficient is read off the straight line of its slope drawn
/// through the part of the curve whose local log-log slope is closest to it (within ±0.15;
/// else NaN). B is the curve minimum over sqrt(2 ln2/π) if the minimum is interior, else NaN.
pub fn slope_method(taus: &[f64], adev: &[f64]) -> Result<NoiseCoefficients> {
    check_curve(taus, adev)?;
    let n = taus.len();
    let slopes: Vec<f64> = (0..n - 1).map(|i| (adev[i + 1] / adev[i]).ln() / (taus[i + 1] / taus[i]).ln()).collect();
    let mut c = [f64::NAN; 5];
    for j in [0usize, 1, 3, 4] {
        let target = TERM_EXPONENTS[j] as f64 / 2.0;
        let best = slopes
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_finite())
            .min_by(|a, b| (a.1 - target).abs().total_cmp(&(b.1 - target).abs()));
        if let Some((i, s)) = best {
            if (s - target).abs() <= 0.15 {
                // the line through the geometric midpoint of the segment
                let t = (taus[i] * taus[i + 1]).sqrt();
                let var = adev[i] * adev[i + 1];
                c[j] = var * t.powi(-TERM_EXPONENTS[j]);
            }
        }
    }
    let (imin, _) = adev.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).unwrap_or((0, &0.0));
    if imin > 0 && imin < n - 1 {
        c[2] = adev[imin] * adev[imin];
    }
    Ok(NoiseCoefficients::from_variance_weights(c))
}
