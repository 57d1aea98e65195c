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

/// Correlation length, in octaves of τ, of the log Allan-variance estimates of neighbouring
/// averaging times: `ρ = exp(−|log₂(τ_i/τ_j)|/1.4)` fits the measured correlation of white rate
/// noise (0.91 one tenth of a decade apart, 0.49 one octave, 0.21 five tenths of a decade;
/// 300 seeds, `benchmarks/bench_allan_identify.py`). Used for the fit covariance.
pub const CORRELATION_OCTAVES: f64 = 1.4;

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

/// Digamma ψ(x) for x > 0: recurrence up to x ≥ 12, then the asymptotic series
/// (Abramowitz & Stegun 6.3.18); absolute error < 1e-13.
pub fn digamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 12.0 {
        acc -= 1.0 / x;
        x += 1.0;
    }
    let x2 = 1.0 / (x * x);
    acc + x.ln() - 0.5 / x - x2 * (1.0 / 12.0 - x2 * (1.0 / 120.0 - x2 * (1.0 / 252.0 - x2 * (1.0 / 240.0 - x2 / 132.0))))
}

/// Trigamma ψ′(x) for x > 0: recurrence up to x ≥ 12, then the asymptotic series
/// (Abramowitz & Stegun 6.4.12); relative error < 1e-12.
pub fn trigamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 12.0 {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    let x2 = 1.0 / (x * x);
    acc + 1.0 / x + 0.5 * x2 + (1.0 / x) * x2 * (1.0 / 6.0 - x2 * (1.0 / 30.0 - x2 * (1.0 / 42.0 - x2 * (1.0 / 30.0 - x2 * 5.0 / 66.0))))
}

/// Mean and variance of `ln(s²/σ²)` when `edf·s²/σ²` is chi-squared with `edf` degrees of
/// freedom: `ψ(edf/2) − ln(edf/2)` and `ψ′(edf/2)` (→ `−1/edf` and `2/edf` for large edf).
/// An Allan variance estimate with `edf` degrees of freedom has exactly this log scatter, which
/// does not depend on the true σ²: the reason the fit works on the log of the variance.
pub fn log_chi2_moments(edf: f64) -> (f64, f64) {
    let h = 0.5 * edf;
    (digamma(h) - h.ln(), trigamma(h))
}

/// Result of [`fit_noise_model`]: the coefficients, their uncertainty and the goodness of fit.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseFit {
    /// The fitted coefficients (0 for a term not in the selected model).
    pub coefficients: NoiseCoefficients,
    /// Variance weights `c_j` of `σ² = Σ c_j τ^{p_j}` (Q, N, B, K, R order), `U²·s^{−p_j}`.
    pub variance_weights: [f64; 5],
    /// Standard uncertainties of the variance weights from the fit covariance (the inverse of
    /// the Fisher matrix of the log-variance residuals; scaled by the residual variance when
    /// no EDF was given). For a term outside the selected model (c_j = 0): the uncertainty
    /// of c_j at 0 with the term added to the model, so `z·sd` is its upper bound. 0 for a
    /// disabled term.
    pub weight_sd: [f64; 5],
    /// Which terms the selected model holds.
    pub support: [bool; 5],
    /// χ² of the log-variance residuals with the EDF-based standard deviations; with no EDF,
    /// the plain sum of squared log residuals.
    pub chi2: f64,
    /// Degrees of freedom of the fit: points − fitted terms.
    pub dof: usize,
    /// Whether EDFs set the errors (then `chi2/dof` ≈ 1 means the model explains the curve).
    pub weighted: bool,
    /// Model error ε: the standard deviation of `ln σ²` added in quadrature to every point's
    /// EDF error so that `χ²/dof` of the fit is 1 (0 when the EDF errors alone explain the
    /// residuals; ε/2 is the relative ADEV misfit). Without EDF, NaN.
    pub model_error: f64,
}

impl NoiseFit {
    /// `chi2 / dof` (NaN if `dof == 0`).
    pub fn reduced_chi2(&self) -> f64 {
        if self.dof == 0 { f64::NAN } else { self.chi2 / self.dof as f64 }
    }

