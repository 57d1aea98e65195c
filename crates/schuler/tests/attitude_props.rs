//! Property tests of the attitude algebra: round trips between every pair of representations,
//! orthonormality, group laws, and batch == loop of singles. Oracles are the defining identities
//! (`c · v = q ⊗ v ⊗ q*`, `Rz Ry Rx`, `q ⊗ q* = 1`), not stored outputs. Tolerances: 1e-12 on
//! dimensionless DCM / quaternion elements and on angles in rad.

#![allow(clippy::needless_range_loop)] // index loops compare batch row i with single item i

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use schuler::attitude::batch::*;
use schuler::attitude::*;

const TOL: f64 = 1e-12;

fn quat() -> impl Strategy<Value = Quat> {
    // uniform-ish on S³ by normalizing a box sample; both signs of q0 occur
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("norm bounded away from 0", |a| {
            a.iter().map(|x| x * x).sum::<f64>() > 0.01
        })
        .prop_map(|a| Quat::from_array(a).normalize().unwrap())
}

fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-r..r).prop_map(Vector3::from)
}

/// Rotation vectors with angle in [0, π − 1e-6] (the canonical range of the logarithm).
fn rotvec() -> impl Strategy<Value = Vector3<f64>> {
    (
        vec3(1.0).prop_filter("axis", |v| v.norm() > 1e-3),
        0.0..(PI - 1e-6),
    )
        .prop_map(|(u, a)| u.normalize() * a)
}

fn euler() -> impl Strategy<Value = Euler> {
    (-PI..PI, -(FRAC_PI_2 - 1e-3)..(FRAC_PI_2 - 1e-3), -PI..PI)
        .prop_map(|(roll, pitch, yaw)| Euler { roll, pitch, yaw })
}

fn same_rotation(a: Quat, b: Quat) -> f64 {
    let d = |s: f64| {
        let (x, y) = (a.to_array(), b.to_array());
        (0..4).map(|i| (x[i] - s * y[i]).abs()).fold(0.0, f64::max)
    };
    d(1.0).min(d(-1.0))
}

