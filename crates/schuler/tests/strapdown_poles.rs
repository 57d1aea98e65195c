//! Wander-azimuth (and ECEF) navigation over both poles (issue 3 §4): truth formulated in ECEF
//! (`trajectory::ecef`, unwrapped latitude μ(t) through ±π/2), exact ideal increments by
//! quadrature, navigator errors compared in ECEF (NED is undefined on the polar axis).
//! Bounds: horizontal ≤ 1 cm, attitude ≤ 2e-9 rad with a perfect altimeter; NED is refused.

use nalgebra::{Matrix3, Vector3};
use schuler::attitude::{quat_from_dcm, quat_multiply, rotvec_from_quat, skew, Quat};
use schuler::earth::geodetic::Geodetic;
use schuler::earth::local_frames::dcm_ecef_to_ned;
use schuler::earth::Ellipsoid;
use schuler::strapdown::{Config, MechFrame, Navigator, VerticalChannel};
use schuler::trajectory::ecef::{EcefGenerator, EcefTrajectory};
use schuler::trajectory::quadrature::GaussLegendre;

const HOUR: f64 = 3600.0;

/// 20 km circles through the pole every 300 s (peak speed 209 m/s), the meridian plane turning
/// once per hour, so each of the 12 crossings per hour follows a different meridian; roll
/// ±0.05 rad at 0.2 Hz, pitch ±0.0125 rad at 0.13 Hz. (With ±0.2 rad roll the two-sample
/// velocity algorithm's own O(T²) error reaches 3 cm in 20 min at 100 Hz in every frame,
/// 3.7e-5 m with `Coning::Exact`: see docs/error_budget.md. That is not a pole effect.)
fn circling(north: bool) -> EcefTrajectory {
    EcefTrajectory::polar_circling(north, 20_000.0, 600.0, 2.0 * std::f64::consts::PI / HOUR, 1500.0, 0.05).unwrap()
}

#[derive(Default, Debug)]
struct Errors {
    horizontal: f64,
    attitude: f64,
    /// Closest approach of the truth to the polar axis, m.
    min_axis_distance: f64,
}

/// Navigator position and attitude in ECEF: r_e from (φ, λ, h), q_eb = q_en ⊗ q_nb (both
/// consistent on the polar axis, where λ is whatever the navigator reports).
fn nav_ecef(nav: &Navigator) -> (Vector3<f64>, Quat) {
    let s = nav.state().unwrap();
    let r = Ellipsoid::WGS84.lla_to_ecef(Geodetic { lat: s.lat, lon: s.lon, alt: s.alt }).unwrap();
    let q_en = quat_from_dcm(&dcm_ecef_to_ned(s.lat, s.lon).unwrap().transpose());
    (Vector3::from(r), quat_multiply(q_en, s.q_nb))
}

/// Flies `seconds` of `traj` at `rate` Hz through one navigator per frame (perfect altimeter).
fn fly(traj: &EcefTrajectory, frames: &[MechFrame], seconds: f64, rate: f64) -> Vec<Errors> {
    let dt = 1.0 / rate;
    let mut gen = EcefGenerator::new(traj, dt, 1).unwrap();
    let init = gen.truth().unwrap().nav_state(traj.gravity()).unwrap();
    let mut navs: Vec<Navigator> = frames
        .iter()
        .map(|&frame| Navigator::new(Config { frame, vertical: VerticalChannel::Altimeter { tau: 100.0 }, ..Config::default() }, init).unwrap())
        .collect();
    let mut errs: Vec<Errors> = frames.iter().map(|_| Errors { min_axis_distance: f64::INFINITY, ..Errors::default() }).collect();
    let (mut th, mut dv) = ([0.0; 3], [0.0; 3]);
    for k in 0..(seconds * rate).round() as usize {
        gen.advance(&mut th, &mut dv).unwrap();
        let truth = gen.truth().unwrap();
        for nav in navs.iter_mut() {
            nav.step_with_altimeter(dt, &th, &dv, Some(truth.alt)).unwrap();
        }
        let r_t = Vector3::from(truth.r_e);
        let axis = r_t.x.hypot(r_t.y);
        for e in errs.iter_mut() {
            e.min_axis_distance = e.min_axis_distance.min(axis);
        }
        // every 10th sample, and every sample within 500 m of the axis
        if k % 10 != 0 && axis > 500.0 {
            continue;
        }
        let up = -traj.kinematics(truth.t).c_em.column(2).into_owned();
        let q_t = Quat::from_array(truth.q_eb);
        for (nav, e) in navs.iter().zip(errs.iter_mut()) {
            let (r, q) = nav_ecef(nav);
            let d = r - r_t;
            e.horizontal = e.horizontal.max((d - d.dot(&up) * up).norm());
            e.attitude = e.attitude.max(rotvec_from_quat(quat_multiply(q_t.conjugate(), q)).norm());
        }
    }
    errs
}

