//! Attitude algebra (seed §3.7.5, Fig. 3.20): rotation vectors, unit quaternions (Hamilton,
//! scalar first), direction cosine matrices and Z-Y-X Euler angles, with every conversion, and
//! the Bortz noncommutative rate vector (Eq. 3.30).
//!
//! Conventions (see `docs/attitude.md`):
//! - A DCM `c_nb` maps body vectors into NED: `v_n = c_nb · v_b`.
//! - A quaternion `q_nb = [q0, q1, q2, q3]` (scalar first, Hamilton product) is the same
//!   rotation: `v_n = q_nb ⊗ v_b ⊗ q_nb*`. SciPy and Eigen store the scalar LAST.
//! - A rotation vector `rv = θ·u` rotates by angle `θ = |rv|` (right hand) about the unit axis
//!   `u`: `c_nb = exp([rv×])`, `q_nb = [cos(θ/2), u sin(θ/2)]`. Logarithms return `θ ≤ π`.
//! - Euler angles are intrinsic Z-Y-X: `c_nb = Rz(yaw) · Ry(pitch) · Rx(roll)`.
//!
//! The single-item functions assume valid input (unit quaternion, orthonormal DCM) and never
//! fail; the validating entry points are [`Quat::unit_checked`], [`check_dcm`] and the batched
//! functions of [`batch`], which return [`crate::Result`].

pub mod batch;
pub mod bortz;
pub mod dcm;
pub mod euler;
pub mod frames;
pub mod quaternion;
pub mod rotvec;
pub(crate) mod sincos;
pub mod skew;

pub use bortz::{bortz_noncommutative, bortz_rate, BORTZ_SERIES_BELOW};
pub use dcm::{check_dcm, dcm_from_quat, quat_from_dcm};
pub use euler::{dcm_from_euler, euler_from_dcm, euler_from_quat, quat_from_euler, Euler};
pub use frames::{Body, Ecef, Eci, Frame, Ned, Platform, Rot, Vec3, Wander};
pub use quaternion::{quat_multiply, quat_propagate_body, quat_propagate_rotvec, Quat};
pub use rotvec::{
    dcm_from_rotvec, quat_from_rotvec, rotvec_from_dcm, rotvec_from_quat, SMALL_ANGLE_SERIES_BELOW,
};
pub use skew::skew;

/// Tolerance on unit length of an input quaternion (`| |q| − 1 | ≤ UNIT_TOLERANCE`, then
/// normalized silently) and on orthonormality of an input DCM (`max |cᵀc − I| ≤ UNIT_TOLERANCE`).
/// Anything worse is refused: it is a bug upstream, not rounding.
pub const UNIT_TOLERANCE: f64 = 1e-6;
