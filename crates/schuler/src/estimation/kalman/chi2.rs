//! χ² quantiles for innovation gating, computed here (no statistics dependency).
//!
//! `chi2_quantile(p, k)` solves `P(k/2, x/2) = p` for `x`, with `P(a, y)` the regularized lower
//! incomplete gamma function: a Wilson–Hilferty start
//! `x0 = k (1 − 2/(9k) + z √(2/(9k)))³` (z the standard normal quantile, Acklam's rational
//! approximation), then Newton steps on `P` with the χ² density as derivative, to ~1e-14
//! relative. `P` is the power series for `y < a + 1` and Lentz's continued fraction for the
//! upper function otherwise (Numerical Recipes §6.2); `ln Γ` is Lanczos (g = 7, n = 9).

use crate::error::{Error, Result};

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; ~1e-15 relative).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // reflection: Γ(x) Γ(1 − x) = π / sin(πx)
        return (std::f64::consts::PI / (std::f64::consts::PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularized lower incomplete gamma P(a, y), a > 0, y ≥ 0.
pub fn gamma_p(a: f64, y: f64) -> f64 {
    if y <= 0.0 {
        return 0.0;
    }
    let log_pre = a * y.ln() - y - ln_gamma(a);
    if y < a + 1.0 {
        // series: P = e^{-y} y^a / Γ(a+1) Σ y^n / ((a+1)…(a+n))
        let (mut ap, mut sum, mut del) = (a, 1.0 / a, 1.0 / a);
        for _ in 0..10_000 {
            ap += 1.0;
            del *= y / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-17 {
                break;
            }
        }
        (sum.ln() + log_pre).exp()
    } else {
        // continued fraction for Q = 1 − P (modified Lentz)
        let tiny = 1e-300;
        let mut b = y + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-17 {
                break;
            }
        }
        1.0 - (log_pre.exp() * h)
    }
}

/// Standard normal quantile (Acklam's rational approximation, |relative error| < 1.2e-9; only
/// the Newton start needs it).
#[allow(clippy::excessive_precision)] // Acklam's published coefficients
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [-3.969683028665376e1, 2.209460984245205e2, -2.759285104469687e2, 1.383577518672690e2, -3.066479806614716e1, 2.506628277459239];
    const B: [f64; 5] = [-5.447609879822406e1, 1.615858368580409e2, -1.556989798598866e2, 6.680131188771972e1, -1.328068155288572e1];
    const C: [f64; 6] = [-7.784894002430293e-3, -3.223964580411365e-1, -2.400758277161838, -2.549732539343734, 4.374664141464968, 2.938163982698783];
    const D: [f64; 4] = [7.784695709041462e-3, 3.224671290700398e-1, 2.445134137142996, 3.754408661907416];
    let pl = 0.02425;
    if p < pl {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5]) / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - pl {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -normal_quantile(1.0 - p)
    }
}

/// The `p` quantile of the χ² distribution with `dof` degrees of freedom: the `x` with
/// `Pr(χ²_dof ≤ x) = p`. `p` in (0, 1), `dof` ≥ 1.
pub fn chi2_quantile(p: f64, dof: usize) -> Result<f64> {
    if !(p > 0.0 && p < 1.0) {
        return Err(Error::OutOfRange { arg: "probability", message: format!("must lie in (0, 1), got {p}") });
    }
    if dof == 0 {
        return Err(Error::OutOfRange { arg: "dof", message: "must be at least 1".into() });
    }
    let k = dof as f64;
    let a = 0.5 * k;
    let z = normal_quantile(p);
    let w = 2.0 / (9.0 * k);
    let mut x = k * (1.0 - w + z * w.sqrt()).powi(3);
    if x.is_nan() || x <= 0.0 || !x.is_finite() {
        x = 1e-3 * k;
    }
    let ln_norm = a * 2f64.ln() + ln_gamma(a);
    for _ in 0..200 {
        let f = gamma_p(a, 0.5 * x) - p;
        let pdf = ((a - 1.0) * x.ln() - 0.5 * x - ln_norm).exp();
        if pdf <= 0.0 || !pdf.is_finite() {
            break;
        }
        let mut step = f / pdf;
        // keep x positive: at most halve it in one step
        if x - step <= 0.0 {
            step = 0.5 * x;
        }
        x -= step;
        if step.abs() <= 1e-15 * x {
            return Ok(x);
        }
    }
    if (gamma_p(a, 0.5 * x) - p).abs() < 1e-12 {
        Ok(x)
    } else {
        Err(Error::NoConvergence { what: "chi2_quantile", message: format!("p = {p}, dof = {dof}") })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Abramowitz & Stegun Table 26.8 (percentage points of χ², 6 significant figures) and
    /// NIST/SEMATECH e-Handbook §1.3.6.7.4 ("upper critical values of χ²").
    #[test]
    fn table_values() {
        let table: [(f64, usize, f64); 10] = [
            (0.95, 1, 3.84146),
            (0.95, 2, 5.99146),
            (0.95, 3, 7.81473),
            (0.95, 6, 12.5916),
            (0.95, 10, 18.3070),
            (0.99, 1, 6.63490),
            (0.999, 1, 10.8276),
            (0.05, 1, 0.00393214),
            (0.975, 100, 129.561),
            (0.025, 100, 74.2219),
        ];
        for (p, k, want) in table {
            let got = chi2_quantile(p, k).unwrap();
            assert!((got - want).abs() <= 6e-6 * want, "p {p} k {k}: {got} vs {want}");
        }
    }

    /// Full double precision against `scipy.stats.chi2.ppf` (scipy 1.17.1, cephes `chdtri`,
    /// an independent implementation).
    #[test]
    fn scipy_values() {
        let v: [(f64, usize, f64); 5] = [
            (0.95, 1, 3.841458820694124),
            (0.95, 6, 12.591587243743977),
            (0.99, 3, 11.344866730144373),
            (0.001, 2, 0.002001000667167068),
            (0.9999, 21, 53.96200011641196),
        ];
        for (p, k, want) in v {
            let got = chi2_quantile(p, k).unwrap();
            assert!((got - want).abs() <= 1e-11 * want, "p {p} k {k}: {got} vs {want}");
        }
    }

    #[test]
    fn refuses_bad_probability() {
        assert!(chi2_quantile(1.0, 3).unwrap_err().to_string().contains("probability"));
        assert!(chi2_quantile(0.5, 0).unwrap_err().to_string().contains("dof"));
    }
}
