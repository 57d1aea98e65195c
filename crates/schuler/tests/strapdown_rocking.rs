//! Scoresby-style rocking (seed §3.9.1: roll ±80° at 1 Hz, pitch ±15° at 0.8 Hz, at rest, 45° N),
//! reduced form of `benchmarks/bench_rocking.py` (1 h table in docs/error_budget.md).
//!
//! What it pins: under this large two-axis rocking, uncompensated coning leaves an attitude error
//! of order T² (halving T divides it by 4); the closed-form multi-sample algorithms (derived for
//! pure coning, where the third Bortz term `ρ×(ρ×ω)/12` vanishes) leave one of order T⁴ for every
//! sub-sample count M ≥ 2 — halving T divides it by 16, not by 2^(2M) — and `Coning::Exact` (RK4
//! on the Bortz equation) removes it. (When this test was written, before the second-order
//! velocity term (1/6)Δθ×(Δθ×Δv) entered the sculling stage in dffeec9, every algorithm showed T²
//! here; the velocity error then reached the attitude through the navigation-frame rotation.)

use schuler::attitude::{quat_multiply, rotvec_from_quat, Quat};
use schuler::strapdown::{Coning, Config, NavState, Navigator, VerticalChannel};
use schuler::trajectory::generate::{GenOptions, Generator};
use schuler::trajectory::scenarios;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Final attitude error (rad) after `seconds` at `rate` Hz, NED, perfect altimeter.
fn attitude_error(coning: Coning, m: usize, rate: f64, seconds: f64) -> f64 {
    let traj = scenarios::rocking(45.0 * DEG, 0.0, 0.0, 0.0, 80.0 * DEG, 1.0, 15.0 * DEG, 0.8).unwrap();
    let dt = 1.0 / rate;
    let mut gen = Generator::new(&traj, dt, m, GenOptions::default()).unwrap();
    let t0 = gen.truth().unwrap();
    let init = NavState { lat: t0.lat, lon: t0.lon, alt: t0.alt, v_n: t0.v_n, q_nb: Quat::from_array(t0.q_nb) };
    let cfg = Config { coning, subsamples: m, vertical: VerticalChannel::Altimeter { tau: 100.0 }, ..Config::default() };
    let mut nav = Navigator::new(cfg, init).unwrap();
    let (mut th, mut dv) = (vec![0.0; 3 * m], vec![0.0; 3 * m]);
    for _ in 0..(seconds * rate).round() as usize {
        gen.advance(&mut th, &mut dv).unwrap();
        let truth = gen.truth().unwrap();
        nav.step_with_altimeter(dt, &th, &dv, Some(truth.alt)).unwrap();
    }
    let truth = gen.truth().unwrap();
    let s = nav.state().unwrap();
    rotvec_from_quat(quat_multiply(Quat::from_array(truth.q_nb).conjugate(), s.q_nb)).norm()
}

#[test]
fn closed_form_error_is_fourth_order_and_exact_mode_removes_it() {
    let secs = 10.0;
    for (coning, m) in [(Coning::None, 1), (Coning::TwoSample, 2), (Coning::FourSample, 4)] {
        let e100 = attitude_error(coning, m, 100.0, secs);
        let e200 = attitude_error(coning, m, 200.0, secs);
        println!("{coning:?} M={m}: attitude error after {secs} s: 100 Hz {e100:.3e}, 200 Hz {e200:.3e} rad, ratio {:.2}", e100 / e200);
        // T² scaling (ratio 4) without compensation, T⁴ (ratio 16) for the closed forms; ± 20 %
        let want = if m == 1 { 4.0 } else { 16.0 };
        let ratio = e100 / e200;
        assert!((0.8 * want..1.2 * want).contains(&ratio), "{coning:?}/{m}: ratio {ratio}, want {want}");
    }
    let two = attitude_error(Coning::TwoSample, 2, 100.0, secs);
    let exact = attitude_error(Coning::Exact, 4, 100.0, secs);
    println!("Exact M=4, 100 Hz, {secs} s: {exact:.3e} rad (two_sample {two:.3e} after {secs} s)");
    assert!(exact < 1e-10, "exact mode {exact}");
}
