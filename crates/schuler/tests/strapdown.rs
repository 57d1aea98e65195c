//! Strapdown navigator: stationary accuracy in every frame, the poles, Schuler and Foucault
//! physics, the vertical channel, batch == streaming, errors.
//!
//! Oracles: ideal stationary increments are exact in closed form (Δθ_b = c_bn w_ie_n T,
//! Δv_b = −c_bn g_n T with the core's normal gravity, so the true state is constant); the
//! Schuler period 2π√(R/g) and the Foucault rate ω_ie sin φ from the model's radii and gravity;
//! the vertical time constant from the numerical gravity gradient; the altimeter loop's
//! closed-form triple-pole response.

use nalgebra::{Matrix3, Vector3};
use schuler::attitude::{dcm_from_quat, quat_from_euler, quat_multiply, rotvec_from_quat, Euler, Quat};
use schuler::earth::normal_gravity::NormalGravity;
use schuler::earth::Ellipsoid;
use schuler::strapdown::{integrate, Coning, Config, GravityEval, MechFrame, NavState, Navigator, Solution, VerticalChannel};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn q_nb0() -> Quat {
    quat_from_euler(&Euler { roll: 10.0 * DEG, pitch: -20.0 * DEG, yaw: 135.0 * DEG })
}

/// Exact ideal increments of a vehicle at rest at (lat, alt) with attitude q_nb.
fn stationary_increments(lat: f64, alt: f64, q_nb: Quat, dt: f64) -> ([f64; 3], [f64; 3]) {
    let ell = Ellipsoid::WGS84;
    let w = ell.earth_rate_n(lat).unwrap();
    let g = NormalGravity::wgs84().gravity_n(lat, alt).unwrap();
    let c_bn: Matrix3<f64> = dcm_from_quat(q_nb).transpose();
    let th = c_bn * Vector3::new(w[0], w[1], w[2]) * dt;
    let dv = -(c_bn * Vector3::new(g[0], g[1], g[2])) * dt;
    ([th.x, th.y, th.z], [dv.x, dv.y, dv.z])
}

fn cfg(frame: MechFrame) -> Config {
    Config { frame, ..Config::default() }
}

/// Horizontal distance (m) between two geodetic points, small separations.
fn horizontal_error(lat: f64, lon: f64, lat0: f64, lon0: f64, alt: f64) -> f64 {
    let r = Ellipsoid::WGS84.radii(lat0).unwrap();
    let dn = (lat - lat0) * (r.r_meridian + alt);
    let mut dl = lon - lon0;
    if dl > std::f64::consts::PI {
        dl -= 2.0 * std::f64::consts::PI;
    }
    let de = dl * (r.r_transverse + alt) * lat0.cos();
    dn.hypot(de)
}

fn attitude_error(q: Quat, q0: Quat) -> f64 {
    rotvec_from_quat(quat_multiply(q0.conjugate(), q)).norm()
}

fn run_stationary(frame: MechFrame, lat: f64, lon: f64, seconds: f64, rate: f64) -> (NavState, Navigator) {
    let alt = 120.0;
    let q = q_nb0();
    let dt = 1.0 / rate;
    let (th, dv) = stationary_increments(lat, alt, q, dt);
    let init = NavState { lat, lon, alt, v_n: [0.0; 3], q_nb: q };
    let mut nav = Navigator::new(cfg(frame), init).unwrap();
    for _ in 0..(seconds * rate).round() as usize {
        nav.step(dt, &th, &dv).unwrap();
    }
    (init, nav)
}

