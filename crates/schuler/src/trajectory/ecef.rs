#![allow(clippy::needless_range_loop)]
//! Truth motion formulated in ECEF, for tracks that pass over the poles (where NED and the
//! geodetic position ODE of [`super::generate`] are singular).
//!
//! The position is an analytic function of time through the *unwrapped* geodetic latitude
//! `μ(t)` (not limited to ±π/2: past the pole `cos μ < 0` puts the point on the opposite
//! meridian), the longitude `λ(t)` and the height `h(t)`:
//!
//! ```text
//! N = a/√(1 − e² sin²μ),  M = N (1 − e²)/(1 − e² sin²μ)
//! r_e = [(N + h) cos μ cos λ, (N + h) cos μ sin λ, (N (1 − e²) + h) sin μ]          (m)
//! ```
//!
//! Every formula below is smooth in (μ, λ, h) for all μ. The frame `m` ("meridian frame") with
//! axes `[∂r/∂μ, ∂r/∂λ, −∂r/∂h]` normalized, i.e. the NED formula
//! `c_em = [[−sμ cλ, −sλ, −cμ cλ], [−sμ sλ, cλ, −cμ sλ], [cμ, 0, −sμ]]` evaluated at the
//! unwrapped latitude, equals NED while |μ| < π/2 and NED turned by 180° in yaw past the pole;
//! it stays regular on the polar axis. With it:
//!
//! ```text
//! v_m = [(M + h) μ̇, (N + h) cos μ λ̇, −ḣ]           v_e = c_em v_m
//! w_em_m = [λ̇ cos μ, −μ̇, −λ̇ sin μ]                 (ċ_em = c_em [w_em_m×])
//! a_e = c_em (v̇_m + w_em_m × v_m)
//! v̇_m = [(M' μ̇ + ḣ) μ̇ + (M + h) μ̈,
//!        (N' μ̇ + ḣ) cos μ λ̇ − (N + h) sin μ μ̇ λ̇ + (N + h) cos μ λ̈,  −ḧ]
//! N' = dN/dμ = N e² sμ cμ/(1 − e² s²μ),  M' = 3 M e² sμ cμ/(1 − e² s²μ)
//! ```
//!
//! The body attitude relative to `m` is Z-Y-X Euler `(roll, pitch, yaw)(t)`: `c_eb = c_em c_mb`.
//! Ideal sensors (from `v̇_e = c_eb f_ib_b − 2 w_ie_e × v_e + g_e`, `g_e` the core's exact normal
//! gravity in ECEF, gravitation plus centrifugal):
//!
//! ```text
//! f_ib_b = c_be (a_e + 2 w_ie_e × v_e − g_e(r_e))
//! w_ib_b = w_mb_b + c_bm w_em_m + c_be w_ie_e,      w_ie_e = [0, 0, ω]
//! ```
//!
//! Increments are Gauss–Legendre quadratures of these analytic rates (no ODE: the position is
//! closed form, so the truth carries no integration error at all).

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3};

use super::generate::{nodes_for, ImuRecord};
use super::quadrature::GaussLegendre;
use crate::attitude::{dcm_from_euler, quat_from_dcm, quat_multiply, Euler, Quat};
use crate::earth::local_frames::dcm_ecef_to_ned;
use crate::earth::normal_gravity::NormalGravity;
use crate::error::{check_finite, Error, Result};
use crate::strapdown::NavState;

/// One analytic channel `x(t) = x0 + rate·t + amplitude·sin(2π freq_hz t + phase)` (t in s from
/// the start; units of the channel: rad for angles, m for height).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Channel {
    /// Value at t = 0 without the sinusoid.
    pub x0: f64,
    /// Constant rate (per s).
    pub rate: f64,
    /// Sinusoid amplitude.
    pub amplitude: f64,
    /// Sinusoid frequency, Hz, ≥ 0.
    pub freq_hz: f64,
    /// Sinusoid phase, rad.
    pub phase: f64,
}