    /// Intervals `[lo, hi]` of the five coefficients for `z` standard uncertainties of the
    /// variance weights: `sqrt(max(c − z·sd, 0)/f)` to `sqrt((c + z·sd)/f)`, SI of the rate.
    /// A term outside the model gets `[0, sqrt(z·sd/f)]`; a disabled term `[0, 0]`.
    pub fn intervals(&self, z: f64) -> [(f64, f64); 5] {
        let f = term_factors();
        let mut out = [(0.0, 0.0); 5];
        for j in 0..5 {
            let (c, sd) = (self.variance_weights[j], self.weight_sd[j]);
            out[j] = (((c - z * sd).max(0.0) / f[j]).sqrt(), ((c + z * sd) / f[j]).sqrt());
        }
        out
    }
}

/// Basis `τ^{p_j}` of the five terms.
fn basis(t: f64) -> [f64; 5] {
    let mut g = [0.0; 5];
    for j in 0..5 {
        g[j] = t.powi(TERM_EXPONENTS[j]);
    }
    g
}

/// The log-variance data of a fit: `y_i = ln σ̂²_i − E[ln χ²/edf]`, their standard deviations
/// `s_i` and the Cholesky factor `L` of their covariance `C_il = s_i s_l ρ_il`,
/// `ρ_il = exp(−|log₂(τ_i/τ_l)| / CORRELATION_OCTAVES)`; residuals are whitened by `L⁻¹`, so
/// χ² = rᵀ C⁻¹ r (generalised least squares).
struct LogData {
    y: Vec<f64>,
    /// log₂ τ
    lt: Vec<f64>,
    g: Vec<[f64; 5]>,
    s: Vec<f64>,
    chol: DMatrix<f64>,
}

impl LogData {
    fn new(y: Vec<f64>, lt: Vec<f64>, g: Vec<[f64; 5]>, s: Vec<f64>) -> Result<Self> {
        let n = y.len();
        let c = DMatrix::from_fn(n, n, |i, l| s[i] * s[l] * (-(lt[i] - lt[l]).abs() / CORRELATION_OCTAVES).exp());
        let chol = c
            .cholesky()
            .ok_or_else(|| Error::OutOfRange { arg: "taus", message: "must be distinct averaging times".into() })?
            .l();
        Ok(Self { y, lt, g, s, chol })
    }

    fn with_sd(&self, s: Vec<f64>) -> Result<Self> {
        Self::new(self.y.clone(), self.lt.clone(), self.g.clone(), s)
    }

    /// `L⁻¹ v`
    fn whiten(&self, v: DVector<f64>) -> DVector<f64> {
        self.chol.solve_lower_triangular(&v).unwrap_or_else(|| DVector::from_element(v.len(), f64::NAN))
    }

    fn residuals(&self, c: &[f64; 5]) -> DVector<f64> {
        DVector::from_fn(self.y.len(), |i, _| self.y[i] - model_at(c, &self.g[i]).ln())
    }

    fn chi2(&self, c: &[f64; 5]) -> f64 {
        self.whiten(self.residuals(c)).norm_squared()
    }

    /// Covariance `(J̃ᵀJ̃)⁻¹` of the variance weights of `cols` at `c`, `J̃ = L⁻¹J`,
    /// `J_ia = τ_i^{p_a} / M_i`. `None` if singular.
    fn covariance(&self, c: &[f64; 5], cols: &[usize]) -> Option<DMatrix<f64>> {
        let (n, k) = (self.y.len(), cols.len());
        let mut j = DMatrix::zeros(n, k);
        for i in 0..n {
            let m = model_at(c, &self.g[i]);
            for (a, &col) in cols.iter().enumerate() {
                j[(i, a)] = self.g[i][col] / m;
            }
        }
        let jw = self.chol.solve_lower_triangular(&j)?;
        (jw.transpose() * jw).try_inverse()
    }

