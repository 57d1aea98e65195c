//! Rotation vectors and the exponential / logarithm maps.
//!
//! A rotation vector `rv = θ u` (rad) rotates by `θ = |rv|` about the unit axis `u` (right-hand
//! rule): `c = exp([rv×]) = I + sin θ [u×] + (1 − cos θ) [u×]²`, `q = [cos(θ/2), u sin(θ/2)]`.
//! Logarithms return the equivalent vector with `θ ∈ [0, π]`.
//!
//! Small angles: every coefficient with a removable singularity at θ = 0 (`sin(θ/2)/θ`,
//! `sin θ/θ`, `(1 − cos θ)/θ²`, `atan(x)/x`) switches to its Taylor series below
//! [`SMALL_ANGLE_SERIES_BELOW`] = 1e-3 rad, where the first omitted term is < 1e-23 relative.
//! Above it the closed forms are used in cancellation-free shape (`1 − cos θ = 2 sin²(θ/2)`),
//! so both sides are accurate to a few ulp.

use nalgebra::{Matrix3, Vector3};

use super::dcm::quat_from_dcm;
use super::quaternion::Quat;
use super::sincos::sin_cos;
use super::skew::skew;

/// Rotation angle (rad) below which the exp/log coefficients use their Taylor series.
pub const SMALL_ANGLE_SERIES_BELOW: f64 = 1e-3;

/// `sin(θ/2)/θ`, the vector-part factor of `exp` (→ 1/2 as θ → 0).
#[cfg(test)]
fn half_sinc_half(theta: f64) -> f64 {
    half_sinc_half_from(theta, (0.5 * theta).sin())
}

/// `sin(θ/2)/θ` given `sin(θ/2)` (computed with the cosine by one `sin_cos`).
fn half_sinc_half_from(theta: f64, sin_half: f64) -> f64 {
    if theta < SMALL_ANGLE_SERIES_BELOW {
        let t2 = theta * theta;
        0.5 * (1.0 - t2 / 24.0 * (1.0 - t2 / 80.0))
    } else {
        sin_half / theta
    }
}

/// Exponential map: unit quaternion of the rotation vector `rv` (rad),
/// `q = [cos(θ/2), rv · sin(θ/2)/θ]` with `θ = |rv|`. Exact at `rv = 0`; any `θ` is accepted
/// (angles beyond π give `q0 < 0`, the same rotation as the canonical one).
pub fn quat_from_rotvec(rv: &Vector3<f64>) -> Quat {
    let theta = rv.norm();
    let (s, c) = sin_cos(0.5 * theta);
    Quat::from_scalar_vector(c, &(rv * half_sinc_half_from(theta, s)))
}

/// Logarithm map: rotation vector (rad) of the unit quaternion `q`, with angle `θ ∈ [0, π]`.
/// A negative-scalar `q` is first replaced by `−q` (same rotation), so the result is the
/// equivalent vector with `θ ≤ π`. Uses `θ = 2 atan2(|q_v|, q0)`, accurate at θ → 0 (series of
/// `atan(x)/x` below [`SMALL_ANGLE_SERIES_BELOW`]) and at θ → π (`q0 → 0`: axis `q_v/|q_v|`).
pub fn rotvec_from_quat(q: Quat) -> Vector3<f64> {
    let q = q.canonical();
    let qv = q.vector();
    let s = qv.norm();
    let factor = if s < 0.5 * SMALL_ANGLE_SERIES_BELOW * q.q0 {
        // θ = 2 atan(x) with x = s/q0 < 5e-4: 2 atan(x)/s = (2/q0)(1 − x²/3 + x⁴/5 − x⁶/7)
        let x2 = (s / q.q0) * (s / q.q0);
        2.0 / q.q0 * (1.0 - x2 * (1.0 / 3.0 - x2 * (1.0 / 5.0 - x2 / 7.0)))
    } else {
        // θ/2 = atan2(s, q0) ∈ [0, π/2] (both ≥ 0), as atan of the ratio ≤ 1: half the cost of
        // libm's atan2, within an ulp of it.
        let half = if s <= q.q0 {
            (s / q.q0).atan()
        } else {
            std::f64::consts::FRAC_PI_2 - (q.q0 / s).atan()
        };
        2.0 * half / s
    };
    qv * factor
}

