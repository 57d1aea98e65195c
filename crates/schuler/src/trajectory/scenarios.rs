#![allow(clippy::too_many_arguments)]
//! Ready-made trajectories (the Python constructors of `schuler.trajectory` build the same
//! start / segment / oscillation data). Angles in rad, lengths in m, times in s.

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use super::motion::{Oscillation, Segment, Start, Trajectory};
use super::profile::RateRamp;
use super::quadrature::GaussLegendre;
use crate::error::{check_finite, Error, Result};

/// At rest with attitude (`roll`, `pitch`, `yaw`): `w_ib_b = c_bn w_ie_n`, `f_ib_b = −c_bn g_n`.
pub fn stationary(lat: f64, lon: f64, alt: f64, roll: f64, pitch: f64, yaw: f64) -> Result<Trajectory> {
    Trajectory::new(Start::at_rest(lat, lon, alt, roll, pitch, yaw), &[], &[])
}

/// Straight and level at `speed` (m/s) on `heading`, speed changing at `accel` (m/s²).
pub fn straight(lat: f64, lon: f64, alt: f64, speed: f64, heading: f64, accel: f64) -> Result<Trajectory> {
    let start = Start { t0: 0.0, lat, lon, alt, speed, heading, flight_path: 0.0, roll_offset: 0.0, pitch_offset: 0.0, yaw_offset: 0.0 };
    Trajectory::new(start, &[Segment { duration: 1.0, transition: 0.0, accel, turn_rate: 0.0, flight_path: 0.0 }], &[])
}

/// Level coordinated turn at `turn_rate` (rad/s, positive right), rolled in over `transition`
/// (s; 0 starts in the steady turn). Bank φ = atan(V ψ̇ / g0).
pub fn coordinated_turn(lat: f64, lon: f64, alt: f64, speed: f64, heading: f64, turn_rate: f64, transition: f64) -> Result<Trajectory> {
    let start = Start { t0: 0.0, lat, lon, alt, speed, heading, flight_path: 0.0, roll_offset: 0.0, pitch_offset: 0.0, yaw_offset: 0.0 };
    let d = transition.max(1.0);
    Trajectory::new(start, &[Segment { duration: d, transition, accel: 0.0, turn_rate, flight_path: 0.0 }], &[])
}

/// Climb (γ > 0) or descent (γ < 0): level flight pitching to flight-path angle `flight_path`
/// over `transition` s, then holding it.
pub fn climb(lat: f64, lon: f64, alt: f64, speed: f64, heading: f64, flight_path: f64, transition: f64) -> Result<Trajectory> {
    let start = Start { t0: 0.0, lat, lon, alt, speed, heading, flight_path: 0.0, roll_offset: 0.0, pitch_offset: 0.0, yaw_offset: 0.0 };
    let d = transition.max(1.0);
    Trajectory::new(start, &[Segment { duration: d, transition, accel: 0.0, turn_rate: 0.0, flight_path }], &[])
}

/// Coning (seed Eq. 3.22) of cone angle `half_angle` at `freq_hz` about body z of a vehicle at
/// rest with attitude (`roll`, `pitch`, `yaw`).
pub fn coning(lat: f64, lon: f64, alt: f64, half_angle: f64, freq_hz: f64, roll: f64, pitch: f64, yaw: f64) -> Result<Trajectory> {
    Trajectory::new(Start::at_rest(lat, lon, alt, roll, pitch, yaw), &[], &[Oscillation::Coning { half_angle, freq_hz, phase: 0.0 }])
}

/// Sculling at rest, level, heading north: roll `angle_amplitude` sin(2πft) (rad) about body x
/// and an east displacement `displacement` sin(2πft + phase) (m) along body y.
pub fn sculling(lat: f64, lon: f64, alt: f64, angle_amplitude: f64, displacement: f64, freq_hz: f64, phase: f64) -> Result<Trajectory> {
    Trajectory::new(
        Start::at_rest(lat, lon, alt, 0.0, 0.0, 0.0),
        &[],
        &[
            Oscillation::Euler { axis: 0, amplitude: angle_amplitude, freq_hz, phase: 0.0 },
            Oscillation::Linear { axis: 1, amplitude: displacement, freq_hz, phase },
        ],
    )
}

/// Scoresby-style rocking at rest (seed §3.9.1): roll `roll_amplitude` sin(2π f_r t), pitch
/// `pitch_amplitude` sin(2π f_p t), heading `yaw`.
pub fn rocking(lat: f64, lon: f64, alt: f64, yaw: f64, roll_amplitude: f64, roll_freq_hz: f64, pitch_amplitude: f64, pitch_freq_hz: f64) -> Result<Trajectory> {
    Trajectory::new(
        Start::at_rest(lat, lon, alt, 0.0, 0.0, yaw),
        &[],
        &[
            Oscillation::Euler { axis: 0, amplitude: roll_amplitude, freq_hz: roll_freq_hz, phase: 0.0 },
            Oscillation::Euler { axis: 1, amplitude: pitch_amplitude, freq_hz: pitch_freq_hz, phase: 0.0 },
        ],
    )
}