fn wrap(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

fn is_rotation(c: &Matrix3<f64>) -> bool {
    (c.transpose() * c - Matrix3::identity()).amax() < TOL && (c.determinant() - 1.0).abs() < TOL
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn quat_dcm_round_trip(q in quat()) {
        let c = dcm_from_quat(q);
        prop_assert!(is_rotation(&c));
        let back = quat_from_dcm(&c);
        prop_assert!(back.q0 >= 0.0);
        prop_assert!(same_rotation(back, q) < TOL);
        prop_assert!((dcm_from_quat(back) - c).amax() < TOL);
        // c · v is the defining sandwich product q ⊗ v ⊗ q*
        let v = Vector3::new(0.3, -1.7, 2.2);
        let s = q * Quat::from_scalar_vector(0.0, &v) * q.conjugate();
        prop_assert!((c * v - s.vector()).amax() < TOL);
        prop_assert!((q.rotate(&v) - s.vector()).amax() < TOL);
    }

    #[test]
    fn quat_rotvec_round_trip(rv in rotvec(), q in quat()) {
        let e = quat_from_rotvec(&rv);
        prop_assert!((e.norm() - 1.0).abs() < TOL);
        prop_assert!((rotvec_from_quat(e) - rv).amax() < TOL);
        let l = rotvec_from_quat(q);
        prop_assert!(l.norm() <= PI + 1e-15);
        prop_assert!(same_rotation(quat_from_rotvec(&l), q) < TOL);
    }

    #[test]
    fn dcm_rotvec_round_trip_exp_log(rv in rotvec(), q in quat()) {
        let c = dcm_from_rotvec(&rv);
        prop_assert!(is_rotation(&c));
        prop_assert!((c - dcm_from_quat(quat_from_rotvec(&rv))).amax() < TOL);
        prop_assert!((rotvec_from_dcm(&c) - rv).amax() < TOL);
        // exp(log R) = R for any rotation, including those with q0 < 0 upstream
        let r = dcm_from_quat(q);
        prop_assert!((dcm_from_rotvec(&rotvec_from_dcm(&r)) - r).amax() < TOL);
    }

    #[test]
    fn euler_dcm_quat_round_trips(e in euler()) {
        let c = dcm_from_euler(&e);
        prop_assert!(is_rotation(&c));
        let (rx, ry, rz) = (
            Matrix3::new(1.0, 0.0, 0.0, 0.0, e.roll.cos(), -e.roll.sin(), 0.0, e.roll.sin(), e.roll.cos()),
            Matrix3::new(e.pitch.cos(), 0.0, e.pitch.sin(), 0.0, 1.0, 0.0, -e.pitch.sin(), 0.0, e.pitch.cos()),
            Matrix3::new(e.yaw.cos(), -e.yaw.sin(), 0.0, e.yaw.sin(), e.yaw.cos(), 0.0, 0.0, 0.0, 1.0),
        );
        prop_assert!((c - rz * ry * rx).amax() < TOL);
        for back in [euler_from_dcm(&c), euler_from_quat(quat_from_euler(&e))] {
            prop_assert!(wrap(back.roll - e.roll).abs() < 1e-9, "{back:?} vs {e:?}"); // cond. ~1/cos θ ≤ 1e3
            prop_assert!((back.pitch - e.pitch).abs() < TOL);
            prop_assert!(wrap(back.yaw - e.yaw).abs() < 1e-9);
            prop_assert!((dcm_from_euler(&back) - c).amax() < TOL);
        }
        prop_assert!((dcm_from_quat(quat_from_euler(&e)) - c).amax() < TOL);
    }

    /// Every rotation (gimbal lock included) decomposes into angles that reproduce it.
    #[test]
    fn euler_from_any_dcm_reproduces_it(q in quat(), lock in prop::sample::select(vec![None, Some(FRAC_PI_2), Some(-FRAC_PI_2)]), a in -PI..PI, b in -PI..PI) {
        let c = match lock {
            None => dcm_from_quat(q),
            Some(p) => dcm_from_euler(&Euler { roll: a, pitch: p, yaw: b }),
        };
        let e = euler_from_dcm(&c);
        prop_assert!(e.pitch.abs() <= FRAC_PI_2 && e.roll.abs() <= PI && e.yaw.abs() <= PI);
        prop_assert!((dcm_from_euler(&e) - c).amax() < TOL, "{e:?}");
    }

    #[test]
    fn group_laws(p in quat(), q in quat()) {
        prop_assert!(same_rotation(q * q.conjugate(), Quat::IDENTITY) < TOL);
        prop_assert!(same_rotation(q.conjugate() * q, Quat::IDENTITY) < TOL);
        // q_ab = q_an ⊗ q_nb ⇔ c_ab = c_an · c_nb
        prop_assert!((dcm_from_quat(p * q) - dcm_from_quat(p) * dcm_from_quat(q)).amax() < TOL);
        prop_assert!((dcm_from_quat(q.conjugate()) - dcm_from_quat(q).transpose()).amax() < TOL);
        prop_assert!(((p * q).norm() - 1.0).abs() < TOL);
    }

    #[test]
    fn propagate_body_composes_on_the_right(q in quat(), theta in vec3(0.5)) {
        // q_k = q_{k−1} ⊗ exp(θ): c_k = c_{k−1} · exp([θ×])
        let qk = quat_propagate_rotvec(q, &theta);
        prop_assert!((dcm_from_quat(qk) - dcm_from_quat(q) * dcm_from_rotvec(&theta)).amax() < TOL);
        prop_assert!(same_rotation(qk, quat_propagate_body(q, quat_from_rotvec(&theta))) < TOL);
    }

    #[test]
    fn batch_equals_loop_of_singles(qs in prop::collection::vec(quat(), 0..6), rvs in prop::collection::vec(rotvec(), 6), es in prop::collection::vec(euler(), 6)) {
        let n = qs.len();
        let qf: Vec<f64> = qs.iter().flat_map(|q| q.to_array()).collect();
        let rvf: Vec<f64> = rvs[..n].iter().flat_map(|v| [v.x, v.y, v.z]).collect();
        let (roll, pitch, yaw): (Vec<f64>, Vec<f64>, Vec<f64>) =
            (es[..n].iter().map(|e| e.roll).collect(), es[..n].iter().map(|e| e.pitch).collect(), es[..n].iter().map(|e| e.yaw).collect());
        let mut c = vec![0.0; 9 * n];
        let mut q4 = vec![0.0; 4 * n];
        let mut v3 = vec![0.0; 3 * n];
        let (mut r1, mut p1, mut y1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let dcm_row = |i: usize, c: &[f64]| Matrix3::from_row_slice(&c[9 * i..9 * i + 9]);
        let quat_row = |i: usize, q: &[f64]| Quat::from_array([q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]]);
        let vec_row = |i: usize, v: &[f64]| Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]);

        // the batch renormalizes each input quaternion (within 1e-6 of unit) before use
        let raw = qs.clone();
        let qs: Vec<Quat> = qs.iter().map(|q| q.unit_checked("q").unwrap()).collect();
        dcm_from_quat_batch(&qf, &mut c).unwrap();
        for i in 0..n { prop_assert_eq!(dcm_row(i, &c), dcm_from_quat(qs[i])); }
        quat_from_dcm_batch(&c, &mut q4).unwrap();
        for i in 0..n { prop_assert_eq!(quat_row(i, &q4), quat_from_dcm(&dcm_row(i, &c))); }
        rotvec_from_dcm_batch(&c, &mut v3).unwrap();
        for i in 0..n { prop_assert_eq!(vec_row(i, &v3), rotvec_from_dcm(&dcm_row(i, &c))); }
        euler_from_dcm_batch(&c, &mut r1, &mut p1, &mut y1).unwrap();
        for i in 0..n { prop_assert_eq!(Euler { roll: r1[i], pitch: p1[i], yaw: y1[i] }, euler_from_dcm(&dcm_row(i, &c))); }
        euler_from_quat_batch(&qf, &mut r1, &mut p1, &mut y1).unwrap();
        for i in 0..n { prop_assert_eq!(Euler { roll: r1[i], pitch: p1[i], yaw: y1[i] }, euler_from_quat(qs[i])); }
        rotvec_from_quat_batch(&qf, &mut v3).unwrap();
        for i in 0..n { prop_assert_eq!(vec_row(i, &v3), rotvec_from_quat(qs[i])); }
        quat_from_rotvec_batch(&rvf, &mut q4).unwrap();
        for i in 0..n { prop_assert_eq!(quat_row(i, &q4), quat_from_rotvec(&rvs[i])); }
        dcm_from_rotvec_batch(&rvf, &mut c).unwrap();
        for i in 0..n { prop_assert_eq!(dcm_row(i, &c), dcm_from_rotvec(&rvs[i])); }
        dcm_from_euler_batch(&roll, &pitch, &yaw, &mut c).unwrap();
        for i in 0..n { prop_assert_eq!(dcm_row(i, &c), dcm_from_euler(&es[i])); }
        quat_from_euler_batch(&roll, &pitch, &yaw, &mut q4).unwrap();
        for i in 0..n { prop_assert_eq!(quat_row(i, &q4), quat_from_euler(&es[i])); }
        // product and conjugate are plain algebra on the raw input (no renormalization)
        let pf: Vec<f64> = raw.iter().rev().flat_map(|q| q.to_array()).collect();
        quat_multiply_batch(&pf, &qf, &mut q4).unwrap();
        for i in 0..n { prop_assert_eq!(quat_row(i, &q4), raw[n - 1 - i] * raw[i]); }
        quat_conjugate_batch(&qf, &mut q4).unwrap();
        for i in 0..n { prop_assert_eq!(quat_row(i, &q4), raw[i].conjugate()); }
        let scaled: Vec<f64> = qf.iter().map(|x| 3.0 * x).collect();
        quat_normalize_batch(&scaled, &mut q4).unwrap();
        for i in 0..n { prop_assert!(same_rotation(quat_row(i, &q4), qs[i]) < 1e-15); }
        quat_rotate_batch(&qf, &rvf, &mut v3).unwrap();
        for i in 0..n { prop_assert_eq!(vec_row(i, &v3), qs[i].rotate(&rvs[i])); }
        let w: Vec<f64> = rvf.iter().map(|x| 0.5 - x).collect();
        bortz_rate_batch(&rvf, &w, &mut v3).unwrap();
        for i in 0..n { prop_assert_eq!(vec_row(i, &v3), bortz_rate(&rvs[i], &vec_row(i, &w)).unwrap()); }
    }
}