impl Channel {
    /// A constant.
    pub fn constant(x0: f64) -> Channel {
        Channel { x0, ..Channel::default() }
    }

    /// Value, first and second time derivative at `t` (s).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let w = 2.0 * PI * self.freq_hz;
        let (s, c) = (w * t + self.phase).sin_cos();
        (self.x0 + self.rate * t + self.amplitude * s, self.rate + self.amplitude * w * c, -self.amplitude * w * w * s)
    }

    fn omega(&self) -> f64 {
        2.0 * PI * self.freq_hz
    }
}

/// Kinematics of an [`EcefTrajectory`] at one instant (ECEF, SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcefKinematics {
    /// Position r_eb_e, m.
    pub r_e: Vector3<f64>,
    /// Velocity relative to the earth in ECEF, m/s.
    pub v_e: Vector3<f64>,
    /// Acceleration d²r_e/dt² in ECEF, m/s².
    pub a_e: Vector3<f64>,
    /// Attitude, `v_e = c_eb · v_b`.
    pub c_eb: Matrix3<f64>,
    /// Meridian frame, `v_e = c_em · v_m` (NED at the unwrapped latitude).
    pub c_em: Matrix3<f64>,
    /// Body rate relative to the earth, resolved in b, rad/s (`ċ_eb = c_eb [w_eb_b×]`).
    pub w_eb_b: Vector3<f64>,
}

/// Truth of an [`EcefTrajectory`] at a sample boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcefTruth {
    /// Time, s.
    pub t: f64,
    /// Position r_eb_e, m.
    pub r_e: [f64; 3],
    /// Velocity relative to the earth in ECEF, m/s.
    pub v_e: [f64; 3],
    /// Attitude `q_eb` (`v_e = q_eb ⊗ v_b ⊗ q_eb*`), scalar first, q0 ≥ 0.
    pub q_eb: [f64; 4],
    /// Height above the ellipsoid h(t), m (exact, for a perfect altimeter).
    pub alt: f64,
    /// Gyro rate w_ib_b, rad/s.
    pub w_ib_b: [f64; 3],
    /// Specific force f_ib_b, m/s².
    pub f_ib_b: [f64; 3],
}

impl EcefTruth {
    /// The state in the navigator's common form: geodetic latitude/longitude of `r_e`, NED
    /// velocity `v_n = c_ne v_e`, `q_nb = q_ne ⊗ q_eb`. On the polar axis the longitude is
    /// whatever `ecef_to_lla` returns and NED is taken at it (consistent, not unique).
    pub fn nav_state(&self, gravity: &NormalGravity) -> Result<NavState> {
        let geo = gravity.ellipsoid().ecef_to_lla(self.r_e)?;
        let c_ne = dcm_ecef_to_ned(geo.lat, geo.lon)?;
        let v_n = c_ne * Vector3::from(self.v_e);
        let q_nb = quat_multiply(quat_from_dcm(&c_ne), Quat::from_array(self.q_eb)).canonical();
        Ok(NavState { lat: geo.lat, lon: geo.lon, alt: geo.alt, v_n: [v_n.x, v_n.y, v_n.z], q_nb })
    }
}

/// Truth motion in ECEF with analytic unwrapped latitude μ(t), longitude λ(t), height h(t) and
/// Z-Y-X Euler attitude relative to the meridian frame (module notes).
#[derive(Debug, Clone)]
pub struct EcefTrajectory {
    /// Unwrapped geodetic latitude μ(t), rad (any value; π/2 is the north pole).
    pub mu: Channel,
    /// Longitude λ(t) of the meridian plane, rad.
    pub lon: Channel,
    /// Height h(t) above the ellipsoid, m.
    pub alt: Channel,
    /// Roll relative to the meridian frame, rad.
    pub roll: Channel,
    /// Pitch relative to the meridian frame, rad.
    pub pitch: Channel,
    /// Yaw relative to the meridian frame, rad (0: body x along increasing μ).
    pub yaw: Channel,
    gravity: NormalGravity,
    omega_max: f64,
}