#[test]
fn stationary_one_hour_45deg_100hz_all_frames() {
    for frame in [MechFrame::Ned, MechFrame::Wander, MechFrame::Ecef, MechFrame::Eci] {
        let (init, nav) = run_stationary(frame, 45.0 * DEG, 7.0 * DEG, 3600.0, 100.0);
        let s = nav.state().unwrap();
        let dh = horizontal_error(s.lat, s.lon, init.lat, init.lon, init.alt);
        let da = attitude_error(s.q_nb, init.q_nb);
        let dz = (s.alt - init.alt).abs();
        println!("{frame:?}: horizontal {dh:.3e} m, attitude {da:.3e} rad, height {dz:.3e} m, v {:?}", s.v_n);
        assert!(dh <= 1e-3, "{frame:?} horizontal error {dh} m");
        assert!(da <= 1e-9, "{frame:?} attitude error {da} rad");
        assert!(dz <= 1e-2, "{frame:?} height error {dz} m (free vertical channel)");
    }
}

/// At the poles the NED frame is refused; the wander-azimuth frame (and ECEF) just work.
#[test]
fn stationary_at_both_poles_wander_and_ecef() {
    for lat in [90.0 * DEG, -90.0 * DEG] {
        let q = q_nb0();
        let bad = Navigator::new(cfg(MechFrame::Ned), NavState { lat, lon: 0.3, alt: 0.0, v_n: [0.0; 3], q_nb: q });
        assert!(bad.is_err(), "NED at the pole must be refused");
        for frame in [MechFrame::Wander, MechFrame::Ecef, MechFrame::Eci] {
            let (init, nav) = run_stationary(frame, lat, 0.3, 600.0, 100.0);
            let s = nav.state().unwrap();
            // distance from the pole along the meridian, m
            let d = (s.lat - init.lat).abs() * 6.4e6;
            // at the pole longitude and yaw are not separately defined: compare c_nb through the
            // frame-independent quantity "body axes in e" instead: c_eb = c_en c_nb
            let c_en = |lat: f64, lon: f64| schuler::earth::local_frames::dcm_ecef_to_ned(lat, lon).unwrap().transpose();
            let c_eb = c_en(s.lat, s.lon) * dcm_from_quat(s.q_nb);
            let c_eb0 = c_en(init.lat, init.lon) * dcm_from_quat(init.q_nb);
            let da = (c_eb - c_eb0).amax();
            println!("{frame:?} lat {:.1}: pole distance {d:.3e} m, attitude {da:.3e}", lat / DEG);
            assert!(d <= 1e-3, "{frame:?}: moved {d} m off the pole");
            assert!(da <= 1e-9, "{frame:?}: attitude error {da}");
        }
    }
}

/// Finds the times of sign changes (linear interpolation) of `y(t)`.
fn zero_crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    let mut z = Vec::new();
    for i in 1..y.len() {
        if y[i - 1] != 0.0 && y[i - 1].signum() != y[i].signum() {
            z.push(t[i - 1] + (t[i] - t[i - 1]) * y[i - 1] / (y[i - 1] - y[i]));
        }
    }
    z
}

