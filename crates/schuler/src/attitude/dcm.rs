//! Direction cosine matrices and their conversion to and from quaternions.
//!
//! `c_nb` maps body vectors into NED, `v_n = c_nb · v_b`, the same rotation as the quaternion
//! `q_nb` with `v_n = q_nb ⊗ v_b ⊗ q_nb*`.

use nalgebra::Matrix3;

use super::quaternion::Quat;
use super::UNIT_TOLERANCE;
use crate::{Error, Result};

/// DCM of the unit quaternion `q_nb`: `v_n = c_nb · v_b` with `c_nb · v = q_nb ⊗ v ⊗ q_nb*`,
/// `c_nb = (q0² − |q_v|²) I + 2 q_v q_vᵀ + 2 q0 [q_v×]`.
///
/// Seed Eq. 3.41 prints `C = (2q0² − 1) I + 2 q_v q_vᵀ − 2 q0 [q_v×]` and calls it
/// body → inertial. For Hamilton quaternions with `v_i = q ⊗ v_b ⊗ q*` that matrix is the
/// transpose, inertial → body (the sign of the `[q_v×]` term is flipped); pinned by
/// `seed_eq_3_41_is_the_transpose`. The expanded Eq. 3.42 also misprints two elements: it gives
/// `(2,3) = 2q2² + 2q0q1` and `(3,2) = 2q2² − 2q0q1`; the transpose of the right `c_nb` has
/// `2q2q3 + 2q0q1` and `2q2q3 − 2q0q1` (pinned by `seed_eq_3_42_element_23_typo` and
/// `seed_eq_3_42_element_32_typo`).
pub fn dcm_from_quat(q: Quat) -> Matrix3<f64> {
    let Quat { q0, q1, q2, q3 } = q;
    let (q00, q11, q22, q33) = (q0 * q0, q1 * q1, q2 * q2, q3 * q3);
    let (q01, q02, q03) = (q0 * q1, q0 * q2, q0 * q3);
    let (q12, q13, q23) = (q1 * q2, q1 * q3, q2 * q3);
    Matrix3::new(
        q00 + q11 - q22 - q33,
        2.0 * (q12 - q03),
        2.0 * (q13 + q02),
        2.0 * (q12 + q03),
        q00 - q11 + q22 - q33,
        2.0 * (q23 - q01),
        2.0 * (q13 - q02),
        2.0 * (q23 + q01),
        q00 - q11 - q22 + q33,
    )
}

/// Unit quaternion `q_nb` (with `q0 ≥ 0`) of an orthonormal DCM `c_nb` (`v_n = c_nb · v_b`),
/// by Shepperd's largest-pivot method: of `4q0² = 1 + tr c`, `4q1² = 1 + c11 − c22 − c33`, …
/// the largest is solved by a square root and the other three components from the off-diagonal
/// sums and differences divided by it, so no division by a small number occurs (angles near π
/// included). The result is normalized, which also absorbs a slightly non-orthonormal `c`.
pub fn quat_from_dcm(c: &Matrix3<f64>) -> Quat {
    let (c11, c22, c33) = (c[(0, 0)], c[(1, 1)], c[(2, 2)]);
    let tr = c11 + c22 + c33;
    let q = if tr >= c11 && tr >= c22 && tr >= c33 {
        let f = (1.0 + tr).max(0.0).sqrt(); // 2|q0|
        let d = 0.5 / f;
        Quat::new(
            0.5 * f,
            (c[(2, 1)] - c[(1, 2)]) * d,
            (c[(0, 2)] - c[(2, 0)]) * d,
            (c[(1, 0)] - c[(0, 1)]) * d,
        )
    } else if c11 >= c22 && c11 >= c33 {
        let f = (1.0 + c11 - c22 - c33).max(0.0).sqrt(); // 2|q1|
        let d = 0.5 / f;
        Quat::new(
            (c[(2, 1)] - c[(1, 2)]) * d,
            0.5 * f,
            (c[(0, 1)] + c[(1, 0)]) * d,
            (c[(0, 2)] + c[(2, 0)]) * d,
        )
    } else if c22 >= c33 {
        let f = (1.0 - c11 + c22 - c33).max(0.0).sqrt(); // 2|q2|
        let d = 0.5 / f;
        Quat::new(
            (c[(0, 2)] - c[(2, 0)]) * d,
            (c[(0, 1)] + c[(1, 0)]) * d,
            0.5 * f,
            (c[(1, 2)] + c[(2, 1)]) * d,
        )
    } else {
        let f = (1.0 - c11 - c22 + c33).max(0.0).sqrt(); // 2|q3|
        let d = 0.5 / f;
        Quat::new(
            (c[(1, 0)] - c[(0, 1)]) * d,
            (c[(0, 2)] + c[(2, 0)]) * d,
            (c[(1, 2)] + c[(2, 1)]) * d,
            0.5 * f,
        )
    };
    let q = q.canonical();
    // |q| ≈ 1 (one component ≥ 1/2 by the pivot choice): the plain norm cannot overflow.
    let n = q.norm_squared().sqrt();
    Quat::new(q.q0 / n, q.q1 / n, q.q2 / n, q.q3 / n)
}