impl EcefTrajectory {
    /// Builds the trajectory on WGS84 with its exact normal gravity (the navigator's field).
    ///
    /// Errors: non-finite channel values, negative frequencies, |pitch| reaching π/2, heights
    /// outside [−1 km, 100 km].
    pub fn new(mu: Channel, lon: Channel, alt: Channel, roll: Channel, pitch: Channel, yaw: Channel) -> Result<EcefTrajectory> {
        let chans = [("mu", mu), ("lon", lon), ("alt", alt), ("roll", roll), ("pitch", pitch), ("yaw", yaw)];
        for (name, c) in chans {
            check_finite(name, &[c.x0, c.rate, c.amplitude, c.freq_hz, c.phase])?;
            if c.freq_hz < 0.0 {
                return Err(Error::OutOfRange { arg: name, message: format!("freq_hz must be >= 0 Hz, got {}", c.freq_hz) });
            }
        }
        if pitch.rate != 0.0 || pitch.x0.abs() + pitch.amplitude.abs() >= 0.5 * PI - 1e-3 {
            return Err(Error::OutOfRange { arg: "pitch", message: "pitch must stay within ±(pi/2 − 1e-3) rad (constant plus sinusoid)".into() });
        }
        if alt.rate != 0.0 || alt.x0 - alt.amplitude.abs() < -1000.0 || alt.x0 + alt.amplitude.abs() > 100_000.0 {
            return Err(Error::OutOfRange { arg: "alt", message: "height must stay within [-1 km, 100 km] (constant plus sinusoid)".into() });
        }
        // Fastest angular frequency: the sinusoids and the angle rates; the factor 2 covers the
        // products of two channels (e.g. μ̇ λ̇) that appear in the rates.
        let mut omega_max: f64 = 0.0;
        for (_, c) in chans {
            omega_max = omega_max.max(c.omega());
        }
        for c in [mu, lon, yaw, roll] {
            omega_max = omega_max.max(c.rate.abs());
        }
        Ok(EcefTrajectory { mu, lon, alt, roll, pitch, yaw, gravity: *NormalGravity::wgs84(), omega_max: 2.0 * omega_max })
    }

    /// The normal gravity field used.
    pub fn gravity(&self) -> &NormalGravity {
        &self.gravity
    }

    /// Fastest angular frequency (rad/s, with the factor 2 for products) steering the steps.
    pub fn omega_max(&self) -> f64 {
        self.omega_max
    }

    /// Longest quadrature step, s: 1.5 rad of the fastest motion, at most 1 s.
    pub fn max_step(&self) -> f64 {
        if self.omega_max > 0.0 {
            (1.5 / self.omega_max).min(1.0)
        } else {
            1.0
        }
    }

