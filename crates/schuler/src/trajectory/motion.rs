//! Analytic motion: a start state, a sequence of segments joined by smooth ramps, and
//! oscillations superposed on the whole record. Everything here is a closed-form function of
//! time (no position dependence): NED velocity `v_n(t)`, its derivative, attitude `c_nb(t)` and
//! the body rate relative to NED `w_nb_b(t)`. Position comes from integrating `v_n` (see
//! [`super::generate`]).
//!
//! Path channels (per segment, each ramped over the segment's `transition` time by the quintic
//! smoothstep, so rates are C² across joins and specific force has no jumps):
//! - speed V (m/s), driven by its rate `accel` (m/s²);
//! - heading ψ (track, rad from north towards east), driven by its rate `turn_rate` (rad/s);
//! - flight-path angle γ (rad, positive climbing), ramped to the segment's `flight_path` value.
//!
//! `v_n = V [cos γ cos ψ, cos γ sin ψ, −sin γ]` (NED, m/s). Attitude, Z-Y-X Euler:
//! yaw = ψ + yaw offset, pitch = γ + pitch offset, roll = atan(V ψ̇ / g0) + roll offset (the
//! coordinated-turn bank angle with `g0` the normal gravity magnitude at the start), each plus
//! the Euler oscillations. With zero offsets body x lies along the velocity at any roll.
//! Coning factors then post-multiply: `c_nb = c_nb(euler) · Π exp([ρ_i(t)×])`.

use nalgebra::{Matrix3, Vector3};

use super::profile::{RateRamp, ValueRamp};
use crate::attitude::{dcm_from_euler, dcm_from_quat, quat_from_euler, quat_from_rotvec, skew, Euler, Quat};
use crate::earth::normal_gravity::NormalGravity;
use crate::error::{check_finite, check_latitude, Error, Result};

/// Start of a trajectory: geodetic position, speed, heading, flight-path angle and constant
/// attitude offsets from the velocity-aligned attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// Time of the first sample, s.
    pub t0: f64,
    /// Geodetic latitude, rad, |lat| < π/2.
    pub lat: f64,
    /// Longitude, rad.
    pub lon: f64,
    /// Height above the ellipsoid, m.
    pub alt: f64,
    /// Speed |v_n|, m/s, ≥ 0.
    pub speed: f64,
    /// Heading ψ of the velocity (and of body x), rad from north towards east.
    pub heading: f64,
    /// Flight-path angle γ, rad, positive climbing, |γ| < π/2.
    pub flight_path: f64,
    /// Constant roll added to the coordinated bank angle, rad.
    pub roll_offset: f64,
    /// Constant pitch added to γ, rad.
    pub pitch_offset: f64,
    /// Constant yaw added to ψ, rad.
    pub yaw_offset: f64,
}

impl Start {
    /// At rest at (`lat`, `lon`, `alt`) with attitude (`roll`, `pitch`, `yaw`), rad and m.
    pub fn at_rest(lat: f64, lon: f64, alt: f64, roll: f64, pitch: f64, yaw: f64) -> Start {
        Start { t0: 0.0, lat, lon, alt, speed: 0.0, heading: yaw, flight_path: pitch, roll_offset: roll, pitch_offset: 0.0, yaw_offset: 0.0 }
    }
}

/// One segment of the path: the targets reached at the end of its `transition`, then held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Length of the segment, s, > 0.
    pub duration: f64,
    /// Ramp time at the segment start, s, 0 ≤ transition ≤ duration (0: rates jump).
    pub transition: f64,
    /// Target speed rate dV/dt, m/s².
    pub accel: f64,
    /// Target heading rate dψ/dt, rad/s (positive turns right, towards east from north).
    pub turn_rate: f64,
    /// Target flight-path angle γ, rad, |γ| < π/2.
    pub flight_path: f64,
}

/// A sinusoid superposed on the whole record, `A sin(2π f t + phase)` with `t` measured from
/// the trajectory start `t0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Oscillation {
    /// Added to one Euler angle (`axis` 0 roll, 1 pitch, 2 yaw); `amplitude` in rad.
    Euler { axis: usize, amplitude: f64, freq_hz: f64, phase: f64 },
    /// Coning (seed Eq. 3.22) about body z of the Euler attitude:
    /// `ρ(t) = θ [cos(2πft + phase), sin(2πft + phase), 0]`, `c_nb ← c_nb · exp([ρ×])`;
    /// `half_angle` is the cone angle θ (rad, 0 ≤ θ < π).
    Coning { half_angle: f64, freq_hz: f64, phase: f64 },
    /// Added to the position along NED axis `axis` (0 N, 1 E, 2 D) as a displacement
    /// `A sin(2πft + phase)` (m): `v_n += A 2πf cos(...)`.
    Linear { axis: usize, amplitude: f64, freq_hz: f64, phase: f64 },
}

