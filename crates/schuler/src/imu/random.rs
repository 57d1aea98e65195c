//! Zero-mean random sensor errors (seed §3.3.1), each exactly discretized for a sample
//! interval `dt` and expressed as the *average rate* over the interval (rad/s or m/s²), so that
//! the increment error is `rate · dt`.
//!
//! - White rate noise of root-PSD `N` (rad/s/√Hz, i.e. the
//!   angle random walk) gives an average rate over `dt` of variance `N²/dt`, hence an increment
//!   variance `N²·dt` and an integrated angle variance `N²·t` (the random walk of §3.3.1.3).
//! - First-order Gauss–Markov `(σ, τ)`: `x_k = φ x_{k−1} + w_k`, `φ = e^{−dt/τ}`,
//!   `Var w = σ²(1 − φ²)`, started from the stationary law `N(0, σ²)`.
//! - Random walk: `ε_k = ε_{k−1} + w_{k−1}`, `Var w = Q_w = K²·dt`, so `σ_k² = σ_0² + k·Q_w`
//!   (§3.3.1.3) with `ε_0 = 0` (the turn-on draw of [`crate::imu::stability`] plays `σ_0`).
//! - Harmonic: `A sin(2π f t + φ)`, integrated exactly over the interval.
//! - 1/f (flicker): a sum of Gauss–Markov processes with log-spaced corners, see [`Flicker`].

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use rand::SeedableRng;
use std::f64::consts::PI;

/// Seeded generator of standard normal draws (xoshiro256++ + ziggurat): the same seed and the
/// same build give bit-identical sequences.
#[derive(Clone, Debug)]
pub struct NormalRng(Xoshiro256PlusPlus);

impl NormalRng {
    /// Generator for `seed`; `stream` selects a non-overlapping sub-stream (2¹⁹² draws apart).
    pub fn new(seed: u64, stream: u32) -> Self {
        let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
        for _ in 0..stream {
            r.long_jump();
        }
        NormalRng(r)
    }
    /// One draw of N(0, 1).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        StandardNormal.sample(&mut self.0)
    }
    /// One raw 64-bit draw (for tests of the stream).
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
}

/// First-order Gauss–Markov process, exactly discretized.
#[derive(Clone, Debug, PartialEq)]
pub struct GaussMarkov {
    /// `φ = e^{−dt/τ}`.
    pub phi: f64,
    /// Standard deviation of the driving noise, `σ √(1 − φ²)`.
    pub q_sd: f64,
    /// Current value (output units).
    pub state: f64,
}

impl GaussMarkov {
    /// Process of stationary standard deviation `sigma` and correlation time `tau` (s), sampled
    /// every `dt` (s), started from a stationary draw.
    pub fn new(sigma: f64, tau: f64, dt: f64, rng: &mut NormalRng) -> Self {
        let phi = (-dt / tau).exp();
        let q_sd = sigma * (1.0 - phi * phi).sqrt();
        GaussMarkov { phi, q_sd, state: sigma * rng.normal() }
    }
    /// Returns the current value, then advances one sample.
    #[inline]
    pub fn step(&mut self, rng: &mut NormalRng) -> f64 {
        let x = self.state;
        self.state = self.phi * x + self.q_sd * rng.normal();
        x
    }
}

/// Random walk `ε_k = ε_{k−1} + w_{k−1}` with `sd(w) = K √dt` (K in units/√s), `ε_0 = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomWalk {
    /// Standard deviation of one step, `√Q_w`.
    pub step_sd: f64,
    /// Current value.
    pub state: f64,
}

impl RandomWalk {
    /// Random walk of intensity `k` (units/√s) sampled every `dt` (s).
    pub fn new(k: f64, dt: f64) -> Self {
        RandomWalk { step_sd: k * dt.sqrt(), state: 0.0 }
    }
    /// Returns the current value, then advances one sample.
    #[inline]
    pub fn step(&mut self, rng: &mut NormalRng) -> f64 {
        let x = self.state;
        self.state += self.step_sd * rng.normal();
        x
    }
}

/// Average over `[t0, t0 + dt]` of `amplitude · sin(2π f t + phase)` (exact integral).
#[inline]
pub fn harmonic_average(amplitude: f64, freq_hz: f64, phase: f64, t0: f64, dt: f64) -> f64 {
    let w = 2.0 * PI * freq_hz;
    if w * dt < 1e-9 {
        // Integrand constant to first order: avoid 0/0.
        return amplitude * (w * (t0 + 0.5 * dt) + phase).sin();
    }
    amplitude * ((w * t0 + phase).cos() - (w * (t0 + dt) + phase).cos()) / (w * dt)
}

/// Corners per decade of the flicker synthesis.
pub const FLICKER_PER_DECADE: f64 = 2.0;
/// Corners added beyond each band edge (1.5 decades at 2/decade) to flatten the edges.
pub const FLICKER_EXTRA: usize = 3;
/// Stated ripple of the flicker model PSD against `B²/(π f)` (one-sided) inside `[f_lo, f_hi]`, dB.
pub const FLICKER_RIPPLE_DB: f64 = 0.2;