/// Hard cases of the design notes, one by one.
#[test]
fn hard_angles_both_sides_of_thresholds() {
    let u = Vector3::new(2.0, -1.0, 2.0) / 3.0;
    let angles = [
        0.0,
        1e-9,
        1e-5,
        SMALL_ANGLE_SERIES_BELOW * (1.0 - 1e-9),
        SMALL_ANGLE_SERIES_BELOW * (1.0 + 1e-9),
        BORTZ_SERIES_BELOW,
        PI - 1e-9,
        PI,
    ];
    for a in angles {
        let rv = u * a;
        let q = quat_from_rotvec(&rv);
        // closed forms: q = [cos(a/2), u sin(a/2)]
        assert!((q.q0 - (0.5 * a).cos()).abs() < 4.5e-16, "a = {a}"); // 2 ulp of 1
        assert!(
            (q.vector() - u * (0.5 * a).sin()).amax() < 4.5e-16,
            "a = {a}"
        );
        let c = dcm_from_rotvec(&rv);
        assert!((c - dcm_from_quat(q)).amax() < 5e-16, "a = {a}");
        for back in [rotvec_from_quat(q), rotvec_from_dcm(&c)] {
            let err = (back - rv).amax().min(if a == PI {
                (back + rv).amax()
            } else {
                f64::MAX
            });
            assert!(err < 1e-15 * a.max(1.0), "a = {a}: {back:?}");
        }
        // negative-scalar twin: same rotation, same logarithm (angle ≤ π)
        let neg = Quat::new(-q.q0, -q.q1, -q.q2, -q.q3);
        assert!((rotvec_from_quat(neg) - rotvec_from_quat(q)).amax() < 1e-15 || a == PI);
    }
}

#[test]
fn unit_tolerance_boundary_in_batch() {
    let mut out = [0.0; 9];
    let ok = [1.0 + 0.9e-6, 0.0, 0.0, 0.0];
    dcm_from_quat_batch(&ok, &mut out).unwrap();
    assert_eq!(out[0], 1.0); // normalized silently
    let bad = [1.0 + 1.1e-6, 0.0, 0.0, 0.0];
    let e = dcm_from_quat_batch(&bad, &mut out).unwrap_err().to_string();
    assert!(e.contains("`q`") && e.contains("unit quaternion"), "{e}");
    let mut c = Matrix3::<f64>::identity();
    c[(0, 1)] = 1.1e-6;
    let flat: Vec<f64> = (0..9).map(|k| c[(k / 3, k % 3)]).collect();
    let e = quat_from_dcm_batch(&flat, &mut [0.0; 4])
        .unwrap_err()
        .to_string();
    assert!(e.contains("`c`") && e.contains("rotation matrix"), "{e}");
}