/// Position-independent kinematics at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Velocity relative to the earth in NED, m/s.
    pub v_n: Vector3<f64>,
    /// Time derivative of the NED components of `v_n`, m/s².
    pub dv_n: Vector3<f64>,
    /// Attitude, `v_n = c_nb · v_b`.
    pub c_nb: Matrix3<f64>,
    /// Same attitude as a quaternion, `v_n = q_nb ⊗ v_b ⊗ q_nb*`.
    pub q_nb: Quat,
    /// Angular rate of b relative to n resolved in b, rad/s (`ċ_nb = c_nb [w_nb_b×]`).
    pub w_nb_b: Vector3<f64>,
}

#[derive(Debug, Clone, Copy)]
struct Piece {
    speed: RateRamp,
    heading: RateRamp,
    gamma: ValueRamp,
}

/// An analytic trajectory on a rotating ellipsoid with its normal gravity field.
#[derive(Debug, Clone)]
pub struct Trajectory {
    start: Start,
    pieces: Vec<Piece>,
    oscillations: Vec<Oscillation>,
    gravity: NormalGravity,
    g0: f64,
    breakpoints: Vec<f64>,
    max_step: f64,
    omega_max: f64,
}

fn out_of_range(arg: &'static str, message: String) -> Error {
    Error::OutOfRange { arg, message }
}

fn check_start(s: &Start) -> Result<()> {
    check_finite("start", &[s.t0, s.lat, s.lon, s.alt, s.speed, s.heading, s.flight_path, s.roll_offset, s.pitch_offset, s.yaw_offset])?;
    check_latitude("lat", s.lat)?;
    if s.lat.abs() >= 0.5 * std::f64::consts::PI - 1e-9 {
        return Err(out_of_range("lat", format!("the NED trajectory needs |lat| < pi/2 (off the polar axis), got {} rad", s.lat)));
    }
    if s.speed < 0.0 {
        return Err(out_of_range("speed", format!("must be >= 0 m/s, got {}", s.speed)));
    }
    if s.flight_path.abs() >= 0.5 * std::f64::consts::PI {
        return Err(out_of_range("flight_path", format!("must satisfy |flight_path| < pi/2 rad, got {}", s.flight_path)));
    }
    Ok(())
}

fn check_segment(k: usize, g: &Segment) -> Result<()> {
    check_finite("segments", &[g.duration, g.transition, g.accel, g.turn_rate, g.flight_path])?;
    if g.duration <= 0.0 {
        return Err(out_of_range("duration", format!("segment {k}: must be > 0 s, got {}", g.duration)));
    }
    if g.transition < 0.0 || g.transition > g.duration {
        return Err(out_of_range("transition", format!("segment {k}: must lie in [0, duration = {}] s, got {}", g.duration, g.transition)));
    }
    if g.flight_path.abs() >= 0.5 * std::f64::consts::PI {
        return Err(out_of_range("flight_path", format!("segment {k}: must satisfy |flight_path| < pi/2 rad, got {}", g.flight_path)));
    }
    Ok(())
}

fn check_oscillation(k: usize, o: &Oscillation) -> Result<()> {
    let (amp, f, ph, axis) = match *o {
        Oscillation::Euler { axis, amplitude, freq_hz, phase } => (amplitude, freq_hz, phase, axis),
        Oscillation::Linear { axis, amplitude, freq_hz, phase } => (amplitude, freq_hz, phase, axis),
        Oscillation::Coning { half_angle, freq_hz, phase } => {
            if !(0.0..std::f64::consts::PI).contains(&half_angle) {
                return Err(out_of_range("half_angle", format!("oscillation {k}: cone angle must lie in [0, pi) rad, got {half_angle}")));
            }
            (half_angle, freq_hz, phase, 0)
        }
    };
    check_finite("oscillations", &[amp, f, ph])?;
    if axis > 2 {
        return Err(out_of_range("axis", format!("oscillation {k}: axis must be 0, 1 or 2, got {axis}")));
    }
    if f < 0.0 {
        return Err(out_of_range("freq_hz", format!("oscillation {k}: must be >= 0 Hz, got {f}")));
    }
    Ok(())
}

impl Trajectory {
    /// Builds a trajectory on WGS84 with its exact normal gravity (the field the navigator uses).
    /// After the last segment the motion continues with the last segment's rates.
    ///
    /// Errors: non-finite values, |lat| ≥ π/2, negative speed (also at any segment join),
    /// non-positive durations, transitions outside [0, duration], |γ| ≥ π/2, bad oscillations.
    pub fn new(start: Start, segments: &[Segment], oscillations: &[Oscillation]) -> Result<Trajectory> {
        Trajectory::with_gravity(start, segments, oscillations, *NormalGravity::wgs84())
    }

