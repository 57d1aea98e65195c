//! Quaternions: Hamilton product, scalar first `[q0, q1, q2, q3]`.
//!
//! `q_nb` is defined by `v_n = q_nb ⊗ v_b ⊗ q_nb*` (the same rotation as `c_nb`). The products
//! compose like DCMs: `q_ab = q_an ⊗ q_nb` as `c_ab = c_an · c_nb`. SciPy's `Rotation.as_quat`
//! and Eigen store `[q1, q2, q3, q0]` (scalar last).

use std::ops::Mul;

use nalgebra::Vector3;

use super::rotvec::quat_from_rotvec;
use super::UNIT_TOLERANCE;
use crate::{Error, Result};

/// A quaternion `q0 + q1 i + q2 j + q3 k`, scalar `q0` first. Rotations use unit quaternions;
/// `q` and `−q` are the same rotation (the conversions return the one with `q0 ≥ 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat {
    /// Scalar part, cos(θ/2) for a rotation by θ.
    pub q0: f64,
    /// Vector part, u·sin(θ/2) for a rotation about the unit axis u.
    pub q1: f64,
    pub q2: f64,
    pub q3: f64,
}

impl Quat {
    /// The identity rotation `[1, 0, 0, 0]`.
    pub const IDENTITY: Quat = Quat {
        q0: 1.0,
        q1: 0.0,
        q2: 0.0,
        q3: 0.0,
    };

    /// Builds `[q0, q1, q2, q3]` as given (no normalization).
    pub const fn new(q0: f64, q1: f64, q2: f64, q3: f64) -> Quat {
        Quat { q0, q1, q2, q3 }
    }

    /// Builds a quaternion from a scalar-first array `[q0, q1, q2, q3]`.
    pub fn from_array(a: [f64; 4]) -> Quat {
        Quat::new(a[0], a[1], a[2], a[3])
    }

    /// Returns the scalar-first array `[q0, q1, q2, q3]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.q0, self.q1, self.q2, self.q3]
    }

    /// Builds `[s, v]` from a scalar and a vector part.
    pub fn from_scalar_vector(s: f64, v: &Vector3<f64>) -> Quat {
        Quat::new(s, v.x, v.y, v.z)
    }

    /// The vector part `[q1, q2, q3]`.
    pub fn vector(&self) -> Vector3<f64> {
        Vector3::new(self.q1, self.q2, self.q3)
    }

    /// The conjugate `q* = [q0, −q1, −q2, −q3]`; for a unit quaternion it is the inverse
    /// rotation (`q_bn = q_nb*`).
    ///
    /// Seed Eq. 3.39 prints `[q1, q2, q3, q4]* = [q1, −q2, −q3, −q4]`, labelling the scalar `q1`
    /// while Eqs. 3.36–3.42 label it `q0`; the operation is the same (scalar kept, vector part
    /// negated). Pinned by `seed_eq_3_39_labels_scalar_q1`.
    pub fn conjugate(self) -> Quat {
        Quat::new(self.q0, -self.q1, -self.q2, -self.q3)
    }

    /// The Euclidean norm `sqrt(q0² + q1² + q2² + q3²)`.
    pub fn norm(&self) -> f64 {
        let m = self
            .q0
            .abs()
            .max(self.q1.abs())
            .max(self.q2.abs())
            .max(self.q3.abs());
        if m == 0.0 || !m.is_finite() {
            return m;
        }
        // Scaled so that tiny or huge quaternions neither underflow nor overflow.
        let (a, b, c, d) = (self.q0 / m, self.q1 / m, self.q2 / m, self.q3 / m);
        m * (a * a + b * b + c * c + d * d).sqrt()
    }

    /// `q0² + q1² + q2² + q3²` (may overflow or underflow far from unit length; [`Quat::norm`]
    /// is scaled and does not).
    pub(crate) fn norm_squared(&self) -> f64 {
        self.q0 * self.q0 + self.q1 * self.q1 + self.q2 * self.q2 + self.q3 * self.q3
    }

    /// `q / |q|`; refuses a zero-norm or non-finite quaternion (`Error::OutOfRange` on `arg`).
    pub fn normalize_named(self, arg: &'static str) -> Result<Quat> {
        let n = self.norm();
        if !(n.is_finite() && n > 0.0) {
            return Err(Error::OutOfRange {
                arg,
                message: format!(
                    "a quaternion of norm {n} cannot be normalized (need a finite, nonzero norm)"
                ),
            });
        }
        Ok(Quat::new(
            self.q0 / n,
            self.q1 / n,
            self.q2 / n,
            self.q3 / n,
        ))
    }

    /// `q / |q|`; refuses a zero-norm or non-finite quaternion (error names `q`).
    pub fn normalize(self) -> Result<Quat> {
        self.normalize_named("q")
    }

    /// Checks that `self` is a unit quaternion within [`UNIT_TOLERANCE`] (`| |q| − 1 | ≤ 1e-6`)
    /// and returns it normalized; anything farther from unit length is refused, naming `arg`.
    pub fn unit_checked(self, arg: &'static str) -> Result<Quat> {
        // Within the tolerance the squares can neither overflow nor underflow, so the plain
        // norm is as accurate as the scaled [`Quat::norm`] at a third of the cost; anything it
        // refuses is reported with the scaled norm.
        let n = self.norm_squared().sqrt();
        if (n - 1.0).abs() <= UNIT_TOLERANCE {
            Ok(Quat::new(
                self.q0 / n,
                self.q1 / n,
                self.q2 / n,
                self.q3 / n,
            ))
        } else {
            let n = self.norm();
            Err(Error::OutOfRange {
                arg,
                message: format!(
                    "a unit quaternion is required (| |q| - 1 | <= {UNIT_TOLERANCE}), got norm {n}; normalize it first"
                ),
            })
        }
    }

    /// The representative of the same rotation with `q0 ≥ 0` (rotation angle ≤ π).
    pub fn canonical(self) -> Quat {
        if self.q0 < 0.0 {
            Quat::new(-self.q0, -self.q1, -self.q2, -self.q3)
        } else {
            self
        }
    }

    /// Rotates `v` by the unit quaternion: returns `q ⊗ [0, v] ⊗ q*`, i.e. `v_n = q_nb ⊗ v_b ⊗ q_nb*`
    /// (same units as `v`). Uses `t = 2 q_v × v`, `v' = v + q0 t + q_v × t` (18 mul, 12 add).
    pub fn rotate(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let qv = self.vector();
        let t = 2.0 * qv.cross(v);
        v + self.q0 * t + qv.cross(&t)
    }
}

