#![allow(clippy::needless_range_loop)]
//! Sampling a [`Trajectory`]: truth at every sample boundary and exact ideal IMU increments
//! over every interval (and sub-interval).
//!
//! Each sub-interval is cut at the trajectory's breakpoints and into steps no longer than
//! [`Trajectory::max_step`]. On each step of length h the nodes `t_j = t_a + c_j h` of an
//! s-node Gauss–Legendre rule carry both
//! - the Gauss collocation solution of the position ODE (stage equations
//!   `Y_i = y_a + h Σ_j a_ij F(t_j, Y_j)` solved by fixed-point iteration, which contracts by
//!   ~h·v/R² per sweep; end value `y_b = y_a + h Σ b_j F(t_j, Y_j)`, order 2s), and
//! - the quadrature of the analytic rates: `theta_b += h Σ b_j w_ib_b(t_j, Y_j)`, likewise dv_b.
//!
//! The stage positions are only order s+1 accurate, but the rates depend on position through
//! the earth rate, transport rate and gravity alone, whose sensitivities (≤ 1e-5 /s per rad,
//! ≤ 3e-6 /s² per m) make that error invisible at 1e-16.

use std::borrow::Cow;

use nalgebra::Vector3;

use super::motion::{Kinematics, Trajectory};
use super::quadrature::GaussLegendre;
use crate::attitude::{euler_from_quat, Euler};
use crate::error::{check_finite, Error, Result};

/// Most nodes a rule may have (the stage buffers live on the stack).
pub const MAX_NODES: usize = 24;

/// Quadrature settings. The defaults (at most 8 nodes, the trajectory's own step limit) give
/// increments converged to ~1e-15 relative; tests refine them to show it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GenOptions {
    /// Gauss–Legendre nodes per step, 1..=MAX_NODES (the most used when `adaptive`).
    pub nodes: usize,
    /// Longest step, s; `None` uses [`Trajectory::max_step`].
    pub max_step: Option<f64>,
    /// Use the fewest nodes s ≥ 2 whose Gauss error bound for the fastest motion,
    /// `(ω h)^{2s} (s!)^4 / ((2s+1) ((2s)!)^3)`, is below 1e-19 (a short step needs few nodes).
    pub adaptive: bool,
}

impl Default for GenOptions {
    fn default() -> Self {
        GenOptions { nodes: 8, max_step: None, adaptive: true }
    }
}

/// Relative Gauss–Legendre error bound for a sinusoid of `x = ω h` rad per step with `s` nodes.
fn gauss_error_bound(s: usize, x: f64) -> f64 {
    let mut c = x.powi(2 * s as i32) / (2 * s + 1) as f64;
    // (s!)^4 / ((2s)!)^3, accumulated as a product to stay in range
    for k in 1..=s {
        let kf = k as f64;
        c *= kf.powi(4);
    }
    for k in 1..=2 * s {
        c /= (k as f64).powi(3);
    }
    c
}

/// Node count for a step of `h` s given the trajectory's fastest angular frequency `omega`.
pub(crate) fn nodes_for(h: f64, omega: f64, max_nodes: usize) -> usize {
    (2..max_nodes).find(|&s| gauss_error_bound(s, omega * h) < 1e-19).unwrap_or(max_nodes).max(1).min(max_nodes)
}

/// Truth at one instant (a sample boundary).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthSample {
    /// Time, s.
    pub t: f64,
    /// Geodetic latitude, rad.
    pub lat: f64,
    /// Longitude, rad (not wrapped: continuous along the record).
    pub lon: f64,
    /// Height above the ellipsoid, m.
    pub alt: f64,
    /// Velocity relative to the earth in NED, m/s.
    pub v_n: [f64; 3],
    /// Attitude quaternion, scalar first, `v_n = q_nb ⊗ v_b ⊗ q_nb*`, `q0 ≥ 0`.
    pub q_nb: [f64; 4],
    /// Z-Y-X Euler angles of `q_nb`, rad.
    pub euler: Euler,
    /// Gyro rate (inertial angular rate of b, resolved in b), rad/s.
    pub w_ib_b: [f64; 3],
    /// Specific force resolved in b, m/s².
    pub f_ib_b: [f64; 3],
}