/// Free-inertial stationary run with a 0.1 m/s north-velocity error: the velocity error
/// oscillates with the Schuler period 2π√(R/g) and its plane turns at the Foucault rate
/// ω_ie sin φ, clockwise seen from above in the north (azimuth from north toward east grows).
#[test]
fn schuler_period_and_foucault_rotation() {
    let (lat, alt, dt) = (45.0 * DEG, 0.0, 0.1);
    let q = q_nb0();
    let (th, dv) = stationary_increments(lat, alt, q, dt);
    let init = NavState { lat, lon: 0.0, alt, v_n: [0.1, 0.0, 0.0], q_nb: q };
    // a perfect altimeter holds the (otherwise unstable) vertical channel
    let config = Config { vertical: VerticalChannel::Altimeter { tau: 30.0 }, ..Config::default() };
    let hours = 10.0;
    let n = (hours * 3600.0 / dt) as usize;
    let mut nav = Navigator::new(config, init).unwrap();
    let (mut t, mut vn, mut ve) = (vec![0.0], vec![0.1], vec![0.0]);
    for _ in 0..n {
        nav.step_with_altimeter(dt, &th, &dv, Some(alt)).unwrap();
        let s = nav.state().unwrap();
        t.push(nav.time());
        vn.push(s.v_n[0]);
        ve.push(s.v_n[1]);
    }
    // expected: ω_s² = g/R with the Gaussian mean radius (the Foucault coupling mixes the
    // north (r_M) and east (r_T) channels), ω = √(ω_s² + Ω_f²) for ẍ + 2iΩ_f ẋ + ω_s² x = 0
    let r = Ellipsoid::WGS84.radii(lat).unwrap();
    let g = NormalGravity::wgs84().gravity_n(lat, alt).unwrap()[2];
    let r_mean = (r.r_meridian * r.r_transverse).sqrt() + alt;
    let period_model = 2.0 * std::f64::consts::PI * (r_mean / g).sqrt();
    // the magnitude of the horizontal velocity error vanishes twice per Schuler period,
    // independent of the Foucault rotation: zero crossings of the projection on the rotating
    // plane; use the component along the instantaneous oscillation plane
    let omega_f = Ellipsoid::WGS84.omega * lat.sin();
    let along: Vec<f64> = t
        .iter()
        .zip(vn.iter().zip(&ve))
        .map(|(t, (n, e))| {
            // the plane's azimuth (from north toward east) is Ω_f t
            let a = omega_f * t;
            n * a.cos() + e * a.sin()
        })
        .collect();
    let z = zero_crossings(&t, &along);
    assert!(z.len() >= 10, "{} zero crossings", z.len());
    let k = z.len() - 1;
    let period = 2.0 * (z[k] - z[0]) / k as f64;
    let omega_s = 2.0 * std::f64::consts::PI / period_model;
    let period_coupled = 2.0 * std::f64::consts::PI / (omega_s * omega_s + omega_f * omega_f).sqrt();
    println!(
        "Schuler period measured {:.4} min, 2π√(R/g) {:.4} min, with Foucault coupling {:.4} min",
        period / 60.0,
        period_model / 60.0,
        period_coupled / 60.0
    );
    assert!((period - period_model).abs() / 60.0 < 0.1, "period {} vs {} min", period / 60.0, period_model / 60.0);
    // the refined 2-D model leaves out the Ω cos φ couplings of the full error equations; it
    // still predicts the measured period 5x better than 2π√(R/g)
    assert!((period - period_coupled).abs() / 60.0 < 0.02);
    // Foucault: the azimuth of the velocity error at its peaks grows at Ω_f (least-squares
    // slope of the azimuth at the peaks of |v|)
    let mut peaks = Vec::new();
    for i in 1..t.len() - 1 {
        let m = |j: usize| vn[j].hypot(ve[j]);
        if m(i) > m(i - 1) && m(i) >= m(i + 1) && m(i) > 0.05 {
            // the velocity error is a line oscillation: fold the angle into (−π/2, π/2]
            let mut a = ve[i].atan2(vn[i]);
            if a > std::f64::consts::FRAC_PI_2 {
                a -= std::f64::consts::PI;
            } else if a <= -std::f64::consts::FRAC_PI_2 {
                a += std::f64::consts::PI;
            }
            peaks.push((t[i], a));
        }
    }
    assert!(peaks.len() >= 10);
    // unwrap modulo π and fit the slope
    let mut un = vec![peaks[0].1];
    for w in peaks.windows(2) {
        let mut d = w[1].1 - w[0].1;
        while d > std::f64::consts::FRAC_PI_2 {
            d -= std::f64::consts::PI;
        }
        while d < -std::f64::consts::FRAC_PI_2 {
            d += std::f64::consts::PI;
        }
        un.push(un.last().unwrap() + d);
    }
    let np = un.len() as f64;
    let (mt, ma) = (peaks.iter().map(|p| p.0).sum::<f64>() / np, un.iter().sum::<f64>() / np);
    let slope = peaks.iter().zip(&un).map(|(p, a)| (p.0 - mt) * (a - ma)).sum::<f64>()
        / peaks.iter().map(|p| (p.0 - mt).powi(2)).sum::<f64>();
    println!("Foucault rate measured {slope:.4e} rad/s, ω_ie sin φ = {omega_f:.4e} rad/s");
    assert!((slope - omega_f).abs() < 0.01 * omega_f, "Foucault rate {slope} vs {omega_f}");
}

