//! Attitude and velocity increments of one update interval from gyro and accelerometer
//! sub-sample increments: coning (rotation vector) and sculling (specific-force velocity
//! increment) compensation, closed form or by numerical integration of the Bortz equation.
//!
//! Inputs over an update interval `[t_{k−1}, t_k]` of length `T` split into `M` equal
//! sub-intervals: gyro increments `Δθ_i = ∫ ω_ib_b dt` (rad) and accelerometer increments
//! `Δv_i = ∫ f_ib_b dt` (m/s), `i = 1..M`. Outputs, both in the body axes at `t_{k−1}`:
//!
//! - `φ`, the rotation vector of the body over the interval relative to inertial space:
//!   `c_{b(k−1) b(k)} = exp([φ×])`. Closed form (Ignagni 1990; Savage, *Strapdown Analytics*
//!   §7.1.1.1): `φ = Δθ + Σ_{i<j} k_ij Δθ_i × Δθ_j`, `Δθ = Σ Δθ_i`.
//! - `Δv_sf = ∫ c_{b(k−1) b(t)} f_ib_b dt`, the specific-force velocity increment:
//!   `Δv_sf = Δv + ½ Δθ × Δv + (1/6) Δθ × (Δθ × Δv) + Δv_scul` (rotation compensation to
//!   second order plus sculling), with `Δv_scul = Σ_{i<j} k_ij (Δθ_i × Δv_j + Δv_i × Δθ_j)`
//!   (Savage §7.2.2.2; same coefficients as coning).
//!
//! Why the `(1/6)` term: with `α(t) = ∫₀ᵗ ω` and `c_{b(k−1)b(t)} ≈ I + [α×] + ½[α×]²`,
//! `Δv_sf = ∫f + ∫α×f + ½∫α×(α×f)`. For rates linear in time the first two integrals are
//! exactly `Δv + ½Δθ×Δv + Δv_scul`; the third is `(1/6)Δθ×(Δθ×Δv)` to leading order
//! (constant rates; remainder `O(|Δθ|³|Δv|)`). Leaving it out — as the textbook forms do —
//! is a body-frame error `(1/6)ω×(ω×f)T³` per step: in a coordinated turn (rate r, speed V)
//! a horizontal acceleration error `r³VT²/6` toward the turn centre, 2e-6 m/s² for a
//! 6°/s turn at 100 m/s and 100 Hz, which left 1.5 cm after 1 h on the figure-8 scenario
//! (6.6 mm with the term; `docs/strapdown.md`). [`Coning::None`] keeps first order.
//!
//! Coefficients (derivation in `docs/strapdown.md`; pinned by the coning tests): for pure coning
//! every cross product `Δθ_i × Δθ_j` lies along the cone axis with size
//! `4 sin²(x/2) sin((j−i)x) sin²β`, `x = Ω h` (`h = T/M`), and the true coning term of the
//! interval is `½ sin²β (Mx − sin Mx)`; matching the Taylor series in `x` term by term fixes the
//! sum `S_d` of the coefficients at each separation `d = j − i` (Miller 1983; Ignagni 1990):
//!
//! | M | coefficients | residual drift (small β) |
//! |---|---|---|
//! | 1, none | — | `β²Ω (ΩT)² / 12` |
//! | 1 + previous | `(1/12) Δθ_{k−1} × Δθ_k` | `β²Ω (ΩT)⁴ / 60` |
//! | 2 | `(2/3) Δθ1×Δθ2` | `β²Ω (ΩT)⁴ / 960` |
//! | 3 | `(9/20) Δθ1×Δθ3 + (27/40) Δθ2×(Δθ3 − Δθ1)` | `β²Ω (ΩT)⁶ / 204 120` |
//! | 4 | `(214/315)(Δθ1×Δθ2 + Δθ2×Δθ3 + Δθ3×Δθ4) + (46/105)(Δθ1×Δθ3 + Δθ2×Δθ4) + (54/105) Δθ1×Δθ4` | `β²Ω (ΩT)⁸ / 82 575 360` |
//!
//! The coefficient sets sometimes quoted for 3 and 4 samples, `33/80, 57/80` and
//! `736, 334, 526, 654 (/945)`, do not satisfy these conditions: they cancel the series only
//! through `x³` and `x⁵` respectively (drift `∝ Ω(ΩT)⁴` and `Ω(ΩT)⁶` instead of `Ω(ΩT)⁶` and
//! `Ω(ΩT)⁸`); the test `quoted_three_and_four_sample_sets_are_lower_order` pins it.
//!
//! The exact residual (any x) is [`coning_residual_rate`].

