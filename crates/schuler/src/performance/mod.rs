//! INS performance metrics of seed §3.8: circular error probable (CEP), CEP rate and the
//! accuracy grades of Table 3.2.
//!
//! - [`cep`]: CEP of a set of horizontal errors — the radius holding half of them (§3.8.2),
//!   as the exact sample median of the radii, with the Gaussian approximation
//!   `CEP ≈ 0.5887 (σ_1 + σ_2)` (isotropic: `σ √(2 ln 2)`) for comparison; CEP(t) across the
//!   runs of a Monte Carlo; horizontal (north, east) errors of geodetic positions.
//! - [`rate`]: CEP rate, the least-squares slope of CEP(t) (through the origin by default).
//! - [`grade`]: high / medium / low classification by the decades of Table 3.2.
//!
//! Units: SI inside (m, s, m/s, rad, rad/s, m/s²); nautical miles per hour appear only through
//! the constant [`M_S_PER_NMI_H`] and the grade table's nominal values.

pub mod cep;
pub mod grade;
pub mod rate;

pub use cep::{
    cep, cep_gaussian, cep_isotropic, cep_normal, cep_over_time, horizontal_errors, GaussianCep,
    CEP_ISOTROPIC_FACTOR,
};
pub use grade::{classify_accel_bias, classify_cep_rate, classify_gyro_bias, Grade};
pub use rate::{cep_rate, CepRate, RateFit};

/// The SI nautical mile, m (seed §3.8.2: 1.852 km).
pub const NMI: f64 = 1852.0;

/// One nautical mile per hour in m/s (1852 / 3600).
pub const M_S_PER_NMI_H: f64 = NMI / 3600.0;
