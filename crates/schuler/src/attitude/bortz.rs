//! The Bortz rotation-vector differential equation (seed Eqs. 3.29–3.31; Bortz 1971).
//!
//! With `c_nb = exp([ρ×])` and the body-frame rate `ω = ω_nb_b` (`ċ_nb = c_nb [ω×]`, i.e.
//! `ρ(t + h) = log(exp(ρ) ⊗ exp(ω h))` for constant ω), the rotation vector obeys
//!
//! `ρ̇ = ω + f_Bortz`, `f_Bortz = ½ ρ × ω + c(|ρ|) ρ × (ρ × ω)`,
//! `c(x) = (1/x²) (1 − x sin x / (2 (1 − cos x))) = (1 − (x/2) cot(x/2)) / x²`.
//!
//! Derivation: `ω = J_r(ρ) ρ̇` with the right Jacobian of SO(3)
//! `J_r = I − ((1 − cos x)/x²)[ρ×] + ((x − sin x)/x³)[ρ×]²`, whose inverse is
//! `J_r⁻¹ = I + ½[ρ×] + c(x)[ρ×]²`; multiplying out gives Eq. 3.30 as printed (with `⊗` there
//! meaning the vector cross product). `c(x) → 1/12` as `x → 0`, the BCH term `(1/12)[ρ,[ρ,ω]]`.
//!
//! Eq. 3.31 states `|ρ| < π/2`. That is not a property of the equation: `c(x)` is analytic for
//! `|x| < 2π` and has its first singularity where `sin(x/2) = 0`, at `|ρ| = 2π` (the poles of
//! `cot(x/2)`); the equation holds through `|ρ| = π` as well (the vector then simply exceeds the
//! canonical range of the logarithm). We accept `|ρ| < 2π` and refuse the rest. Keeping `|ρ|`
//! small per interval is still wise for the accuracy of the numerical integration (Eq. 3.32),
//! and `|ρ| ≤ π` keeps `ρ` the canonical vector of the attitude change.

use nalgebra::Vector3;

use super::sincos::sin_cos;
use crate::{Error, Result};

/// `|ρ|` (rad) below which `c(|ρ|)` uses its Taylor series. At 0.1 the first omitted term,
/// `691 x¹⁰ / (2730 · 12!) ≈ 5.3e-10 x¹⁰`, is < 1e-18 relative; the closed form above it loses
/// at most `~1.2e-15 / x² ≈ 1e-13` relative (cancellation in `1 − (x/2) cot(x/2)`), of a term
/// that is itself only `x²/12` of `|ω|`.
pub const BORTZ_SERIES_BELOW: f64 = 0.1;

/// `c(x) = (1 − (x/2) cot(x/2)) / x²` (rad⁻²), `x = |ρ| < 2π`; series
/// `1/12 + x²/720 + x⁴/30240 + x⁶/1209600 + x⁸/47900160` (Bernoulli numbers) below 0.1.
pub fn bortz_coefficient(x: f64) -> f64 {
    if x < BORTZ_SERIES_BELOW {
        let x2 = x * x;
        1.0 / 12.0
            + x2 * (1.0 / 720.0
                + x2 * (1.0 / 30240.0 + x2 * (1.0 / 1_209_600.0 + x2 / 47_900_160.0)))
    } else {
        let h = 0.5 * x;
        let (s, c) = sin_cos(h);
        (1.0 - h * c / s) / (x * x)
    }
}

fn check_rho(rho: &Vector3<f64>) -> Result<f64> {
    let x = rho.norm();
    if x < 2.0 * std::f64::consts::PI {
        Ok(x)
    } else {
        Err(Error::OutOfRange {
            arg: "rho",
            message: format!(
                "the Bortz equation is singular at |rho| = 2 pi; need |rho| < 2 pi rad, got {x}"
            ),
        })
    }
}

/// The Bortz noncommutative rate vector alone (seed Eq. 3.30), rad/s:
/// `f_Bortz = ½ ρ × ω + c(|ρ|) ρ × (ρ × ω)` for the rotation vector `rho` (rad) and the body
/// rate `omega` (rad/s). Refuses `|ρ| ≥ 2π` (or NaN) with `Error::OutOfRange` on `rho`.
pub fn bortz_noncommutative(rho: &Vector3<f64>, omega: &Vector3<f64>) -> Result<Vector3<f64>> {
    let x = check_rho(rho)?;
    let rxw = rho.cross(omega);
    Ok(0.5 * rxw + bortz_coefficient(x) * rho.cross(&rxw))
}