use nalgebra::Vector3;

use crate::attitude::{bortz_rate, quat_from_rotvec};
use crate::{Error, Result};

/// Largest number of sub-samples per update interval accepted (fixed-size buffers: the step
/// allocates nothing).
pub const MAX_SUBSAMPLES: usize = 8;

/// Attitude (coning) and velocity (sculling) algorithm of one update interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coning {
    /// No coning or sculling compensation: `φ = Δθ`, `Δv_sf = Δv + ½ Δθ × Δv` (first-order
    /// rotation compensation only; every other algorithm adds `(1/6) Δθ × (Δθ × Δv)`). Any number of sub-samples (summed).
    None,
    /// One previous interval: `φ = Δθ + (1/12) Δθ_{k−1} × Δθ`,
    /// `Δv_scul = (1/12)(Δθ_{k−1} × Δv + Δv_{k−1} × Δθ)` with the interval totals. Any number of
    /// sub-samples (summed). On the first step (no previous interval) the correction is 0.
    OnePrevious,
    /// Two-sample algorithm. With 2 sub-samples the closed form `(2/3) Δθ1 × Δθ2`; with 1
    /// sub-sample the first of the two samples is the previous interval, which is
    /// [`Coning::OnePrevious`].
    TwoSample,
    /// Three sub-samples, coefficients 9/20 and 27/40.
    ThreeSample,
    /// Four sub-samples, coefficients 214/315, 46/105, 54/105.
    FourSample,
    /// Numerical integration of the Bortz equation `ρ̇ = ω + f_Bortz(ρ, ω)` (seed Eq. 3.29) and
    /// of `Δv_sf = ∫ exp([ρ×]) f dt` by RK4 ([`EXACT_RK4_PER_SUBSAMPLE`] steps per sub-sample),
    /// with the rates `ω(t)`, `f(t)` the derivatives of the polynomial through the cumulative
    /// increments at the sub-sample boundaries (plus the last sub-sample of the previous interval
    /// when there is one). Exact for rates that are polynomials of degree `M − 1` (degree `M`
    /// after the first step), to the RK4 truncation.
    Exact,
}

/// RK4 steps per sub-sample of [`Coning::Exact`].
pub const EXACT_RK4_PER_SUBSAMPLE: usize = 8;

impl Coning {
    /// Parses `"none"`, `"one_previous"`, `"two_sample"`, `"three_sample"`, `"four_sample"`,
    /// `"exact"`.
    pub fn parse(name: &str) -> Result<Coning> {
        Ok(match name {
            "none" => Coning::None,
            "one_previous" => Coning::OnePrevious,
            "two_sample" => Coning::TwoSample,
            "three_sample" => Coning::ThreeSample,
            "four_sample" => Coning::FourSample,
            "exact" => Coning::Exact,
            _ => {
                return Err(Error::OutOfRange {
                    arg: "coning",
                    message: format!(
                        "unknown coning algorithm {name:?}; expected one of none, one_previous, two_sample, three_sample, four_sample, exact"
                    ),
                })
            }
        })
    }