    /// Levenberg–Marquardt in `θ_j = ln c_j` over the terms `cols` (positivity built in).
    /// `None` if a term's share of the model falls below 1e-9 at every τ (its optimum is at
    /// c_j = 0: the support without it gives the same fit) or the iteration fails.
    fn fit_support(&self, cols: &[usize]) -> Option<([f64; 5], f64)> {
        let (n, k) = (self.y.len(), cols.len());
        // start: each term at 1/k of the largest value that stays below every data point
        let mut c = [0.0; 5];
        for &j in cols {
            let cap = (0..n).map(|i| self.y[i].exp() / self.g[i][j]).fold(f64::INFINITY, f64::min);
            c[j] = cap / k as f64;
        }
        if cols.iter().any(|&j| !(c[j].is_finite() && c[j] > 0.0)) {
            return None;
        }
        let mut chi2 = self.chi2(&c);
        let mut lambda = 1e-3;
        for _ in 0..500 {
            let r = self.whiten(self.residuals(&c));
            let mut jac = DMatrix::zeros(n, k);
            for i in 0..n {
                let m = model_at(&c, &self.g[i]);
                for (a, &j) in cols.iter().enumerate() {
                    jac[(i, a)] = -c[j] * self.g[i][j] / m;
                }
            }
            let jac = self.chol.solve_lower_triangular(&jac)?;
            let jtj = jac.transpose() * &jac;
            let jtr = jac.transpose() * r;
            let mut accepted = false;
            for _ in 0..30 {
                let mut a = jtj.clone();
                for d in 0..k {
                    a[(d, d)] += lambda * jtj[(d, d)].max(1e-300);
                }
                let step = a.lu().solve(&(-&jtr))?;
                let mut trial = c;
                for (idx, &j) in cols.iter().enumerate() {
                    trial[j] = c[j] * step[idx].clamp(-30.0, 30.0).exp();
                }
                let t2 = self.chi2(&trial);
                if t2.is_finite() && t2 <= chi2 {
                    let done = chi2 - t2 <= 1e-13 * chi2.max(1e-300) && step.amax() < 1e-9;
                    c = trial;
                    chi2 = t2;
                    lambda = (lambda / 3.0).max(1e-12);
                    accepted = true;
                    if done {
                        return self.check_shares(c, cols).map(|c| (c, chi2));
                    }
                    break;
                }
                lambda *= 4.0;
            }
            if !accepted {
                break; // no descent left: at the optimum to rounding
            }
        }
        self.check_shares(c, cols).map(|c| (c, chi2))
    }

    fn check_shares(&self, c: [f64; 5], cols: &[usize]) -> Option<[f64; 5]> {
        for &j in cols {
            let share = (0..self.y.len()).map(|i| c[j] * self.g[i][j] / model_at(&c, &self.g[i])).fold(0.0, f64::max);
            if share.is_nan() || share < 1e-9 {
                return None;
            }
        }
        Some(c)
    }
}