/// A generated record in flat row-major buffers: n intervals, n + 1 boundaries.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImuRecord {
    /// Sample interval, s.
    pub dt: f64,
    /// Sub-intervals per interval.
    pub subsamples: usize,
    /// Boundary times, s, (n+1).
    pub t: Vec<f64>,
    /// Latitude, rad, (n+1).
    pub lat: Vec<f64>,
    /// Longitude, rad, (n+1).
    pub lon: Vec<f64>,
    /// Height, m, (n+1).
    pub alt: Vec<f64>,
    /// NED velocity, m/s, (n+1)×3.
    pub v_n: Vec<f64>,
    /// q_nb scalar first, (n+1)×4.
    pub q_nb: Vec<f64>,
    /// Euler angles [roll, pitch, yaw], rad, (n+1)×3.
    pub euler: Vec<f64>,
    /// Gyro rate at the boundaries, rad/s, (n+1)×3.
    pub w_ib_b: Vec<f64>,
    /// Specific force at the boundaries, m/s², (n+1)×3.
    pub f_ib_b: Vec<f64>,
    /// Gyro increments ∫ w_ib_b dt per interval, rad, n×3.
    pub theta_b: Vec<f64>,
    /// Accelerometer increments ∫ f_ib_b dt per interval, m/s, n×3.
    pub dv_b: Vec<f64>,
    /// Increments per sub-interval, rad, (n·k)×3 (interval-major).
    pub theta_sub: Vec<f64>,
    /// Increments per sub-interval, m/s, (n·k)×3.
    pub dv_sub: Vec<f64>,
}

impl ImuRecord {
    /// Number of intervals n.
    pub fn len(&self) -> usize {
        self.theta_b.len() / 3
    }

    /// True when the record has no intervals.
    pub fn is_empty(&self) -> bool {
        self.theta_b.is_empty()
    }

    fn push_truth(&mut self, s: &TruthSample) {
        self.t.push(s.t);
        self.lat.push(s.lat);
        self.lon.push(s.lon);
        self.alt.push(s.alt);
        self.v_n.extend_from_slice(&s.v_n);
        self.q_nb.extend_from_slice(&s.q_nb);
        self.euler.extend_from_slice(&[s.euler.roll, s.euler.pitch, s.euler.yaw]);
        self.w_ib_b.extend_from_slice(&s.w_ib_b);
        self.f_ib_b.extend_from_slice(&s.f_ib_b);
    }
}

/// Rows `k0..k0+m` of a generated record in *file* (row) form: row `k` holds the truth at the
/// boundary `t_k` and the increments over `(t_{k−1}, t_k]`; row 0 (the start) holds zero
/// increments. Every buffer has `m` rows (flat, row-major), so consecutive chunks concatenate
/// to the rows of one [`ImuRecord`] with its zero row prepended to the increments.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RowChunk {
    /// Boundary times, s, (m).
    pub t: Vec<f64>,
    /// Latitude, rad, (m).
    pub lat: Vec<f64>,
    /// Longitude, rad, (m).
    pub lon: Vec<f64>,
    /// Height, m, (m).
    pub alt: Vec<f64>,
    /// NED velocity, m/s, m×3.
    pub v_n: Vec<f64>,
    /// q_nb scalar first, m×4.
    pub q_nb: Vec<f64>,
    /// Euler angles [roll, pitch, yaw], rad, m×3.
    pub euler: Vec<f64>,
    /// Gyro rate at the boundaries, rad/s, m×3.
    pub w_ib_b: Vec<f64>,
    /// Specific force at the boundaries, m/s², m×3.
    pub f_ib_b: Vec<f64>,
    /// Gyro increments over the interval ending at the row, rad, m×3 (row 0: zeros).
    pub theta_b: Vec<f64>,
    /// Accelerometer increments over the interval ending at the row, m/s, m×3.
    pub dv_b: Vec<f64>,
    /// Sub-interval increments, rad, (m·k)×3 (row-major, row 0: zeros).
    pub theta_sub: Vec<f64>,
    /// Sub-interval increments, m/s, (m·k)×3.
    pub dv_sub: Vec<f64>,
}

