//! Per-step quaternion kernels of the navigator: the exponential map for the small rotations of
//! one update interval and the renormalization of a quaternion that is unit to rounding, both
//! without transcendentals, square roots or divisions on the usual path. They agree with the
//! general [`quat_from_rotvec`] and with `q/|q|` to rounding (tests below) and fall back to them
//! outside their ranges.

use nalgebra::Vector3;

use crate::attitude::{quat_from_rotvec, Quat};

/// θ² (rad²) below which [`quat_exp`] uses the series, θ < 0.07 rad. The first omitted terms,
/// `θ⁸/10 321 920` of `cos(θ/2)` and `θ⁸/185 794 560` of `sin(θ/2)/θ` (relative `θ⁸/92 897 280`),
/// are below 5.6e-17 and 3.1e-18 there: under half an ulp of the result.
pub const QUAT_EXP_SERIES_BELOW_SQ: f64 = 0.07 * 0.07;

/// θ² below which [`quat_exp`] stops the series at θ²: θ < 1e-4 rad, where the first omitted
/// terms, `θ⁴/384` of `cos(θ/2)` and `θ⁴/3 840` of `sin(θ/2)/θ`, are below 2.7e-19 and 2.7e-20
/// (relative 5.3e-20): far under half an ulp.
pub const QUAT_EXP_SHORT_BELOW_SQ: f64 = 1e-4 * 1e-4;

/// Unit quaternion of the rotation vector `rv` (rad), `[cos(θ/2), rv sin(θ/2)/θ]`: for θ < 0.07
/// rad the Taylor series in θ² through θ⁶ (through θ² below 1e-4 rad; exact to rounding, no
/// square root), else
/// [`quat_from_rotvec`]. One update interval rotates by ≪ 0.07 rad in any realistic motion.
#[inline(always)]
pub fn quat_exp(rv: &Vector3<f64>) -> Quat {
    let t2 = rv.norm_squared();
    if t2 < QUAT_EXP_SHORT_BELOW_SQ {
        // the navigation-frame rotation of a step (earth + transport rate, ~1e-6 rad)
        return Quat::new(1.0 - t2 * (1.0 / 8.0), (0.5 - t2 * (1.0 / 48.0)) * rv.x, (0.5 - t2 * (1.0 / 48.0)) * rv.y, (0.5 - t2 * (1.0 / 48.0)) * rv.z);
    }
    if t2 < QUAT_EXP_SERIES_BELOW_SQ {
        // cos(θ/2) = 1 − θ²/8 + θ⁴/384 − θ⁶/46 080, sin(θ/2)/θ = ½ − θ²/48 + θ⁴/3 840 − θ⁶/645 120
        let c = 1.0 - t2 * (1.0 / 8.0 - t2 * (1.0 / 384.0 - t2 * (1.0 / 46_080.0)));
        let k = 0.5 - t2 * (1.0 / 48.0 - t2 * (1.0 / 3_840.0 - t2 * (1.0 / 645_120.0)));
        Quat::new(c, k * rv.x, k * rv.y, k * rv.z)
    } else {
        quat_from_rotvec(rv)
    }
}

/// `|n² − 1|` below which [`unit`] uses one Newton step for `1/√n²`: `1/√(1+ε) = 1 − ε/2 +
/// 3ε²/8 − …`, so `1.5 − 0.5 n²` leaves `3ε²/8 ≤ 3.75e-17`, under half an ulp.
pub const UNIT_NEWTON_BELOW: f64 = 1e-8;

/// `q / |q|`: for `|q|² = 1 + ε` with `|ε| <` [`UNIT_NEWTON_BELOW`] (a product of unit
/// quaternions) the scale `1.5 − 0.5 |q|²`, else the exact square root and division.
#[inline(always)]
pub fn unit(q: Quat) -> Quat {
    let n2 = q.q0 * q.q0 + q.q1 * q.q1 + q.q2 * q.q2 + q.q3 * q.q3;
    let k = if (n2 - 1.0).abs() < UNIT_NEWTON_BELOW { 1.5 - 0.5 * n2 } else { 1.0 / n2.sqrt() };
    Quat::new(q.q0 * k, q.q1 * k, q.q2 * k, q.q3 * k)
}

