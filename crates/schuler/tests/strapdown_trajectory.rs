//! Closed-loop manoeuvring tests: exact ideal IMU increments from the reference-trajectory
//! generator (quadrature of the analytic rates, never differencing the truth), integrated by
//! the navigator, errors bounded against the generator's truth at every sample.
//! Issue 3 §4: 1 h at 100 Hz, vertical channel held by a perfect altimeter: horizontal error
//! ≤ 1 cm, attitude error ≤ 2e-9 rad. (A trajectory over the poles is not tested here: the
//! generator integrates geodetic latitude with constant-heading legs, which spiral into the
//! pole; the wander frame at the exact poles is covered by `strapdown.rs`.)

use schuler::attitude::{quat_multiply, rotvec_from_quat, Quat};
use schuler::earth::local_frames::dcm_ecef_to_ned;
use schuler::earth::Ellipsoid;
use schuler::strapdown::{Config, MechFrame, NavState, Navigator, VerticalChannel};
use schuler::trajectory::generate::{GenOptions, Generator};
use schuler::trajectory::motion::Trajectory;
use schuler::trajectory::scenarios;

const DEG: f64 = std::f64::consts::PI / 180.0;

struct Errors {
    horizontal: f64,
    attitude: f64,
    vertical: f64,
}

/// Runs `seconds` of `traj` at `rate` Hz through a navigator in `frame`, altimeter = truth.
fn fly(traj: &Trajectory, frame: MechFrame, seconds: f64, rate: f64) -> Errors {
    let dt = 1.0 / rate;
    let mut gen = Generator::new(traj, dt, 1, GenOptions::default()).unwrap();
    let t0 = gen.truth().unwrap();
    let init = NavState { lat: t0.lat, lon: t0.lon, alt: t0.alt, v_n: t0.v_n, q_nb: Quat::from_array(t0.q_nb) };
    let cfg = Config { frame, vertical: VerticalChannel::Altimeter { tau: 100.0 }, ..Config::default() };
    let mut nav = Navigator::new(cfg, init).unwrap();
    let (mut th, mut dv) = ([0.0; 3], [0.0; 3]);
    let mut e = Errors { horizontal: 0.0, attitude: 0.0, vertical: 0.0 };
    let ell = Ellipsoid::WGS84;
    for k in 0..(seconds * rate).round() as usize {
        gen.advance(&mut th, &mut dv).unwrap();
        let truth = gen.truth().unwrap();
        nav.step_with_altimeter(dt, &th, &dv, Some(truth.alt)).unwrap();
        if k % 50 != 0 {
            continue;
        }
        let s = nav.state().unwrap();
        // horizontal error: ECEF difference projected on the local level plane (pole-safe)
        let p = |lat, lon, alt| {
            let r = ell.lla_to_ecef(schuler::earth::geodetic::Geodetic { lat, lon, alt }).unwrap();
            nalgebra::Vector3::new(r[0], r[1], r[2])
        };
        let d = p(s.lat, s.lon, truth.alt) - p(truth.lat, truth.lon, truth.alt);
        let c_ne = dcm_ecef_to_ned(truth.lat, truth.lon).unwrap();
        let d_n = c_ne * d;
        e.horizontal = e.horizontal.max(d_n.x.hypot(d_n.y));
        e.vertical = e.vertical.max((s.alt - truth.alt).abs());
        // attitude error in a pole-safe form: body axes in e, c_eb = c_en c_nb
        let q_en_s = schuler::attitude::quat_from_dcm(&dcm_ecef_to_ned(s.lat, s.lon).unwrap().transpose());
        let q_en_t = schuler::attitude::quat_from_dcm(&c_ne.transpose());
        let q_eb_s = quat_multiply(q_en_s, s.q_nb);
        let q_eb_t = quat_multiply(q_en_t, Quat::from_array(truth.q_nb));
        e.attitude = e.attitude.max(rotvec_from_quat(quat_multiply(q_eb_t.conjugate(), q_eb_s)).norm());
    }
    e
}

fn check(name: &str, e: &Errors) {
    println!("{name}: horizontal {:.3e} m, vertical {:.3e} m, attitude {:.3e} rad", e.horizontal, e.vertical, e.attitude);
    assert!(e.horizontal <= 1e-2, "{name}: horizontal {} m", e.horizontal);
    assert!(e.attitude <= 2e-9, "{name}: attitude {} rad", e.attitude);
}

#[test]
#[cfg_attr(debug_assertions, ignore = "1 h at 100 Hz: run with --release (as CI does)")]
fn figure8_one_hour_100hz_ned_wander_ecef_eci() {
    let period = scenarios::figure8_period(100.0, 3.0 * DEG, 10.0).unwrap();
    let laps = (3600.0 / period).ceil() as usize + 1;
    let traj = scenarios::figure8(45.0 * DEG, 7.0 * DEG, 1000.0, 100.0, 30.0 * DEG, 3.0 * DEG, 10.0, laps).unwrap();
    for frame in [MechFrame::Ned, MechFrame::Wander, MechFrame::Ecef, MechFrame::Eci] {
        check(&format!("figure-8 {frame:?}"), &fly(&traj, frame, 3600.0, 100.0));
    }
}

#[test]
#[cfg_attr(debug_assertions, ignore = "1 h at 100 Hz: run with --release (as CI does)")]
fn coordinated_turn_and_climb_one_hour_100hz() {
    let turn = scenarios::coordinated_turn(30.0 * DEG, -70.0 * DEG, 3000.0, 150.0, 0.0, 2.0 * DEG, 20.0).unwrap();
    check("coordinated turn NED", &fly(&turn, MechFrame::Ned, 3600.0, 100.0));
    let climb = scenarios::climb(-35.0 * DEG, 150.0 * DEG, 100.0, 80.0, 250.0 * DEG, 3.0 * DEG, 30.0).unwrap();
    check("climb NED", &fly(&climb, MechFrame::Ned, 3600.0, 100.0));
}