    /// Kinematics at time `t` (s) from the closed forms of the module notes.
    pub fn kinematics(&self, t: f64) -> EcefKinematics {
        let ell = self.gravity.ellipsoid();
        let e2 = ell.e2();
        let (mu, dmu, ddmu) = self.mu.eval(t);
        let (lam, dlam, ddlam) = self.lon.eval(t);
        let (h, dh, ddh) = self.alt.eval(t);
        let (sm, cm) = mu.sin_cos();
        let (sl, cl) = lam.sin_cos();
        let w2 = 1.0 - e2 * sm * sm;
        let n = ell.a / w2.sqrt();
        let m = n * (1.0 - e2) / w2;
        let dn = n * e2 * sm * cm / w2;
        let dm = 3.0 * m * e2 * sm * cm / w2;
        let r_e = Vector3::new((n + h) * cm * cl, (n + h) * cm * sl, (n * (1.0 - e2) + h) * sm);
        #[rustfmt::skip]
        let c_em = Matrix3::new(
            -sm * cl, -sl, -cm * cl,
            -sm * sl,  cl, -cm * sl,
             cm,      0.0, -sm,
        );
        let v_m = Vector3::new((m + h) * dmu, (n + h) * cm * dlam, -dh);
        let w_em = Vector3::new(dlam * cm, -dmu, -dlam * sm);
        let dv_m = Vector3::new(
            (dm * dmu + dh) * dmu + (m + h) * ddmu,
            (dn * dmu + dh) * cm * dlam - (n + h) * sm * dmu * dlam + (n + h) * cm * ddlam,
            -ddh,
        );
        let v_e = c_em * v_m;
        let a_e = c_em * (dv_m + w_em.cross(&v_m));
        let (roll, droll, _) = self.roll.eval(t);
        let (pitch, dpitch, _) = self.pitch.eval(t);
        let (yaw, dyaw, _) = self.yaw.eval(t);
        let c_mb = dcm_from_euler(&Euler { roll, pitch, yaw });
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        // Z-Y-X Euler rates → body rate (as in motion.rs)
        let w_mb_b = Vector3::new(droll - dyaw * sp, dpitch * cr + dyaw * cp * sr, -dpitch * sr + dyaw * cp * cr);
        let w_eb_b = w_mb_b + c_mb.transpose() * w_em;
        EcefKinematics { r_e, v_e, a_e, c_eb: c_em * c_mb, c_em, w_eb_b }
    }

    /// Ideal sensor rates `(w_ib_b, f_ib_b)` (rad/s, m/s²) for the kinematics `k`.
    pub fn sensor_rates(&self, k: &EcefKinematics) -> Result<(Vector3<f64>, Vector3<f64>)> {
        let w_ie_e = Vector3::new(0.0, 0.0, self.gravity.ellipsoid().omega);
        let g_e = Vector3::from(self.gravity.gravity_e(&[k.r_e.x, k.r_e.y, k.r_e.z])?);
        let c_be = k.c_eb.transpose();
        let f_e = k.a_e + 2.0 * w_ie_e.cross(&k.v_e) - g_e;
        Ok((k.w_eb_b + c_be * w_ie_e, c_be * f_e))
    }

    /// Full truth at time `t` (s).
    pub fn truth(&self, t: f64) -> Result<EcefTruth> {
        check_finite("t", &[t])?;
        let k = self.kinematics(t);
        let (w, f) = self.sensor_rates(&k)?;
        Ok(EcefTruth {
            t,
            r_e: [k.r_e.x, k.r_e.y, k.r_e.z],
            v_e: [k.v_e.x, k.v_e.y, k.v_e.z],
            q_eb: quat_from_dcm(&k.c_eb).canonical().to_array(),
            alt: self.alt.eval(t).0,
            w_ib_b: [w.x, w.y, w.z],
            f_ib_b: [f.x, f.y, f.z],
        })
    }

    /// `(∫ w_ib_b dt, ∫ f_ib_b dt)` over [a, b] (s) by Gauss–Legendre quadrature on steps no
    /// longer than [`EcefTrajectory::max_step`], each with the fewest nodes whose error bound
    /// for the fastest motion is below 1e-19 (`rules[i]` has i + 1 nodes).
    pub fn increments(&self, rules: &[GaussLegendre], a: f64, b: f64) -> Result<(Vector3<f64>, Vector3<f64>)> {
        let mut th = Vector3::zeros();
        let mut dv = Vector3::zeros();
        let steps = ((b - a) / self.max_step()).ceil().max(1.0) as usize;
        for j in 0..steps {
            let s0 = a + (b - a) * j as f64 / steps as f64;
            let s1 = if j + 1 == steps { b } else { a + (b - a) * (j + 1) as f64 / steps as f64 };
            let h = s1 - s0;
            let gl = &rules[nodes_for(h, self.omega_max, rules.len()) - 1];
            for (c, w) in gl.c.iter().zip(&gl.b) {
                let (wr, fr) = self.sensor_rates(&self.kinematics(s0 + c * h))?;
                th += wr * (h * w);
                dv += fr * (h * w);
            }
        }
        Ok((th, dv))
    }

