//! Reference-trajectory generator: closed forms, quadrature convergence, truth kinematics.
//! Oracles: closed-form rates/increments derived in docs/trajectory.md, refinement of the
//! quadrature itself, and central differences of the reported position.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Vector3};
use schuler::attitude::{dcm_from_euler, Euler};
use schuler::earth::normal_gravity::NormalGravity;
use schuler::earth::Ellipsoid;
use schuler::trajectory::scenarios::{coning, coordinated_turn, figure8, figure8_period, rocking, sculling, stationary};
use schuler::trajectory::{generate, generate_with, GenOptions, Oscillation, Segment, Start, Trajectory};

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

fn row(v: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2])
}

/// Stationary: w_ib_b = c_bn w_ie_n and f_ib_b = −c_bn g_n are constant, so the increments are
/// exactly rate × dt.
#[test]
fn stationary_closed_form() {
    let (lat, alt) = (45f64.to_radians(), 120.0);
    let e = Euler { roll: 0.2, pitch: -0.1, yaw: 2.0 };
    let tr = stationary(lat, 0.3, alt, e.roll, e.pitch, e.yaw).unwrap();
    let dt = 0.01;
    let rec = generate(&tr, dt, 50, 2).unwrap();
    let c_bn = dcm_from_euler(&e).transpose();
    let w = 7.292115e-5;
    let w_ie_n = Vector3::new(w * lat.cos(), 0.0, -w * lat.sin());
    let g_n = Vector3::from(NormalGravity::wgs84().gravity_n(lat, alt).unwrap());
    let w_b = c_bn * w_ie_n;
    let f_b = -(c_bn * g_n);
    for i in 0..rec.len() {
        assert!((row(&rec.theta_b, i) - w_b * dt).amax() <= 1e-13 * (w_b * dt).amax(), "theta {i}");
        assert!((row(&rec.dv_b, i) - f_b * dt).amax() <= 1e-13 * (f_b * dt).amax(), "dv {i}");
        assert!((row(&rec.theta_sub, 2 * i) - w_b * dt / 2.0).amax() <= 1e-13 * (w_b * dt).amax());
    }
    assert_eq!(*rec.lat.last().unwrap(), lat);
    assert!((rec.euler[rec.euler.len() - 1] - e.yaw).abs() < 1e-15);
}

/// Constant yaw rate r about the local vertical at rest: w_ib_b = [Ω cL cψ, −Ω cL sψ, r − Ω sL]
/// with ψ = ψ0 + r t, whose integral is closed form.
#[test]
fn constant_rate_rotation_closed_form() {
    let (lat, r, psi0) = (0.7, 0.5, 0.3);
    let start = Start::at_rest(lat, 0.0, 0.0, 0.0, 0.0, psi0);
    let tr = Trajectory::new(start, &[Segment { duration: 10.0, transition: 0.0, accel: 0.0, turn_rate: r, flight_path: 0.0 }], &[]).unwrap();
    let dt = 0.1;
    let rec = generate(&tr, dt, 20, 1).unwrap();
    let w = 7.292115e-5;
    let g_n = NormalGravity::wgs84().gravity_n(lat, 0.0).unwrap();
    for i in 0..rec.len() {
        let (a, b) = (psi0 + r * dt * i as f64, psi0 + r * dt * (i + 1) as f64);
        let th = [w * lat.cos() * (b.sin() - a.sin()) / r, w * lat.cos() * (b.cos() - a.cos()) / r, (r - w * lat.sin()) * dt];
        // f_b = Rz(−ψ) (−g_n) with g_n = [gN, 0, gD] (gN = 0 on the ellipsoid to rounding).
        let dv = [-g_n[0] * (b.sin() - a.sin()) / r, -g_n[0] * (b.cos() - a.cos()) / r, -g_n[2] * dt];
        let got = &rec.theta_b[3 * i..3 * i + 3];
        for k in 0..3 {
            assert!((got[k] - th[k]).abs() <= 1e-13 * th[2].abs(), "theta {i} {k}: {} vs {}", got[k], th[k]);
            assert!((rec.dv_b[3 * i + k] - dv[k]).abs() <= 1e-13 * dv[2].abs(), "dv {i} {k}");
        }
    }
}

