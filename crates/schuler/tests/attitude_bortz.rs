//! The Bortz rate against an independent computation: numerical differentiation of the exact
//! rotation composition `ρ(t + h) = log(exp(ρ) ⊗ exp(ω h))` (body-frame rate), central
//! difference with one Richardson step; agreement 1e-8 relative for |ρ| up to 3 rad.

use std::f64::consts::PI;

use nalgebra::Vector3;
use proptest::prelude::*;
use schuler::attitude::*;

fn compose(rho: &Vector3<f64>, omega: &Vector3<f64>, h: f64) -> Vector3<f64> {
    rotvec_from_quat(quat_from_rotvec(rho) * quat_from_rotvec(&(omega * h)))
}

fn numeric_rate(rho: &Vector3<f64>, omega: &Vector3<f64>) -> Vector3<f64> {
    let d = |h: f64| (compose(rho, omega, h) - compose(rho, omega, -h)) / (2.0 * h);
    let h = 1e-3;
    (4.0 * d(h / 2.0) - d(h)) / 3.0
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn bortz_rate_is_derivative_of_composition(
        axis in prop::array::uniform3(-1.0f64..1.0).prop_filter("axis", |a| Vector3::from(*a).norm() > 0.1),
        x in prop_oneof![0.0..3.0, 0.0..0.2, 0.0..1e-4],
        w in prop::array::uniform3(-2.0f64..2.0).prop_filter("rate", |a| Vector3::from(*a).norm() > 0.05),
    ) {
        let rho = Vector3::from(axis).normalize() * x;
        let omega = Vector3::from(w);
        let exact = numeric_rate(&rho, &omega);
        let got = bortz_rate(&rho, &omega).unwrap();
        prop_assert!((got - exact).norm() < 1e-8 * exact.norm(), "|ρ| = {x}: {got:?} vs {exact:?}");
        let f = bortz_noncommutative(&rho, &omega).unwrap();
        prop_assert!((got - omega - f).amax() < 1e-15 * got.amax());
        // f_Bortz is orthogonal to... nothing in general, but it vanishes for ω ∥ ρ
        let par = bortz_noncommutative(&rho, &(rho * 0.7)).unwrap();
        prop_assert!(par.amax() < 1e-15);
    }
}

/// Integrating the Bortz equation (RK4) under coning motion reproduces the attitude obtained
/// by composing exact quaternion increments: the rotation vector carries the noncommutativity.
#[test]
fn integrated_bortz_equals_quaternion_composition_under_coning() {
    let (amp, freq) = (0.2, 2.0 * PI * 5.0); // rad, rad/s
    let omega = |t: f64| {
        Vector3::new(
            -amp * freq * (freq * t).sin(),
            amp * freq * (freq * t).cos(),
            0.0,
        ) * 0.5
    };
    let (dt, steps) = (1e-4, 2000); // 0.2 s: one coning period; |ρ| stays < 0.2 rad
    let mut rho = Vector3::zeros();
    let mut q = Quat::IDENTITY;
    for k in 0..steps {
        let t = k as f64 * dt;
        let f = |t: f64, r: &Vector3<f64>| bortz_rate(r, &omega(t)).unwrap();
        let k1 = f(t, &rho);
        let k2 = f(t + dt / 2.0, &(rho + k1 * dt / 2.0));
        let k3 = f(t + dt / 2.0, &(rho + k2 * dt / 2.0));
        let k4 = f(t + dt, &(rho + k3 * dt));
        rho += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * dt / 6.0;
        // reference: 16 sub-steps of exact midpoint-rate increments per step (error ~ (dt/16)³)
        for j in 0..16 {
            let h = dt / 16.0;
            q = quat_propagate_rotvec(q, &(omega(t + (j as f64 + 0.5) * h) * h));
        }
    }
    let r_q = rotvec_from_quat(q);
    assert!((rho - r_q).amax() < 1e-8, "{rho:?} vs {r_q:?}");
    // the plain integral of ω differs by the coning drift, which is far larger
    let plain: Vector3<f64> = (0..steps * 16)
        .map(|k| omega((k as f64 + 0.5) * dt / 16.0) * dt / 16.0)
        .sum();
    assert!((plain - r_q).amax() > 1e-3);
}
