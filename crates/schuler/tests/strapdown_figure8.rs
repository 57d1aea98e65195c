//! The shipped figure-8 scenario (`python/schuler/scenarios/figure8.toml`: 100 m/s at 1 km,
//! 6°/s turns rolled in over 5 s, 45° N) flown for 1 h at 100 Hz with ideal increments from the
//! generator (quadrature of the analytic rates), NED, two-sample coning with the previous
//! interval (1 sub-sample), vertical channel held by a perfect altimeter. Issue 3 §4 bounds:
//! horizontal ≤ 1 cm, attitude ≤ 2e-9 rad against the earth frame (`q_eb`). Before the
//! second-order rotation term of the sculling stage (`(1/6)Δθ×(Δθ×Δv)`, see
//! `strapdown::coning`) the horizontal error here was 1.48 cm.

use nalgebra::Vector3;
use schuler::attitude::{quat_from_dcm, quat_multiply, rotvec_from_quat, Quat};
use schuler::earth::geodetic::Geodetic;
use schuler::earth::local_frames::dcm_ecef_to_ned;
use schuler::earth::Ellipsoid;
use schuler::strapdown::{Coning, Config, GravityEval, MechFrame, NavState, Navigator, VerticalChannel};
use schuler::trajectory::generate::{generate, GenOptions, Generator, ImuRecord};
use schuler::trajectory::motion::Trajectory;
use schuler::trajectory::scenarios;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// The scenario parameters, read from the shipped TOML (flat `key = number` lines) so the test
/// follows the file: (lat, lon, alt, speed, heading, turn rate, transition, laps).
fn scenario() -> Trajectory {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../python/schuler/scenarios/figure8.toml")).unwrap();
    let get = |key: &str| -> f64 {
        let line = text.lines().find(|l| l.split('=').next().map(str::trim) == Some(key)).unwrap_or_else(|| panic!("{key} missing"));
        line.split('=').nth(1).unwrap().trim().parse().unwrap()
    };
    assert_eq!((get("rate_hz"), get("duration")), (100.0, 3600.0));
    scenarios::figure8(
        get("lat_deg") * DEG,
        get("lon_deg") * DEG,
        get("alt"),
        get("speed"),
        get("heading_deg") * DEG,
        get("turn_rate_dps") * DEG,
        get("transition"),
        get("laps") as usize,
    )
    .unwrap()
}

#[derive(Debug, Default)]
struct Errors {
    horizontal: f64,
    attitude: f64,
}

/// Error of the navigator state `s` against the truth (lat, lon, alt, q_nb): horizontal from the
/// ECEF difference at the true height projected on the true level plane; attitude as the angle
/// of `q_eb_true* ⊗ q_eb_nav`.
fn error(s: &NavState, lat: f64, lon: f64, alt: f64, q_nb: Quat, e: &mut Errors) {
    let ell = Ellipsoid::WGS84;
    let p = |lat, lon| Vector3::from(ell.lla_to_ecef(Geodetic { lat, lon, alt }).unwrap());
    let c_ne = dcm_ecef_to_ned(lat, lon).unwrap();
    let d = c_ne * (p(s.lat, s.lon) - p(lat, lon));
    e.horizontal = e.horizontal.max(d.x.hypot(d.y));
    let q_eb_s = quat_multiply(quat_from_dcm(&dcm_ecef_to_ned(s.lat, s.lon).unwrap().transpose()), s.q_nb);
    let q_eb_t = quat_multiply(quat_from_dcm(&c_ne.transpose()), q_nb);
    e.attitude = e.attitude.max(rotvec_from_quat(quat_multiply(q_eb_t.conjugate(), q_eb_s)).norm());
}

fn altimeter_cfg() -> Config {
    Config { vertical: VerticalChannel::Altimeter { tau: 100.0 }, ..Config::default() }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "1 h at 100 Hz: run with --release (as CI does)")]
fn figure8_scenario_one_hour_100hz_two_sample_one_subsample() {
    let traj = scenario();
    let dt = 0.01;
    let mut gen = Generator::new(&traj, dt, 1, GenOptions::default()).unwrap();
    let t0 = gen.truth().unwrap();
    let init = NavState { lat: t0.lat, lon: t0.lon, alt: t0.alt, v_n: t0.v_n, q_nb: Quat::from_array(t0.q_nb) };
    let cfg = Config { coning: Coning::TwoSample, subsamples: 1, ..altimeter_cfg() };
    let mut nav = Navigator::new(cfg, init).unwrap();
    let (mut th, mut dv) = ([0.0; 3], [0.0; 3]);
    let mut e = Errors::default();
    for k in 1..=360_000 {
        gen.advance(&mut th, &mut dv).unwrap();
        let t = gen.truth().unwrap();
        nav.step_with_altimeter(dt, &th, &dv, Some(t.alt)).unwrap();
        if k % 50 == 0 {
            error(&nav.state().unwrap(), t.lat, t.lon, t.alt, Quat::from_array(t.q_nb), &mut e);
        }
    }
    println!("figure8.toml NED two-sample m=1: {e:?}");
    assert!(e.horizontal <= 1e-2, "horizontal {} m", e.horizontal);
    assert!(e.attitude <= 2e-9, "attitude {} rad", e.attitude);
}