    /// The name [`Coning::parse`] reads (what users type; messages use it, never the Rust name).
    pub fn name(self) -> &'static str {
        match self {
            Coning::None => "none",
            Coning::OnePrevious => "one_previous",
            Coning::TwoSample => "two_sample",
            Coning::ThreeSample => "three_sample",
            Coning::FourSample => "four_sample",
            Coning::Exact => "exact",
        }
    }

    /// Checks that `subsamples` (sub-intervals per update) suits the algorithm: 1 or 2 for
    /// `TwoSample`, exactly 3 / 4 for `ThreeSample` / `FourSample`, 1..=[`MAX_SUBSAMPLES`]
    /// otherwise.
    pub fn check_subsamples(self, subsamples: usize) -> Result<()> {
        let ok = (1..=MAX_SUBSAMPLES).contains(&subsamples)
            && match self {
                Coning::TwoSample => subsamples <= 2,
                Coning::ThreeSample => subsamples == 3,
                Coning::FourSample => subsamples == 4,
                _ => true,
            };
        if ok {
            Ok(())
        } else {
            Err(Error::OutOfRange {
                arg: "subsamples",
                message: format!(
                    "coning {:?} needs {} sub-samples per interval, got {subsamples}",
                    self.name(),
                    match self {
                        Coning::TwoSample => "1 (with the previous interval) or 2".to_string(),
                        Coning::ThreeSample => "3".to_string(),
                        Coning::FourSample => "4".to_string(),
                        _ => format!("1 to {MAX_SUBSAMPLES}"),
                    }
                ),
            })
        }
    }
}

/// Pair coefficients `(i, j, k_ij)` (0-based sub-sample indices) of the closed-form algorithms.
fn pair_coefficients(m: usize) -> &'static [(usize, usize, f64)] {
    const TWO: [(usize, usize, f64); 1] = [(0, 1, 2.0 / 3.0)];
    const THREE: [(usize, usize, f64); 3] = [(0, 2, 9.0 / 20.0), (1, 2, 27.0 / 40.0), (0, 1, 27.0 / 40.0)];
    const FOUR: [(usize, usize, f64); 6] = [
        (0, 1, 214.0 / 315.0),
        (1, 2, 214.0 / 315.0),
        (2, 3, 214.0 / 315.0),
        (0, 2, 46.0 / 105.0),
        (1, 3, 46.0 / 105.0),
        (0, 3, 54.0 / 105.0),
    ];
    match m {
        2 => &TWO,
        3 => &THREE,
        4 => &FOUR,
        _ => &[],
    }
}

/// History kept between intervals by the algorithms that use the previous interval.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ConingHistory {
    /// Whether a previous interval exists.
    pub valid: bool,
    /// Previous interval totals Δθ (rad) and Δv (m/s).
    pub theta: Vector3<f64>,
    pub dv: Vector3<f64>,
    /// Last sub-sample increments of the previous interval and its length (s).
    pub theta_last: Vector3<f64>,
    pub dv_last: Vector3<f64>,
    pub h_last: f64,
}

/// Rotation vector `φ` (rad) and specific-force velocity increment `Δv_sf` (m/s), both in the
/// body axes at the start of the interval, from `M = theta.len()` sub-sample increments of one
/// interval of length `dt` (s). Updates `hist` for the next interval.
///
/// `theta` and `dv` hold `M` rows of body-frame increments (rad, m/s). The caller has checked
/// `M` against the algorithm ([`Coning::check_subsamples`]).
pub fn interval_increments(
    alg: Coning,
    dt: f64,
    theta: &[Vector3<f64>],
    dv: &[Vector3<f64>],
    hist: &mut ConingHistory,
) -> Result<(Vector3<f64>, Vector3<f64>)> {
    let m = theta.len();
    if m == 1 && alg != Coning::Exact {
        let r = increments_one(alg, &theta[0], &dv[0], hist);
        hist.record_one(&theta[0], &dv[0], dt);
        return Ok(r);
    }
    let mut th = Vector3::zeros();
    let mut v = Vector3::zeros();
    for i in 0..m {
        th += theta[i];
        v += dv[i];
    }
    let mut phi = th;
    let mut dv_sf = v + 0.5 * th.cross(&v);
    if alg != Coning::None {
        // second-order rotation term (1/6) Δθ × (Δθ × Δv) of ∫ exp([α×]) f dt (module notes)
        dv_sf += th.cross(&th.cross(&v)) * (1.0 / 6.0);
    }
    match alg {
        Coning::None => {}
        Coning::OnePrevious => add_previous(&mut phi, &mut dv_sf, &th, &v, hist),
        Coning::TwoSample | Coning::ThreeSample | Coning::FourSample if m == 1 => {
            add_previous(&mut phi, &mut dv_sf, &th, &v, hist)
        }
        Coning::TwoSample | Coning::ThreeSample | Coning::FourSample => {
            for &(i, j, k) in pair_coefficients(m) {
                phi += k * theta[i].cross(&theta[j]);
                dv_sf += k * (theta[i].cross(&dv[j]) + dv[i].cross(&theta[j]));
            }
        }
        Coning::Exact => {
            let (p, d) = exact_increments(dt, theta, dv, hist)?;
            phi = p;
            dv_sf = d;
        }
    }
    *hist = ConingHistory {
        valid: true,
        theta: th,
        dv: v,
        theta_last: theta[m - 1],
        dv_last: dv[m - 1],
        h_last: dt / m as f64,
    };
    Ok((phi, dv_sf))
}

