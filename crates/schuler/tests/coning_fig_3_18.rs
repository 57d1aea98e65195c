//! Seed Fig. 3.18 example (cone angle θ = 0.1°, coning rate 1 kHz) by exact computation:
//! the body rate is obtained independently from the attitude `C(t) = exp([ρ(t)×])`,
//! `ρ = θ[cos Ωt, sin Ωt, 0]` (Eq. 3.22/3.24), by differentiating C numerically
//! (`[ω×] = Cᵀ Ċ`, fourth-order central differences), and the attitude is integrated over one
//! cycle from those rates by RK4 on `q̇ = ½ q ⊗ ω`. Results: the attitude returns to itself
//! after each cycle, while the integral of the rate (what an uncompensated algorithm takes as
//! the rotation) gains `−2π(1 − cos θ) = −9.57e-6 rad` per cycle along the cone axis — not
//! the printed `≈ −1.9e-5 rad` (`−2πθ sin θ`, from the wrong Eqs. 3.25–3.28).

use nalgebra::{Matrix3, Vector3};
use schuler::attitude::{dcm_from_rotvec, quat_from_rotvec, quat_multiply, rotvec_from_quat, Quat};
use schuler::trajectory::GaussLegendre;

const THETA: f64 = 0.1 * std::f64::consts::PI / 180.0;
const OMEGA: f64 = 2.0 * std::f64::consts::PI * 1000.0;

fn c(t: f64) -> Matrix3<f64> {
    dcm_from_rotvec(&Vector3::new(THETA * (OMEGA * t).cos(), THETA * (OMEGA * t).sin(), 0.0))
}

/// ω_b(t) = vee(Cᵀ Ċ), Ċ by the 5-point central difference (h = 1 µs: truncation
/// h⁴Ω⁵θ/30 ≈ 6e-10 rad/s, rounding ≈ 1e-10 rad/s).
fn rate(t: f64) -> Vector3<f64> {
    let h = 1e-6;
    let cd = (c(t - 2.0 * h) - 8.0 * c(t - h) + 8.0 * c(t + h) - c(t + 2.0 * h)) / (12.0 * h);
    let w = c(t).transpose() * cd;
    Vector3::new(0.5 * (w[(2, 1)] - w[(1, 2)]), 0.5 * (w[(0, 2)] - w[(2, 0)]), 0.5 * (w[(1, 0)] - w[(0, 1)]))
}

#[test]
fn fig_3_18_drift_per_cycle_by_exact_computation() {
    let period = 2.0 * std::f64::consts::PI / OMEGA;
    // the rate against the closed form of docs/trajectory.md (derived independently there)
    for k in 0..7 {
        let t = period * k as f64 / 7.0;
        let (s, cs) = (OMEGA * t).sin_cos();
        let closed = OMEGA * Vector3::new(-THETA.sin() * s, THETA.sin() * cs, -(1.0 - THETA.cos()));
        assert!((rate(t) - closed).norm() < 1e-8, "t {t}: {} vs {}", rate(t), closed);
    }
    // ∫ω over one cycle (Gauss–Legendre, 200 panels × 8 nodes of the numerically derived rate)
    let gl = GaussLegendre::new(8);
    let mut integral = Vector3::zeros();
    let panels = 200;
    for p in 0..panels {
        let a = period * p as f64 / panels as f64;
        let h = period / panels as f64;
        for (ci, wi) in gl.c.iter().zip(&gl.b) {
            integral += rate(a + ci * h) * (h * wi);
        }
    }
    let exact = -2.0 * std::f64::consts::PI * (1.0 - THETA.cos());
    let printed = -2.0 * std::f64::consts::PI * THETA * THETA.sin();
    println!("∫ω over one cycle: {integral:?}; −2π(1−cos θ) = {exact:.6e}; seed's −2πθ sin θ = {printed:.6e}");
    assert!((integral.z - exact).abs() < 1e-12, "{} vs {exact}", integral.z);
    assert!(integral.x.abs() < 1e-12 && integral.y.abs() < 1e-12);
    assert!((exact - (-9.57e-6)).abs() < 5e-9);
    assert!((integral.z - printed).abs() > 0.4 * printed.abs(), "the printed value is twice the drift");
    // RK4 attitude integration over one cycle from the same rates: back to C(0)
    let steps = 4000;
    let h = period / steps as f64;
    let qdot = |q: Quat, w: Vector3<f64>| {
        let d = quat_multiply(q, Quat::new(0.0, w.x, w.y, w.z));
        Quat::new(0.5 * d.q0, 0.5 * d.q1, 0.5 * d.q2, 0.5 * d.q3)
    };
    let add = |q: Quat, d: Quat, s: f64| Quat::new(q.q0 + s * d.q0, q.q1 + s * d.q1, q.q2 + s * d.q2, q.q3 + s * d.q3);
    let q0 = quat_from_rotvec(&Vector3::new(THETA, 0.0, 0.0));
    let mut q = q0;
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = qdot(q, rate(t));
        let k2 = qdot(add(q, k1, 0.5 * h), rate(t + 0.5 * h));
        let k3 = qdot(add(q, k2, 0.5 * h), rate(t + 0.5 * h));
        let k4 = qdot(add(q, k3, h), rate(t + h));
        q = add(q, Quat::new(k1.q0 + 2.0 * k2.q0 + 2.0 * k3.q0 + k4.q0, k1.q1 + 2.0 * k2.q1 + 2.0 * k3.q1 + k4.q1, k1.q2 + 2.0 * k2.q2 + 2.0 * k3.q2 + k4.q2, k1.q3 + 2.0 * k2.q3 + 2.0 * k3.q3 + k4.q3), h / 6.0);
    }
    let back = rotvec_from_quat(quat_multiply(q0.conjugate(), q)).norm();
    println!("attitude after one cycle vs start: {back:.3e} rad");
    assert!(back < 1e-11, "{back}");
}
