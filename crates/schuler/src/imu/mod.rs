//! Inertial sensor error models and IMU simulation (seed §3.3, §3.4.2, §3.4.3, Tables 3.1/3.2).
//!
//! The simulator takes *ideal* body-frame increments over one sample — `theta_b` (rad, gyro
//! angle increment) and `dv_b` (m/s, accelerometer velocity increment) — or ideal rates
//! `w_ib_b` (rad/s) and `f_ib_b` (m/s²), and returns what a sensor cluster with the modelled
//! errors would output. One concept per file:
//!
//! - [`units`]: the one place where datasheet units (deg/h, deg/√h, µg, m/s/√h, ppm) become SI.
//! - [`random`]: white noise, first-order Gauss–Markov, random walk, harmonic, 1/f (flicker).
//! - [`fixed_pattern`]: scale-factor sign asymmetry, polynomial nonlinearity, dead zone (Fig. 3.3).
//! - [`quantization`]: accumulating (carry-the-remainder) and independent per-sample rounding.
//! - [`cluster`]: the matrix `M` of Eq. 3.1 for triads and skewed clusters of N ≥ 3 sensors,
//!   and the pseudo-inverse compensation of Eq. 3.4.
//! - [`cross_sensitivity`]: g/g² sensitivity, rate sensitivity, lever arms (Eq. 3.8), hinge
//!   angular-acceleration sensitivity, temperature, saturation.
//! - [`stability`]: turn-on-to-turn-on parameter draws (Eq. 3.9) and in-run drift.
//! - [`faults`]: stuck output, bias step, dropped samples, reported as flags.
//! - [`spec`]: sensor specifications in datasheet units and their conversion to the SI
//!   [`simulate::SensorModel`]; [`presets`]: the seed's grades and typical IMUs.
//! - [`simulate`]: the streaming [`simulate::ImuSimulator`].
//!
//! Output model of one sensor `i` of a cluster (rates, per sample; see `docs/imu.md`):
//! `y_i = sat( dz( nl( asym( m_i · u_i · (1 + δs_i(t) + s_T,i ΔT) ) ) ) + cross_i + b_i(t) )`,
//! increment `= y_i · dt`, then quantized. `m_i` is row `i` of `M` (Eq. 3.1 written with an
//! *output* bias, `z_out = M z_in + b`).

pub mod cluster;
pub mod cross_sensitivity;
pub mod faults;
pub mod fixed_pattern;
pub mod presets;
pub mod quantization;
pub mod random;
pub mod simulate;
pub mod spec;
pub mod stability;
pub mod units;

pub use faults::{Fault, FaultKind, SensorKind};
pub use quantization::QuantMode;
pub use simulate::{ImuModel, ImuSimulator, SensorModel};
pub use spec::{AccelSpec, FaultSpec, GyroSpec, HarmonicSpec, ImuSpec};