    /// Circling over a pole: μ(t) = ±π/2 + `radius`/R · sin(2π t/`period` − π/2) (starts
    /// `radius` m on the near side, crosses the pole twice per period), the meridian plane turning
    /// at `lon_rate` (rad/s) so each crossing follows a different meridian; height `alt` (m);
    /// body x along increasing μ with a roll oscillation `roll_amplitude` (rad) at 0.2 Hz and a
    /// pitch oscillation a quarter of it at 0.13 Hz. `north` picks the pole.
    pub fn polar_circling(north: bool, radius: f64, period: f64, lon_rate: f64, alt: f64, roll_amplitude: f64) -> Result<EcefTrajectory> {
        check_finite("polar_circling", &[radius, period, lon_rate, alt, roll_amplitude])?;
        if period <= 0.0 || radius <= 0.0 || radius > 1e6 {
            return Err(Error::OutOfRange { arg: "period", message: format!("need period > 0 s and 0 < radius <= 1000 km, got {period}, {radius}") });
        }
        let pole = if north { 0.5 * PI } else { -0.5 * PI };
        let r_pole = {
            let ell = NormalGravity::wgs84().ellipsoid();
            ell.a * ell.a / ell.b()
        };
        let mu = Channel { x0: pole, rate: 0.0, amplitude: radius / r_pole, freq_hz: 1.0 / period, phase: -0.5 * PI };
        let lon = Channel { x0: 0.3, rate: lon_rate, ..Channel::default() };
        let roll = Channel { amplitude: roll_amplitude, freq_hz: 0.2, ..Channel::default() };
        let pitch = Channel { amplitude: 0.25 * roll_amplitude, freq_hz: 0.13, phase: 0.4, ..Channel::default() };
        EcefTrajectory::new(mu, lon, Channel::constant(alt), roll, pitch, Channel::constant(0.0))
    }
}

/// Streaming generator for an [`EcefTrajectory`]: exact ideal increments over each interval
/// (and each of `subsamples` equal sub-intervals), no allocation per interval.
#[derive(Debug, Clone)]
pub struct EcefGenerator<'a> {
    traj: &'a EcefTrajectory,
    rules: Vec<GaussLegendre>,
    dt: f64,
    subsamples: usize,
    k: u64,
}

