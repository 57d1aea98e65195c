//! Tests of the IMU error models and simulator against closed forms, sample statistics with
//! tolerances from the estimators' standard deviations, and independent computations.

use schuler::imu::cluster::{build_m, compensate, cone_axes};
use schuler::imu::faults::{FLAG_BIAS_STEP, FLAG_DROPPED, FLAG_SATURATED, FLAG_STUCK};
use schuler::imu::presets::{preset, preset_names};
use schuler::imu::random::{NormalRng};
use schuler::imu::simulate::HarmonicTerm;
use schuler::imu::spec::{FaultSpec, FaultSpecKind, QuantKind};
use schuler::imu::units::{self, DEG, G0};
use schuler::imu::*;
use schuler::Error;

struct Out {
    g: Vec<f64>,
    a: Vec<f64>,
    flags: Vec<u8>,
}

fn run(model: &ImuModel, theta: &[f64], dv: &[f64], temp: Option<&[f64]>, dt: f64, seed: u64) -> Out {
    let mut sim = ImuSimulator::new(model, dt, seed).unwrap();
    let n = theta.len() / 3;
    let (ng, na) = (sim.n_gyro(), sim.n_accel());
    let mut o = Out { g: vec![0.0; n * ng], a: vec![0.0; n * na], flags: vec![0; n * (ng + na)] };
    sim.process_increments(theta, dv, temp, &mut o.g, &mut o.a, &mut o.flags).unwrap();
    o
}

fn constant(n: usize, v: [f64; 3], dt: f64) -> Vec<f64> {
    (0..n).flat_map(|_| [v[0] * dt, v[1] * dt, v[2] * dt]).collect()
}

fn mean_var(x: impl Iterator<Item = f64> + Clone) -> (f64, f64, usize) {
    let n = x.clone().count();
    let m = x.clone().sum::<f64>() / n as f64;
    let v = x.map(|v| (v - m) * (v - m)).sum::<f64>() / (n as f64 - 1.0);
    (m, v, n)
}

/// |est − truth| ≤ 5 sd, with sd the standard deviation of the sample variance of n
/// independent Gaussian draws: σ² √(2/(n−1)).
fn assert_var_close(est: f64, truth: f64, n_eff: f64, what: &str) {
    let sd = truth * (2.0 / (n_eff - 1.0)).sqrt();
    assert!((est - truth).abs() < 5.0 * sd, "{what}: variance {est} vs {truth} (5 sd = {})", 5.0 * sd);
}

#[test]
fn unit_conversions_one_place() {
    assert!((units::deg_rt_h(1.0) - std::f64::consts::PI / 180.0 / 60.0).abs() < 1e-18);
    assert!((units::dph(3600.0) - DEG).abs() < 1e-18);
    assert!((units::ug(1e6) - 9.80665).abs() < 1e-15);
    assert!((units::m_s_rt_h(60.0) - 1.0).abs() < 1e-15);
    assert!((units::dph_rt_h(1.0) - DEG / 3600.0 / 60.0).abs() < 1e-20);
}

#[test]
fn table_3_1_deg_per_root_s_column_is_inconsistent_with_deg_per_root_h() {
    // 1 deg/√h = 1/60 deg/√s. Printed intermediate: 1e-2..1e-1 deg/√h vs 1e-5..1e-4 deg/√s;
    // moderate: 1..10 deg/√h vs 1e-4..1e-3 deg/√s. The inertial row is consistent in order.
    let conv = |x: f64| x / 60.0;
    assert!(conv(1e-2) > 1e-4 && conv(1e-1) > 1e-3, "intermediate: converted range above the printed one");
    assert!(conv(1.0) > 1e-3 * 10.0, "moderate: two orders above the printed range");
    assert!(conv(1e-4) > 1e-6 && conv(1e-3) < 1e-4, "inertial: within the printed decade range");
}

#[test]
fn white_noise_increment_variance_is_n2_dt() {
    let dt = 0.01;
    let mut m = ImuSpec::ideal();
    m.gyro.arw_deg_rt_h = vec![0.5; 3];
    m.accel.vrw_m_s_rt_h = vec![0.1; 3];
    let model = m.to_model().unwrap();
    let n = 100_000;
    let z = vec![0.0; 3 * n];
    let o = run(&model, &z, &z, None, dt, 7);
    let ng = units::deg_rt_h(0.5);
    let na = units::m_s_rt_h(0.1);
    for ax in 0..3 {
        let (mu, v, k) = mean_var(o.g.iter().skip(ax).step_by(3).copied());
        assert_var_close(v, ng * ng * dt, k as f64, "gyro increments");
        assert!(mu.abs() < 5.0 * ng * dt.sqrt() / (k as f64).sqrt());
        let (_, v, k) = mean_var(o.a.iter().skip(ax).step_by(3).copied());
        assert_var_close(v, na * na * dt, k as f64, "accel increments");
    }
}

#[test]
fn gauss_markov_variance_and_correlation() {
    let dt = 0.1;
    let (sigma_dph, tau) = (2.0, 1.0);
    let mut m = ImuSpec::ideal();
    m.gyro.gm_sigma_dph = vec![sigma_dph; 3];
    m.gyro.gm_tau_s = vec![tau; 3];
    let model = m.to_model().unwrap();
    let n = 200_000;
    let z = vec![0.0; 3 * n];
    let o = run(&model, &z, &z, None, dt, 11);
    let sigma = units::dph(sigma_dph);
    let phi = (-dt / tau).exp();
    let x: Vec<f64> = o.g.iter().step_by(3).map(|v| v / dt).collect();
    let (mu, v, k) = mean_var(x.iter().copied());
    // Effective sample size of the variance estimator of an AR(1): n (1 − φ²)/(1 + φ²).
    let n_eff = k as f64 * (1.0 - phi * phi) / (1.0 + phi * phi);
    assert_var_close(v, sigma * sigma, n_eff, "Gauss-Markov");
    let r1 = x.windows(2).map(|w| (w[0] - mu) * (w[1] - mu)).sum::<f64>() / ((k - 1) as f64 * v);
    let sd_r1 = ((1.0 - phi * phi) / k as f64).sqrt();
    assert!((r1 - phi).abs() < 5.0 * sd_r1, "lag-1 correlation {r1} vs phi {phi}");
}