impl RowChunk {
    /// Number of rows m.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when the chunk has no rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    fn clear_reserve(&mut self, m: usize, k: usize) {
        for (v, w) in [
            (&mut self.t, 1),
            (&mut self.lat, 1),
            (&mut self.lon, 1),
            (&mut self.alt, 1),
            (&mut self.v_n, 3),
            (&mut self.q_nb, 4),
            (&mut self.euler, 3),
            (&mut self.w_ib_b, 3),
            (&mut self.f_ib_b, 3),
            (&mut self.theta_b, 3),
            (&mut self.dv_b, 3),
        ] {
            v.clear();
            v.reserve(w * m);
        }
        self.theta_sub.clear();
        self.theta_sub.resize(3 * k * m, 0.0);
        self.dv_sub.clear();
        self.dv_sub.resize(3 * k * m, 0.0);
    }

    fn push_truth(&mut self, s: &TruthSample) {
        self.t.push(s.t);
        self.lat.push(s.lat);
        self.lon.push(s.lon);
        self.alt.push(s.alt);
        self.v_n.extend_from_slice(&s.v_n);
        self.q_nb.extend_from_slice(&s.q_nb);
        self.euler.extend_from_slice(&[s.euler.roll, s.euler.pitch, s.euler.yaw]);
        self.w_ib_b.extend_from_slice(&s.w_ib_b);
        self.f_ib_b.extend_from_slice(&s.f_ib_b);
    }
}

/// Streaming generator: one interval per [`Generator::advance`] (or `m` file rows per
/// [`Generator::next_rows`]), no allocation per step, so a 24 h record can be produced (and
/// consumed) chunk by chunk in bounded memory. It holds the whole integration state (the
/// interval counter and the integrated position), so chunks continue the one record exactly:
/// the output does not depend on how it is cut.
#[derive(Debug, Clone)]
pub struct Generator<'a> {
    traj: Cow<'a, Trajectory>,
    rules: Vec<GaussLegendre>,
    adaptive: bool,
    dt: f64,
    subsamples: usize,
    max_step: f64,
    k: u64,
    pos: [f64; 3],
    row0_done: bool,
}

impl Generator<'static> {
    /// As [`Generator::new`] owning (a copy of) the trajectory, for holders that outlive it
    /// (e.g. a Python object streaming a long record).
    pub fn owned(traj: Trajectory, dt: f64, subsamples: usize, opts: GenOptions) -> Result<Generator<'static>> {
        Generator::build(Cow::Owned(traj), dt, subsamples, opts)
    }
}