/// §3.8.1: a free vertical channel is unstable. A 1 cm/s initial (upward) vertical velocity
/// error grows as δh = v0 τ sinh(t/τ), τ = 1/√(−∂g_D/∂h) ≈ √(R/2g).
#[test]
fn free_vertical_channel_is_unstable() {
    let (lat, alt, dt) = (45.0 * DEG, 0.0, 0.1);
    let q = q_nb0();
    let (th, dv) = stationary_increments(lat, alt, q, dt);
    let v0 = 0.01;
    let init = NavState { lat, lon: 0.0, alt, v_n: [0.0, 0.0, -v0], q_nb: q };
    let mut nav = Navigator::new(Config::default(), init).unwrap();
    let grav = NormalGravity::wgs84();
    let grad = (grav.gravity_n(lat, alt + 1.0).unwrap()[2] - grav.gravity_n(lat, alt - 1.0).unwrap()[2]) / 2.0;
    let tau = 1.0 / (-grad).sqrt();
    let r = Ellipsoid::WGS84.radii(lat).unwrap();
    let tau_rough = ((r.r_meridian * r.r_transverse).sqrt() / (2.0 * grav.gravity_n(lat, alt).unwrap()[2])).sqrt();
    println!("tau from the gravity gradient {tau:.2} s, sqrt(R/2g) {tau_rough:.2} s");
    assert!((tau - tau_rough).abs() < 0.01 * tau_rough);
    for k in 1..=6 {
        for _ in 0..(600.0 / dt) as usize {
            nav.step(dt, &th, &dv).unwrap();
        }
        let t = nav.time();
        let dh = nav.state().unwrap().alt - alt;
        let expect = v0 * tau * (t / tau).sinh();
        println!("t = {t:.0} s: δh = {dh:.4} m, v0 τ sinh(t/τ) = {expect:.4} m");
        assert!((dh - expect).abs() < 0.01 * expect, "k {k}: {dh} vs {expect}");
    }
}

/// The third-order altimeter loop: with a perfect altimeter the height error obeys
/// (s + 1/τ)³ δh = 0: δh = (−v0 t + v0 t²/(2τ)) e^{−t/τ} for an initial upward velocity error v0.
#[test]
fn altimeter_loop_triple_pole_response() {
    let (lat, alt, dt, tau) = (45.0 * DEG, 100.0, 0.01, 20.0);
    let q = q_nb0();
    let (th, dv) = stationary_increments(lat, alt, q, dt);
    let v0 = 0.5; // upward error (m/s); δh starts rising
    let init = NavState { lat, lon: 0.0, alt, v_n: [0.0, 0.0, -v0], q_nb: q };
    let config = Config { vertical: VerticalChannel::Altimeter { tau }, ..Config::default() };
    let mut nav = Navigator::new(config, init).unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..(400.0 / dt) as usize {
        nav.step_with_altimeter(dt, &th, &dv, Some(alt)).unwrap();
        let t = nav.time();
        let dh = nav.state().unwrap().alt - alt;
        let expect = (v0 * t - v0 * t * t / (2.0 * tau)) * (-t / tau).exp();
        worst = worst.max((dh - expect).abs());
    }
    let peak = v0 * tau * 0.2; // |δh| reaches ≈ 0.24 v0 τ
    println!("altimeter loop: worst deviation from the closed form {worst:.3e} m (peak ≈ {peak:.2} m)");
    assert!(worst < 0.01 * peak, "{worst}");
    // 20 τ later the error has died out (closed form: 4e-6 m)
    assert!((nav.state().unwrap().alt - alt).abs() < 1e-4);
}

