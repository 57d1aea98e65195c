//! Euler angles, intrinsic Z-Y-X: yaw ψ about z, then pitch θ about the new y, then roll φ about
//! the newest x, producing `c_nb = Rz(ψ) · Ry(θ) · Rx(φ)` (`v_n = c_nb · v_b`) with the
//! right-hand elementary rotations `Rz(ψ) = [[cψ, −sψ, 0], [sψ, cψ, 0], [0, 0, 1]]` etc.
//! (SciPy: `Rotation.from_euler('ZYX', [yaw, pitch, roll])`.)

use nalgebra::Matrix3;

use super::dcm::dcm_from_quat;
use super::quaternion::Quat;
use super::sincos::sin_cos;

/// Attitude of the body in NED as intrinsic Z-Y-X Euler angles (rad). Named fields only, so
/// the order of the sequence (yaw, pitch, roll) can never be confused with argument order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Euler {
    /// Rotation about body x (last applied), rad; returned in (−π, π].
    pub roll: f64,
    /// Rotation about the intermediate y, rad; returned in [−π/2, π/2].
    pub pitch: f64,
    /// Rotation about NED z (first applied), rad; returned in (−π, π].
    pub yaw: f64,
}

/// `c_nb = Rz(yaw) · Ry(pitch) · Rx(roll)` (`v_n = c_nb · v_b`), written out element by element.
pub fn dcm_from_euler(e: &Euler) -> Matrix3<f64> {
    let (sr, cr) = sin_cos(e.roll);
    let (sp, cp) = sin_cos(e.pitch);
    let (sy, cy) = sin_cos(e.yaw);
    Matrix3::new(
        cp * cy,
        sr * sp * cy - cr * sy,
        cr * sp * cy + sr * sy,
        cp * sy,
        sr * sp * sy + cr * cy,
        cr * sp * sy - sr * cy,
        -sp,
        sr * cp,
        cr * cp,
    )
}

/// Z-Y-X Euler angles of an orthonormal `c_nb` (`v_n = c_nb · v_b`): pitch in [−π/2, π/2],
/// roll and yaw in (−π, π]. Valid at gimbal lock: yaw comes from the first column,
/// `ψ = atan2(c21, c11)` (arbitrary but harmless when `cos θ = 0`), pitch from
/// `θ = atan2(−c31, hypot(c11, c21))`, and roll from `M = Rz(ψ)ᵀ c_nb = Ry(θ) Rx(φ)`, whose
/// second row is `[0, cos φ, −sin φ]`. Roll is thus solved consistently with the yaw chosen, and
/// `dcm_from_euler` of the result reproduces `c_nb` to rounding everywhere, including pitch ±π/2.
pub fn euler_from_dcm(c: &Matrix3<f64>) -> Euler {
    let yaw = c[(1, 0)].atan2(c[(0, 0)]);
    let pitch = (-c[(2, 0)]).atan2(c[(0, 0)].hypot(c[(1, 0)]));
    let (sy, cy) = sin_cos(yaw);
    let m22 = cy * c[(1, 1)] - sy * c[(0, 1)];
    let m23 = cy * c[(1, 2)] - sy * c[(0, 2)];
    let roll = (-m23).atan2(m22);
    Euler { roll, pitch, yaw }
}

/// `q_nb = qz(yaw) ⊗ qy(pitch) ⊗ qx(roll)` (same rotation as [`dcm_from_euler`]), returned with
/// `q0 ≥ 0`.
pub fn quat_from_euler(e: &Euler) -> Quat {
    let (sr, cr) = sin_cos(0.5 * e.roll);
    let (sp, cp) = sin_cos(0.5 * e.pitch);
    let (sy, cy) = sin_cos(0.5 * e.yaw);
    Quat::new(
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )
    .canonical()
}

/// Z-Y-X Euler angles of the unit quaternion `q_nb`, through its DCM (so gimbal lock is handled
/// as in [`euler_from_dcm`]).
pub fn euler_from_quat(q: Quat) -> Euler {
    euler_from_dcm(&dcm_from_quat(q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn rx(a: f64) -> Matrix3<f64> {
        Matrix3::new(1.0, 0.0, 0.0, 0.0, a.cos(), -a.sin(), 0.0, a.sin(), a.cos())
    }
    fn ry(a: f64) -> Matrix3<f64> {
        Matrix3::new(a.cos(), 0.0, a.sin(), 0.0, 1.0, 0.0, -a.sin(), 0.0, a.cos())
    }
    fn rz(a: f64) -> Matrix3<f64> {
        Matrix3::new(a.cos(), -a.sin(), 0.0, a.sin(), a.cos(), 0.0, 0.0, 0.0, 1.0)
    }

    #[test]
    fn sequence_is_rz_ry_rx() {
        let e = Euler {
            roll: 0.3,
            pitch: -0.7,
            yaw: 2.5,
        };
        let explicit = rz(e.yaw) * ry(e.pitch) * rx(e.roll);
        assert!((dcm_from_euler(&e) - explicit).amax() < 1e-15);
        assert!((dcm_from_quat(quat_from_euler(&e)) - explicit).amax() < 1e-15);
        let back = euler_from_dcm(&explicit);
        assert!((back.roll - e.roll).abs() < 1e-15 && (back.pitch - e.pitch).abs() < 1e-15);
        assert!((back.yaw - e.yaw).abs() < 1e-15);
    }

    #[test]
    fn nose_up_pitch_turns_forward_axis_up() {
        // NED: positive pitch raises the nose, so body x gets a negative down component.
        let c = dcm_from_euler(&Euler {
            roll: 0.0,
            pitch: 0.1,
            yaw: 0.0,
        });
        assert!((c[(2, 0)] + 0.1f64.sin()).abs() < 1e-16);
        // positive yaw turns the nose from north towards east
        let c = dcm_from_euler(&Euler {
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.1,
        });
        assert!(c[(1, 0)] > 0.0);
    }

    #[test]
    fn gimbal_lock_reproduces_dcm() {
        for pitch in [FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2 - 1e-9, -FRAC_PI_2 + 1e-12] {
            for (roll, yaw) in [(0.4, -1.1), (-2.9, 3.0), (0.0, 0.0), (1.0, 1.0)] {
                let c = rz(yaw) * ry(pitch) * rx(roll);
                let e = euler_from_dcm(&c);
                assert!(
                    (dcm_from_euler(&e) - c).amax() < 1e-15,
                    "pitch {pitch} roll {roll} yaw {yaw}: {e:?}"
                );
                assert!(e.pitch.abs() <= FRAC_PI_2);
                let q = quat_from_euler(&Euler { roll, pitch, yaw });
                assert!((dcm_from_euler(&euler_from_quat(q)) - c).amax() < 1e-15);
            }
        }
    }
}