/// Coning on a non-rotating earth: the derived rate ω_b = [−Ω sinθ sinΩt, Ω sinθ cosΩt,
/// −Ω(1 − cosθ)] integrates to closed-form increments. Seed Eq. 3.25 (ω = Cᵀ ρ̇) and hence
/// Eqs. 3.27/3.28 are wrong: their axial term −θ sinθ Ω is twice the true −Ω(1 − cosθ) for small θ.
#[test]
fn coning_closed_form_and_seed_eq_3_27_is_wrong() {
    let still = NormalGravity::new(Ellipsoid { omega: 0.0, ..Ellipsoid::WGS84 }).unwrap();
    for (theta, f_hz) in [(0.1f64.to_radians(), 1000.0), (0.3, 2.0), (1.2, 0.5)] {
        let start = Start::at_rest(0.4, 0.0, 0.0, 0.0, 0.0, 0.0);
        let tr = Trajectory::with_gravity(start, &[], &[Oscillation::Coning { half_angle: theta, freq_hz: f_hz, phase: 0.0 }], still).unwrap();
        let om = 2.0 * PI * f_hz;
        let dt = 0.1 / f_hz;
        let rec = generate(&tr, dt, 25, 1).unwrap();
        for i in 0..rec.len() {
            let (a, b) = (om * dt * i as f64, om * dt * (i + 1) as f64);
            let exact = [theta.sin() * (b.cos() - a.cos()), theta.sin() * (b.sin() - a.sin()), -(1.0 - theta.cos()) * (b - a)];
            let got = &rec.theta_b[3 * i..3 * i + 3];
            assert!(rel(got, &exact) <= 1e-13, "theta {theta} f {f_hz} interval {i}: {got:?} vs {exact:?}");
            // sampled rate at the boundary
            let w = &rec.w_ib_b[3 * i..3 * i + 3];
            let w_exact = [-om * theta.sin() * a.sin(), om * theta.sin() * a.cos(), -om * (1.0 - theta.cos())];
            assert!(rel(w, &w_exact) <= 1e-13);
        }
        // The seed's axial rate −θ sinθ Ω differs from the truth by far more than the tolerance.
        let seed_axial = -theta * theta.sin() * om;
        let ours = rec.w_ib_b[2];
        assert!((seed_axial - ours).abs() > 0.3 * ours.abs(), "seed {seed_axial} vs {ours}");
    }
    // Fig. 3.18 (0.1°, 1 kHz): drift over one cycle is −2π(1 − cos θ) = −9.57e-6 rad, not the
    // printed ≈ −1.9e-5 rad (which is −2π θ sin θ).
    let th = 0.1f64.to_radians();
    let per_cycle = -2.0 * PI * (1.0 - th.cos());
    assert!((per_cycle + 9.5695e-6).abs() < 1e-9);
    assert!((-2.0 * PI * th * th.sin() + 1.9139e-5).abs() < 1e-8);
}

/// Refining the quadrature (more nodes, shorter steps) changes nothing beyond 1e-12 relative.
#[test]
fn increments_converge_under_refinement() {
    let cases = [
        figure8(0.8, 0.1, 500.0, 120.0, 0.4, 0.05, 8.0, 1).unwrap(),
        rocking(0.8, 0.0, 0.0, 0.3, 80f64.to_radians(), 1.0, 15f64.to_radians(), 0.8).unwrap(),
        sculling(0.5, 0.0, 0.0, 0.01, 0.002, 20.0, 0.0).unwrap(),
        coning(0.5, 0.0, 0.0, 0.02, 100.0, 0.1, 0.2, 0.3).unwrap(),
    ];
    for (c, tr) in cases.iter().enumerate() {
        let (dt, n) = (0.013, 40);
        let base = generate(tr, dt, n, 2).unwrap();
        let fine = generate_with(tr, dt, n, 2, GenOptions { nodes: 14, max_step: Some(tr.max_step() / 3.0), adaptive: false }).unwrap();
        // relative to the size of the increments over the record (a component crossing zero
        // inside one interval has no relative accuracy of its own)
        assert!(rel(&base.theta_b, &fine.theta_b) <= 1e-12, "case {c} theta: {}", rel(&base.theta_b, &fine.theta_b));
        assert!(rel(&base.dv_b, &fine.dv_b) <= 1e-12, "case {c} dv: {}", rel(&base.dv_b, &fine.dv_b));
        assert!(rel(&base.theta_sub, &fine.theta_sub) <= 1e-12 && rel(&base.dv_sub, &fine.dv_sub) <= 1e-12);
        assert!((base.lat[n] - fine.lat[n]).abs() < 1e-15 && (base.alt[n] - fine.alt[n]).abs() < 1e-9);
        // sub-increments add up to the interval increments
        for i in 0..n {
            for k in 0..3 {
                let s = base.theta_sub[6 * i + k] + base.theta_sub[6 * i + 3 + k];
                assert!((s - base.theta_b[3 * i + k]).abs() <= 1e-16 + 1e-15 * s.abs());
            }
        }
    }
}