/// Segments of a closed figure-8 at constant `speed`: a leg of length ℓ on the start heading,
/// a right turn of 270° at `turn_rate` (rad/s > 0) rolled in and out over `transition` s, a leg
/// of 2ℓ through the crossing, a left turn of 270°, and ℓ back to the start, `laps` times.
///
/// Closure: each turn's heading profile is symmetric about its midpoint, so its chord L_t
/// points along the mid heading (start + 135°); the loop returns to the crossing iff
/// ℓ√2 = L_t. L_t = ∫ V cos(ψ(s) − ψ_mid) ds is evaluated by Gauss–Legendre quadrature (exact
/// to rounding: the integrand is analytic on each of the three ramp/hold pieces). With
/// `transition = 0` the turns are circles of radius R = V/r and ℓ = R.
pub fn figure8_segments(speed: f64, turn_rate: f64, transition: f64, laps: usize) -> Result<Vec<Segment>> {
    check_finite("figure8", &[speed, turn_rate, transition])?;
    let bad = |arg: &'static str, message: String| Err(Error::OutOfRange { arg, message });
    if speed <= 0.0 {
        return bad("speed", format!("must be > 0 m/s, got {speed}"));
    }
    if turn_rate <= 0.0 {
        return bad("turn_rate", format!("must be > 0 rad/s, got {turn_rate}"));
    }
    let t_turn = 1.5 * PI / turn_rate;
    if transition < 0.0 || transition > t_turn {
        return bad("transition", format!("must lie in [0, 3 pi / (2 turn_rate) = {t_turn}] s, got {transition}"));
    }
    if laps == 0 || laps > 100_000 {
        return bad("laps", format!("must lie in [1, 100000], got {laps}"));
    }
    let ramp_in = RateRamp { t0: 0.0, tau: transition, x0: 0.0, r0: 0.0, r1: turn_rate };
    let psi_hold_end = ramp_in.eval(t_turn).0;
    let ramp_out = RateRamp { t0: t_turn, tau: transition, x0: psi_hold_end, r0: turn_rate, r1: 0.0 };
    let psi = |s: f64| if s <= t_turn { ramp_in.eval(s).0 } else { ramp_out.eval(s).0 };
    let mid = 0.75 * PI;
    let gl = GaussLegendre::new(16);
    let mut chord = 0.0;
    for (a, b) in [(0.0, transition), (transition, t_turn), (t_turn, t_turn + transition)] {
        let panels = 64;
        for p in 0..panels {
            let lo = a + (b - a) * p as f64 / panels as f64;
            let h = (b - a) / panels as f64;
            for (c, w) in gl.c.iter().zip(&gl.b) {
                chord += h * w * speed * (psi(lo + c * h) - mid).cos();
            }
        }
    }
    let leg = chord * FRAC_1_SQRT_2;
    let seg = |duration: f64, transition: f64, turn_rate: f64| Segment { duration, transition, accel: 0.0, turn_rate, flight_path: 0.0 };
    let mut out = vec![seg(leg / speed, 0.0, 0.0)];
    for lap in 0..laps {
        out.push(seg(t_turn, transition, turn_rate));
        out.push(seg(transition + 2.0 * leg / speed, transition, 0.0));
        out.push(seg(t_turn, transition, -turn_rate));
        let last = if lap + 1 == laps { leg } else { 2.0 * leg };
        out.push(seg(transition + last / speed, transition, 0.0));
    }
    Ok(out)
}

/// Closed figure-8 ([`figure8_segments`]) at height `alt`, first leg on `heading`. One lap
/// lasts [`figure8_period`] s; the motion continues straight after the last lap.
pub fn figure8(lat: f64, lon: f64, alt: f64, speed: f64, heading: f64, turn_rate: f64, transition: f64, laps: usize) -> Result<Trajectory> {
    let start = Start { t0: 0.0, lat, lon, alt, speed, heading, flight_path: 0.0, roll_offset: 0.0, pitch_offset: 0.0, yaw_offset: 0.0 };
    Trajectory::new(start, &figure8_segments(speed, turn_rate, transition, laps)?, &[])
}

/// Duration of one figure-8 lap, s (sum of its segment durations).
pub fn figure8_period(speed: f64, turn_rate: f64, transition: f64) -> Result<f64> {
    Ok(figure8_segments(speed, turn_rate, transition, 1)?.iter().map(|s| s.duration).sum())
}
