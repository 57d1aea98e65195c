//! Equivalent degrees of freedom (EDF) of the deviation estimators, for chi-squared confidence
//! intervals `edf·s²/χ²_{1−p/2}(edf) ≤ σ² ≤ edf·s²/χ²_{p/2}(edf)` (NIST SP1065 eq. 45).
//!
//! Noise types are named by `α`, the exponent of the one-sided rate PSD `S_y(f) ∝ f^α`:
//! `α = 2` white phase (angle quantization), `1` flicker phase, `0` white rate (angle/velocity
//! random walk), `−1` flicker rate (bias instability), `−2` random-walk rate (rate random walk),
//! `−3`, `−4` (Hadamard only).
//!
//! [`edf_greenhall`] is the general algorithm of C. A. Greenhall and W. J. Riley, "Uncertainty of
//! stability variances based on finite differences", 35th PTTI (2003), eqs. 7–13 and tables 1–3;
//! Stable32 uses it. [`edf_simple`] is the older closed-form table for the overlapping ADEV
//! (NIST SP1065 Table 5).

use crate::allan::dev::Deviation;
use crate::error::{Error, Result};

/// Greenhall's `sw(t)` (eq. 7): the generalized autocovariance kernel of noise type `alpha`.
fn sw(t: f64, alpha: i32) -> f64 {
    let tl = |p: i32| if t == 0.0 { 0.0 } else { t.powi(p) * t.abs().ln() };
    match alpha {
        2 => -t.abs(),
        1 => tl(2),
        0 => t.abs().powi(3),
        -1 => tl(4),
        -2 => t.abs().powi(5),
        -3 => tl(6),
        _ => t.abs().powi(7), // -4
    }
}

/// `sx(t)` (eq. 8): the kernel after the averaging filter of factor `f` (`None` = F → ∞).
fn sx(t: f64, f: Option<f64>, alpha: i32) -> f64 {
    match f {
        None => sw(t, alpha + 2),
        Some(f) => f * f * (2.0 * sw(t, alpha) - sw(t - 1.0 / f, alpha) - sw(t + 1.0 / f, alpha)),
    }
}

/// `sz(t)` (eq. 9): the kernel after the `d`-th difference, Σ_k (−1)^k C(2d, d+k) sx(t+k).
fn sz(t: f64, f: Option<f64>, alpha: i32, d: usize) -> f64 {
    let d = d as i32;
    let mut binom = 1.0; // C(2d, 0)
    let mut total = 0.0;
    for j in 0..=2 * d {
        let k = j - d;
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        total += sign * binom * sx(t + k as f64, f, alpha);
        binom = binom * (2 * d - j) as f64 / (j + 1) as f64;
    }
    total
}

/// `BasicSum` (eq. 10).
fn basic_sum(j: f64, m_big: f64, s: f64, f: Option<f64>, alpha: i32, d: usize) -> f64 {
    let mut total = sz(0.0, f, alpha, d).powi(2) + (1.0 - j / m_big) * sz(j / s, f, alpha, d).powi(2);
    let mut i = 1.0;
    while i < j {
        total += 2.0 * (1.0 - i / m_big) * sz(i / s, f, alpha, d).powi(2);
        i += 1.0;
    }
    total
}

/// Greenhall table 1 (modified variances): (a0, a1) by alpha row (2..−4) and d column (1..3).
fn table1(alpha: i32, d: usize) -> Option<(f64, f64)> {
    let t: [[(f64, f64); 3]; 7] = [
        [(2.0 / 3.0, 1.0 / 3.0), (7.0 / 9.0, 1.0 / 2.0), (22.0 / 25.0, 2.0 / 3.0)],
        [(0.840, 0.345), (0.997, 0.616), (1.141, 0.843)],
        [(1.079, 0.368), (1.033, 0.607), (1.184, 0.848)],
        [(f64::NAN, f64::NAN), (1.048, 0.534), (1.180, 0.816)],
        [(f64::NAN, f64::NAN), (1.302, 0.535), (1.175, 0.777)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.194, 0.703)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.489, 0.702)],
    ];
    let v = t[(2 - alpha) as usize][d - 1];
    (!v.0.is_nan()).then_some(v)
}