/// Rotation matrix `c = exp([rv×])` of the rotation vector `rv` (rad) by Rodrigues' formula,
/// `c = I + (sin θ/θ)[rv×] + ((1 − cos θ)/θ²)[rv×]²`; `v_to = c · v_from` when `rv` rotates
/// the `from` axes into the `to` axes (e.g. `c_nb` from the vector turning n into b).
pub fn dcm_from_rotvec(rv: &Vector3<f64>) -> Matrix3<f64> {
    let theta = rv.norm();
    let k = skew(rv);
    if theta < SMALL_ANGLE_SERIES_BELOW {
        let t2 = theta * theta;
        let a = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)); // sin θ / θ
        let b = 0.5 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0))); // (1 − cos θ)/θ²
        Matrix3::identity() + k * a + k * k * b
    } else {
        // unit axis form: no overflow of θ² for huge inputs, no cancellation in 1 − cos θ;
        // sin θ = 2 sin(θ/2) cos(θ/2) and 1 − cos θ = 2 sin²(θ/2) from one sin_cos
        let ku = k / theta;
        let (s, c) = sin_cos(0.5 * theta);
        Matrix3::identity() + ku * (2.0 * s * c) + ku * ku * (2.0 * s * s)
    }
}

/// Logarithm of an orthonormal DCM: rotation vector (rad) with `θ ∈ [0, π]`, via the
/// largest-pivot quaternion of [`quat_from_dcm`] so that angles near π keep an accurate axis
/// (the trace / skew-part formula loses it there).
pub fn rotvec_from_dcm(c: &Matrix3<f64>) -> Vector3<f64> {
    rotvec_from_quat(quat_from_dcm(c))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::dcm::dcm_from_quat;
    use std::f64::consts::PI;

    /// High-accuracy reference of `sin(θ/2)/θ` etc. on both sides of the threshold: the
    /// series must meet the closed form there (both are accurate at 1e-3).
    #[test]
    fn series_meets_closed_form_at_threshold() {
        for theta in [
            SMALL_ANGLE_SERIES_BELOW * (1.0 - 1e-9),
            SMALL_ANGLE_SERIES_BELOW * (1.0 + 1e-9),
        ] {
            let closed = (0.5 * theta).sin() / theta;
            assert!((half_sinc_half(theta) - closed).abs() < 1e-16);
            let rv = Vector3::new(0.6, -0.8, 0.0) * theta;
            let c = dcm_from_rotvec(&rv);
            let via_q = dcm_from_quat(quat_from_rotvec(&rv));
            assert!((c - via_q).amax() < 4.5e-16, "{}", (c - via_q).amax()); // 2 ulp of 1
            assert!((rotvec_from_quat(quat_from_rotvec(&rv)) - rv).amax() < 4e-16 * theta);
        }
    }

    #[test]
    fn exp_log_at_zero_and_tiny_angles() {
        assert_eq!(quat_from_rotvec(&Vector3::zeros()), Quat::IDENTITY);
        assert_eq!(rotvec_from_quat(Quat::IDENTITY), Vector3::zeros());
        assert_eq!(dcm_from_rotvec(&Vector3::zeros()), Matrix3::identity());
        for theta in [1e-300, 1e-9, 1e-5] {
            let rv = Vector3::new(2.0, -3.0, 6.0) / 7.0 * theta;
            let q = quat_from_rotvec(&rv);
            // closed form: q_v = u sin(θ/2), sin(θ/2) = θ/2 (1 − θ²/24) to double precision here
            let expect = rv * 0.5 * (1.0 - theta * theta / 24.0);
            assert!((q.vector() - expect).amax() <= 1e-17 * theta.max(1e-300));
            let back = rotvec_from_quat(q);
            assert!((back - rv).amax() <= 1e-16 * theta, "θ = {theta}");
        }
    }

    #[test]
    fn log_near_pi_keeps_axis() {
        let u = Vector3::new(1.0, 2.0, -2.0) / 3.0;
        for theta in [PI - 1e-9, PI - 1e-6, PI] {
            let rv = u * theta;
            let from_q = rotvec_from_quat(quat_from_rotvec(&rv));
            assert!((from_q - rv).amax() < 1e-15, "θ = {theta}: {from_q:?}");
            let from_c = rotvec_from_dcm(&dcm_from_rotvec(&rv));
            // at exactly π, u and −u are the same rotation
            let err = (from_c - rv).amax().min(if theta == PI {
                (from_c + rv).amax()
            } else {
                f64::MAX
            });
            assert!(err < 1e-14, "θ = {theta}: {from_c:?}");
        }
    }

    #[test]
    fn negative_scalar_and_beyond_pi_give_equivalent_vector() {
        // θ = 4 rad about z: the equivalent vector is (4 − 2π) about z, i.e. angle 2π − 4 about −z
        let rv = Vector3::new(0.0, 0.0, 4.0);
        let q = quat_from_rotvec(&rv);
        assert!(q.q0 < 0.0);
        let back = rotvec_from_quat(q);
        assert!((back - Vector3::new(0.0, 0.0, 4.0 - 2.0 * PI)).amax() < 1e-15);
        let neg = Quat::new(-q.q0, -q.q1, -q.q2, -q.q3);
        assert_eq!(rotvec_from_quat(neg), back);
    }
}