fn check(name: &str, frames: &[MechFrame], errs: &[Errors]) {
    for (f, e) in frames.iter().zip(errs) {
        println!("{name} {f:?}: horizontal {:.3e} m, attitude {:.3e} rad, closest to the axis {:.3e} m", e.horizontal, e.attitude, e.min_axis_distance);
        assert!(e.min_axis_distance < 5.0, "{name}: the track must cross the pole (closest {} m)", e.min_axis_distance);
        assert!(e.horizontal <= 1e-2, "{name} {f:?}: horizontal {} m", e.horizontal);
        assert!(e.attitude <= 2e-9, "{name} {f:?}: attitude {} rad", e.attitude);
    }
}

/// The closed forms are mutually consistent: v_e and a_e are the time derivatives of r_e and
/// v_e, ċ_eb = c_eb [w_eb_b×] (central differences), at times on both sides of and on the pole;
/// off the pole the meridian frame is the core's NED and r_e the core's lla_to_ecef.
#[test]
fn ecef_kinematics_are_derivatives_of_each_other() {
    for north in [true, false] {
        let traj = circling(north);
        for t in [0.0, 37.0, 149.3, 150.0, 150.1, 222.0, 450.0] {
            // h = 10 ms for r and v (truncation h²|r'''|/6 < 1e-6), 0.1 ms for the rotation
            // (the 0.2 Hz roll has |ω''| ≈ 0.4 rad/s³: truncation < 1e-9, rounding ~1e-12)
            let h = 1e-2;
            let k = traj.kinematics(t);
            let (kp, km) = (traj.kinematics(t + h), traj.kinematics(t - h));
            let v_fd = (kp.r_e - km.r_e) / (2.0 * h);
            let a_fd = (kp.v_e - km.v_e) / (2.0 * h);
            let hc = 1e-4;
            let cdot = (traj.kinematics(t + hc).c_eb - traj.kinematics(t - hc).c_eb) / (2.0 * hc);
            assert!((v_fd - k.v_e).norm() < 2e-6, "t {t}: v {} vs {}", v_fd, k.v_e);
            assert!((a_fd - k.a_e).norm() < 1e-6, "t {t}: a {} vs {}", a_fd, k.a_e);
            let w_fd = k.c_eb.transpose() * cdot;
            let w_err = (w_fd - skew(&k.w_eb_b)).norm();
            assert!(w_err < 1e-8, "t {t}: w_eb_b {w_err}");
            let mu = traj.mu.eval(t).0;
            if (mu.abs() - std::f64::consts::FRAC_PI_2).abs() > 1e-6 && mu.abs() < std::f64::consts::FRAC_PI_2 {
                let lon = traj.lon.eval(t).0;
                let c_en: Matrix3<f64> = dcm_ecef_to_ned(mu, lon).unwrap().transpose();
                assert!((c_en - k.c_em).norm() < 1e-15);
                let r = Ellipsoid::WGS84.lla_to_ecef(Geodetic { lat: mu, lon, alt: traj.alt.eval(t).0 }).unwrap();
                assert!((Vector3::from(r) - k.r_e).norm() < 1e-8);
            }
        }
    }
}