fn ramp_inputs(n: usize, dt: f64) -> (Vec<f64>, Vec<f64>) {
    // arbitrary but smooth inputs (not a physical trajectory): exercise every term
    let mut th = Vec::with_capacity(3 * n);
    let mut dv = Vec::with_capacity(3 * n);
    for k in 0..n {
        let t = k as f64 * dt;
        th.extend_from_slice(&[1e-3 * (0.3 * t).sin(), 2e-4, 1e-3 * (0.2 * t).cos()]);
        dv.extend_from_slice(&[0.01 * (0.1 * t).sin(), 0.003, -9.8 * dt]);
    }
    (th, dv)
}

#[test]
fn batch_equals_streaming_bit_for_bit_and_chunks_equal_one_call() {
    let dt = 0.01;
    let n = 2000;
    let (th, dv) = ramp_inputs(n, dt);
    let init = NavState { lat: 0.7, lon: -2.0, alt: 300.0, v_n: [50.0, -20.0, 1.0], q_nb: q_nb0() };
    for frame in [MechFrame::Ned, MechFrame::Wander, MechFrame::Ecef, MechFrame::Eci] {
        for coning in [Coning::TwoSample, Coning::Exact] {
            let config = Config { frame, coning, ..Config::default() };
            let sol = integrate(config, init, &[dt], &th, &dv, None, 1, true).unwrap();
            let mut nav = Navigator::new(config, init).unwrap();
            for k in 0..n {
                nav.step(dt, &th[3 * k..3 * k + 3], &dv[3 * k..3 * k + 3]).unwrap();
                let s = nav.state().unwrap();
                assert_eq!(sol.lat[k + 1].to_bits(), s.lat.to_bits());
                assert_eq!(sol.lon[k + 1].to_bits(), s.lon.to_bits());
                assert_eq!(sol.alt[k + 1].to_bits(), s.alt.to_bits());
                assert_eq!(&sol.v_n[3 * (k + 1)..3 * (k + 2)], &s.v_n);
                assert_eq!(&sol.q_nb[4 * (k + 1)..4 * (k + 2)], &s.q_nb.to_array());
            }
            // chunks of uneven size with decimation by 7 == one decimated call
            let every = 7;
            let one = integrate(config, init, &[dt], &th, &dv, None, every, false).unwrap();
            let mut nav = Navigator::new(config, init).unwrap();
            let mut chunked = Solution::new(false);
            chunked.push(&nav).unwrap();
            let mut k = 0;
            for size in [1usize, 13, 500, 486, 1000] {
                nav.run(&[dt], &th[3 * k..3 * (k + size)], &dv[3 * k..3 * (k + size)], None, every, &mut chunked).unwrap();
                k += size;
            }
            assert_eq!(k, n);
            assert_eq!(one, chunked, "{frame:?} {coning:?}");
            assert_eq!(one.len(), 1 + n / every);
        }
    }
}