    /// As [`Trajectory::new`] on another ellipsoid / normal field (e.g. a non-rotating earth for
    /// closed-form tests, `Ellipsoid { omega: 0.0, ..Ellipsoid::WGS84 }`).
    pub fn with_gravity(start: Start, segments: &[Segment], oscillations: &[Oscillation], gravity: NormalGravity) -> Result<Trajectory> {
        check_start(&start)?;
        for (k, g) in segments.iter().enumerate() {
            check_segment(k, g)?;
        }
        for (k, o) in oscillations.iter().enumerate() {
            check_oscillation(k, o)?;
        }
        let g_n = gravity.gravity_n(start.lat, start.alt)?;
        let g0 = (g_n[0] * g_n[0] + g_n[2] * g_n[2]).sqrt();
        let mut pieces = Vec::with_capacity(segments.len() + 1);
        let mut breakpoints = vec![start.t0];
        let mut t = start.t0;
        let (mut v, mut psi, mut gam, mut acc, mut rate) = (start.speed, start.heading, start.flight_path, 0.0, 0.0);
        let mut omega_max: f64 = 0.0;
        if segments.is_empty() {
            pieces.push(Piece {
                speed: RateRamp { t0: t, tau: 0.0, x0: v, r0: 0.0, r1: 0.0 },
                heading: RateRamp { t0: t, tau: 0.0, x0: psi, r0: 0.0, r1: 0.0 },
                gamma: ValueRamp { t0: t, tau: 0.0, x0: gam, x1: gam },
            });
        }
        for (k, g) in segments.iter().enumerate() {
            let p = Piece {
                speed: RateRamp { t0: t, tau: g.transition, x0: v, r0: acc, r1: g.accel },
                heading: RateRamp { t0: t, tau: g.transition, x0: psi, r0: rate, r1: g.turn_rate },
                gamma: ValueRamp { t0: t, tau: g.transition, x0: gam, x1: g.flight_path },
            };
            pieces.push(p);
            if g.transition > 0.0 {
                breakpoints.push(t + g.transition);
                omega_max = omega_max.max(2.0 / g.transition);
            }
            omega_max = omega_max.max(g.turn_rate.abs());
            t += g.duration;
            breakpoints.push(t);
            v = p.speed.eval(t).0;
            psi = p.heading.eval(t).0;
            gam = g.flight_path;
            acc = g.accel;
            rate = g.turn_rate;
            if v < -1e-9 {
                return Err(out_of_range("accel", format!("segment {k}: speed becomes negative ({v} m/s) by its end")));
            }
        }
        for o in oscillations {
            let f = match *o {
                Oscillation::Euler { freq_hz, .. } | Oscillation::Coning { freq_hz, .. } | Oscillation::Linear { freq_hz, .. } => freq_hz,
            };
            omega_max = omega_max.max(2.0 * std::f64::consts::PI * f);
        }
        // Steps no longer than 1.5 rad of the fastest motion (and 1 s): the 8-node Gauss rule's
        // error for a sinusoid, (ωh)^16 (8!)^4 / (17 (16!)^3) ≈ 1e-20 relative, is far below
        // rounding (tests refine the step threefold to show it).
        let max_step = if omega_max > 0.0 { (1.5 / omega_max).min(1.0) } else { 1.0 };
        breakpoints.dedup();
        Ok(Trajectory { start, pieces, oscillations: oscillations.to_vec(), gravity, g0, breakpoints, max_step, omega_max })
    }

    /// The start state.
    pub fn start(&self) -> &Start {
        &self.start
    }

    /// The normal gravity field (and, through it, the ellipsoid and earth rate) used.
    pub fn gravity(&self) -> &NormalGravity {
        &self.gravity
    }

    /// Gravity magnitude used in the coordinated-turn bank angle, m/s².
    pub fn g0(&self) -> f64 {
        self.g0
    }

    /// Times (s) where the path channels switch between polynomial pieces (segment starts and
    /// ends of transitions), ascending; integration steps never straddle them.
    pub fn breakpoints(&self) -> &[f64] {
        &self.breakpoints
    }

    /// Longest integration step, s (1.5 rad of the fastest motion, at most 1 s).
    pub fn max_step(&self) -> f64 {
        self.max_step
    }

    /// Fastest angular frequency of the motion, rad/s (oscillations, turn rates, 2/transition).
    pub fn omega_max(&self) -> f64 {
        self.omega_max
    }

    /// End time of the last segment, s.
    pub fn end_of_segments(&self) -> f64 {
        *self.breakpoints.last().unwrap_or(&self.start.t0)
    }

    fn piece(&self, t: f64) -> &Piece {
        let k = self.pieces.partition_point(|p| p.speed.t0 <= t);
        &self.pieces[k.saturating_sub(1)]
    }