/// Runs a record through `cfg` with `sub` sub-samples per interval (1: the interval totals).
fn fly_record(rec: &ImuRecord, cfg: Config, sub: usize) -> Errors {
    let q = |i: usize| Quat::from_array([rec.q_nb[4 * i], rec.q_nb[4 * i + 1], rec.q_nb[4 * i + 2], rec.q_nb[4 * i + 3]]);
    let init = NavState { lat: rec.lat[0], lon: rec.lon[0], alt: rec.alt[0], v_n: [rec.v_n[0], rec.v_n[1], rec.v_n[2]], q_nb: q(0) };
    let mut nav = Navigator::new(Config { subsamples: sub, ..cfg }, init).unwrap();
    let k = rec.subsamples;
    let mut e = Errors::default();
    for i in 0..rec.len() {
        let (th, dv) = if sub == 1 {
            (&rec.theta_b[3 * i..3 * i + 3], &rec.dv_b[3 * i..3 * i + 3])
        } else {
            (&rec.theta_sub[3 * k * i..3 * k * (i + 1)], &rec.dv_sub[3 * k * i..3 * k * (i + 1)])
        };
        nav.step_with_altimeter(rec.dt, th, dv, Some(rec.alt[i + 1])).unwrap();
        if (i + 1) % 50 == 0 {
            error(&nav.state().unwrap(), rec.lat[i + 1], rec.lon[i + 1], rec.alt[i + 1], q(i + 1), &mut e);
        }
    }
    e
}

/// The error budget of docs/strapdown.md: the same record through variants of the algorithm
/// (`cargo test --release --test strapdown_figure8 -- --ignored --nocapture`; RATE=200 for the
/// rate scaling). It checks the budget's conclusions: the gravity model and the NED-only terms
/// (NED vs wander vs ECEF) matter below 1 mm, two sub-samples and the exact velocity integral
/// each beat the default, and every variant is inside issue 3's 1 cm / 2e-9 rad.
#[test]
#[ignore = "8 variants of a 1 h, 100 Hz run (about a minute in release): the error-budget study behind docs/strapdown.md; its first row runs in CI as the test above"]
fn figure8_scenario_error_budget() {
    let rate: f64 = std::env::var("RATE").map(|s| s.parse().unwrap()).unwrap_or(100.0);
    let rec = generate(&scenario(), 1.0 / rate, (3600.0 * rate).round() as usize, 2).unwrap();
    let base = altimeter_cfg();
    let cases = [
        ("NED two_sample m=1", base, 1),
        ("NED two_sample m=1, exact gravity", Config { gravity: GravityEval::Exact, ..base }, 1),
        ("NED two_sample m=2", base, 2),
        ("NED exact (Bortz RK4) m=1", Config { coning: Coning::Exact, ..base }, 1),
        ("NED exact (Bortz RK4) m=2", Config { coning: Coning::Exact, ..base }, 2),
        ("wander two_sample m=1", Config { frame: MechFrame::Wander, ..base }, 1),
        ("ECEF two_sample m=1", Config { frame: MechFrame::Ecef, ..base }, 1),
        ("ECEF exact m=2", Config { frame: MechFrame::Ecef, coning: Coning::Exact, ..base }, 2),
    ];
    let mut errors = Vec::new();
    for (name, cfg, sub) in cases {
        let e = fly_record(&rec, cfg, sub);
        println!("{name:36} horizontal {:.3e} m  attitude {:.3e} rad", e.horizontal, e.attitude);
        assert!(e.horizontal <= 1e-2 && e.attitude <= 2e-9, "{name}: {} m, {} rad", e.horizontal, e.attitude);
        errors.push(e.horizontal);
    }
    let base = errors[0];
    assert!((errors[1] - base).abs() < 1e-3, "gravity model: {} vs {base}", errors[1]);
    assert!((errors[5] - base).abs() < 1e-3 && (errors[6] - base).abs() < 1e-3, "frames: {errors:?}");
    assert!(errors[2] < base && errors[4] < base, "two sub-samples / exact: {errors:?}");
}
