//! The one place where datasheet units become SI. Every conversion of the IMU module goes
//! through these functions, so a wrong factor is wrong (and tested) once.
//!
//! Conventions (IEEE Std 952/1293 usage):
//! - angle random walk `N` in deg/√h is the root-PSD of white rate noise:
//!   `N [rad/s/√Hz] = N [deg/√h] · (π/180) / 60` (since √h = 60 √s and 1/√Hz = √s);
//! - velocity random walk in m/s/√h: `N [m/s²/√Hz] = N [m/s/√h] / 60`;
//! - rate random walk `K` in deg/h/√h: `K [rad/s/√s] = K · (π/180) / 3600 / 60`;
//! - µg uses standard gravity `G0 = 9.80665 m/s²` (the seed's Table 3.2 rounds it to 9.8).

use std::f64::consts::PI;

/// Standard gravity, m/s² (CGPM 1901, ISO 80000-3); the unit `g` of datasheets.
pub const G0: f64 = 9.80665;
/// One degree in radians.
pub const DEG: f64 = PI / 180.0;
/// Seconds per hour.
pub const HOUR: f64 = 3600.0;

/// deg/h → rad/s (gyro bias, bias instability).
pub fn dph(x: f64) -> f64 {
    x * DEG / HOUR
}
/// deg/s → rad/s.
pub fn dps(x: f64) -> f64 {
    x * DEG
}
/// deg/√h → rad/√s = rad/s/√Hz (angle random walk to white-rate root-PSD).
pub fn deg_rt_h(x: f64) -> f64 {
    x * DEG / 60.0
}
/// deg/h/√h → rad/s/√s (rate random walk).
pub fn dph_rt_h(x: f64) -> f64 {
    x * DEG / HOUR / 60.0
}
/// µg → m/s².
pub fn ug(x: f64) -> f64 {
    x * 1e-6 * G0
}
/// g → m/s².
pub fn g(x: f64) -> f64 {
    x * G0
}
/// m/s/√h → m/s²/√Hz (velocity random walk to white specific-force root-PSD).
pub fn m_s_rt_h(x: f64) -> f64 {
    x / 60.0
}
/// µg/√h → m/s²/√s (accelerometer bias random walk).
pub fn ug_rt_h(x: f64) -> f64 {
    ug(x) / 60.0
}
/// ppm → dimensionless.
pub fn ppm(x: f64) -> f64 {
    x * 1e-6
}
/// ppm/√h → 1/√s (in-run scale-factor random walk).
pub fn ppm_rt_h(x: f64) -> f64 {
    x * 1e-6 / 60.0
}
/// µrad → rad.
pub fn urad(x: f64) -> f64 {
    x * 1e-6
}
/// mm/s → m/s.
pub fn mm_s(x: f64) -> f64 {
    x * 1e-3
}