/// The three mechanizations are different algorithms for the same equations: on the same
/// (non-trivial) inputs they must agree far below any sensor-error effect.
#[test]
fn ned_wander_ecef_agree_on_a_moving_record() {
    let dt = 0.01;
    let n = 60_000; // 10 min
    // near-level flight: stationary increments plus zero-mean wobbles (±3 mrad, ±0.3 m/s²)
    let (th0, dv0) = stationary_increments(0.7, 300.0, q_nb0(), dt);
    let (mut th, mut dv) = (Vec::with_capacity(3 * n), Vec::with_capacity(3 * n));
    for k in 0..n {
        let t = k as f64 * dt;
        let w = [1e-3 * (0.3 * t).sin(), 2e-3 * (0.7 * t).cos(), 1e-3 * (0.2 * t).cos()];
        let f = [0.3 * (0.1 * t).sin(), 0.2 * (0.05 * t).cos(), 0.01 * (0.4 * t).sin()];
        for j in 0..3 {
            th.push(th0[j] + w[j] * dt);
            dv.push(dv0[j] + f[j] * dt);
        }
    }
    let init = NavState { lat: 0.7, lon: -2.0, alt: 300.0, v_n: [50.0, -20.0, 0.1], q_nb: q_nb0() };
    // free vertical channel (it drifts by a few hundred m, identically in all frames)
    let run = |frame, gravity| {
        let config = Config { frame, gravity, ..Config::default() };
        integrate(config, init, &[dt], &th, &dv, None, n, false).unwrap()
    };
    let a = run(MechFrame::Ned, GravityEval::Local);
    let b = run(MechFrame::Wander, GravityEval::Local);
    let c = run(MechFrame::Ecef, GravityEval::Local);
    let e = run(MechFrame::Eci, GravityEval::Local);
    // the local gravity model against exact evaluation at every step (documented ≲ 5e-11 m/s²)
    let d = run(MechFrame::Ned, GravityEval::Exact);
    for (name, o) in [("wander", &b), ("ecef", &c), ("eci", &e), ("ned exact gravity", &d)] {
        let dh = horizontal_error(o.lat[1], o.lon[1], a.lat[1], a.lon[1], 300.0);
        let qa = Quat::from_array([a.q_nb[4], a.q_nb[5], a.q_nb[6], a.q_nb[7]]);
        let qo = Quat::from_array([o.q_nb[4], o.q_nb[5], o.q_nb[6], o.q_nb[7]]);
        let da = attitude_error(qo, qa);
        let dvel = (0..3).map(|j| (o.v_n[3 + j] - a.v_n[3 + j]).abs()).fold(0.0, f64::max);
        println!("(alt {:.1} m) NED vs {name} after 10 min: horizontal {dh:.3e} m, velocity {dvel:.3e} m/s, attitude {da:.3e} rad", a.alt[1]);
        assert!(dh < 1e-3 && dvel < 1e-5 && da < 1e-9, "{name}: {dh} {dvel} {da}");
    }
}

#[test]
fn errors_name_the_argument_and_index() {
    let init = NavState { lat: 0.5, lon: 0.0, alt: 0.0, v_n: [0.0; 3], q_nb: Quat::IDENTITY };
    let th = [0.0; 12];
    let dv = [0.0; 12];
    let e = integrate(Config::default(), init, &[0.01, 0.01, -1.0, 0.01], &th, &dv, None, 1, false).unwrap_err();
    assert!(e.to_string().contains("`dt`") && e.to_string().contains("index 2"), "{e}");
    let mut bad = th;
    bad[7] = f64::NAN;
    let e = integrate(Config::default(), init, &[0.01], &bad, &dv, None, 1, false).unwrap_err();
    assert!(e.to_string().contains("`theta_b`") && e.to_string().contains("index 2"), "{e}");
    let e = integrate(Config::default(), init, &[0.01], &th[..11], &dv, None, 1, false).unwrap_err();
    assert!(e.to_string().contains("`theta_b`"), "{e}");
    let e = Navigator::new(Config::default(), NavState { lat: 1.6, ..init }).unwrap_err();
    assert!(e.to_string().contains("`lat`"), "{e}");
    let e = Navigator::new(Config::default(), NavState { q_nb: Quat::new(2.0, 0.0, 0.0, 0.0), ..init }).unwrap_err();
    assert!(e.to_string().contains("`q_nb`"), "{e}");
    let e = Navigator::new(Config { coning: Coning::ThreeSample, ..Config::default() }, init).unwrap_err();
    assert!(e.to_string().contains("`subsamples`"), "{e}");
    let mut nav = Navigator::new(Config::default(), init).unwrap();
    assert!(nav.step(0.0, &[0.0; 3], &[0.0; 3]).is_err());
    assert!(nav.step(f64::NAN, &[0.0; 3], &[0.0; 3]).is_err());
    assert!(nav.step(0.01, &[0.0; 6], &[0.0; 6]).is_err());
    assert_eq!(nav.steps(), 0);
}