// The constant factors multiply (1/6 and 1/12 rounded) instead of dividing: the same to one
// rounding of a correction term ≲ 1e-6 of the increment, and off the divider.
#[inline(always)]
fn add_previous(phi: &mut Vector3<f64>, dv_sf: &mut Vector3<f64>, th: &Vector3<f64>, v: &Vector3<f64>, hist: &ConingHistory) {
    if hist.valid {
        *phi += hist.theta.cross(th) * (1.0 / 12.0);
        *dv_sf += (hist.theta.cross(v) + hist.dv.cross(th)) * (1.0 / 12.0);
    }
}

/// [`interval_increments`] for one sub-sample and a closed-form algorithm (every algorithm
/// but [`Coning::Exact`]): the same arithmetic without the sub-sample loop, for the per-step
/// hot path. `th`, `v` the interval's increments (rad, m/s); the caller records them in the
/// history ([`ConingHistory::record_one`]) once the step has succeeded.
#[inline(always)]
pub(crate) fn increments_one(alg: Coning, th: &Vector3<f64>, v: &Vector3<f64>, hist: &ConingHistory) -> (Vector3<f64>, Vector3<f64>) {
    let mut phi = *th;
    let mut dv_sf = v + 0.5 * th.cross(v);
    if alg != Coning::None {
        dv_sf += th.cross(&th.cross(v)) * (1.0 / 6.0);
        add_previous(&mut phi, &mut dv_sf, th, v, hist);
    }
    (phi, dv_sf)
}

impl ConingHistory {
    /// The history after an interval of one sub-sample `th`, `v` (rad, m/s) of length `dt`
    /// (s), field by field (no temporary of the whole struct in the step).
    #[inline(always)]
    pub(crate) fn record_one(&mut self, th: &Vector3<f64>, v: &Vector3<f64>, dt: f64) {
        self.valid = true;
        self.theta = *th;
        self.dv = *v;
        self.theta_last = *th;
        self.dv_last = *v;
        self.h_last = dt;
    }
}

/// Nodes (in units of the sub-interval h, interval start at 0) and cumulative increments of the
/// polynomial fit of [`Coning::Exact`]: `(count, tau, cum_theta, cum_dv)`.
type Fit = (usize, [f64; MAX_SUBSAMPLES + 2], [Vector3<f64>; MAX_SUBSAMPLES + 2], [Vector3<f64>; MAX_SUBSAMPLES + 2]);

fn fit_nodes(h: f64, theta: &[Vector3<f64>], dv: &[Vector3<f64>], hist: &ConingHistory) -> Fit {
    let mut tau = [0.0; MAX_SUBSAMPLES + 2];
    let mut ct = [Vector3::zeros(); MAX_SUBSAMPLES + 2];
    let mut cv = [Vector3::zeros(); MAX_SUBSAMPLES + 2];
    let mut n = 0;
    if hist.valid {
        tau[0] = -hist.h_last / h;
        ct[0] = -hist.theta_last;
        cv[0] = -hist.dv_last;
        n = 1;
    }
    // node at the interval start: cumulative 0
    n += 1;
    for i in 0..theta.len() {
        tau[n] = (i + 1) as f64;
        ct[n] = ct[n - 1] + theta[i];
        cv[n] = cv[n - 1] + dv[i];
        n += 1;
    }
    (n, tau, ct, cv)
}