#[test]
fn random_walk_variance_grows_as_k_qw() {
    // σ_k² = σ_0² + k Q_w with σ_0 = 0, Q_w = K² dt (§3.3.1.3), over R independent runs.
    let dt = 0.01;
    let mut m = ImuSpec::ideal();
    m.accel.bias_rw_ug_rt_h = vec![100.0; 3];
    let model = m.to_model().unwrap();
    let (n, runs) = (1000, 600);
    let z = vec![0.0; 3 * n];
    let k_si = units::ug_rt_h(100.0);
    for &k in &[100usize, 999] {
        let vals: Vec<f64> = (0..runs).map(|s| run(&model, &z, &z, None, dt, s as u64).a[3 * k] / dt).collect();
        let (_, v, r) = mean_var(vals.iter().copied());
        assert_var_close(v, k as f64 * k_si * k_si * dt, r as f64, "random walk");
    }
}

#[test]
fn harmonic_is_exactly_integrated() {
    let dt = 0.01;
    let mut model = ImuModel::ideal();
    model.gyro.harmonics.push(HarmonicTerm { sensor: 1, amplitude: 1e-3, freq_hz: 3.0, phase: 0.2 });
    let n = 500;
    let z = vec![0.0; 3 * n];
    let o = run(&model, &z, &z, None, dt, 1);
    for k in 0..n {
        // Independent: fine midpoint quadrature of the sinusoid over the interval.
        let t0 = k as f64 * dt;
        let m = 400;
        let q: f64 = (0..m)
            .map(|j| 1e-3 * (2.0 * std::f64::consts::PI * 3.0 * (t0 + (j as f64 + 0.5) * dt / m as f64) + 0.2).sin())
            .sum::<f64>()
            * dt
            / m as f64;
        assert!((o.g[3 * k + 1] - q).abs() < 1e-13, "sample {k}");
        assert_eq!(o.g[3 * k], 0.0);
    }
}

fn fixed_spec() -> ImuSpec {
    let mut s = ImuSpec::ideal();
    s.gyro.bias_dph = vec![10.0, -20.0, 5.0];
    s.gyro.scale_factor_ppm = vec![100.0, -300.0, 50.0];
    s.gyro.misalignment_urad = vec![0.0, 200.0, -100.0, 50.0, 0.0, 300.0, -250.0, 150.0, 0.0];
    s.accel.bias_ug = vec![100.0, -50.0, 200.0];
    s.accel.scale_factor_ppm = vec![-200.0, 400.0, 10.0];
    s.accel.misalignment_urad = vec![0.0, -100.0, 80.0, 120.0, 0.0, -60.0, 30.0, 90.0, 0.0];
    s
}

#[test]
fn bias_scale_misalignment_exactly_applied() {
    let s = fixed_spec();
    let model = s.to_model().unwrap();
    let dt = 0.005;
    let w = [0.3, -0.2, 0.5];
    let f = [1.0, 2.0, -9.8];
    let n = 10;
    let o = run(&model, &constant(n, w, dt), &constant(n, f, dt), None, dt, 3);
    for i in 0..3 {
        // Hand-built row of Eq. 3.1: m_ij = (1 + s_i)(δ_ij + μ_ij), z_out = M z_in + b.
        let mut yg = units::dph(s.gyro.bias_dph[i]);
        let mut ya = units::ug(s.accel.bias_ug[i]);
        for j in 0..3 {
            let d = if i == j { 1.0 } else { 0.0 };
            yg += (1.0 + 1e-6 * s.gyro.scale_factor_ppm[i]) * (d + 1e-6 * s.gyro.misalignment_urad[3 * i + j]) * w[j];
            ya += (1.0 + 1e-6 * s.accel.scale_factor_ppm[i]) * (d + 1e-6 * s.accel.misalignment_urad[3 * i + j]) * f[j];
        }
        for k in 0..n {
            assert!((o.g[3 * k + i] - yg * dt).abs() < 1e-16, "gyro {i}");
            assert!((o.a[3 * k + i] - ya * dt).abs() < 1e-15, "accel {i}");
        }
    }
}

#[test]
fn least_squares_recovers_m_and_b_of_a_six_gyro_skewed_cluster() {
    // Calibration (Eqs. 3.5/3.6) as an independent check: from known inputs and the noiseless
    // simulated outputs, solve [u_kᵀ 1][m_i; b_i] = y_ik by least squares per sensor.
    let axes = cone_axes(6).unwrap();
    let mut s = ImuSpec::ideal();
    s.gyro = GyroSpec::ideal(&axes).unwrap();
    s.gyro.bias_dph = vec![1.0, -2.0, 3.0, -4.0, 5.0, -6.0];
    s.gyro.scale_factor_ppm = vec![100.0, 200.0, -300.0, 400.0, -500.0, 600.0];
    s.gyro.misalignment_urad = (0..18).map(|j| (j as f64 * 37.0) % 200.0 - 100.0).collect();
    let model = s.to_model().unwrap();
    let dt = 0.01;
    let n = 40;
    let mut rng = NormalRng::new(99, 0);
    let theta: Vec<f64> = (0..3 * n).map(|_| rng.normal() * dt).collect();
    let z = vec![0.0; 3 * n];
    let o = run(&model, &theta, &z, None, dt, 5);
    let m_true = build_m(&axes, &s.gyro.scale_factor_ppm.iter().map(|v| v * 1e-6).collect::<Vec<_>>(),
        &s.gyro.misalignment_urad.iter().map(|v| v * 1e-6).collect::<Vec<_>>()).unwrap();
    let a = nalgebra::DMatrix::from_fn(n, 4, |k, c| if c < 3 { theta[3 * k + c] / dt } else { 1.0 });
    for i in 0..6 {
        let y = nalgebra::DVector::from_fn(n, |k, _| o.g[6 * k + i] / dt);
        let x = a.clone().svd(true, true).solve(&y, 1e-14).unwrap();
        for j in 0..3 {
            assert!((x[j] - m_true[3 * i + j]).abs() < 1e-12, "m[{i},{j}]");
        }
        assert!((x[3] - units::dph(s.gyro.bias_dph[i])).abs() < 1e-14, "b[{i}]");
    }
}