impl Mul for Quat {
    type Output = Quat;
    /// Hamilton product `self ⊗ rhs` (see [`quat_multiply`]).
    fn mul(self, rhs: Quat) -> Quat {
        quat_multiply(self, rhs)
    }
}

/// Hamilton product `p ⊗ q = [p0 q0 − p_v·q_v, p0 q_v + q0 p_v + p_v × q_v]` (`i² = j² = k² = ijk = −1`).
/// For rotations it composes like DCMs: `q_ab = q_an ⊗ q_nb` ⇔ `c_ab = c_an · c_nb`.
/// Defined for every quaternion (no unit-norm requirement).
pub fn quat_multiply(p: Quat, q: Quat) -> Quat {
    Quat::new(
        p.q0 * q.q0 - p.q1 * q.q1 - p.q2 * q.q2 - p.q3 * q.q3,
        p.q0 * q.q1 + p.q1 * q.q0 + p.q2 * q.q3 - p.q3 * q.q2,
        p.q0 * q.q2 - p.q1 * q.q3 + p.q2 * q.q0 + p.q3 * q.q1,
        p.q0 * q.q3 + p.q1 * q.q2 - p.q2 * q.q1 + p.q3 * q.q0,
    )
}

/// Attitude update by a body-frame increment: `q_k = q_{k−1} ⊗ Δq`, where `q = q_nb` (so
/// `v_n = q ⊗ v_b ⊗ q*`) and `Δq = q_{b(k−1) b(k)}` is the rotation of the body over the step.
///
/// Seed Eq. 3.38 prints `q_k = Δq × q_{k−1} × Δq*`: that is a similarity transform (it changes
/// the axis of `q_{k−1}` but never its angle, so from the identity it never moves) and is not an
/// attitude update. The right composition for body-frame increments is `q_{k−1} ⊗ Δq`. Pinned
/// by `seed_eq_3_38_similarity_transform_is_not_propagation`.
pub fn quat_propagate_body(q: Quat, dq: Quat) -> Quat {
    quat_multiply(q, dq)
}