/// Derivative at `t` of the Lagrange polynomial through `(tau[j], y[j])`, `j < n`.
fn lagrange_derivative(n: usize, tau: &[f64], y: &[Vector3<f64>], t: f64) -> Vector3<f64> {
    let mut d = Vector3::zeros();
    for j in 0..n {
        // L_j'(t) = Σ_{m≠j} 1/(τ_j − τ_m) Π_{l≠j,m} (t − τ_l)/(τ_j − τ_l)
        let mut lj = 0.0;
        for m in 0..n {
            if m == j {
                continue;
            }
            let mut p = 1.0 / (tau[j] - tau[m]);
            for l in 0..n {
                if l != j && l != m {
                    p *= (t - tau[l]) / (tau[j] - tau[l]);
                }
            }
            lj += p;
        }
        d += y[j] * lj;
    }
    d
}

fn exact_increments(
    dt: f64,
    theta: &[Vector3<f64>],
    dv: &[Vector3<f64>],
    hist: &ConingHistory,
) -> Result<(Vector3<f64>, Vector3<f64>)> {
    let m = theta.len();
    let h = dt / m as f64;
    let (n, tau, ct, cv) = fit_nodes(h, theta, dv, hist);
    // rates in rad/s and m/s² at time τ (units of h)
    let rates = |t: f64| (lagrange_derivative(n, &tau, &ct, t) / h, lagrange_derivative(n, &tau, &cv, t) / h);
    let steps = EXACT_RK4_PER_SUBSAMPLE * m;
    let s = dt / steps as f64; // RK4 step, s
    let ds = m as f64 / steps as f64; // RK4 step in units of h
    let mut rho = Vector3::zeros();
    let mut u = Vector3::zeros();
    // u̇ = exp([ρ×]) f: the specific force carried into the start-of-interval body axes
    let deriv = |rho: &Vector3<f64>, t: f64| -> Result<(Vector3<f64>, Vector3<f64>)> {
        let (w, f) = rates(t);
        Ok((bortz_rate(rho, &w)?, quat_from_rotvec(rho).rotate(&f)))
    };
    for k in 0..steps {
        let t0 = k as f64 * ds;
        let (k1r, k1u) = deriv(&rho, t0)?;
        let (k2r, k2u) = deriv(&(rho + 0.5 * s * k1r), t0 + 0.5 * ds)?;
        let (k3r, k3u) = deriv(&(rho + 0.5 * s * k2r), t0 + 0.5 * ds)?;
        let (k4r, k4u) = deriv(&(rho + s * k3r), t0 + ds)?;
        rho += s / 6.0 * (k1r + 2.0 * k2r + 2.0 * k3r + k4r);
        u += s / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
    }
    Ok((rho, u))
}

/// Exact (any `x`) small-cone-angle residual drift rate (rad/s, along the cone axis, per unit
/// `sin²β`) of the closed-form algorithm with `m` sub-samples under pure coning at angular
/// frequency `omega` (rad/s) with update interval `dt` (s): the true coning term of the interval
/// `½(Mx − sin Mx)` minus the algorithm's `4 sin²(x/2) Σ k_ij sin((j−i)x)`, over `dt`,
/// `x = omega·dt/m`. `m = 1` with `previous = true` is [`Coning::OnePrevious`] (the previous
/// interval's increment lags by one interval); `m = 1` without it is the uncompensated
/// algorithm. A positive value means the algorithm under-estimates the coning rotation.
pub fn coning_residual_rate(m: usize, previous: bool, omega: f64, dt: f64) -> f64 {
    if m == 1 && previous {
        // (1/12) Δθ_{k−1} × Δθ_k: one pair at separation one interval
        pair_residual_rate(1, &[(0, 1, 1.0 / 12.0)], omega, dt)
    } else {
        pair_residual_rate(m, pair_coefficients(m), omega, dt)
    }
}