/// The full rate of the rotation vector (seed Eq. 3.29), rad/s: `ρ̇ = ω + f_Bortz(ρ, ω)`, for
/// `c_nb = exp([ρ×])` turning with the body-frame rate `omega` (`ċ_nb = c_nb [ω×]`).
/// Refuses `|ρ| ≥ 2π` (or NaN) with `Error::OutOfRange` on `rho`.
pub fn bortz_rate(rho: &Vector3<f64>, omega: &Vector3<f64>) -> Result<Vector3<f64>> {
    Ok(omega + bortz_noncommutative(rho, omega)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::quaternion::quat_multiply;
    use crate::attitude::rotvec::{quat_from_rotvec, rotvec_from_quat};
    use std::f64::consts::PI;

    /// ρ(t + h) = log(exp(ρ) ⊗ exp(ω h)), continued on the branch nearest ρ (so |ρ| > π works).
    fn compose(rho: &Vector3<f64>, omega: &Vector3<f64>, h: f64) -> Vector3<f64> {
        let r = rotvec_from_quat(quat_multiply(
            quat_from_rotvec(rho),
            quat_from_rotvec(&(omega * h)),
        ));
        let a = r.norm();
        if rho.norm() > PI && a > 0.0 {
            r * (1.0 - 2.0 * PI / a) // the equivalent vector of angle 2π − a about −r
        } else {
            r
        }
    }

    /// Central difference with one Richardson step (error O(h⁴) + rounding/h).
    fn numeric_rate(rho: &Vector3<f64>, omega: &Vector3<f64>) -> Vector3<f64> {
        let d = |h: f64| (compose(rho, omega, h) - compose(rho, omega, -h)) / (2.0 * h);
        let h = 1e-3;
        (4.0 * d(h / 2.0) - d(h)) / 3.0
    }

    #[test]
    fn rate_matches_numerical_differentiation_of_composition() {
        let omega = Vector3::new(0.3, -0.5, 0.8);
        let axes = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.6, 0.0, 0.8),
            Vector3::new(-2.0, 1.0, 2.0) / 3.0,
        ];
        let norms = [
            1e-9,
            1e-5,
            BORTZ_SERIES_BELOW * (1.0 - 1e-6),
            BORTZ_SERIES_BELOW * (1.0 + 1e-6),
            0.5,
            PI / 2.0,
            2.0,
            3.0,
            4.0,
            5.5,
        ];
        for u in axes {
            for x in norms {
                let rho = u * x;
                let exact = numeric_rate(&rho, &omega);
                let got = bortz_rate(&rho, &omega).unwrap();
                let rel = (got - exact).norm() / exact.norm();
                assert!(rel < 1e-8, "|ρ| = {x}, u = {u:?}: rel error {rel:e}");
            }
        }
    }

    #[test]
    fn zero_rho_gives_omega() {
        let omega = Vector3::new(0.3, -0.5, 0.8);
        assert_eq!(bortz_rate(&Vector3::zeros(), &omega).unwrap(), omega);
        assert_eq!(
            bortz_noncommutative(&Vector3::zeros(), &omega).unwrap(),
            Vector3::zeros()
        );
    }

    #[test]
    fn coefficient_series_meets_closed_form() {
        assert_eq!(bortz_coefficient(0.0), 1.0 / 12.0);
        let below = bortz_coefficient(BORTZ_SERIES_BELOW * (1.0 - 1e-12));
        let h = 0.5 * BORTZ_SERIES_BELOW;
        let above = (1.0 - h * h.cos() / h.sin()) / (BORTZ_SERIES_BELOW * BORTZ_SERIES_BELOW);
        assert!((below - above).abs() / above < 2e-13, "{below} vs {above}");
        // closed form at a value where cancellation is mild: x = π, c = 1/π² (cot(π/2) = 0)
        assert!((bortz_coefficient(PI) - 1.0 / (PI * PI)).abs() < 1e-16);
    }

    /// Seed Eq. 3.31 (|ρ| < π/2) is conservative: the equation holds past π/2 and π (checked in
    /// `rate_matches_numerical_differentiation_of_composition` up to 5.5 rad); it breaks at 2π.
    #[test]
    fn seed_eq_3_31_true_singularity_is_two_pi() {
        let omega = Vector3::new(0.0, 1.0, 0.0);
        assert!(bortz_rate(&Vector3::new(2.0 * PI, 0.0, 0.0), &omega).is_err());
        assert!(bortz_rate(&Vector3::new(f64::NAN, 0.0, 0.0), &omega).is_err());
        let near = bortz_rate(&Vector3::new(2.0 * PI - 1e-6, 0.0, 0.0), &omega).unwrap();
        assert!(
            near.norm() > 1e5,
            "c(|ρ|) grows like 1/(2π (2π − |ρ|)) near 2π"
        );
    }
}