/// Attitude update by a body-frame rotation vector increment `theta_b` (rad):
/// `q_k = normalize(q_{k−1} ⊗ exp(theta_b))`, with `exp` of [`quat_from_rotvec`]. The
/// renormalization keeps rounding from accumulating over many steps (`|q_k| = 1` to 1 ulp).
pub fn quat_propagate_rotvec(q: Quat, theta_b: &Vector3<f64>) -> Quat {
    let r = quat_multiply(q, quat_from_rotvec(theta_b));
    let n = r.norm();
    Quat::new(r.q0 / n, r.q1 / n, r.q2 / n, r.q3 / n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::rotvec::rotvec_from_quat;

    fn close(a: Quat, b: Quat, tol: f64) -> bool {
        a.to_array()
            .iter()
            .zip(b.to_array())
            .all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn hamilton_units_ijk() {
        let i = Quat::new(0.0, 1.0, 0.0, 0.0);
        let j = Quat::new(0.0, 0.0, 1.0, 0.0);
        let k = Quat::new(0.0, 0.0, 0.0, 1.0);
        let minus_one = Quat::new(-1.0, 0.0, 0.0, 0.0);
        assert_eq!(i * j, k); // Hamilton: ij = k (JPL would give −k)
        assert_eq!(j * k, i);
        assert_eq!(k * i, j);
        assert_eq!(i * i, minus_one);
        assert_eq!(i * j * k, minus_one);
    }

    #[test]
    fn rotate_matches_sandwich_product() {
        let q = Quat::new(0.3, -0.5, 0.7, 0.2).normalize().unwrap();
        let v = Vector3::new(1.0, -2.0, 0.5);
        let s = q * Quat::from_scalar_vector(0.0, &v) * q.conjugate();
        assert!(s.q0.abs() < 1e-15);
        assert!((s.vector() - q.rotate(&v)).amax() < 1e-15);
        // 90° about z maps x to y (right-hand rule).
        let qz = Quat::new(
            std::f64::consts::FRAC_1_SQRT_2,
            0.0,
            0.0,
            std::f64::consts::FRAC_1_SQRT_2,
        );
        assert!((qz.rotate(&Vector3::x()) - Vector3::y()).amax() < 1e-15);
    }

    #[test]
    fn normalize_refuses_zero_and_checks_unit() {
        assert!(Quat::new(0.0, 0.0, 0.0, 0.0).normalize().is_err());
        assert!(Quat::new(f64::NAN, 0.0, 0.0, 0.0).normalize().is_err());
        let q = Quat::new(1.0 + 5e-7, 0.0, 0.0, 0.0)
            .unit_checked("q")
            .unwrap();
        assert_eq!(q, Quat::IDENTITY);
        let e = Quat::new(1.0 + 2e-6, 0.0, 0.0, 0.0)
            .unit_checked("p")
            .unwrap_err();
        assert!(e.to_string().contains("`p`"), "{e}");
        // tiny and huge quaternions normalize without under/overflow
        let t = Quat::new(1e-300, 1e-300, 0.0, 0.0).normalize().unwrap();
        assert!((t.q0 - std::f64::consts::FRAC_1_SQRT_2).abs() < 2.3e-16);
        let h = Quat::new(1e300, 0.0, -1e300, 0.0).normalize().unwrap();
        assert!((h.q2 + std::f64::consts::FRAC_1_SQRT_2).abs() < 2.3e-16);
    }

    /// Seed Eq. 3.38 `q_k = Δq ⊗ q_{k−1} ⊗ Δq*` is a similarity transform: it preserves the
    /// rotation angle of `q_{k−1}`, so a vehicle starting level never rotates. The body-frame
    /// update `q_{k−1} ⊗ Δq` of a constant rate reproduces the closed form `exp(ω t)`.
    #[test]
    fn seed_eq_3_38_similarity_transform_is_not_propagation() {
        let w_b = Vector3::new(0.1, -0.2, 0.3); // rad/s, constant body rate
        let dt = 0.01;
        let dq = quat_from_rotvec(&(w_b * dt));
        let (mut printed, mut right) = (Quat::IDENTITY, Quat::IDENTITY);
        for _ in 0..100 {
            printed = dq * printed * dq.conjugate();
            right = quat_propagate_body(right, dq);
        }
        // (only rounding moves it: |Δq|² ≠ 1 by an ulp, 100 times)
        assert!(
            close(printed, Quat::IDENTITY, 1e-13),
            "Eq. 3.38 as printed never leaves the identity: {printed:?}"
        );
        let exact = quat_from_rotvec(&(w_b * 1.0));
        assert!(close(right, exact, 1e-14));
        // From a general attitude the printed form keeps the angle of q_{k−1} fixed.
        let q = quat_from_rotvec(&Vector3::new(0.4, 0.1, -0.9));
        let p = dq * q * dq.conjugate();
        assert!((rotvec_from_quat(p).norm() - rotvec_from_quat(q).norm()).abs() < 1e-15);
        assert!(
            (rotvec_from_quat(quat_propagate_body(q, dq)).norm() - rotvec_from_quat(q).norm())
                .abs()
                > 1e-4
        );
    }

    /// Seed Eq. 3.39 labels the scalar `q1` (components `q1..q4`); Eqs. 3.36–3.42 label it `q0`.
    /// Same operation: the scalar (index 0) is kept, the vector part negated.
    #[test]
    fn seed_eq_3_39_labels_scalar_q1() {
        let printed = |q: [f64; 4]| [q[0], -q[1], -q[2], -q[3]]; // [q1,q2,q3,q4]* = [q1,−q2,−q3,−q4]
        let q = Quat::new(0.5, 0.5, -0.5, 0.5);
        assert_eq!(q.conjugate().to_array(), printed(q.to_array()));
        assert!(close(q * q.conjugate(), Quat::IDENTITY, 1e-16));
    }

    #[test]
    fn propagate_rotvec_stays_unit() {
        let mut q = Quat::IDENTITY;
        for _ in 0..10_000 {
            q = quat_propagate_rotvec(q, &Vector3::new(1e-3, -2e-3, 3e-3));
        }
        assert!((q.norm() - 1.0).abs() < 1e-15);
        let exact = quat_from_rotvec(&Vector3::new(10.0, -20.0, 30.0));
        // constant axis: 10_000 increments compose to the total rotation (rounding ~1e-12)
        assert!(
            close(q, exact, 1e-11)
                || close(
                    q,
                    Quat::new(-exact.q0, -exact.q1, -exact.q2, -exact.q3),
                    1e-11
                )
        );
    }
}
