//! Calibration-parameter instabilities (seed §3.4.3).
//!
//! **Turn-on to turn-on** (Eq. 3.9, `P_k = P_{k−1} + ΔP`): the calibration error of bias, scale
//! factor and misalignment at turn-on `k` is a random walk over turn-ons,
//! `e_k = e_0 + Σ_{j=1..k} d_j`, `e_0 ~ N(0, P_0)`, `d_j ~ N(0, ΔP)`, so
//! `Var e_k = P_0 + k·ΔP`. The path is drawn from the run's seed on its own stream, so turn-on
//! `k+1` of a seed equals turn-on `k` plus one more step.
//!
//! **In-run drift**: the bias random walk of [`crate::imu::random::RandomWalk`] and a
//! scale-factor random walk (`δs_k = δs_{k−1} + w`, `sd(w) = K_s √dt`), advanced by the
//! simulator every sample.

use super::random::NormalRng;

/// Standard deviations (per sensor, SI) of the turn-on calibration errors, Eq. 3.9.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TurnOnSpec {
    /// `√P_0` of the bias (rad/s or m/s²).
    pub bias0: f64,
    /// `√ΔP` of the bias per turn-on.
    pub bias_delta: f64,
    /// `√P_0` of the scale factor (dimensionless).
    pub scale0: f64,
    /// `√ΔP` of the scale factor per turn-on.
    pub scale_delta: f64,
    /// `√P_0` of each misalignment angle (rad), perpendicular to the input axis.
    pub mis0: f64,
    /// `√ΔP` of each misalignment angle per turn-on.
    pub mis_delta: f64,
}

/// Draws the calibration errors of turn-on `k` and applies them in place to `m` (N×3,
/// row-major) and the output `bias` (N): `m_i ← (1 + δs_i)(m_i + |m_i| μ⊥_i)`,
/// `b_i ← b_i + δb_i`, with `μ⊥_i` the drawn misalignment with its component along `m_i`
/// removed (a pure tilt of the input axis). Draws 5 normals per sensor per step whatever the
/// σ's, so the stream position does not depend on which σ's are zero.
pub fn apply_turn_on(spec: &TurnOnSpec, k: u32, m: &mut [f64], bias: &mut [f64], rng: &mut NormalRng) {
    let n = bias.len();
    let mut acc = vec![[0.0f64; 5]; n];
    for j in 0..=k {
        let (sb, ss, sm) = if j == 0 {
            (spec.bias0, spec.scale0, spec.mis0)
        } else {
            (spec.bias_delta, spec.scale_delta, spec.mis_delta)
        };
        for a in acc.iter_mut() {
            a[0] += sb * rng.normal();
            a[1] += ss * rng.normal();
            for c in 0..3 {
                a[2 + c] += sm * rng.normal();
            }
        }
    }
    for (i, a) in acc.iter().enumerate() {
        let row = &mut m[3 * i..3 * i + 3];
        let norm = (row[0] * row[0] + row[1] * row[1] + row[2] * row[2]).sqrt();
        if norm > 0.0 {
            let u = [row[0] / norm, row[1] / norm, row[2] / norm];
            let v = [a[2], a[3], a[4]];
            let along = v[0] * u[0] + v[1] * u[1] + v[2] * u[2];
            for c in 0..3 {
                row[c] = (1.0 + a[1]) * (row[c] + norm * (v[c] - along * u[c]));
            }
        }
        bias[i] += a[0];
    }
}