#[test]
fn pseudo_inverse_compensation_eq_3_4_recovers_the_input() {
    let axes = cone_axes(4).unwrap();
    // Isotropy of the cone at the magic angle: Σ a aᵀ = (n/3) I.
    for r in 0..3 {
        for c in 0..3 {
            let s: f64 = (0..4).map(|i| axes[3 * i + r] * axes[3 * i + c]).sum();
            assert!((s - if r == c { 4.0 / 3.0 } else { 0.0 }).abs() < 1e-14);
        }
    }
    let m = build_m(&axes, &[1e-3, -2e-3, 5e-4, 0.0], &[1e-3, 0.0, -2e-3, 0.0, 5e-4, 0.0, 0.0, 0.0, 1e-3, 2e-3, -1e-3, 0.0]).unwrap();
    let b = [0.01, -0.02, 0.03, 0.005];
    let x = [0.3, -0.7, 1.1];
    let z: Vec<f64> = (0..4).map(|i| m[3 * i] * x[0] + m[3 * i + 1] * x[1] + m[3 * i + 2] * x[2] + b[i]).collect();
    let back = compensate(&m, &b, &z).unwrap();
    for j in 0..3 {
        assert!((back[j] - x[j]).abs() < 1e-14);
    }
    assert!(matches!(compensate(&m[..6], &b[..2], &z[..2]), Err(Error::OutOfRange { arg: "m", .. })));
}

#[test]
fn accumulating_quantization_cumulative_error_bounded_by_half_lsb() {
    let dt = 0.01;
    let lsb = 1e-6; // rad
    let mut s = ImuSpec::ideal();
    s.gyro.quant_mode = QuantKind::Accumulating;
    s.gyro.lsb_urad = 1.0;
    s.gyro.arw_deg_rt_h = vec![0.05; 3]; // noise so that the input is not a trivial pattern
    let q = s.to_model().unwrap();
    s.gyro.quant_mode = QuantKind::None;
    let p = s.to_model().unwrap();
    let n = 50_000;
    let th = constant(n, [3.7e-5, -1.23e-4, 0.0], dt);
    let z = vec![0.0; 3 * n];
    let (oq, op) = (run(&q, &th, &z, None, dt, 4), run(&p, &th, &z, None, dt, 4));
    for ax in 0..3 {
        // Sum the per-sample differences: float error stays ~1e-20 rad, far below the bound.
        let mut e = 0.0f64;
        let mut emax = 0.0f64;
        for k in 0..n {
            e += oq.g[3 * k + ax] - op.g[3 * k + ax];
            emax = emax.max(e.abs());
            assert!(((oq.g[3 * k + ax] / lsb).round() - oq.g[3 * k + ax] / lsb).abs() < 1e-6, "whole LSBs");
            assert!(e.abs() <= 0.5 * lsb * (1.0 + 1e-9), "axis {ax} sample {k}: {}", e / lsb);
        }
        assert!(emax > 0.45 * lsb, "the bound is approached");
    }
}

#[test]
fn independent_quantization_cumulative_error_variance_grows_linearly() {
    // Quantization error = quantized run − unquantized run with the same seed (same noise).
    // Var of its sum over k samples = k (LSB·dt)²/12 (uniform rounding, dithered by noise).
    let dt = 0.01;
    let lsb_dps = 0.05;
    let mut s = ImuSpec::ideal();
    s.gyro.arw_deg_rt_h = vec![3.0; 3]; // σ per sample = 0.5 deg/s ≫ LSB: rounding errors ≈ uniform, independent
    s.gyro.quant_mode = QuantKind::Independent;
    s.gyro.lsb_dps = lsb_dps;
    let q = s.to_model().unwrap();
    s.gyro.quant_mode = QuantKind::None;
    let p = s.to_model().unwrap();
    let (n, runs) = (400, 500);
    let z = vec![0.0; 3 * n];
    let lsb_inc = units::dps(lsb_dps) * dt;
    let mut ends = Vec::new();
    let mut mids = Vec::new();
    for seed in 0..runs {
        let (oq, op) = (run(&q, &z, &z, None, dt, seed), run(&p, &z, &z, None, dt, seed));
        let e: Vec<f64> = (0..n).map(|k| oq.g[3 * k] - op.g[3 * k]).collect();
        mids.push(e[..100].iter().sum::<f64>());
        ends.push(e.iter().sum::<f64>());
    }
    let (_, v100, r) = mean_var(mids.iter().copied());
    assert_var_close(v100, 100.0 * lsb_inc * lsb_inc / 12.0, r as f64, "after 100 samples");
    let (_, v400, r) = mean_var(ends.iter().copied());
    assert_var_close(v400, 400.0 * lsb_inc * lsb_inc / 12.0, r as f64, "after 400 samples");
    // And far beyond the ±½ LSB bound of the accumulating scheme.
    assert!(v400.sqrt() > 2.0 * lsb_inc);
}