/// Greenhall table 2 (unmodified variances): (a0, a1).
fn table2(alpha: i32, d: usize) -> Option<(f64, f64)> {
    let t: [[(f64, f64); 3]; 7] = [
        [(3.0 / 2.0, 1.0 / 2.0), (35.0 / 18.0, 1.0), (231.0 / 100.0, 3.0 / 2.0)],
        [(78.6, 25.2), (790.0, 410.0), (9950.0, 6520.0)],
        [(2.0 / 3.0, 1.0 / 6.0), (2.0 / 3.0, 1.0 / 3.0), (7.0 / 9.0, 1.0 / 2.0)],
        [(f64::NAN, f64::NAN), (0.852, 0.375), (0.997, 0.617)],
        [(f64::NAN, f64::NAN), (1.079, 0.368), (1.033, 0.607)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.053, 0.553)],
        [(f64::NAN, f64::NAN), (f64::NAN, f64::NAN), (1.302, 0.535)],
    ];
    let v = t[(2 - alpha) as usize][d - 1];
    (!v.0.is_nan()).then_some(v)
}

/// Greenhall table 3 (flicker phase, unmodified): (b0, b1) by d.
fn table3(d: usize) -> (f64, f64) {
    [(6.0, 4.0), (15.23, 12.0), (47.8, 40.0)][d - 1]
}

/// Refuses a noise exponent that the estimator cannot see (α + 2d ≤ 1) or outside −4..=2.
fn check_alpha(alpha: i32, d: usize) -> Result<()> {
    if (-4..=2).contains(&alpha) && alpha + 2 * d as i32 > 1 {
        Ok(())
    } else {
        Err(Error::OutOfRange {
            arg: "alpha",
            message: format!("noise exponent must lie in {}..=2 for a difference of order {d}, got {alpha}", 2 - 2 * d as i32),
        })
    }
}

/// EDF of the deviation `kind` (any but [`Deviation::Total`], see [`edf_total`]) at factor `m`
/// from `n_phase` phase points, for a noise of rate-PSD exponent `alpha` (Greenhall–Riley 2003;
/// `J_max = 100`).
pub fn edf_greenhall(kind: Deviation, alpha: i32, m: usize, n_phase: usize) -> Result<f64> {
    let d = kind.order();
    check_alpha(alpha, d)?;
    if m == 0 || kind.terms(n_phase, m) == 0 {
        return Err(Error::OutOfRange { arg: "m", message: format!("averaging factor {m} leaves no term for {n_phase} phase points") });
    }
    match kind {
        Deviation::Total => {
            return Err(Error::OutOfRange { arg: "kind", message: "Greenhall's EDF does not cover the total deviation; use edf_total".into() })
        }
        Deviation::Parabolic | Deviation::StdDev | Deviation::HadamardTotal => {
            return Err(Error::OutOfRange { arg: "kind", message: "no EDF is implemented for pdev, stddev and htotdev".into() })
        }
        _ => {}
    }
    // TVAR is MVAR times τ²/3: the same chi-squared statistic
    let modified = matches!(kind, Deviation::Modified | Deviation::Time);
    let (mf, nf, df) = (m as f64, n_phase as f64, d as f64);
    // stride factor: S = m for overlapping starts (one sample apart), 1 for starts m apart
    let s = if kind.overlapping() { mf } else { 1.0 };
    let f_fac = if modified { 1.0 } else { mf };
    let l = mf / f_fac + mf * df;
    let m_big = 1.0 + (s * (nf - l) / mf).floor();
    let j = m_big.min((df + 1.0) * s);
    let j_max = 100.0;
    let r = m_big / s;
    let inv = if modified {
        if j <= j_max {
            basic_sum(j, m_big, s, Some(1.0), alpha, d) / (sz(0.0, Some(1.0), alpha, d).powi(2) * m_big)
        } else if r > df + 1.0 {
            let (a0, a1) = table1(alpha, d).ok_or_else(untabulated)?;
            (a0 - a1 / r) / r
        } else {
            let mp = j_max / r;
            basic_sum(j_max, j_max, mp, Some(1.0), alpha, d) / (sz(0.0, Some(1.0), alpha, d).powi(2) * j_max)
        }
    } else if alpha <= 0 {
        if j <= j_max {
            let fp = if mf * (df + 1.0) <= j_max { Some(mf) } else { None };
            basic_sum(j, m_big, s, fp, alpha, d) / (sz(0.0, fp, alpha, d).powi(2) * m_big)
        } else if r > df + 1.0 {
            let (a0, a1) = table2(alpha, d).ok_or_else(untabulated)?;
            (a0 - a1 / r) / r
        } else {
            let mp = j_max / r;
            basic_sum(j_max, j_max, mp, None, alpha, d) / (sz(0.0, None, alpha, d).powi(2) * j_max)
        }
    } else if alpha == 1 {
        if j <= j_max {
            basic_sum(j, m_big, s, Some(mf), 1, d) / (sz(0.0, Some(mf), 1, d).powi(2) * m_big)
        } else {
            let (b0, b1) = table3(d);
            let scale = (b0 + b1 * mf.ln()).powi(2);
            if r > df + 1.0 {
                let (a0, a1) = table2(1, d).ok_or_else(untabulated)?;
                (a0 - a1 / r) / (scale * r)
            } else {
                let mp = j_max / r;
                basic_sum(j_max, j_max, mp, Some(mp), 1, d) / (scale * j_max)
            }
        }
    } else {
        // alpha = 2, unmodified: eq. for white phase; for r ≤ d use the exact basic sum.
        if r.ceil() > df {
            let a0 = binom(4 * d, 2 * d) / binom(2 * d, d).powi(2);
            (a0 - (df / 2.0) / r) / m_big
        } else {
            basic_sum(j, m_big, s, Some(mf), 2, d) / (sz(0.0, Some(mf), 2, d).powi(2) * m_big)
        }
    };
    Ok(1.0 / inv)
}