/// 1/f noise over a declared band `[f_lo, f_hi]` (Hz) with the IEEE Std 952 bias-instability
/// PSD: two-sided `B²/(2π f)`, i.e. one-sided `S(f) = B²/(π f)`, whose Allan-deviation floor
/// is `√(2 ln 2/π) B = 0.664 B` (one-sided `h/f` gives `σ² = 2 ln 2 · h`).
///
/// Synthesis: Gauss–Markov processes with corners `f_j` log-spaced at
/// [`FLICKER_PER_DECADE`] per decade from `f_lo` to `f_hi` (plus [`FLICKER_EXTRA`] beyond
/// each edge), all of variance `s² = B² ln r / π` (`r` the corner ratio). A Lorentzian of
/// variance `s²` has one-sided PSD `(2s²/(π f_j)) / (1 + (f/f_j)²)`; summing over corners of
/// density `1/ln r` per unit `ln f_j` gives `(2s²/(π ln r)) ∫ df_j/(f_j² + f²) = s²/(f ln r)`,
/// i.e. `B²/(π f)`. The discrete sum ripples within [`FLICKER_RIPPLE_DB`] inside the band
/// (continuous-time PSD). Extension corners above the Nyquist frequency are not simulated, so
/// for `f_hi` near Nyquist the top of the band droops by a fraction of a dB.
#[derive(Clone, Debug, PartialEq)]
pub struct Flicker {
    /// The component processes.
    pub parts: Vec<GaussMarkov>,
}

/// Corner frequencies (Hz) and common standard deviation of the flicker synthesis.
pub fn flicker_corners(b: f64, f_lo: f64, f_hi: f64) -> (Vec<f64>, f64) {
    let step = 1.0 / FLICKER_PER_DECADE;
    let decades = (f_hi / f_lo).log10();
    let inner = (decades / step).ceil().max(1.0) as usize; // intervals inside the band
    let step = decades / inner as f64; // exact fit of the band ends
    let lo = f_lo.log10() - FLICKER_EXTRA as f64 * step;
    let count = inner + 1 + 2 * FLICKER_EXTRA;
    let corners: Vec<f64> = (0..count).map(|j| 10f64.powf(lo + j as f64 * step)).collect();
    let ln_r = step * std::f64::consts::LN_10;
    (corners, b * (ln_r / PI).sqrt())
}

/// Continuous-time one-sided PSD of the flicker synthesis at `f` (Hz), units²/Hz.
pub fn flicker_model_psd(b: f64, f_lo: f64, f_hi: f64, f: f64) -> f64 {
    let (corners, s) = flicker_corners(b, f_lo, f_hi);
    corners
        .iter()
        .map(|fc| 2.0 * s * s / (PI * fc) / (1.0 + (f / fc).powi(2)))
        .sum()
}

impl Flicker {
    /// Flicker noise of coefficient `b` (units of rate) over `[f_lo, f_hi]` Hz, sampled every `dt`.
    pub fn new(b: f64, f_lo: f64, f_hi: f64, dt: f64, rng: &mut NormalRng) -> Self {
        let (corners, s) = flicker_corners(b, f_lo, f_hi);
        // Corners above Nyquist would fold into a white floor over the band: leave them out
        // (only extension corners can be there, since f_hi <= Nyquist is enforced).
        let parts = corners
            .iter()
            .filter(|fc| **fc <= 0.5 / dt)
            .map(|fc| GaussMarkov::new(s, 1.0 / (2.0 * PI * fc), dt, rng))
            .collect();
        Flicker { parts }
    }
    /// Returns the current value, then advances one sample.
    #[inline]
    pub fn step(&mut self, rng: &mut NormalRng) -> f64 {
        self.parts.iter_mut().map(|p| p.step(rng)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flicker_model_ripple_within_stated_bound() {
        // Analytic check of the synthesis (independent of sampling): |10 log10(S/target)| in band.
        for (lo, hi) in [(1e-3f64, 1.0f64), (0.01, 5.0), (1e-4, 0.1)] {
            let b = 2.0;
            for k in 0..=400 {
                let f = lo * (hi / lo).powf(k as f64 / 400.0);
                let s = flicker_model_psd(b, lo, hi, f);
                let target = b * b / (PI * f); // one-sided
                let db = 10.0 * (s / target).log10();
                assert!(db.abs() < FLICKER_RIPPLE_DB, "ripple {db} dB at {f} Hz band ({lo},{hi})");
            }
        }
    }

    #[test]
    fn harmonic_average_is_the_exact_integral() {
        // Compare with a fine midpoint quadrature.
        let (a, f, ph, t0, dt) = (0.3, 7.0, 0.4, 1.234, 0.01);
        let m = 20000;
        let q: f64 = (0..m)
            .map(|j| a * (2.0 * PI * f * (t0 + (j as f64 + 0.5) * dt / m as f64) + ph).sin())
            .sum::<f64>()
            / m as f64;
        assert!((harmonic_average(a, f, ph, t0, dt) - q).abs() < 1e-9);
    }
}