fn everything_model() -> ImuModel {
    let mut s = preset("tactical-fog").unwrap();
    s.gyro.gm_sigma_dph = vec![0.3; 3];
    s.gyro.gm_tau_s = vec![20.0; 3];
    s.gyro.bias_rw_dph_rt_h = vec![0.01; 3];
    s.gyro.harmonics.push(HarmonicSpec { sensor: 2, amplitude: 0.5, freq_hz: 0.7, phase_rad: 1.0 });
    s.gyro.scale_rw_ppm_rt_h = vec![5.0; 3];
    s.gyro.bias_tc_dph_per_k = vec![0.01; 3];
    s.gyro.g2_sens_dph_per_g2 = vec![0.01; 18];
    s.gyro.dead_zone_dph = vec![0.1; 3];
    s.gyro.asymmetry_ppm = vec![30.0; 3];
    s.gyro.k2_ppm_per_dps = vec![1.0; 3];
    s.accel.lever_arm_m = vec![0.02, 0.0, 0.0, 0.0, 0.03, 0.0, 0.0, 0.0, 0.01];
    s.accel.hinge_axis = vec![0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
    s.accel.hinge_offset_m = vec![0.005; 3];
    s.accel.rate_sens_ug_per_dps = vec![1.0; 9];
    s.accel.gm_sigma_ug = vec![30.0; 3];
    s.accel.gm_tau_s = vec![5.0; 3];
    s.faults.push(FaultSpec { cluster: SensorKind::Gyro, sensor: 0, kind: FaultSpecKind::BiasStep, t_start_s: 1.0, t_end_s: f64::INFINITY, step: 100.0 });
    s.faults.push(FaultSpec { cluster: SensorKind::Accel, sensor: 1, kind: FaultSpecKind::Dropout, t_start_s: 2.0, t_end_s: 2.5, step: 0.0 });
    s.faults.push(FaultSpec { cluster: SensorKind::Gyro, sensor: 2, kind: FaultSpecKind::Stuck, t_start_s: 3.0, t_end_s: 3.2, step: 0.0 });
    s.turn_on = 2;
    s.to_model().unwrap()
}

fn motion(n: usize, dt: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut th = Vec::with_capacity(3 * n);
    let mut dv = Vec::with_capacity(3 * n);
    let mut temp = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        th.extend_from_slice(&[0.1 * (t).sin() * dt, 0.05 * dt, -0.2 * (2.0 * t).cos() * dt]);
        dv.extend_from_slice(&[0.3 * dt, -0.1 * (t).cos() * dt, -G0 * dt]);
        temp.push(25.0 + 10.0 * (t / 5.0).sin());
    }
    (th, dv, temp)
}