/// [`coning_residual_rate`] for any coefficient set `pairs` of `(i, j, k_ij)` with `i < j`
/// (0-based sub-sample indices; `j` may reach past `m` for pairs with later samples).
pub fn pair_residual_rate(m: usize, pairs: &[(usize, usize, f64)], omega: f64, dt: f64) -> f64 {
    let x = omega * dt / m as f64;
    let truth = 0.5 * (m as f64 * x - (m as f64 * x).sin());
    let s2 = (0.5 * x).sin().powi(2);
    let alg: f64 = pairs.iter().map(|&(i, j, k)| 4.0 * s2 * k * ((j - i) as f64 * x).sin()).sum();
    (truth - alg) / dt
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::dcm_from_rotvec;

    /// `∫₀ᵀ exp([ω t ×]) f dt` for constant `ω`, `f` by 2000-panel Simpson quadrature of the
    /// core's `dcm_from_rotvec` (independent of the closed form).
    fn fine_dv_sf(w: &Vector3<f64>, f: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        let n = 2000;
        let h = dt / n as f64;
        let mut s = Vector3::zeros();
        for i in 0..=n {
            let wgt = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            s += wgt * (dcm_from_rotvec(&(w * (i as f64 * h))) * f);
        }
        s * h / 3.0
    }

    /// Issue 8: the sub-sample error showed the Rust name `ThreeSample`; messages use the name
    /// users type, and every name parses back to its algorithm.
    #[test]
    fn subsample_error_showed_internal_enum_name() {
        let err = Coning::ThreeSample.check_subsamples(1).unwrap_err().to_string();
        assert!(err.contains("\"three_sample\"") && !err.contains("ThreeSample"), "{err}");
        for c in [Coning::None, Coning::OnePrevious, Coning::TwoSample, Coning::ThreeSample, Coning::FourSample, Coning::Exact] {
            assert_eq!(Coning::parse(c.name()).unwrap(), c);
        }
    }

    /// Constant rates: the closed forms (any algorithm but `None`) match `∫ exp([α×]) f` to the
    /// third-order remainder `|Δθ|³|Δv|/24`; the error shrinks 8× per halving of the angle
    /// (without the (1/6) term it would be `|Δθ|²|Δv|/6` and shrink 4×).
    #[test]
    fn second_order_rotation_term_constant_rates() {
        let f = Vector3::new(0.3, -1.2, -9.8);
        let dir = Vector3::new(0.2, 0.7, 0.5).normalize();
        let mut errs = Vec::new();
        for angle in [4e-2, 2e-2, 1e-2] {
            let dt = 0.01;
            let w = dir * (angle / dt);
            let exact = fine_dv_sf(&w, &f, dt);
            for (alg, m) in [(Coning::OnePrevious, 1), (Coning::TwoSample, 1), (Coning::TwoSample, 2), (Coning::ThreeSample, 3), (Coning::FourSample, 4)] {
                let th = vec![w * (dt / m as f64); m];
                let dv = vec![f * (dt / m as f64); m];
                // a previous interval with the same constant rates (its sculling term is 0)
                let mut hist = ConingHistory::default();
                interval_increments(alg, dt, &th, &dv, &mut hist).unwrap();
                let (_, dv_sf) = interval_increments(alg, dt, &th, &dv, &mut hist).unwrap();
                let err = (dv_sf - exact).norm();
                let bound = angle.powi(3) * (f.norm() * dt) / 24.0;
                assert!(err <= 1.05 * bound, "{alg:?} m={m} angle {angle}: {err:e} > {bound:e}");
                if alg == Coning::TwoSample && m == 1 {
                    errs.push(err);
                }
            }
        }
        for w in errs.windows(2) {
            let ratio = w[0] / w[1];
            assert!((7.0..9.0).contains(&ratio), "error ratio per halving {ratio}");
        }
    }
}