/// Hamilton product `p ⊗ q`, the arithmetic of [`crate::attitude::quat_multiply`] (same
/// operations in the same order, so bit-identical), always inlined into the step.
#[inline(always)]
pub fn qmul(p: Quat, q: Quat) -> Quat {
    Quat::new(
        p.q0 * q.q0 - p.q1 * q.q1 - p.q2 * q.q2 - p.q3 * q.q3,
        p.q0 * q.q1 + p.q1 * q.q0 + p.q2 * q.q3 - p.q3 * q.q2,
        p.q0 * q.q2 - p.q1 * q.q3 + p.q2 * q.q0 + p.q3 * q.q1,
        p.q0 * q.q3 + p.q1 * q.q2 - p.q2 * q.q1 + p.q3 * q.q0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn max_diff(a: Quat, b: Quat) -> f64 {
        let (a, b) = (a.to_array(), b.to_array());
        (0..4).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
    }

    /// Both sides of the threshold against the general exponential map (a different evaluation:
    /// `sin_cos` of θ/2 and its own series below 1e-3 rad), and below it against the closed form
    /// with std's `sin`/`cos` (components of size ≤ 1: 2 ulp of 1 is 4.4e-16).
    #[test]
    fn series_matches_the_exponential_map_on_both_sides() {
        let dirs = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.3, -0.8, 0.52).normalize(), Vector3::new(-0.1, 0.2, -0.97).normalize()];
        let thresh = QUAT_EXP_SERIES_BELOW_SQ.sqrt();
        for d in dirs {
            for theta in [0.0_f64, 1e-12, 1e-8, 3e-6, 0.9999e-4, 1e-4, 1.0001e-4, 1e-3, 1.0001e-3, 0.01, 0.05, 0.9999 * thresh, thresh, 1.0001 * thresh, 0.3, 2.0] {
                let rv = d * theta;
                let q = quat_exp(&rv);
                assert!(max_diff(q, quat_from_rotvec(&rv)) <= 4.5e-16, "θ = {theta}");
                let (s, c) = (0.5 * theta).sin_cos();
                let k = if theta == 0.0 { 0.5 } else { s / theta };
                let closed = Quat::new(c, k * rv.x, k * rv.y, k * rv.z);
                assert!(max_diff(q, closed) <= 4.5e-16, "θ = {theta}: {q:?} vs {closed:?}");
                let n = q.norm();
                assert!((n - 1.0).abs() <= 4.5e-16, "θ = {theta}: |q| − 1 = {}", n - 1.0);
            }
        }
        // above the threshold it is the general map itself
        let rv = Vector3::new(0.05, 0.05, 0.03);
        assert!(rv.norm_squared() >= QUAT_EXP_SERIES_BELOW_SQ);
        assert_eq!(quat_exp(&rv), quat_from_rotvec(&rv));
    }

    #[test]
    fn qmul_is_quat_multiply() {
        let (p, q) = (Quat::new(0.5, -0.5, 0.7, 0.1), Quat::new(-0.3, 0.2, 0.9, -0.4));
        assert_eq!(qmul(p, q), crate::attitude::quat_multiply(p, q));
    }

    /// The Newton scale agrees with `q/|q|` to 1 ulp inside its range, and the exact branch
    /// outside it normalizes too.
    #[test]
    fn unit_matches_division_by_the_norm() {
        let base = Quat::new(0.5, -0.5, 0.7, 0.1);
        let base = Quat::new(base.q0 / base.norm(), base.q1 / base.norm(), base.q2 / base.norm(), base.q3 / base.norm());
        for eps in [0.0_f64, 1e-16, -3e-16, 1e-12, -1e-10, 4.9e-9, -4.9e-9, 2e-8, 1e-3, -0.5, 3.0] {
            let s = (1.0 + eps).sqrt();
            let q = Quat::new(base.q0 * s, base.q1 * s, base.q2 * s, base.q3 * s);
            let n = q.norm();
            let exact = Quat::new(q.q0 / n, q.q1 / n, q.q2 / n, q.q3 / n);
            let u = unit(q);
            assert!(max_diff(u, exact) <= 2.3e-16, "ε = {eps}: {u:?} vs {exact:?}");
        }
    }
}