#[test]
fn same_seed_is_bit_identical_and_another_seed_differs() {
    let model = everything_model();
    let dt = 0.01;
    let (th, dv, temp) = motion(2000, dt);
    let a = run(&model, &th, &dv, Some(&temp), dt, 42);
    let b = run(&model, &th, &dv, Some(&temp), dt, 42);
    let c = run(&model, &th, &dv, Some(&temp), dt, 43);
    assert!(a.g.iter().zip(&b.g).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(a.a.iter().zip(&b.a).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_eq!(a.flags, b.flags);
    assert!(a.g.iter().zip(&c.g).any(|(x, y)| x != y));
}

#[test]
fn chunked_processing_is_bit_identical_to_one_call() {
    let model = everything_model();
    let dt = 0.01;
    let n = 5000;
    let (th, dv, temp) = motion(n, dt);
    let whole = run(&model, &th, &dv, Some(&temp), dt, 8);
    let mut sim = ImuSimulator::new(&model, dt, 8).unwrap();
    let (mut g, mut a, mut fl) = (vec![0.0; 3 * n], vec![0.0; 3 * n], vec![0u8; 6 * n]);
    let mut start = 0;
    for (j, size) in [1usize, 7, 500, 1, 1234, 999, 3].iter().cycle().enumerate() {
        if start >= n {
            break;
        }
        let end = (start + size + j).min(n);
        sim.process_increments(&th[3 * start..3 * end], &dv[3 * start..3 * end], Some(&temp[start..end]),
            &mut g[3 * start..3 * end], &mut a[3 * start..3 * end], &mut fl[6 * start..6 * end]).unwrap();
        start = end;
    }
    assert_eq!(sim.sample_index(), n as u64);
    assert!(whole.g.iter().zip(&g).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(whole.a.iter().zip(&a).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_eq!(whole.flags, fl);
}

#[test]
fn turn_on_draws_follow_eq_3_9() {
    // Var e_k = P_0 + k ΔP over seeds; and e_{k+1} − e_k of one seed has variance ΔP.
    let mut s = ImuSpec::ideal();
    s.gyro.bias_turn_on_dph = 1.0;
    s.gyro.bias_turn_on_delta_dph = 0.5;
    s.accel.scale_turn_on_ppm = 100.0;
    s.accel.scale_turn_on_delta_ppm = 50.0;
    let runs = 3000;
    let draw = |k: u32, seed: u64| {
        let mut m = s.to_model().unwrap();
        m.turn_on = k;
        let sim = ImuSimulator::new(&m, 0.01, seed).unwrap();
        (sim.gyro_bias()[0], sim.accel_m()[0] - 1.0)
    };
    let (p0, dp) = (units::dph(1.0).powi(2), units::dph(0.5).powi(2));
    for k in [0u32, 4] {
        let v: Vec<(f64, f64)> = (0..runs).map(|sd| draw(k, sd)).collect();
        let (_, vb, r) = mean_var(v.iter().map(|x| x.0));
        assert_var_close(vb, p0 + k as f64 * dp, r as f64, "turn-on bias");
        let (_, vs, r) = mean_var(v.iter().map(|x| x.1));
        assert_var_close(vs, 1e-8 + k as f64 * 2.5e-9, r as f64, "turn-on scale factor");
    }
    let d: Vec<f64> = (0..runs).map(|sd| draw(3, sd).0 - draw(2, sd).0).collect();
    let (_, vd, r) = mean_var(d.iter().copied());
    assert_var_close(vd, dp, r as f64, "one turn-on step");
}

#[test]
fn misalignment_turn_on_tilts_axis_without_changing_scale() {
    let mut s = ImuSpec::ideal();
    s.gyro.misalignment_turn_on_urad = 1000.0;
    let sim = ImuSimulator::new(&s.to_model().unwrap(), 0.01, 5).unwrap();
    let m = sim.gyro_m();
    for i in 0..3 {
        assert_eq!(m[4 * i], 1.0, "diagonal untouched (perpendicular tilt)");
    }
    assert!(m[1] != 0.0 && m[1].abs() < 1e-2);
}

#[test]
fn faults_are_flagged_and_applied() {
    let model = {
        let mut s = ImuSpec::ideal();
        s.faults.push(FaultSpec { cluster: SensorKind::Gyro, sensor: 0, kind: FaultSpecKind::BiasStep, t_start_s: 0.5, t_end_s: f64::INFINITY, step: 3600.0 });
        s.faults.push(FaultSpec { cluster: SensorKind::Gyro, sensor: 1, kind: FaultSpecKind::Stuck, t_start_s: 0.3, t_end_s: 0.6, step: 0.0 });
        s.faults.push(FaultSpec { cluster: SensorKind::Accel, sensor: 2, kind: FaultSpecKind::Dropout, t_start_s: 0.2, t_end_s: 0.4, step: 0.0 });
        s.to_model().unwrap()
    };
    let dt = 0.01;
    let n = 100;
    let th: Vec<f64> = (0..n).flat_map(|k| [0.1 * dt, 0.001 * k as f64 * dt, 0.0]).collect();
    let dv = constant(n, [0.0, 0.0, -G0], dt);
    let o = run(&model, &th, &dv, None, dt, 1);
    for k in 0..n {
        let t = k as f64 * dt;
        let f = &o.flags[6 * k..6 * k + 6];
        let step = if t >= 0.5 { DEG * dt } else { 0.0 };
        assert!((o.g[3 * k] - (0.1 * dt + step)).abs() < 1e-17);
        assert_eq!(f[0] & FLAG_BIAS_STEP != 0, t >= 0.5);
        let stuck = (0.3..0.6).contains(&t);
        assert_eq!(f[1] & FLAG_STUCK != 0, stuck);
        let k_last = (0.3f64 / dt).round() as usize - 1; // last sample before the fault
        let want = if stuck { 0.001 * k_last as f64 * dt } else { 0.001 * k as f64 * dt };
        assert!((o.g[3 * k + 1] - want).abs() < 1e-17, "stuck sample {k}");
        let dropped = (0.2..0.4).contains(&t);
        assert_eq!(f[5] & FLAG_DROPPED != 0, dropped);
        assert_eq!(o.a[3 * k + 2], if dropped { 0.0 } else { -G0 * dt });
        assert!(o.g.iter().chain(&o.a).all(|v| v.is_finite()));
    }
}

#[test]
fn saturation_clamps_and_flags() {
    let mut s = ImuSpec::ideal();
    s.gyro.range_dps = 100.0;
    let model = s.to_model().unwrap();
    let dt = 0.01;
    let th = constant(3, [dps(150.0), dps(-150.0), dps(50.0)], dt);
    let z = vec![0.0; 9];
    let o = run(&model, &th, &z, None, dt, 1);
    assert!((o.g[0] - dps(100.0) * dt).abs() < 1e-17);
    assert!((o.g[1] + dps(100.0) * dt).abs() < 1e-17);
    assert!((o.g[2] - dps(50.0) * dt).abs() < 1e-17);
    assert_eq!(&o.flags[..3], &[FLAG_SATURATED, FLAG_SATURATED, 0]);
}

fn dps(x: f64) -> f64 {
    x * DEG
}

#[test]
fn cross_sensitivities_closed_forms() {
    let mut s = ImuSpec::ideal();
    s.gyro.g_sens_dph_per_g = vec![1.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 3.0];
    s.gyro.g2_sens_dph_per_g2 = vec![0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    s.accel.lever_arm_m = vec![0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let model = s.to_model().unwrap();
    let dt = 0.01;
    let w = 3.0;
    let f = [0.0, 0.0, -G0];
    let n = 5;
    let o = run(&model, &constant(n, [0.0, 0.0, w], dt), &constant(n, f, dt), None, dt, 1);
    for k in 0..n {
        // g-sensitivity: 3 deg/h per g on z times −1 g; g² on x: 0.5 deg/h per g² · fz².
        assert!((o.g[3 * k + 2] - (w + units::dph(-3.0)) * dt).abs() < 1e-16);
        assert!((o.g[3 * k] - units::dph(0.5) * dt).abs() < 1e-18);
        // Centripetal specific force at r = 0.1 m along x, ω = 3 rad/s about z: −ω² r.
        assert!((o.a[3 * k] - (-w * w * 0.1) * dt).abs() < 1e-15);
    }
}

#[test]
fn hinge_sensitivity_to_angular_acceleration() {
    let mut s = ImuSpec::ideal();
    s.accel.hinge_axis = vec![0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    s.accel.hinge_offset_m = vec![0.01, 0.0, 0.0];
    let model = s.to_model().unwrap();
    let dt = 0.001;
    let alpha = 1e3; // rad/s² about y
    let n = 10;
    let th: Vec<f64> = (0..n).flat_map(|k| [0.0, alpha * k as f64 * dt * dt, 0.0]).collect();
    let z = vec![0.0; 3 * n];
    let o = run(&model, &th, &z, None, dt, 1);
    assert_eq!(o.a[0], 0.0, "no angular acceleration known at the first sample");
    for k in 1..n {
        assert!((o.a[3 * k] - 10.0 * dt).abs() < 1e-12, "1 g-class error for 1 cm and 1e3 rad/s²");
    }
}

#[test]
fn temperature_drives_bias_and_scale_factor() {
    let mut s = ImuSpec::ideal();
    s.accel.bias_tc_ug_per_k = vec![10.0, 0.0, 0.0];
    s.accel.scale_tc_ppm_per_k = vec![0.0, 0.0, 50.0];
    s.accel.temp_ref_c = 20.0;
    let model = s.to_model().unwrap();
    let dt = 0.01;
    let temp = [20.0, 30.0, 0.0];
    let o = run(&model, &[0.0; 9], &constant(3, [0.0, 0.0, -G0], dt), Some(&temp), dt, 1);
    for (k, t) in temp.iter().enumerate() {
        let d = t - 20.0;
        assert!((o.a[3 * k] - units::ug(10.0 * d) * dt).abs() < 1e-18);
        assert!((o.a[3 * k + 2] - (-G0) * (1.0 + 50e-6 * d) * dt).abs() < 1e-15);
    }
}

#[test]
fn dead_zone_asymmetry_nonlinearity_in_the_loop() {
    let mut s = ImuSpec::ideal();
    s.gyro.dead_zone_dph = vec![100.0, 0.0, 0.0];
    s.gyro.asymmetry_ppm = vec![0.0, 1000.0, 0.0];
    s.accel.k2_ug_per_g2 = vec![0.0, 0.0, 50.0];
    let model = s.to_model().unwrap();
    let dt = 0.01;
    let w0 = units::dph(99.0);
    let o = run(&model, &constant(2, [w0, 0.5, 0.0], dt), &constant(2, [0.0, 0.0, -2.0 * G0], dt), None, dt, 1);
    assert_eq!(o.g[0], 0.0, "below lock-in");
    assert!((o.g[1] - 0.5 * (1.0 + 0.5e-3) * dt).abs() < 1e-16);
    // y = s + k2 s²: −2 g + 50 µg/g² · 4 g² = −2 g + 200 µg.
    assert!((o.a[2] - (-2.0 * G0 + 200e-6 * G0) * dt).abs() < 1e-14);
}

#[test]
fn config_rejections_name_the_field() {
    let mut s = ImuSpec::ideal();
    s.gyro.arw_deg_rt_h = vec![-1.0; 3];
    assert!(matches!(s.to_model(), Err(Error::OutOfRange { arg: "arw_deg_rt_h", .. })));
    let mut s = ImuSpec::ideal();
    s.gyro.gm_tau_s = vec![0.0; 3];
    assert!(matches!(s.to_model(), Err(Error::OutOfRange { arg: "gm_tau_s", .. })));
    let mut s = ImuSpec::ideal();
    s.accel.bias_ug = vec![1.0, 2.0];
    assert!(matches!(s.to_model(), Err(Error::Shape { arg: "bias_ug", .. })));
    let mut s = ImuSpec::ideal();
    s.gyro.bias_instability_dph = vec![1.0; 3];
    s.gyro.flicker_f_hi_hz = 80.0;
    let m = s.to_model().unwrap();
    assert!(matches!(ImuSimulator::new(&m, 0.01, 0), Err(Error::OutOfRange { arg: "flicker_f_hi", .. })));
    assert!(matches!(ImuSimulator::new(&ImuModel::ideal(), 0.0, 0), Err(Error::OutOfRange { arg: "dt", .. })));
    let mut s = ImuSpec::ideal();
    s.gyro.quant_mode = QuantKind::Accumulating;
    assert!(s.to_model().is_err());
    assert!(preset("no-such").is_err());
}

#[test]
fn presets_convert_in_datasheet_units_and_run() {
    for name in preset_names() {
        let m = preset(name).unwrap().to_model().unwrap();
        let (th, dv, _) = motion(200, 0.01);
        let o = run(&m, &th, &dv, None, 0.01, 3);
        assert!(o.g.iter().chain(&o.a).all(|v| v.is_finite()), "{name}");
    }
    // Table 3.2 medium: 1e-2 deg/h and 1e-6 g.
    let m = preset("table3.2-medium").unwrap().to_model().unwrap();
    assert!((m.gyro.turn_on.bias0 - 1e-2 * DEG / 3600.0).abs() < 1e-20);
    assert!((m.accel.turn_on.bias0 - 1e-6 * G0).abs() < 1e-20);
    // Table 3.1 inertial: geometric middles 1e-5 part/part, 1e-3 deg/h, 10^-3.5 deg/√h.
    let s = preset("table3.1-inertial").unwrap();
    assert!((s.gyro.scale_turn_on_ppm - 10.0).abs() < 1e-9);
    assert!((s.gyro.bias_turn_on_dph - 1e-3).abs() < 1e-15);
    assert!((s.gyro.arw_deg_rt_h[0] - 10f64.powf(-3.5)).abs() < 1e-15);
}

#[test]
fn rates_variant_equals_increments_over_dt() {
    let model = everything_model();
    let dt = 0.01;
    let (th, dv, temp) = motion(300, dt);
    let inc = run(&model, &th, &dv, Some(&temp), dt, 9);
    let w: Vec<f64> = th.iter().map(|v| v / dt).collect();
    let f: Vec<f64> = dv.iter().map(|v| v / dt).collect();
    let mut sim = ImuSimulator::new(&model, dt, 9).unwrap();
    let (mut g, mut a, mut fl) = (vec![0.0; 900], vec![0.0; 900], vec![0u8; 1800]);
    sim.process_rates(&w, &f, Some(&temp), &mut g, &mut a, &mut fl).unwrap();
    for (x, y) in inc.g.iter().zip(&g).chain(inc.a.iter().zip(&a)) {
        assert!((x / dt - y).abs() <= 1e-12 * y.abs().max(1e-3));
    }
}

// ---------------------------------------------------------------------------------------------
// Per-sensor random-noise intensities (issue 4 §1 "per axis").

/// FNV-1a over the little-endian bytes of `words`.
fn fnv1a(words: impl Iterator<Item = u64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for w in words {
        for b in w.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

fn output_hash(spec: &ImuSpec) -> u64 {
    let model = spec.to_model().unwrap();
    let dt = 0.01;
    let (th, dv, _) = motion(500, dt);
    let o = run(&model, &th, &dv, None, dt, 2024);
    fnv1a(o.g.iter().chain(&o.a).map(|v| v.to_bits()).chain(o.flags.iter().map(|f| *f as u64)))
}

#[test]
fn equal_per_sensor_intensities_reproduce_the_scalar_model_bit_for_bit() {
    // The hashes were computed by the scalar-field code of main (b6fb3f8) before the
    // intensities became per sensor, with every scalar below; the per-sensor model with each
    // scalar repeated N times must draw in the same order and give the same bits.
    let mut s = preset("tactical-fog").unwrap(); // ARW, VRW, 1/f, accumulating LSB, turn-on draws
    s.gyro.gm_sigma_dph = vec![0.3; 3];
    s.gyro.gm_tau_s = vec![20.0; 3];
    s.gyro.bias_rw_dph_rt_h = vec![0.01; 3];
    s.gyro.scale_rw_ppm_rt_h = vec![5.0; 3];
    s.accel.gm_sigma_ug = vec![30.0; 3];
    s.accel.gm_tau_s = vec![5.0; 3];
    s.accel.bias_rw_ug_rt_h = vec![50.0; 3];
    s.accel.scale_rw_ppm_rt_h = vec![3.0; 3];
    s.turn_on = 2;
    assert_eq!(output_hash(&s), 0x23bd_16fa_e6c3_0f80, "triad with every process");
    let mut s = ImuSpec::ideal();
    s.gyro = GyroSpec::ideal(&cone_axes(5).unwrap()).unwrap();
    s.gyro.arw_deg_rt_h = vec![0.1; 5];
    s.gyro.bias_instability_dph = vec![0.5; 5];
    s.gyro.flicker_f_lo_hz = 0.01;
    s.gyro.flicker_f_hi_hz = 2.0;
    s.gyro.gm_sigma_dph = vec![1.0; 5];
    s.gyro.gm_tau_s = vec![3.0; 5];
    s.gyro.bias_rw_dph_rt_h = vec![0.2; 5];
    s.gyro.scale_rw_ppm_rt_h = vec![10.0; 5];
    s.accel.vrw_m_s_rt_h = vec![0.05; 3];
    s.accel.bias_instability_ug = vec![40.0; 3];
    assert_eq!(output_hash(&s), 0x04d3_ae42_b7c2_0796, "5-gyro cone cluster");
}

#[test]
fn each_sensor_scales_its_own_white_noise() {
    // Changing sensor 2's ARW leaves the draws (and so sensors 0 and 1) untouched and scales
    // sensor 2's output by the ratio of the intensities.
    let dt = 0.01;
    let z = vec![0.0; 3 * 1000];
    let mut s = ImuSpec::ideal();
    s.gyro.arw_deg_rt_h = vec![0.1, 0.1, 0.1];
    let a = run(&s.to_model().unwrap(), &z, &z, None, dt, 5);
    s.gyro.arw_deg_rt_h = vec![0.1, 0.1, 0.4];
    let b = run(&s.to_model().unwrap(), &z, &z, None, dt, 5);
    for k in 0..1000 {
        assert_eq!(a.g[3 * k].to_bits(), b.g[3 * k].to_bits());
        assert_eq!(a.g[3 * k + 1].to_bits(), b.g[3 * k + 1].to_bits());
        assert!((b.g[3 * k + 2] - 4.0 * a.g[3 * k + 2]).abs() <= 1e-14 * b.g[3 * k + 2].abs());
    }
    // A zero intensity on one sensor: that sensor is noise-free.
    s.gyro.arw_deg_rt_h = vec![0.1, 0.0, 0.4];
    let c = run(&s.to_model().unwrap(), &z, &z, None, dt, 5);
    assert!((0..1000).all(|k| c.g[3 * k + 1] == 0.0));
    assert!((0..1000).any(|k| c.g[3 * k] != 0.0));
}

/// Overlapping ADEV of column `col` of an `(n, k)` increment record at `tau_s`, as rates.
fn adev_of(inc: &[f64], k: usize, col: usize, dt: f64, m: usize) -> f64 {
    let rate: Vec<f64> = inc.iter().skip(col).step_by(k).map(|v| v / dt).collect();
    schuler::allan::deviation_from_rate(schuler::allan::Deviation::Allan, &rate, 1, dt, &[m]).unwrap()[0]
}

#[test]
fn per_axis_arw_and_vrw_identified_from_one_hour_at_100_hz() {
    // White rate noise of root-PSD N_i on sensor i: σ_ADEV(τ) = N_i/√τ. Tolerance 5 sd of the
    // estimate, sd = σ/√(2·EDF) with the NIST SP1065 Table 5 EDF for white FM (alpha = 0).
    let dt = 0.01;
    let n = 360_000;
    let arw = [0.05, 0.3, 2.0]; // deg/√h
    let vrw = [0.01, 0.08, 0.5]; // m/s/√h
    let mut s = ImuSpec::ideal();
    s.gyro.arw_deg_rt_h = arw.to_vec();
    s.accel.vrw_m_s_rt_h = vrw.to_vec();
    let z = vec![0.0; 3 * n];
    let o = run(&s.to_model().unwrap(), &z, &z, None, dt, 17);
    for m in [10usize, 100, 1000] {
        let tau = m as f64 * dt;
        let edf = schuler::allan::edf_simple(0, m, n + 1).unwrap();
        let tol = 5.0 / (2.0 * edf).sqrt();
        for i in 0..3 {
            for (what, inc, truth) in [
                ("gyro", &o.g, units::deg_rt_h(arw[i]) / tau.sqrt()),
                ("accel", &o.a, units::m_s_rt_h(vrw[i]) / tau.sqrt()),
            ] {
                let est = adev_of(inc, 3, i, dt, m);
                assert!((est / truth - 1.0).abs() < tol, "{what} {i} at tau {tau} s: adev {est} vs N/sqrt(tau) {truth} (tol {tol})");
            }
        }
    }
}

#[test]
fn per_axis_gauss_markov_sigma_and_tau() {
    let dt = 0.1;
    let n = 200_000;
    let (sigma_dph, tau) = ([0.5, 2.0, 0.0], [1.0, 5.0, 100.0]);
    let mut s = ImuSpec::ideal();
    s.gyro.gm_sigma_dph = sigma_dph.to_vec();
    s.gyro.gm_tau_s = tau.to_vec();
    let z = vec![0.0; 3 * n];
    let o = run(&s.to_model().unwrap(), &z, &z, None, dt, 23);
    for i in 0..2 {
        let sigma = units::dph(sigma_dph[i]);
        let phi = (-dt / tau[i]).exp();
        let x: Vec<f64> = o.g.iter().skip(i).step_by(3).map(|v| v / dt).collect();
        let (mu, v, k) = mean_var(x.iter().copied());
        let n_eff = k as f64 * (1.0 - phi * phi) / (1.0 + phi * phi);
        assert_var_close(v, sigma * sigma, n_eff, &format!("Gauss-Markov sensor {i}"));
        let r1 = x.windows(2).map(|w| (w[0] - mu) * (w[1] - mu)).sum::<f64>() / ((k - 1) as f64 * v);
        let sd_r1 = ((1.0 - phi * phi) / k as f64).sqrt();
        assert!((r1 - phi).abs() < 5.0 * sd_r1, "sensor {i}: lag-1 correlation {r1} vs phi {phi}");
    }
    assert!(o.g.iter().skip(2).step_by(3).all(|v| *v == 0.0), "sensor 2 has no GM process");
}

#[test]
fn per_axis_bias_random_walk_variance_grows_as_k_qw() {
    let dt = 0.01;
    let k_ug = [20.0, 200.0, 0.0];
    let mut s = ImuSpec::ideal();
    s.accel.bias_rw_ug_rt_h = k_ug.to_vec();
    let model = s.to_model().unwrap();
    let (n, runs, k) = (1000, 600, 999usize);
    let z = vec![0.0; 3 * n];
    let outs: Vec<Out> = (0..runs).map(|r| run(&model, &z, &z, None, dt, 1000 + r as u64)).collect();
    for (i, &k_i) in k_ug.iter().enumerate() {
        let vals: Vec<f64> = outs.iter().map(|o| o.a[3 * k + i] / dt).collect();
        let (_, v, r) = mean_var(vals.iter().copied());
        let q = units::ug_rt_h(k_i);
        if k_i > 0.0 {
            assert_var_close(v, k as f64 * q * q * dt, r as f64, &format!("random walk sensor {i}"));
        } else {
            assert_eq!(v, 0.0);
        }
    }
}

#[test]
fn per_sensor_noise_rejections_name_the_field() {
    let mut s = ImuSpec::ideal();
    s.gyro.arw_deg_rt_h = vec![0.1, 0.2];
    match s.to_model() {
        Err(Error::Shape { arg: "arw_deg_rt_h", expected, .. }) => assert!(expected.contains('3'), "{expected}"),
        other => panic!("{other:?}"),
    }
    let mut s = ImuSpec::ideal();
    s.accel.bias_rw_ug_rt_h = vec![1.0, -2.0, 0.0];
    match s.to_model() {
        Err(Error::OutOfRange { arg: "bias_rw_ug_rt_h", message }) => assert!(message.contains("sensor 1"), "{message}"),
        other => panic!("{other:?}"),
    }
    let mut s = ImuSpec::ideal();
    s.accel.vrw_m_s_rt_h = vec![0.1, f64::NAN, 0.1];
    assert!(matches!(s.to_model(), Err(Error::NonFinite { arg: "vrw_m_s_rt_h", index: 1, .. })));
    let mut s = ImuSpec::ideal();
    s.gyro.gm_tau_s = vec![1.0, 1.0, 0.0];
    assert!(matches!(s.to_model(), Err(Error::OutOfRange { arg: "gm_tau_s", .. })));
    for field in ["scale_rw_ppm_rt_h", "bias_instability_dph", "gm_sigma_dph", "bias_rw_dph_rt_h"] {
        let mut s = ImuSpec::ideal();
        let v = match field {
            "scale_rw_ppm_rt_h" => &mut s.gyro.scale_rw_ppm_rt_h,
            "bias_instability_dph" => &mut s.gyro.bias_instability_dph,
            "gm_sigma_dph" => &mut s.gyro.gm_sigma_dph,
            _ => &mut s.gyro.bias_rw_dph_rt_h,
        };
        v.push(0.0);
        assert!(matches!(s.to_model(), Err(Error::Shape { arg, .. }) if arg == field), "{field}");
    }
    // The SI model checks its own vectors too.
    let mut m = ImuModel::ideal();
    m.accel.white = vec![0.0; 2];
    assert!(matches!(ImuSimulator::new(&m, 0.01, 0), Err(Error::Shape { arg: "white", .. })));
    let mut m = ImuModel::ideal();
    m.gyro.gm_sigma = vec![0.0, 1e-5, 0.0];
    m.gyro.gm_tau = vec![1.0, 0.0, 1.0];
    assert!(matches!(ImuSimulator::new(&m, 0.01, 0), Err(Error::OutOfRange { arg: "gm_tau", .. })));
}