impl<'a> Generator<'a> {
    /// Starts at the trajectory start with interval `dt` (s, > 0) split into `subsamples`
    /// (≥ 1) equal sub-intervals.
    pub fn new(traj: &'a Trajectory, dt: f64, subsamples: usize, opts: GenOptions) -> Result<Generator<'a>> {
        Generator::build(Cow::Borrowed(traj), dt, subsamples, opts)
    }

    fn build(traj: Cow<'a, Trajectory>, dt: f64, subsamples: usize, opts: GenOptions) -> Result<Generator<'a>> {
        check_finite("dt", &[dt])?;
        if dt <= 0.0 {
            return Err(Error::OutOfRange { arg: "dt", message: format!("sample interval must be > 0 s, got {dt}") });
        }
        if subsamples == 0 || subsamples > 1_000_000 {
            return Err(Error::OutOfRange { arg: "subsamples", message: format!("must lie in [1, 1e6], got {subsamples}") });
        }
        if opts.nodes == 0 || opts.nodes > MAX_NODES {
            return Err(Error::OutOfRange { arg: "nodes", message: format!("must lie in [1, {MAX_NODES}], got {}", opts.nodes) });
        }
        let max_step = opts.max_step.unwrap_or(traj.max_step());
        if !(max_step.is_finite() && max_step > 0.0) {
            return Err(Error::OutOfRange { arg: "max_step", message: format!("must be > 0 s, got {max_step}") });
        }
        let s = traj.start();
        let rules = (1..=opts.nodes).map(GaussLegendre::new).collect();
        let pos = [s.lat, s.lon, s.alt];
        Ok(Generator { traj, rules, adaptive: opts.adaptive, dt, subsamples, max_step, k: 0, pos, row0_done: false })
    }

    /// The trajectory sampled.
    pub fn trajectory(&self) -> &Trajectory {
        &self.traj
    }

    /// Sample interval, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Longest quadrature step in use, s.
    pub fn max_step(&self) -> f64 {
        self.max_step
    }

    /// Intervals integrated so far.
    pub fn intervals(&self) -> u64 {
        self.k
    }

    /// File rows emitted so far by [`Generator::next_rows`] (0, or intervals + 1).
    pub fn rows(&self) -> u64 {
        if self.row0_done {
            self.k + 1
        } else {
            0
        }
    }

    /// Fills `out` with the next `m` file rows (see [`RowChunk`]): the first call starts with
    /// row 0 (the current boundary, zero increments), every further row integrates one
    /// interval. Reuses the buffers of `out`; allocates nothing once they are large enough.
    pub fn next_rows(&mut self, m: usize, out: &mut RowChunk) -> Result<()> {
        let k = self.subsamples;
        out.clear_reserve(m, k);
        for r in 0..m {
            if !self.row0_done {
                self.row0_done = true;
                out.theta_b.extend_from_slice(&[0.0; 3]);
                out.dv_b.extend_from_slice(&[0.0; 3]);
            } else {
                let span = 3 * k * r..3 * k * (r + 1);
                let (th, dv) = self.advance(&mut out.theta_sub[span.clone()], &mut out.dv_sub[span])?;
                out.theta_b.extend_from_slice(&th);
                out.dv_b.extend_from_slice(&dv);
            }
            out.push_truth(&self.truth()?);
        }
        Ok(())
    }

    /// Time of the current boundary, s.
    pub fn time(&self) -> f64 {
        self.traj.start().t0 + self.k as f64 * self.dt
    }

    /// Truth at the current boundary (the start before the first `advance`).
    pub fn truth(&self) -> Result<TruthSample> {
        truth_at(&self.traj, self.time(), self.pos)
    }

    /// Integrates one interval: writes its `subsamples` sub-increments into `theta_sub` and
    /// `dv_sub` (each `3·subsamples` long, rad and m/s) and returns the interval totals
    /// `(theta_b, dv_b)`. The boundary truth is then [`Generator::truth`].
    pub fn advance(&mut self, theta_sub: &mut [f64], dv_sub: &mut [f64]) -> Result<([f64; 3], [f64; 3])> {
        let n = 3 * self.subsamples;
        if theta_sub.len() != n || dv_sub.len() != n {
            return Err(Error::Shape { arg: "theta_sub", expected: format!("length {n}"), got: format!("{} and {}", theta_sub.len(), dv_sub.len()) });
        }
        let t_a = self.time();
        let t_b = self.traj.start().t0 + (self.k + 1) as f64 * self.dt;
        let mut total_th = Vector3::zeros();
        let mut total_dv = Vector3::zeros();
        for j in 0..self.subsamples {
            let a = t_a + (t_b - t_a) * j as f64 / self.subsamples as f64;
            let b = if j + 1 == self.subsamples { t_b } else { t_a + (t_b - t_a) * (j + 1) as f64 / self.subsamples as f64 };
            let mut th = Vector3::zeros();
            let mut dv = Vector3::zeros();
            let rules = if self.adaptive { &self.rules[..] } else { &self.rules[self.rules.len() - 1..] };
            integrate_span(&self.traj, rules, self.max_step, a, b, &mut self.pos, Some((&mut th, &mut dv)))?;
            theta_sub[3 * j..3 * j + 3].copy_from_slice(th.as_slice());
            dv_sub[3 * j..3 * j + 3].copy_from_slice(dv.as_slice());
            total_th += th;
            total_dv += dv;
        }
        self.k += 1;
        self.row0_done = true;
        Ok(([total_th.x, total_th.y, total_th.z], [total_dv.x, total_dv.y, total_dv.z]))
    }
}

/// Generates `n` intervals of length `dt` (s) with `subsamples` sub-intervals each, default
/// quadrature. The record holds n+1 boundaries (the start first) and n intervals.
pub fn generate(traj: &Trajectory, dt: f64, n: usize, subsamples: usize) -> Result<ImuRecord> {
    generate_with(traj, dt, n, subsamples, GenOptions::default())
}

/// [`generate`] with explicit quadrature settings.
pub fn generate_with(traj: &Trajectory, dt: f64, n: usize, subsamples: usize, opts: GenOptions) -> Result<ImuRecord> {
    let mut g = Generator::new(traj, dt, subsamples, opts)?;
    let k = subsamples;
    let mut rec = ImuRecord {
        dt,
        subsamples: k,
        t: Vec::with_capacity(n + 1),
        lat: Vec::with_capacity(n + 1),
        lon: Vec::with_capacity(n + 1),
        alt: Vec::with_capacity(n + 1),
        v_n: Vec::with_capacity(3 * (n + 1)),
        q_nb: Vec::with_capacity(4 * (n + 1)),
        euler: Vec::with_capacity(3 * (n + 1)),
        w_ib_b: Vec::with_capacity(3 * (n + 1)),
        f_ib_b: Vec::with_capacity(3 * (n + 1)),
        theta_b: Vec::with_capacity(3 * n),
        dv_b: Vec::with_capacity(3 * n),
        theta_sub: vec![0.0; 3 * n * k],
        dv_sub: vec![0.0; 3 * n * k],
    };
    rec.push_truth(&g.truth()?);
    for i in 0..n {
        let r = 3 * k * i..3 * k * (i + 1);
        let (th, dv) = g.advance(&mut rec.theta_sub[r.clone()], &mut rec.dv_sub[r])?;
        rec.theta_b.extend_from_slice(&th);
        rec.dv_b.extend_from_slice(&dv);
        rec.push_truth(&g.truth()?);
    }
    Ok(rec)
}

impl Trajectory {
    /// Full truth at time `t` (s, ≥ t0): position integrated from the start (same method as
    /// the generator), velocity, attitude and the ideal sensor rates.
    pub fn state(&self, t: f64) -> Result<TruthSample> {
        check_finite("t", &[t])?;
        let t0 = self.start().t0;
        if t < t0 {
            return Err(Error::OutOfRange { arg: "t", message: format!("must be >= t0 = {t0} s, got {t}") });
        }
        let s = self.start();
        let mut pos = [s.lat, s.lon, s.alt];
        let rules: Vec<GaussLegendre> = (1..=8).map(GaussLegendre::new).collect();
        integrate_span(self, &rules, self.max_step(), t0, t, &mut pos, None)?;
        truth_at(self, t, pos)
    }

    /// Ideal sensor rates `(w_ib_b, f_ib_b)` (rad/s, m/s²) for the kinematics `kin` at
    /// position (`lat`, `lon`, `alt`).
    pub fn sensor_rates(&self, kin: &Kinematics, lat: f64, alt: f64) -> Result<(Vector3<f64>, Vector3<f64>)> {
        let e = self.gravity().ellipsoid();
        let v = [kin.v_n.x, kin.v_n.y, kin.v_n.z];
        let w_ie_n = Vector3::from(e.earth_rate_n(lat)?);
        let w_en_n = Vector3::from(e.transport_rate_n(lat, alt, v)?);
        let g_n = Vector3::from(self.gravity().gravity_n(lat, alt)?);
        let f_n = kin.dv_n + (2.0 * w_ie_n + w_en_n).cross(&kin.v_n) - g_n;
        let c_bn = kin.c_nb.transpose();
        Ok((kin.w_nb_b + c_bn * (w_ie_n + w_en_n), c_bn * f_n))
    }
}

fn truth_at(traj: &Trajectory, t: f64, pos: [f64; 3]) -> Result<TruthSample> {
    let kin = traj.kinematics(t);
    let (w, f) = traj.sensor_rates(&kin, pos[0], pos[2])?;
    Ok(TruthSample {
        t,
        lat: pos[0],
        lon: pos[1],
        alt: pos[2],
        v_n: [kin.v_n.x, kin.v_n.y, kin.v_n.z],
        q_nb: kin.q_nb.to_array(),
        euler: euler_from_quat(kin.q_nb),
        w_ib_b: [w.x, w.y, w.z],
        f_ib_b: [f.x, f.y, f.z],
    })
}

/// Integrates position over [a, b] (and, with `incr`, the increments), cutting at breakpoints
/// and into steps ≤ `max_step`. `rules[i]` has i + 1 nodes unless a single rule is given; the
/// step uses the fewest nodes its length allows ([`GenOptions::adaptive`]).
fn integrate_span(
    traj: &Trajectory,
    rules: &[GaussLegendre],
    max_step: f64,
    a: f64,
    b: f64,
    pos: &mut [f64; 3],
    mut incr: Option<(&mut Vector3<f64>, &mut Vector3<f64>)>,
) -> Result<()> {
    let bp = traj.breakpoints();
    let mut i = bp.partition_point(|&x| x <= a);
    let mut lo = a;
    while lo < b {
        let hi_cut = if i < bp.len() && bp[i] < b { bp[i] } else { b };
        let m = ((hi_cut - lo) / max_step).ceil().max(1.0) as usize;
        for j in 0..m {
            let s0 = lo + (hi_cut - lo) * j as f64 / m as f64;
            let s1 = if j + 1 == m { hi_cut } else { lo + (hi_cut - lo) * (j + 1) as f64 / m as f64 };
            let gl = if rules.len() == 1 { &rules[0] } else { &rules[nodes_for(s1 - s0, traj.omega_max(), rules.len()) - 1] };
            match incr.as_mut() {
                Some((th, dv)) => gauss_step(traj, gl, s0, s1, pos, Some((&mut **th, &mut **dv)))?,
                None => gauss_step(traj, gl, s0, s1, pos, None)?,
            }
        }
        lo = hi_cut;
        if hi_cut < b {
            i += 1;
        }
    }
    Ok(())
}

/// Position rates [lat', lon', h'] for velocity `v` at `y`.
fn pos_rate(traj: &Trajectory, y: &[f64; 3], v: &Vector3<f64>) -> Result<[f64; 3]> {
    let r = traj.gravity().ellipsoid().latlon_rates(y[0], y[2], [v.x, v.y, v.z])?;
    Ok([r.lat_rate, r.lon_rate, r.alt_rate])
}

/// One Gauss collocation step over [a, b] for position plus quadrature of the rates.
fn gauss_step(
    traj: &Trajectory,
    gl: &GaussLegendre,
    a: f64,
    b: f64,
    pos: &mut [f64; 3],
    incr: Option<(&mut Vector3<f64>, &mut Vector3<f64>)>,
) -> Result<()> {
    let s = gl.len();
    let h = b - a;
    if h <= 0.0 {
        return Ok(());
    }
    let mut kin = [traj.kinematics(a); MAX_NODES];
    for j in 0..s {
        kin[j] = traj.kinematics(a + gl.c[j] * h);
    }
    let y0 = *pos;
    let mut f = [[0.0; 3]; MAX_NODES];
    for j in 0..s {
        f[j] = pos_rate(traj, &y0, &kin[j].v_n)?;
    }
    let mut y = [y0; MAX_NODES];
    for _sweep in 0..12 {
        let mut change: f64 = 0.0;
        for i in 0..s {
            let mut yi = y0;
            for j in 0..s {
                let aij = gl.a[i * s + j] * h;
                for c in 0..3 {
                    yi[c] += aij * f[j][c];
                }
            }
            change = change.max((yi[0] - y[i][0]).abs()).max((yi[1] - y[i][1]).abs()).max((yi[2] - y[i][2]).abs() * 1e-7);
            y[i] = yi;
        }
        for j in 0..s {
            f[j] = pos_rate(traj, &y[j], &kin[j].v_n)?;
        }
        // Converged when the sweep moves nothing beyond a few ulp of the coordinates.
        if change <= 4.0 * f64::EPSILON * (1.0 + y0[1].abs()) {
            break;
        }
    }
    for j in 0..s {
        for c in 0..3 {
            pos[c] += h * gl.b[j] * f[j][c];
        }
    }
    if let Some((th, dv)) = incr {
        for j in 0..s {
            let (w, fb) = traj.sensor_rates(&kin[j], y[j][0], y[j][2])?;
            *th += w * (h * gl.b[j]);
            *dv += fb * (h * gl.b[j]);
        }
    }
    Ok(())
}