impl<'a> EcefGenerator<'a> {
    /// Starts at t = 0 with interval `dt` (s, > 0) split into `subsamples` (1..=1e6).
    pub fn new(traj: &'a EcefTrajectory, dt: f64, subsamples: usize) -> Result<EcefGenerator<'a>> {
        check_finite("dt", &[dt])?;
        if dt <= 0.0 {
            return Err(Error::OutOfRange { arg: "dt", message: format!("sample interval must be > 0 s, got {dt}") });
        }
        if subsamples == 0 || subsamples > 1_000_000 {
            return Err(Error::OutOfRange { arg: "subsamples", message: format!("must lie in [1, 1e6], got {subsamples}") });
        }
        Ok(EcefGenerator { traj, rules: (1..=12).map(GaussLegendre::new).collect(), dt, subsamples, k: 0 })
    }

    /// Time of the current boundary, s.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// Truth at the current boundary.
    pub fn truth(&self) -> Result<EcefTruth> {
        self.traj.truth(self.time())
    }

    /// One interval: sub-increments into `theta_sub`, `dv_sub` (each `3·subsamples`, rad and
    /// m/s); returns the interval totals `(theta_b, dv_b)`.
    pub fn advance(&mut self, theta_sub: &mut [f64], dv_sub: &mut [f64]) -> Result<([f64; 3], [f64; 3])> {
        let n = 3 * self.subsamples;
        if theta_sub.len() != n || dv_sub.len() != n {
            return Err(Error::Shape { arg: "theta_sub", expected: format!("length {n}"), got: format!("{} and {}", theta_sub.len(), dv_sub.len()) });
        }
        let t_a = self.time();
        let t_b = (self.k + 1) as f64 * self.dt;
        let (mut tt, mut tv) = (Vector3::zeros(), Vector3::zeros());
        for j in 0..self.subsamples {
            let a = t_a + (t_b - t_a) * j as f64 / self.subsamples as f64;
            let b = if j + 1 == self.subsamples { t_b } else { t_a + (t_b - t_a) * (j + 1) as f64 / self.subsamples as f64 };
            let (th, dv) = self.traj.increments(&self.rules, a, b)?;
            theta_sub[3 * j..3 * j + 3].copy_from_slice(th.as_slice());
            dv_sub[3 * j..3 * j + 3].copy_from_slice(dv.as_slice());
            tt += th;
            tv += dv;
        }
        self.k += 1;
        Ok(([tt.x, tt.y, tt.z], [tv.x, tv.y, tv.z]))
    }
}

/// A whole record of an [`EcefTrajectory`]: the [`ImuRecord`] (truth in the navigator's NED
/// form at the `n + 1` boundaries, ideal increments over the `n` intervals) plus the ECEF truth,
/// which stays regular over the poles (on the polar axis the NED rows use whatever longitude
/// `ecef_to_lla` gives).
#[derive(Debug, Clone, PartialEq)]
pub struct EcefRecord {
    /// Truth (NED form) and increments, flat row-major.
    pub imu: ImuRecord,
    /// Position r_eb_e, m ((n+1)×3).
    pub r_e: Vec<f64>,
    /// Velocity relative to the earth in ECEF, m/s ((n+1)×3).
    pub v_e: Vec<f64>,
    /// `q_eb`, scalar first ((n+1)×4).
    pub q_eb: Vec<f64>,
}

impl EcefTrajectory {
    /// `n` intervals of `dt` s (each split into `subsamples`) from t = 0: the
    /// [`EcefGenerator`] run to the end.
    pub fn record(&self, dt: f64, n: usize, subsamples: usize) -> Result<EcefRecord> {
        let mut gen = EcefGenerator::new(self, dt, subsamples)?;
        let mut imu = ImuRecord { dt, subsamples, ..ImuRecord::default() };
        let (mut r_e, mut v_e, mut q_eb) = (Vec::new(), Vec::new(), Vec::new());
        let (mut th, mut dv) = (vec![0.0; 3 * subsamples], vec![0.0; 3 * subsamples]);
        for k in 0..=n {
            let truth = gen.truth()?;
            let s = truth.nav_state(&self.gravity)?;
            let e = crate::attitude::euler_from_quat(s.q_nb);
            r_e.extend_from_slice(&truth.r_e);
            v_e.extend_from_slice(&truth.v_e);
            q_eb.extend_from_slice(&truth.q_eb);
            imu.t.push(truth.t);
            imu.lat.push(s.lat);
            imu.lon.push(s.lon);
            imu.alt.push(truth.alt);
            imu.v_n.extend_from_slice(&s.v_n);
            imu.q_nb.extend_from_slice(&s.q_nb.to_array());
            imu.euler.extend_from_slice(&[e.roll, e.pitch, e.yaw]);
            imu.w_ib_b.extend_from_slice(&truth.w_ib_b);
            imu.f_ib_b.extend_from_slice(&truth.f_ib_b);
            if k < n {
                let (a, b) = gen.advance(&mut th, &mut dv)?;
                imu.theta_b.extend_from_slice(&a);
                imu.dv_b.extend_from_slice(&b);
                imu.theta_sub.extend_from_slice(&th);
                imu.dv_sub.extend_from_slice(&dv);
            }
        }
        Ok(EcefRecord { imu, r_e, v_e, q_eb })
    }
}
