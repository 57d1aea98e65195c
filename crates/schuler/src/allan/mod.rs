//! Allan-variance noise analysis of inertial sensor records (IEEE Std 952-1997 Annex C,
//! IEEE Std 1293, NIST SP1065).
//!
//! - [`dev`]: overlapping Allan, modified Allan and overlapping Hadamard deviations of rate
//!   samples (rad/s, m/s²) or phase data, O(N) per averaging factor `m` (τ = m·dt); also the
//!   non-overlapping Allan and Hadamard, time and total deviations.
//! - [`row_sums`]: the cache-friendly evaluation of long factors that are multiples of 1024.
//! - [`edf`]: equivalent degrees of freedom for chi-squared confidence intervals.
//! - [`identify`]: the five-term noise model (Q, N, B, K, R) fitted to ln AVAR with the
//!   EDF-based errors (generalised least squares, coefficient intervals, goodness of fit), and
//!   the slope-line method.
//!
//! Units: τ in s; deviations in the units of the input rate; noise coefficients in SI of that
//! rate (for a gyro in rad/s: Q rad, N rad/√s, B rad/s, K rad/s/√s, R rad/s²).

pub mod dev;
pub mod edf;
pub mod identify;
pub mod row_sums;

pub use dev::{deviation_from_phase, deviation_from_phase_rows, deviation_from_rate, m_grid, phase_from_rate, Deviation, Grid};
pub use edf::{edf_greenhall, edf_simple, edf_total};
pub use identify::{digamma, fit_noise_model, log_chi2_moments, slope_method, term_factors, trigamma, NoiseCoefficients, NoiseFit, TERM_EXPONENTS};