/// Error for a (d, alpha) pair the tables do not cover (unreachable after `check_alpha`).
fn untabulated() -> Error {
    Error::OutOfRange { arg: "alpha", message: "no Greenhall table entry for this noise type".into() }
}

/// Binomial coefficient C(n, k) as f64.
fn binom(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// EDF of the overlapping Allan deviation from the closed forms of NIST SP1065 Table 5
/// (`n_phase` = N phase points, factor `m`, `alpha` in 2, 1, 0, −1, −2).
pub fn edf_simple(alpha: i32, m: usize, n_phase: usize) -> Result<f64> {
    check_alpha(alpha, 2)?;
    if m == 0 || 2 * m >= n_phase {
        return Err(Error::OutOfRange { arg: "m", message: format!("averaging factor {m} leaves no term for {n_phase} phase points") });
    }
    let (n, m) = (n_phase as f64, m as f64);
    Ok(match alpha {
        2 => (n + 1.0) * (n - 2.0 * m) / (2.0 * (n - m)),
        1 => (((n - 1.0) / (2.0 * m)).ln() * ((2.0 * m + 1.0) * (n - 1.0) / 4.0).ln()).sqrt().exp(),
        0 => (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * (4.0 * m * m / (4.0 * m * m + 5.0)),
        -1 if m == 1.0 => 2.0 * (n - 2.0) / (2.3 * n - 4.9),
        -1 => 5.0 * n * n / (4.0 * m * (n + 3.0 * m)),
        _ => (n - 2.0) / (m * (n - 3.0).powi(2)) * ((n - 1.0).powi(2) - 3.0 * m * (n - 1.0) + 4.0 * m * m),
    })
}

/// EDF of the total deviation at factor `m` from `n_phase` phase points (record length
/// `T = (n_phase − 1)·τ0`) for white (`alpha = 0`), flicker (`−1`) or random-walk (`−2`) rate
/// noise: `b·T/τ − c` with (b, c) = (1.50, 0), (1.17, 0.22), (0.93, 0.36) (NIST SP1065 §5.2.11,
/// Table 11; Howe & Greenhall). Phase noises (alpha > 0) are not covered.
pub fn edf_total(alpha: i32, m: usize, n_phase: usize) -> Result<f64> {
    let (b, c) = match alpha {
        0 => (1.50, 0.0),
        -1 => (1.17, 0.22),
        -2 => (0.93, 0.36),
        _ => {
            return Err(Error::OutOfRange {
                arg: "alpha",
                message: format!("the total-deviation EDF covers rate noises alpha = 0, -1, -2 only, got {alpha}"),
            })
        }
    };
    if m == 0 || Deviation::Total.terms(n_phase, m) == 0 {
        return Err(Error::OutOfRange { arg: "m", message: format!("averaging factor {m} leaves no term for {n_phase} phase points") });
    }
    Ok(b * (n_phase - 1) as f64 / m as f64 - c)
}