/// At rest (all channels constant) the sensors read `f_ib_b = −c_be g_e` and `w_ib_b = c_be w_ie_e`,
/// with g_e from the core's gravity_e and c_be = (c_en c_nb)ᵀ from the core's NED frame.
#[test]
fn at_rest_reads_gravity_and_earth_rate() {
    use schuler::trajectory::ecef::Channel;
    let c = Channel::constant;
    let traj = EcefTrajectory::new(c(0.7), c(-1.1), c(300.0), c(0.1), c(-0.2), c(2.0)).unwrap();
    let tr = traj.truth(5.0).unwrap();
    let c_eb = dcm_ecef_to_ned(0.7, -1.1).unwrap().transpose()
        * schuler::attitude::dcm_from_euler(&schuler::attitude::Euler { roll: 0.1, pitch: -0.2, yaw: 2.0 });
    let r = Ellipsoid::WGS84.lla_to_ecef(Geodetic { lat: 0.7, lon: -1.1, alt: 300.0 }).unwrap();
    let g = Vector3::from(schuler::earth::normal_gravity::NormalGravity::wgs84().gravity_e(&r).unwrap());
    let f = -(c_eb.transpose() * g);
    let w = c_eb.transpose() * Vector3::new(0.0, 0.0, Ellipsoid::WGS84.omega);
    assert!((Vector3::from(tr.f_ib_b) - f).norm() < 1e-13);
    assert!((Vector3::from(tr.w_ib_b) - w).norm() < 1e-19);
}

/// Increments converge: default steps/nodes against a third of the step with 12 nodes.
#[test]
fn increments_converge_under_refinement() {
    let traj = circling(true);
    let rules: Vec<GaussLegendre> = (1..=12).map(GaussLegendre::new).collect();
    let fine = [GaussLegendre::new(12)];
    for a in [0.0, 149.995, 300.0] {
        let (th, dv) = traj.increments(&rules, a, a + 0.01).unwrap();
        let (mut th2, mut dv2) = (Vector3::zeros(), Vector3::zeros());
        for j in 0..3 {
            let s = a + 0.01 * j as f64 / 3.0;
            let (x, y) = traj.increments(&fine, s, s + 0.01 / 3.0).unwrap();
            th2 += x;
            dv2 += y;
        }
        assert!((th - th2).norm() <= 1e-12 * th.norm(), "{} vs {}", th, th2);
        assert!((dv - dv2).norm() <= 1e-12 * dv.norm(), "{} vs {}", dv, dv2);
    }
}

/// One north-pole crossing (3 min at 100 Hz, short enough for debug builds).
#[test]
fn wander_ecef_eci_cross_the_north_pole() {
    let frames = [MechFrame::Wander, MechFrame::Ecef, MechFrame::Eci];
    check("north pole, 180 s", &frames, &fly(&circling(true), &frames, 180.0, 100.0));
}

#[test]
#[cfg_attr(debug_assertions, ignore = "1 h at 100 Hz: run with --release (as CI does)")]
fn wander_ecef_eci_one_hour_over_each_pole_100hz() {
    let frames = [MechFrame::Wander, MechFrame::Ecef, MechFrame::Eci];
    check("north pole, 1 h", &frames, &fly(&circling(true), &frames, HOUR, 100.0));
    check("south pole, 1 h", &frames, &fly(&circling(false), &frames, HOUR, 100.0));
}

/// NED cannot pass over the pole: the navigator refuses the step with an error that names the
/// pole and points to the wander frame (and never returns a silently wrong solution).
#[test]
fn ned_is_refused_over_the_pole() {
    for north in [true, false] {
        let traj = circling(north);
        let dt = 0.01;
        let mut gen = EcefGenerator::new(&traj, dt, 1).unwrap();
        let init = gen.truth().unwrap().nav_state(traj.gravity()).unwrap();
        let mut nav = Navigator::new(Config::default(), init).unwrap();
        let (mut th, mut dv) = ([0.0; 3], [0.0; 3]);
        let mut failed = None;
        for k in 0..20_000 {
            gen.advance(&mut th, &mut dv).unwrap();
            if let Err(e) = nav.step(dt, &th, &dv) {
                failed = Some((k, e.to_string()));
                break;
            }
        }
        let (k, msg) = failed.expect("NED must refuse the pole crossing");
        println!("NED refused at step {k}: {msg}");
        // the crossing is at t = 150 s; the refusal comes at most a few steps before it
        assert!((14_900..=15_001).contains(&k), "refused at step {k}");
        assert!(msg.contains("wander"), "{msg}");
    }
}
