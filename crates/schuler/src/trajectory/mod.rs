//! Reference trajectories with exact ideal IMU output (seed §3.7, issue 3 §1).
//!
//! A [`Trajectory`] is truth motion on the rotating ellipsoid, written as closed-form functions
//! of time ([`motion`]); [`generate`] turns it into the output of an error-free ISA (gyro and
//! accelerometer triads, body axes forward-right-down):
//!
//! - specific force `f_ib_n = v̇_n + (2 w_ie_n + w_en_n) × v_n − g_n(lat, h)` (from
//!   `v̇_n = c_nb f_ib_b − (2 w_ie_n + w_en_n) × v_n + g_n`), `f_ib_b = c_bn f_ib_n`, with
//!   `g_n` the exact normal gravity of [`crate::earth::normal_gravity`] (the navigator's);
//! - angular rate `w_ib_b = w_nb_b + c_bn (w_ie_n + w_en_n)`;
//! - increments `theta_b = ∫ w_ib_b dt`, `dv_b = ∫ f_ib_b dt` over each (sub-)interval by
//!   8-node Gauss–Legendre quadrature on steps that never straddle a segment join, never by
//!   differencing the truth;
//! - geodetic position from `lat' = v_N/(r_M+h)`, `lon' = v_E/((r_T+h) cos lat)`, `h' = −v_D`
//!   by the Gauss collocation method of order 16 on the same nodes.

pub mod ecef;
pub mod generate;
pub mod motion;
pub mod profile;
pub mod quadrature;
pub mod scenarios;

pub use ecef::{Channel, EcefGenerator, EcefKinematics, EcefTrajectory, EcefTruth};
pub use generate::{generate, generate_with, GenOptions, Generator, ImuRecord, RowChunk, TruthSample};
pub use motion::{right_jacobian_times, Kinematics, Oscillation, Segment, Start, Trajectory};
pub use quadrature::GaussLegendre;