/// Fit of the five-term model to an ADEV curve on the log of the Allan variance.
///
/// Minimises `χ² = Σ_i ((ln σ̂²_i − b_i − ln Σ_j c_j τ_i^{p_j}) / s_i)²` over `c_j ≥ 0`, where
/// `b_i, s_i²` = [`log_chi2_moments`]`(edf_i)` are the mean and variance of the log of a
/// chi-squared variance estimate with `edf_i` degrees of freedom (≈ −1/edf, 2/edf); without
/// `edf`, `b_i = 0, s_i = 1`. The log residual has the same spread wherever the model sits,
/// so the fit has no pull towards overshooting or undershooting the data (the variance-space
/// fit it replaces weighted points by the model itself, which made overshoot cheap and put
/// the curve 3–15× above the data: see docs/allan.md). Every support set of the enabled terms
/// is fitted by Levenberg–Marquardt in `ln c_j` (positivity exact); a set whose optimum
/// drives a term to zero is dropped (the smaller set gives the same fit), and the model kept
/// is the one with the least `χ² + k·ln n` (Schwarz: a term must lower χ² by more than ln n
/// to be kept). `taus` in s, `adev` in the rate units `U`; coefficients in SI of `U`.
pub fn fit_noise_model(taus: &[f64], adev: &[f64], edf: Option<&[f64]>, enabled: [bool; 5]) -> Result<NoiseFit> {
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
    let n = taus.len();
    let mut y = Vec::with_capacity(n);
    let mut var_edf = Vec::with_capacity(n);
    for i in 0..n {
        let (b, v) = edf.map_or((0.0, 1.0), |e| log_chi2_moments(e[i]));
        y.push((adev[i] * adev[i]).ln() - b);
        var_edf.push(v);
    }
    let lt: Vec<f64> = taus.iter().map(|t| t.log2()).collect();
    let g: Vec<[f64; 5]> = taus.iter().map(|&t| basis(t)).collect();
    let base = LogData::new(y, lt, g, var_edf.iter().map(|v| v.sqrt()).collect())?;
    let (mut c, mut cols) = select_model(&base, enabled, n, edf.is_some())?;
    let chi2_edf = base.chi2(&c);
    let mut data = base.with_sd(base.s.clone())?;
    let mut model_error = if edf.is_some() { 0.0 } else { f64::NAN };
    if edf.is_some() && n > cols.len() && chi2_edf > (n - cols.len()) as f64 {
        // The EDF errors alone do not explain the residuals: the five-term model misses the
        // curve (a band-limited flicker, a quantizer input moving less than one LSB per
        // sample, ...). Without a model-error term the most precise points (short τ, EDF
        // ~1e5) pull the whole fit to their misfit. ε² is added to every point's variance
        // (same correlation) and solved for χ²(ε) = dof by bisection, alternating with the fit.
        for _ in 0..20 {
            let dof = (n - cols.len()) as f64;
            let r = base.residuals(&c);
            let excess = |e2: f64| -> Result<f64> {
                let d = base.with_sd(var_edf.iter().map(|v| (v + e2).sqrt()).collect())?;
                Ok(d.whiten(r.clone()).norm_squared() - dof)
            };
            if excess(0.0)? <= 0.0 {
                break;
            }
            let (mut lo, mut hi) = (0.0, r.norm_squared() / dof + 1.0);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if excess(mid)? > 0.0 { lo = mid } else { hi = mid }
            }
            let e = hi.sqrt();
            let converged = (e - model_error).abs() <= 1e-4 * e;
            model_error = e;
            data = base.with_sd(var_edf.iter().map(|v| (v + hi).sqrt()).collect())?;
            (c, cols) = select_model(&data, enabled, n, true)?;
            if converged {
                break;
            }
        }
    }
    // goodness of fit against the EDF errors alone (or the plain χ² without EDF)
    let chi2 = base.chi2(&c);
    let dof = n - cols.len();
    let scale = if edf.is_some() || dof == 0 { 1.0 } else { chi2 / dof as f64 };
    let mut sd = [0.0; 5];
    if let Some(inv) = data.covariance(&c, &cols) {
        for (a, &j) in cols.iter().enumerate() {
            sd[j] = (inv[(a, a)].max(0.0) * scale).sqrt();
        }
    } else {
        for &j in &cols {
            sd[j] = f64::INFINITY;
        }
    }
    for j in (0..5).filter(|&j| enabled[j] && !cols.contains(&j)) {
        let mut with = cols.clone();
        with.push(j);
        sd[j] = match data.covariance(&c, &with) {
            Some(inv) => (inv[(cols.len(), cols.len())].max(0.0) * scale).sqrt(),
            None => f64::INFINITY,
        };
    }
    let mut support = [false; 5];
    for &j in &cols {
        support[j] = true;
    }
    Ok(NoiseFit {
        coefficients: NoiseCoefficients::from_variance_weights(c),
        variance_weights: c,
        weight_sd: sd,
        support,
        chi2,
        dof,
        weighted: edf.is_some(),
        model_error,
    })
}

fn model_at(c: &[f64; 5], g: &[f64; 5]) -> f64 {
    (0..5).map(|j| c[j] * g[j]).sum()
}

/// Fits every support set of the enabled terms and keeps the best by Schwarz's criterion.
fn select_model(data: &LogData, enabled: [bool; 5], n: usize, weighted: bool) -> Result<([f64; 5], Vec<usize>)> {
    let mut best: Option<([f64; 5], f64, Vec<usize>)> = None;
    let penalty = (n as f64).ln();
    for mask in 1u32..32 {
        let cols: Vec<usize> = (0..5).filter(|&j| mask & (1 << j) != 0).collect();
        if cols.iter().any(|&j| !enabled[j]) || cols.len() >= n {
            continue;
        }
        let Some((c, chi2)) = data.fit_support(&cols) else { continue };
        // Schwarz (BIC): χ² + k·ln n with known (EDF) errors, n·ln(χ²/n) + k·ln n when the
        // scatter is unknown. Akaike's 2k kept a rate random walk on a 10-minute record whose
        // ADEV rose 10 % over 10–60 s by chance (neighbouring τ are correlated, so χ² drops
        // more than for independent points when a term follows such a wiggle).
        let score = if weighted { chi2 } else { n as f64 * (chi2.max(1e-300) / n as f64).ln() } + penalty * cols.len() as f64;
        if best.as_ref().is_none_or(|b| score < b.1) {
            best = Some((c, score, cols));
        }
    }
    best.map(|(c, _, cols)| (c, cols))
        .ok_or_else(|| Error::NoConvergence { what: "Allan noise fit", message: "no enabled term fits the curve".into() })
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