/// The reported velocity is the derivative of the reported position (central differences of
/// `state`, step h = 0.01 s: truncation h²/6 · |v̈| with |v̈| = V ψ̇² in the turns).
#[test]
fn velocity_is_derivative_of_position() {
    let tr = figure8(0.9, -2.0, 1000.0, 150.0, 1.0, 0.06, 6.0, 1).unwrap();
    let e = Ellipsoid::WGS84;
    let h = 0.01;
    for t in [3.0, 40.0, 77.7, 123.0] {
        let s = tr.state(t).unwrap();
        let (p, m) = (tr.state(t + h).unwrap(), tr.state(t - h).unwrap());
        let r = e.radii(s.lat).unwrap();
        let v_n = (p.lat - m.lat) / (2.0 * h) * (r.r_meridian + s.alt);
        let v_e = (p.lon - m.lon) / (2.0 * h) * (r.r_transverse + s.alt) * s.lat.cos();
        let v_d = -(p.alt - m.alt) / (2.0 * h);
        let tol = 1.5 * h * h / 6.0 * 150.0 * 0.06f64.powi(2) + 1e-6; // m/s
        assert!((v_n - s.v_n[0]).abs() < tol && (v_e - s.v_n[1]).abs() < tol && (v_d - s.v_n[2]).abs() < 1e-9, "t {t}: {v_n} {v_e} vs {:?}", s.v_n);
    }
    // generator and state() agree at a boundary
    let rec = generate(&tr, 0.1, 400, 1).unwrap();
    let s = tr.state(40.0).unwrap();
    assert!((rec.lat[400] - s.lat).abs() < 1e-14 && (rec.lon[400] - s.lon).abs() < 1e-14);
}

/// The figure-8 returns to its start: velocity and attitude exactly; position to 1 mm. The
/// planar construction closes to rounding (leg = chord/√2); on the ellipsoid a path flown by
/// NED heading does not close exactly (metric terms of second order in loop size / R): the
/// residual measured here is 0.4 mm at 46° (0.1 mm at the equator) for ~1.5 km loops.
#[test]
fn figure8_closes() {
    let (lat, lon, v, r, tau) = (0.8, 0.1, 100.0, 0.1, 5.0);
    let tr = figure8(lat, lon, 300.0, v, 0.2, r, tau, 1).unwrap();
    let period = figure8_period(v, r, tau).unwrap();
    let end = tr.state(period).unwrap();
    let e = Ellipsoid::WGS84;
    let rad = e.radii(lat).unwrap();
    let dn = (end.lat - lat) * rad.r_meridian;
    let de = (end.lon - lon) * rad.r_transverse * lat.cos();
    assert!(dn.hypot(de) < 1e-3, "miss {dn} {de} m");
    assert!((end.alt - 300.0).abs() < 1e-9);
    let s0 = tr.state(0.0).unwrap();
    assert!(rel(&end.v_n, &s0.v_n) < 1e-12 && rel(&end.q_nb, &s0.q_nb) < 1e-12);
    // it really went somewhere: halfway it is far from the start
    let mid = tr.state(0.25 * period).unwrap();
    assert!(((mid.lat - lat) * rad.r_meridian).abs() + ((mid.lon - lon) * rad.r_transverse).abs() > 500.0);
}

/// Coordinated turn: no lateral specific force, up to the Coriolis/transport terms the bank
/// formula φ = atan(Vψ̇/g0) leaves out (≤ 2 ω_ie V + V²/R), versus V ψ̇ unbanked.
#[test]
fn coordinated_turn_has_no_lateral_force() {
    let (v, r) = (200.0, 0.05);
    let tr = coordinated_turn(0.7, 0.0, 5000.0, v, 0.0, r, 4.0).unwrap();
    let rec = generate(&tr, 0.1, 300, 1).unwrap();
    let bound = 2.0 * 7.292115e-5 * v + v * v / 6.3e6 + 1e-3 * v * r;
    for i in 50..301 {
        let f = row(&rec.f_ib_b, i);
        assert!(f.y.abs() < bound, "sample {i}: f_y {} vs bound {bound}", f.y);
    }
    assert!(bound < 0.01 * v * r);
    // steady bank
    let phi = rec.euler[3 * 300];
    assert!((phi - (v * r / tr.g0()).atan()).abs() < 1e-12);
}

/// Smooth joins: specific force and angular rate are continuous across segment joins, while a
/// zero-transition join produces the jump one asked for.
#[test]
fn smooth_joins() {
    let start = Start { t0: 0.0, lat: 0.5, lon: 0.0, alt: 0.0, speed: 50.0, heading: 0.0, flight_path: 0.0, roll_offset: 0.0, pitch_offset: 0.0, yaw_offset: 0.0 };
    let segs = |tau: f64| {
        vec![
            Segment { duration: 10.0, transition: 0.0, accel: 0.0, turn_rate: 0.0, flight_path: 0.0 },
            Segment { duration: 10.0, transition: tau, accel: 1.0, turn_rate: 0.1, flight_path: 0.05 },
        ]
    };
    let eps = 1e-7;
    for (tau, expect_jump) in [(3.0, false), (0.0, true)] {
        let tr = Trajectory::new(start, &segs(tau), &[]).unwrap();
        let (a, b) = (tr.state(10.0 - eps).unwrap(), tr.state(10.0 + eps).unwrap());
        let jump = rel(&a.f_ib_b, &b.f_ib_b).max((Vector3::from(a.w_ib_b) - Vector3::from(b.w_ib_b)).amax());
        if expect_jump {
            assert!(jump > 1e-2, "tau 0 should jump: {jump}");
        } else {
            assert!(jump < 1e-9, "tau {tau}: {jump}");
        }
    }
}

