//! Sculling (Savage / Ignagni classic case): angular oscillation about body x,
//! `θ_x(t) = A sin Ωt` (`c_ib = Rx(θ_x)`), with an in-phase specific force along body y,
//! `f_y(t) = B sin Ωt`. In inertial axes `f_i = B sin Ωt [0, cos θ_x, sin θ_x]`: the mean along z is
//! the rectified sculling acceleration `B J1(A)` (`≈ ½AB`; J1 the Bessel function), along y 0.
//!
//! Algorithm residual (derived in docs/coning_and_sculling.md): every pair term
//! `Δθ_i×Δv_j + Δv_i×Δθ_j` is `(AB/Ω) 4 sin²(x/2) sin((j−i)x) ẑ`, and the true rectified
//! first-order term of an interval is `(AB/Ω) ½(Mx − sin Mx)` — the coning expressions with
//! `sin²β → AB/Ω`. So the velocity drift rate of each algorithm is
//! `−(AB/Ω) · coning_residual_rate(M, previous, Ω, T)` (algorithm minus truth), to O(A²).

use nalgebra::{Matrix3, Vector3};
use schuler::strapdown::coning::{coning_residual_rate, interval_increments, Coning, ConingHistory};

/// J1(a) by its power series (|a| ≤ 1: 12 terms reach rounding).
fn bessel_j1(a: f64) -> f64 {
    let mut term = a / 2.0;
    let mut sum = term;
    for k in 1..12 {
        term *= -(a * a / 4.0) / (k as f64 * (k + 1) as f64);
        sum += term;
    }
    sum
}

fn c_ib(a: f64, omega: f64, t: f64) -> Matrix3<f64> {
    let th = a * (omega * t).sin();
    let (s, c) = th.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Exact increments over [t0, t1]: Δθ = A(sin Ωt1 − sin Ωt0) x̂ (single-axis rotation: the rate
/// integral is the angle change), Δv = (B/Ω)(cos Ωt0 − cos Ωt1) ŷ.
fn increments(a: f64, b: f64, omega: f64, t0: f64, t1: f64) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(a * ((omega * t1).sin() - (omega * t0).sin()), 0.0, 0.0),
        Vector3::new(0.0, b / omega * ((omega * t0).cos() - (omega * t1).cos()), 0.0),
    )
}

/// Inertial velocity from `Σ c_ib(t_{k−1}) Δv_sf,k` (exact attitude, so only the velocity
/// algorithm is tested) over whole periods; returns the mean acceleration (m/s²).
fn mean_acceleration(alg: Coning, m: usize, a: f64, b: f64, omega: f64, per_period: usize, periods: usize) -> Vector3<f64> {
    let dt = 2.0 * std::f64::consts::PI / omega / per_period as f64;
    let h = dt / m as f64;
    let mut hist = ConingHistory::default();
    let mut th = vec![Vector3::zeros(); m];
    let mut dv = vec![Vector3::zeros(); m];
    for i in 0..m {
        (th[i], dv[i]) = increments(a, b, omega, -dt + i as f64 * h, -dt + (i + 1) as f64 * h);
    }
    interval_increments(alg, dt, &th, &dv, &mut hist).unwrap();
    let mut v = Vector3::zeros();
    let k = per_period * periods;
    for j in 0..k {
        for i in 0..m {
            let t0 = j as f64 * dt + i as f64 * h;
            (th[i], dv[i]) = increments(a, b, omega, t0, t0 + h);
        }
        let (_, dv_sf) = interval_increments(alg, dt, &th, &dv, &mut hist).unwrap();
        v += c_ib(a, omega, j as f64 * dt) * dv_sf;
    }
    v / (k as f64 * dt)
}

#[test]
fn sculling_drift_matches_the_residual_formula() {
    let (a, b) = (1e-3, 2.0); // rad, m/s²
    let omega = 2.0 * std::f64::consts::PI * 2.0; // 2 Hz
    let rect = b * bessel_j1(a);
    assert!((rect - 0.5 * a * b).abs() < 1e-6 * rect);
    let cases = [
        (Coning::None, 1, false, 40),
        (Coning::OnePrevious, 1, true, 20),
        (Coning::TwoSample, 2, false, 10),
        (Coning::ThreeSample, 3, false, 4),
        (Coning::FourSample, 4, false, 2),
    ];
    for (alg, m, prev, p) in cases {
        let dt = 2.0 * std::f64::consts::PI / omega / p as f64;
        let acc = mean_acceleration(alg, m, a, b, omega, p, 5);
        let err = acc.z - rect;
        let expect = -(a * b / omega) * coning_residual_rate(m, prev, omega, dt);
        println!("{alg:?} M={m} ΩT={:.3}: sculling error {err:.4e} m/s², formula {expect:.4e}, y {:.1e}", omega * dt, acc.y);
        // second-order (A²) terms are ~1e-6 of the rectified ½AB = 1e-3 m/s²
        assert!((err - expect).abs() < 0.01 * expect.abs() + 2e-9, "{alg:?}/{m}: {err} vs {expect}");
        assert!(acc.y.abs() < 1e-9, "{alg:?}: y {}", acc.y);
    }
}

/// Uncompensated accumulation: `Σ c_ib(t_{k−1}) Δv_k` (each interval's Δv resolved with the
/// attitude at its start, no sculling term) drifts by the intra-interval part of the rectified
/// acceleration, `−(AB/Ω)(ΩT − sin ΩT)/(2T) ≈ −AB(ΩT)²/12`; here the rotation compensation
/// ½Δθ×Δv has zero mean (derivation in the doc), so `Coning::None` drifts the same, and the
/// one-previous sculling term removes all but `(ΩT)⁴/60`.
#[test]
fn uncompensated_accumulation_shows_the_rectified_drift() {
    let (a, b) = (1e-3, 2.0);
    let omega = 2.0 * std::f64::consts::PI * 2.0;
    let p = 20;
    let dt = 2.0 * std::f64::consts::PI / omega / p as f64;
    let x = omega * dt;
    let rect = b * bessel_j1(a);
    let mut v = Vector3::zeros();
    for j in 0..5 * p {
        let t0 = j as f64 * dt;
        v += c_ib(a, omega, t0) * increments(a, b, omega, t0, t0 + dt).1;
    }
    let raw = v.z / (5.0 * p as f64 * dt) - rect;
    let expect = -a * b * (x - x.sin()) / (2.0 * x);
    let none = mean_acceleration(Coning::None, 1, a, b, omega, p, 5).z - rect;
    let prev = mean_acceleration(Coning::OnePrevious, 1, a, b, omega, p, 5).z - rect;
    println!("raw {raw:.4e}, Coning::None {none:.4e}, formula {expect:.4e}, OnePrevious {prev:.4e} m/s²");
    assert!((raw - expect).abs() < 0.01 * expect.abs(), "{raw} vs {expect}");
    assert!((none - expect).abs() < 0.01 * expect.abs(), "{none} vs {expect}");
    assert!(prev.abs() * 20.0 < none.abs());
}