/// Refuses a matrix that is not a rotation: `max |cᵀc − I| > UNIT_TOLERANCE` (1e-6) or
/// `det c < 0` (a reflection), naming `arg`. NaN/inf fail the test too.
pub fn check_dcm(arg: &'static str, c: &Matrix3<f64>) -> Result<()> {
    let err = orthonormality_error(c);
    if err.is_nan() || err > UNIT_TOLERANCE {
        return Err(Error::OutOfRange {
            arg,
            message: format!(
                "a rotation matrix is required (max |c^T c - I| <= {UNIT_TOLERANCE}), got {err:e}"
            ),
        });
    }
    let det = c.determinant();
    if det < 0.0 {
        return Err(Error::OutOfRange {
            arg,
            message: format!(
                "a rotation matrix is required (det = +1), got a reflection with det = {det}"
            ),
        });
    }
    Ok(())
}

/// `max |cᵀc − I|` from the six distinct entries of the symmetric `cᵀc` (column dot
/// products; 18 mul instead of nalgebra's full 27-mul product and 9-entry scan). NaN if any
/// entry of `c` is NaN.
fn orthonormality_error(c: &Matrix3<f64>) -> f64 {
    let col = |j: usize| [c[(0, j)], c[(1, j)], c[(2, j)]];
    let (a, b, d) = (col(0), col(1), col(2));
    let dot = |x: [f64; 3], y: [f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    let e = [
        dot(a, a) - 1.0,
        dot(b, b) - 1.0,
        dot(d, d) - 1.0,
        dot(a, b),
        dot(a, d),
        dot(b, d),
    ];
    let max = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // f64::max drops NaN; the sum keeps it
    if e.iter().sum::<f64>().is_nan() {
        f64::NAN
    } else {
        max
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
        crate::attitude::skew::skew(v)
    }

    fn sample() -> Quat {
        Quat::new(0.4, -0.3, 0.6, 0.2).normalize().unwrap()
    }

    /// Seed Eq. 3.41 as printed: `(2q0² − 1) I + 2 q qᵀ − 2 q0 [q×]`.
    fn seed_3_41(q: Quat) -> Matrix3<f64> {
        let v = q.vector();
        Matrix3::identity() * (2.0 * q.q0 * q.q0 - 1.0) + v * v.transpose() * 2.0
            - skew(&v) * (2.0 * q.q0)
    }

    /// Seed Eq. 3.42 as printed (element by element).
    fn seed_3_42(q: Quat) -> Matrix3<f64> {
        let Quat { q0, q1, q2, q3 } = q;
        let d = 2.0 * q0 * q0 - 1.0;
        Matrix3::new(
            d + 2.0 * q1 * q1,
            2.0 * q1 * q2 + 2.0 * q0 * q3,
            2.0 * q1 * q3 - 2.0 * q0 * q2,
            2.0 * q1 * q2 - 2.0 * q0 * q3,
            d + 2.0 * q2 * q2,
            2.0 * q2 * q2 + 2.0 * q0 * q1,
            2.0 * q1 * q3 + 2.0 * q0 * q2,
            2.0 * q2 * q2 - 2.0 * q0 * q1,
            d + 2.0 * q3 * q3,
        )
    }

    /// Independent oracle: column j of c_nb is q ⊗ e_j ⊗ q* (the defining sandwich product).
    fn sandwich_dcm(q: Quat) -> Matrix3<f64> {
        let cols: Vec<Vector3<f64>> = (0..3)
            .map(|j| {
                (q * Quat::from_scalar_vector(0.0, &Vector3::ith(j, 1.0)) * q.conjugate()).vector()
            })
            .collect();
        Matrix3::from_columns(&cols)
    }

    #[test]
    fn dcm_from_quat_is_the_sandwich_product() {
        let q = sample();
        assert!((dcm_from_quat(q) - sandwich_dcm(q)).amax() < 1e-15);
    }

    #[test]
    fn seed_eq_3_41_is_the_transpose() {
        let q = sample();
        let printed = seed_3_41(q);
        assert!(
            (printed - dcm_from_quat(q).transpose()).amax() < 1e-15,
            "3.41 is inertial→body"
        );
        assert!(
            (printed - dcm_from_quat(q)).amax() > 0.1,
            "3.41 is not body→inertial"
        );
    }

    #[test]
    fn seed_eq_3_42_element_23_typo() {
        let q = sample();
        let (printed, right) = (seed_3_42(q), seed_3_41(q));
        let Quat { q0, q1, q2, q3 } = q;
        assert!((right[(1, 2)] - (2.0 * q2 * q3 + 2.0 * q0 * q1)).abs() < 1e-15);
        assert!(
            (printed[(1, 2)] - right[(1, 2)]).abs() > 0.05,
            "printed (2,3) = 2q2² + 2q0q1 is wrong"
        );
    }

    #[test]
    fn seed_eq_3_42_element_32_typo() {
        let q = sample();
        let (printed, right) = (seed_3_42(q), seed_3_41(q));
        let Quat { q0, q1, q2, q3 } = q;
        assert!((right[(2, 1)] - (2.0 * q2 * q3 - 2.0 * q0 * q1)).abs() < 1e-15);
        assert!(
            (printed[(2, 1)] - right[(2, 1)]).abs() > 0.05,
            "printed (3,2) = 2q2² − 2q0q1 is wrong"
        );
        // the other seven printed elements agree with 3.41; the printed matrix is not orthogonal
        let mut diff = printed - right;
        diff[(1, 2)] = 0.0;
        diff[(2, 1)] = 0.0;
        assert!(diff.amax() < 1e-15);
        assert!((printed * printed.transpose() - Matrix3::identity()).amax() > 1e-2);
    }

    #[test]
    fn shepperd_every_pivot_and_sign() {
        // one rotation per pivot branch: small angle (trace), and π-ish about x, y, z
        let qs = [
            Quat::new(0.9, 0.1, -0.3, 0.2),
            Quat::new(0.1, 0.9, 0.3, -0.2),
            Quat::new(-0.1, 0.2, 0.9, 0.3),
            Quat::new(0.05, -0.3, 0.2, -0.9),
        ];
        for q in qs {
            let q = q.normalize().unwrap();
            let back = quat_from_dcm(&sandwich_dcm(q));
            let expect = q.canonical();
            assert!(back.q0 >= 0.0);
            assert!((Vector3::new(back.q1, back.q2, back.q3) - expect.vector()).amax() < 1e-15);
            assert!((back.q0 - expect.q0).abs() < 1e-15);
        }
    }

    #[test]
    fn check_dcm_refuses_non_rotations() {
        assert!(check_dcm("c", &Matrix3::identity()).is_ok());
        let mut c = Matrix3::identity();
        c[(0, 1)] = 2e-6;
        assert!(check_dcm("c", &c).unwrap_err().to_string().contains("`c`"));
        c[(0, 1)] = 5e-7;
        assert!(check_dcm("c", &c).is_ok());
        let reflection = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        assert!(check_dcm("c_nb", &reflection)
            .unwrap_err()
            .to_string()
            .contains("det"));
        let mut nan = Matrix3::identity();
        nan[(2, 2)] = f64::NAN;
        assert!(check_dcm("c", &nan).is_err());
    }
}