    /// Position-independent kinematics at time `t` (s, ≥ t0; earlier times extrapolate the
    /// first segment).
    pub fn kinematics(&self, t: f64) -> Kinematics {
        let p = self.piece(t);
        let (v, dv, _) = p.speed.eval(t);
        let (psi, dpsi, ddpsi) = p.heading.eval(t);
        let (gam, dgam) = p.gamma.eval(t);
        let (sp, cp) = psi.sin_cos();
        let (sg, cg) = gam.sin_cos();
        let dir = Vector3::new(cg * cp, cg * sp, -sg);
        let ddir = Vector3::new(-sg * dgam * cp - cg * sp * dpsi, -sg * dgam * sp + cg * cp * dpsi, -cg * dgam);
        let mut v_n = dir * v;
        let mut dv_n = dir * dv + ddir * v;
        // Coordinated bank: φ = atan(k), k = V ψ̇ / g0, φ̇ = k̇ / (1 + k²).
        let k = v * dpsi / self.g0;
        let dk = (dv * dpsi + v * ddpsi) / self.g0;
        let s = &self.start;
        let mut e = [k.atan() + s.roll_offset, gam + s.pitch_offset, psi + s.yaw_offset];
        let mut de = [dk / (1.0 + k * k), dgam, dpsi];
        let t_rel = t - s.t0;
        for o in &self.oscillations {
            match *o {
                Oscillation::Euler { axis, amplitude, freq_hz, phase } => {
                    let w = 2.0 * std::f64::consts::PI * freq_hz;
                    let (sn, cs) = (w * t_rel + phase).sin_cos();
                    e[axis] += amplitude * sn;
                    de[axis] += amplitude * w * cs;
                }
                Oscillation::Linear { axis, amplitude, freq_hz, phase } => {
                    let w = 2.0 * std::f64::consts::PI * freq_hz;
                    let (sn, cs) = (w * t_rel + phase).sin_cos();
                    v_n[axis] += amplitude * w * cs;
                    dv_n[axis] -= amplitude * w * w * sn;
                }
                Oscillation::Coning { .. } => {}
            }
        }
        let euler = Euler { roll: e[0], pitch: e[1], yaw: e[2] };
        let (sr, cr) = e[0].sin_cos();
        let (sth, cth) = e[1].sin_cos();
        // Z-Y-X Euler rates → body rate: w_nb_b = [φ̇ − ψ̇ sθ, θ̇ cφ + ψ̇ cθ sφ, −θ̇ sφ + ψ̇ cθ cφ].
        let mut w_nb_b = Vector3::new(de[0] - de[2] * sth, de[1] * cr + de[2] * cth * sr, -de[1] * sr + de[2] * cth * cr);
        let mut q_nb = quat_from_euler(&euler);
        let mut c_nb = dcm_from_euler(&euler);
        let mut coned = false;
        for o in &self.oscillations {
            if let Oscillation::Coning { half_angle, freq_hz, phase } = *o {
                let w = 2.0 * std::f64::consts::PI * freq_hz;
                let (sn, cs) = (w * t_rel + phase).sin_cos();
                let rho = Vector3::new(half_angle * cs, half_angle * sn, 0.0);
                let drho = Vector3::new(-half_angle * w * sn, half_angle * w * cs, 0.0);
                let dq = quat_from_rotvec(&rho);
                let c = dcm_from_quat(dq);
                w_nb_b = c.transpose() * w_nb_b + right_jacobian_times(&rho, &drho);
                q_nb = q_nb * dq;
                coned = true;
            }
        }
        if coned {
            let n = q_nb.norm();
            q_nb = Quat::new(q_nb.q0 / n, q_nb.q1 / n, q_nb.q2 / n, q_nb.q3 / n).canonical();
            c_nb = dcm_from_quat(q_nb);
        }
        Kinematics { v_n, dv_n, c_nb, q_nb, w_nb_b }
    }
}

/// `J_r(ρ) ρ̇`, the body rate of `C(t) = exp([ρ(t)×])` (`Cᵀ Ċ = [ω×]`):
/// `ω = ρ̇ − ((1 − cos θ)/θ²) ρ × ρ̇ + ((θ − sin θ)/θ³) ρ × (ρ × ρ̇)`, θ = |ρ|, with the Taylor
/// series of both coefficients below θ = 1e-2 (first omitted terms < 1e-17 relative).
pub fn right_jacobian_times(rho: &Vector3<f64>, drho: &Vector3<f64>) -> Vector3<f64> {
    let th = rho.norm();
    let (a, b) = if th < 1e-2 {
        let t2 = th * th;
        (0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)), 1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0)))
    } else {
        let half = (0.5 * th).sin();
        (2.0 * half * half / (th * th), (th - th.sin()) / (th * th * th))
    };
    let k = skew(rho);
    let kd = k * drho;
    drho - kd * a + k * kd * b
}