/// Bad input is refused naming the argument.
#[test]
fn refuses_bad_input() {
    let start = Start::at_rest(0.5, 0.0, 0.0, 0.0, 0.0, 0.0);
    let seg = Segment { duration: 1.0, transition: 2.0, accel: 0.0, turn_rate: 0.0, flight_path: 0.0 };
    let e = Trajectory::new(start, &[seg], &[]).unwrap_err();
    assert!(e.to_string().contains("transition"), "{e}");
    let e = Trajectory::new(Start { lat: 2.0, ..start }, &[], &[]).unwrap_err();
    assert!(e.to_string().contains("lat"));
    let tr = Trajectory::new(start, &[], &[]).unwrap();
    assert!(generate(&tr, 0.0, 3, 1).unwrap_err().to_string().contains("dt"));
    assert!(generate(&tr, 0.1, 3, 0).unwrap_err().to_string().contains("subsamples"));
    let _ = Matrix3::<f64>::identity();
}

/// Regression (issue 8, `schuler trajectory` held the whole record in memory): the row stream
/// of [`Generator::next_rows`] cut into any chunk sizes reproduces the one-call record bit for
/// bit (row 0 = the start with zero increments, row k = boundary k and interval k), so the
/// integrated position continues across chunks.
#[test]
fn trajectory_whole_record_in_memory_row_stream_is_bit_identical_to_one_call() {
    use schuler::trajectory::{Generator, RowChunk};
    let tr = figure8(0.7, 0.1, 300.0, 120.0, 0.4, 0.05, 4.0, 1).unwrap();
    let (dt, n, k) = (0.5, 157usize, 2usize); // 78.5 s: across the first segment join (about 20 s)
    let rec = generate(&tr, dt, n, k).unwrap();
    for chunk in [1usize, 7, 64, n + 1, 1000] {
        let mut g = Generator::owned(tr.clone(), dt, k, GenOptions::default()).unwrap();
        let mut all = RowChunk::default();
        let mut buf = RowChunk::default();
        let mut left = n + 1;
        while left > 0 {
            let m = chunk.min(left);
            g.next_rows(m, &mut buf).unwrap();
            assert_eq!(buf.len(), m);
            for (dst, src) in [
                (&mut all.t, &buf.t),
                (&mut all.lat, &buf.lat),
                (&mut all.lon, &buf.lon),
                (&mut all.alt, &buf.alt),
                (&mut all.v_n, &buf.v_n),
                (&mut all.q_nb, &buf.q_nb),
                (&mut all.euler, &buf.euler),
                (&mut all.w_ib_b, &buf.w_ib_b),
                (&mut all.f_ib_b, &buf.f_ib_b),
                (&mut all.theta_b, &buf.theta_b),
                (&mut all.dv_b, &buf.dv_b),
                (&mut all.theta_sub, &buf.theta_sub),
                (&mut all.dv_sub, &buf.dv_sub),
            ] {
                dst.extend_from_slice(src);
            }
            left -= m;
        }
        assert_eq!(g.rows(), (n + 1) as u64);
        let pad = |v: &[f64], w: usize| [vec![0.0; w], v.to_vec()].concat();
        assert_eq!(all.t, rec.t, "chunk {chunk}");
        assert_eq!(all.lat, rec.lat, "chunk {chunk}");
        assert_eq!(all.lon, rec.lon, "chunk {chunk}");
        assert_eq!(all.alt, rec.alt, "chunk {chunk}");
        assert_eq!(all.v_n, rec.v_n);
        assert_eq!(all.q_nb, rec.q_nb);
        assert_eq!(all.euler, rec.euler);
        assert_eq!(all.w_ib_b, rec.w_ib_b);
        assert_eq!(all.f_ib_b, rec.f_ib_b);
        assert_eq!(all.theta_b, pad(&rec.theta_b, 3), "chunk {chunk}");
        assert_eq!(all.dv_b, pad(&rec.dv_b, 3), "chunk {chunk}");
        assert_eq!(all.theta_sub, pad(&rec.theta_sub, 3 * k));
        assert_eq!(all.dv_sub, pad(&rec.dv_sub, 3 * k));
    }
}
