//! Tests of the estimation filter core: Kalman (Joseph, sequential, gating, feedback, clock,
//! refusals), RTS smoother, batch run, UD filter, measurement models. Each test compares with a
//! closed form or an independent computation with its own tolerance.
#![allow(clippy::excessive_precision, clippy::needless_range_loop)] // mpmath digits; index loops mirror the equations

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;
use schuler::attitude::{dcm_from_euler, dcm_from_rotvec, quat_from_dcm, Euler};
use schuler::earth::Ellipsoid;
use schuler::estimation::kalman::chi2::chi2_quantile;
use schuler::estimation::kalman::{run, to_row_major, Accumulation, Feedback, KalmanFilter, MeasurementRecord, Options, Record, UpdateForm};
use schuler::estimation::measurement::{AttitudeFix, HeadingFix, HeightFix, MeasurementModel, PositionFix, VelocityFix, ZeroVelocity};
use schuler::estimation::rts::smooth;
use schuler::estimation::ud::UdFilter;
use schuler::strapdown::NavState;

fn rm(m: &DMatrix<f64>) -> Vec<f64> {
    to_row_major(m)
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1e-300)
}

fn randn(rng: &mut Xoshiro256PlusPlus) -> f64 {
    StandardNormal.sample(rng)
}

/// A random symmetric positive definite matrix with eigenvalues in [lo, lo + 1].
fn spd(n: usize, lo: f64, rng: &mut Xoshiro256PlusPlus) -> DMatrix<f64> {
    let a = DMatrix::from_fn(n, n, |_, _| randn(rng));
    let mut p = &a * a.transpose() / n as f64 + DMatrix::identity(n, n) * lo;
    p = 0.5 * (&p + p.transpose());
    p
}

fn opts() -> Options {
    Options::default()
}

// ---------------------------------------------------------------- closed forms

/// Constant x observed with noise variance r: P_k = σ0² r / (r + k σ0²) and the estimate is the
/// precision-weighted mean of the prior and the measurements.
#[test]
fn constant_from_noisy_measurements_closed_form() {
    let (s0, r, x0) = (4.0f64, 0.25f64, 1.5f64);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    for sequential in [false, true] {
        let mut f = KalmanFilter::new(0.0, DVector::from_element(1, x0), DMatrix::from_element(1, 1, s0 * s0), opts()).unwrap();
        let mut sum = 0.0;
        for k in 1..=200 {
            let z = 3.0 + r.sqrt() * randn(&mut rng);
            sum += z;
            f.predict_to(k as f64, &[1.0], &[0.0]).unwrap();
            let h = DMatrix::from_element(1, 1, 1.0);
            if sequential {
                f.update_sequential(k as f64, &DVector::from_element(1, z), &h, &[r], "z").unwrap();
            } else {
                f.update(k as f64, &DVector::from_element(1, z), &h, &DMatrix::from_element(1, 1, r), "z").unwrap();
            }
            let kf = k as f64;
            let p_want = s0 * s0 * r / (r + kf * s0 * s0);
            let x_want = (x0 / (s0 * s0) + sum / r) / (1.0 / (s0 * s0) + kf / r);
            assert!((f.p()[(0, 0)] - p_want).abs() <= 1e-13 * p_want, "k {k}");
            assert!((f.x()[0] - x_want).abs() <= 1e-12 * x_want.abs(), "k {k}");
        }
    }
}

/// Scalar random walk (q) observed in white noise (r): the prior variance converges to the
/// positive root of P² − qP − qr = 0, P⁻ = (q + √(q² + 4qr))/2, and P⁺ = P⁻ r/(P⁻ + r).
#[test]
fn random_walk_steady_state_riccati() {
    let (q, r) = (0.01f64, 2.0f64);
    let mut f = KalmanFilter::new(0.0, DVector::zeros(1), DMatrix::from_element(1, 1, 100.0), opts()).unwrap();
    let pm = 0.5 * (q + (q * q + 4.0 * q * r).sqrt());
    let pp = pm * r / (pm + r);
    let h = DMatrix::from_element(1, 1, 1.0);
    let mut last_prior = 0.0;
    for k in 1..=400 {
        f.predict_to(k as f64, &[1.0], &[q]).unwrap();
        last_prior = f.p()[(0, 0)];
        f.update(k as f64, &DVector::zeros(1), &h, &DMatrix::from_element(1, 1, r), "z").unwrap();
    }
    assert!((last_prior - pm).abs() <= 1e-12 * pm, "{last_prior} vs {pm}");
    assert!((f.p()[(0, 0)] - pp).abs() <= 1e-12 * pp);
}

/// Sequential scalar updates equal the batch update for a diagonal R (9 states, 6 scalars).
#[test]
fn sequential_equals_batch_for_diagonal_r() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let n = 9;
    let p0 = spd(n, 0.5, &mut rng);
    let x0 = DVector::from_fn(n, |_, _| randn(&mut rng));
    let h = DMatrix::from_fn(6, n, |_, _| randn(&mut rng));
    let z = DVector::from_fn(6, |_, _| randn(&mut rng));
    let rd: Vec<f64> = (0..6).map(|i| 0.1 + 0.3 * i as f64).collect();
    let r = DMatrix::from_diagonal(&DVector::from_column_slice(&rd));
    let mut a = KalmanFilter::new(0.0, x0.clone(), p0.clone(), opts()).unwrap();
    let mut b = KalmanFilter::new(0.0, x0, p0, opts()).unwrap();
    let oa = a.update(0.0, &z, &h, &r, "m").unwrap();
    let ob = b.update_sequential(0.0, &z, &h, &rd, "m").unwrap();
    assert!((oa.nis - ob.nis).abs() <= 1e-12 * oa.nis);
    assert!(rel(b.p(), a.p()) < 1e-10, "{}", rel(b.p(), a.p()));
    assert!((b.x() - a.x()).amax() < 1e-10 * a.x().amax());
}

/// Joseph and plain forms agree on a well-conditioned problem (and the Joseph P is symmetric).
#[test]
fn joseph_and_plain_agree_when_well_conditioned() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let n = 6;
    let p0 = spd(n, 1.0, &mut rng);
    let h = DMatrix::from_fn(3, n, |_, _| randn(&mut rng));
    let r = spd(3, 0.5, &mut rng);
    let z = DVector::from_fn(3, |_, _| randn(&mut rng));
    let mut a = KalmanFilter::new(0.0, DVector::zeros(n), p0.clone(), opts()).unwrap();
    let mut b = KalmanFilter::new(0.0, DVector::zeros(n), p0, Options { form: UpdateForm::Plain, ..opts() }).unwrap();
    a.update(0.0, &z, &h, &r, "m").unwrap();
    b.update(0.0, &z, &h, &r, "m").unwrap();
    assert!(rel(b.p(), a.p()) < 1e-12);
    assert_eq!(a.p(), &a.p().transpose());
}

// ---------------------------------------------------------------- gating, feedback, clock

#[test]
fn nis_gate_rejects_an_outlier_and_records_it() {
    let p0 = DMatrix::identity(3, 3);
    let mut f = KalmanFilter::new(0.0, DVector::zeros(3), p0.clone(), Options { gate_probability: Some(0.99), ..opts() }).unwrap();
    let h = DMatrix::identity(3, 3);
    let r = DMatrix::identity(3, 3);
    // S = 2 I: NIS = |z|²/2; the 99 % χ²(3) quantile is 11.3449
    let ok = f.update(1.0, &DVector::from_column_slice(&[1.0, 1.0, 1.0]), &h, &r, "gnss").unwrap();
    assert!(ok.accepted && (ok.nis - 1.5).abs() < 1e-14);
    let (x, p) = (f.x().clone(), f.p().clone());
    let bad = f.update(2.0, &DVector::from_column_slice(&[5.0, 0.0, 0.0]), &h, &r, "gnss").unwrap();
    assert!(!bad.accepted);
    assert_eq!((f.x(), f.p()), (&x, &p), "a refused measurement changes nothing");
    let rej = &f.rejected()[0];
    let s = p.clone() + &r;
    let nis = 25.0 / s[(0, 0)] * (1.0 + 0.0); // S diagonal after the first update? check below
    let _ = nis;
    let s_inv = s.try_inverse().unwrap();
    let want = DVector::from_column_slice(&[5.0, 0.0, 0.0]) - &x;
    let want = (want.transpose() * s_inv * &want)[0];
    assert!((rej.nis - want).abs() < 1e-12 * want);
    assert!((rej.threshold - chi2_quantile(0.99, 3).unwrap()).abs() < 1e-12);
    assert_eq!((rej.t, rej.label.as_str(), rej.index), (2.0, "gnss", 1));
    assert_eq!(f.nis().len(), 2);
    assert!(!f.nis()[1].accepted);
}

/// Closed loop: the corrections, propagated like the error they removed, add up to the
/// open-loop estimate at every epoch; the covariances are identical.
#[test]
fn closed_loop_corrections_equal_open_loop_estimate() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let n = 4;
    let dt = 0.1;
    let phi = DMatrix::from_row_slice(4, 4, &[1.0, 0.0, dt, 0.0, 0.0, 1.0, 0.0, dt, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    let q = DMatrix::from_diagonal(&DVector::from_column_slice(&[1e-4, 1e-4, 1e-3, 1e-3]));
    let h = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    let r = DMatrix::identity(2, 2) * 0.5;
    let p0 = DMatrix::identity(n, n);
    let mut open = KalmanFilter::new(0.0, DVector::zeros(n), p0.clone(), opts()).unwrap();
    let mut closed = KalmanFilter::new(0.0, DVector::zeros(n), p0, Options { feedback: Feedback::Closed, ..opts() }).unwrap();
    let mut applied = DVector::zeros(n); // corrections applied to the navigator, propagated
    for k in 1..=50 {
        let t = k as f64 * dt;
        open.predict_to(t, &rm(&phi), &rm(&q)).unwrap();
        closed.predict_to(t, &rm(&phi), &rm(&q)).unwrap();
        applied = &phi * applied;
        let z = DVector::from_fn(2, |_, _| randn(&mut rng) + 3.0);
        open.update(t, &z, &h, &r, "p").unwrap();
        // the corrected navigator's residual: the error it still has is (error − applied)
        let zc = &z - &h * &applied;
        let o = closed.update(t, &zc, &h, &r, "p").unwrap();
        applied += o.correction.unwrap();
        assert_eq!(closed.x().amax(), 0.0);
        assert!((&applied - open.x()).amax() < 1e-12 * open.x().amax().max(1.0), "k {k}");
        assert!(rel(closed.p(), open.p()) < 1e-14);
    }
}

// ---------------------------------------------------------------- refusals

#[test]
fn bad_input_is_refused_naming_the_argument() {
    let n = 3;
    let x0 = DVector::zeros(n);
    let mut asym = DMatrix::identity(n, n);
    asym[(0, 1)] = 0.5;
    let e = KalmanFilter::new(0.0, x0.clone(), asym, opts()).unwrap_err().to_string();
    assert!(e.contains("`p0`") && e.contains("symmetric"), "{e}");
    let mut npd = DMatrix::identity(n, n);
    npd[(2, 2)] = -1.0;
    let e = KalmanFilter::new(0.0, x0.clone(), npd, opts()).unwrap_err().to_string();
    assert!(e.contains("`p0`") && e.contains("positive definite"), "{e}");
    let e = KalmanFilter::new(0.0, x0.clone(), DMatrix::identity(2, 2), opts()).unwrap_err().to_string();
    assert!(e.contains("`p0`") && e.contains("(3, 3)"), "{e}");
    let e = KalmanFilter::new(0.0, x0.clone(), DMatrix::identity(3, 3), Options { gate_probability: Some(1.5), ..opts() }).unwrap_err().to_string();
    assert!(e.contains("gate_probability"), "{e}");

    let mut f = KalmanFilter::new(10.0, x0, DMatrix::identity(n, n), opts()).unwrap();
    let before = (f.x().clone(), f.p().clone(), f.t());
    let h = DMatrix::identity(n, n);
    let r = DMatrix::identity(n, n);
    let z = DVector::zeros(n);
    let cases: Vec<(String, &str)> = vec![
        (f.update(10.0, &DVector::from_column_slice(&[0.0, f64::NAN, 0.0]), &h, &r, "").unwrap_err().to_string(), "`z` must be finite"),
        (f.update(10.0, &z, &DMatrix::from_element(3, 3, f64::INFINITY), &r, "").unwrap_err().to_string(), "`h` must be finite"),
        (f.update(10.0, &z, &h, &DMatrix::from_element(3, 3, f64::NAN), "").unwrap_err().to_string(), "`r` must be finite"),
        (f.update(10.0, &z, &DMatrix::identity(3, 2), &r, "").unwrap_err().to_string(), "`h` must have shape (3, 3)"),
        (f.update(10.0, &z, &h, &DMatrix::identity(2, 2), "").unwrap_err().to_string(), "`r` must have shape (3, 3)"),
        (f.update(9.0, &z, &h, &r, "").unwrap_err().to_string(), "earlier than the filter time"),
        (f.update(10.0, &z, &h, &(-&r), "").unwrap_err().to_string(), "not positive definite"),
        (f.update_sequential(10.0, &z, &h, &[1.0, 0.0, 1.0], "").unwrap_err().to_string(), "`r_diag`"),
        (f.predict_to(9.5, &rm(&h), &rm(&r)).unwrap_err().to_string(), "`t` out of range"),
        (f.predict(&[1.0; 4], &rm(&r)).unwrap_err().to_string(), "`phi` must have shape (3, 3)"),
        (f.predict(&rm(&h), &[f64::NAN; 9]).unwrap_err().to_string(), "`q_d` must be finite"),
    ];
    for (msg, want) in cases {
        assert!(msg.contains(want), "{msg:?} lacks {want:?}");
    }
    assert_eq!((f.x().clone(), f.p().clone(), f.t()), before, "refused calls change nothing");
    assert!(f.nis().is_empty());
}

// ---------------------------------------------------------------- smoother

/// Constant velocity with acceleration noise: the RTS smoother equals the batch weighted least
/// squares over all states x_0..x_N (prior + dynamics + measurements, normal equations solved
/// directly), states and covariances to 1e-9.
#[test]
fn rts_equals_batch_weighted_least_squares() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (dt, qa, r) = (0.5f64, 0.02f64, 0.3f64);
    let phi = DMatrix::from_row_slice(2, 2, &[1.0, dt, 0.0, 1.0]);
    let q = DMatrix::from_row_slice(2, 2, &[dt.powi(3) / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt]) * qa;
    let h = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let x0 = DVector::from_column_slice(&[0.5, -0.2]);
    let p0 = DMatrix::from_row_slice(2, 2, &[4.0, 0.5, 0.5, 1.0]);
    let big_n = 40;
    let zs: Vec<f64> = (0..=big_n).map(|k| 0.3 * k as f64 * dt + 1.0 + r.sqrt() * randn(&mut rng)).collect();
    let mut f = KalmanFilter::new(0.0, x0.clone(), p0.clone(), Options { history: true, ..opts() }).unwrap();
    let rr = DMatrix::from_element(1, 1, r);
    f.update(0.0, &DVector::from_element(1, zs[0]), &h, &rr, "p").unwrap();
    for k in 1..=big_n {
        let t = k as f64 * dt;
        f.predict_to(t, &rm(&phi), &rm(&q)).unwrap();
        if k % 3 != 1 {
            f.update(t, &DVector::from_element(1, zs[k]), &h, &rr, "p").unwrap();
        }
    }
    let s = smooth(f.history()).unwrap();
    // batch WLS: information matrix A and vector b over 2(N+1) unknowns
    let m = 2 * (big_n + 1);
    let mut a = DMatrix::<f64>::zeros(m, m);
    let mut b = DVector::<f64>::zeros(m);
    let add = |a: &mut DMatrix<f64>, b: &mut DVector<f64>, jac: &DMatrix<f64>, cols: &[usize], w: &DMatrix<f64>, y: &DVector<f64>| {
        // residual y − J x_cols with weight w
        let jtw = jac.transpose() * w;
        let ata = &jtw * jac;
        let atb = &jtw * y;
        for (i, &ci) in cols.iter().enumerate() {
            b[ci] += atb[i];
            for (j, &cj) in cols.iter().enumerate() {
                a[(ci, cj)] += ata[(i, j)];
            }
        }
    };
    let p0i = p0.clone().try_inverse().unwrap();
    add(&mut a, &mut b, &DMatrix::identity(2, 2), &[0, 1], &p0i, &x0);
    let qi = q.clone().try_inverse().unwrap();
    let mut dyn_j = DMatrix::<f64>::zeros(2, 4);
    dyn_j.view_mut((0, 0), (2, 2)).copy_from(&(-&phi));
    dyn_j.view_mut((0, 2), (2, 2)).copy_from(&DMatrix::identity(2, 2));
    let ri = DMatrix::from_element(1, 1, 1.0 / r);
    for k in 0..=big_n {
        if k > 0 {
            add(&mut a, &mut b, &dyn_j, &[2 * k - 2, 2 * k - 1, 2 * k, 2 * k + 1], &qi, &DVector::zeros(2));
        }
        if k == 0 || k % 3 != 1 {
            add(&mut a, &mut b, &h, &[2 * k, 2 * k + 1], &ri, &DVector::from_element(1, zs[k]));
        }
    }
    let cov = a.clone().try_inverse().unwrap();
    let xhat = &cov * &b;
    for k in 0..=big_n {
        for i in 0..2 {
            let (xw, xs) = (xhat[2 * k + i], s.x[k][i]);
            assert!((xs - xw).abs() <= 1e-9 * xw.abs().max(1.0), "k {k} i {i}: {xs} vs {xw}");
            for j in 0..2 {
                let (pw, ps) = (cov[(2 * k + i, 2 * k + j)], s.p[k][(i, j)]);
                assert!((ps - pw).abs() <= 1e-9 * cov[(2 * k + i, 2 * k + i)], "k {k} P{i}{j}: {ps} vs {pw}");
            }
        }
    }
}

fn cv_model(n_axes: usize, dt: f64, qa: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = 2 * n_axes;
    let mut phi = DMatrix::identity(n, n);
    let mut q = DMatrix::zeros(n, n);
    for a in 0..n_axes {
        phi[(a, n_axes + a)] = dt;
        q[(a, a)] = qa * dt.powi(3) / 3.0;
        q[(a, n_axes + a)] = qa * dt * dt / 2.0;
        q[(n_axes + a, a)] = qa * dt * dt / 2.0;
        q[(n_axes + a, n_axes + a)] = qa * dt;
    }
    (phi, q)
}

/// The batch run gives the streaming numbers (batch and sequential updates); with Simpson
/// accumulation x and P agree to the accuracy of its Q.
#[test]
fn batch_run_equals_streaming() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
    let (phi, q) = cv_model(3, 0.01, 0.1);
    let n = 6;
    let big_n = 500;
    let t: Vec<f64> = (1..=big_n).map(|k| k as f64 * 0.01).collect();
    let phi_seq: Vec<f64> = (0..big_n).flat_map(|_| rm(&phi)).collect();
    let h = DMatrix::identity(n, n);
    let hr = rm(&h);
    let r = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.0, 1.0, 2.0, 0.01, 0.01, 0.02]));
    let rr = rm(&r);
    let zs: Vec<Vec<f64>> = (0..5).map(|_| (0..n).map(|_| randn(&mut rng)).collect()).collect();
    let meas: Vec<MeasurementRecord> = (0..5).map(|j| MeasurementRecord { epoch: 100 * (j + 1), z: &zs[j], h: &hr, r: &rr, label: "pv" }).collect();
    let p0 = DMatrix::identity(n, n) * 10.0;
    let mk = || KalmanFilter::new(0.0, DVector::from_element(n, 0.1), p0.clone(), Options { history: true, ..opts() }).unwrap();
    let mut stream = mk();
    for k in 1..=big_n {
        stream.predict_to(t[k - 1], &rm(&phi), &rm(&q)).unwrap();
        if k % 100 == 0 {
            stream.update(t[k - 1], &DVector::from_column_slice(&zs[k / 100 - 1]), &h, &r, "pv").unwrap();
        }
    }
    for (seq, acc) in [(false, Accumulation::None), (true, Accumulation::None), (false, Accumulation::Simpson)] {
        let mut f = mk();
        let rec = Record { t: &t, phi: &phi_seq, q_d: &rm(&q), measurements: meas.clone(), sequential: seq, accumulation: acc };
        let out = run(&mut f, &rec).unwrap();
        assert_eq!(out.epoch, vec![100, 200, 300, 400, 500]);
        let px = DVector::from_column_slice(&out.x_post[4 * n..]);
        let tol_p = if acc == Accumulation::None { 1e-12 } else { 1e-3 };
        // Simpson: measured 4.7e-3 (x) and 1.6e-4 (P), O(Δt/T) from Σ Q_d,k standing for ∫ Q_c
        let tol_x = if acc == Accumulation::None { 1e-10 } else { 1e-2 };
        assert!((f.x() - stream.x()).amax() < tol_x * stream.x().amax(), "{seq} {acc:?}: {} vs {}", f.x(), stream.x());
        assert_eq!(&px, f.x());
        assert!(rel(f.p(), stream.p()) < tol_p, "{seq} {acc:?}: {}", rel(f.p(), stream.p()));
        if acc == Accumulation::None && !seq {
            assert_eq!(f.history().len(), big_n + 1);
            let a = smooth(f.history()).unwrap();
            let b = smooth(stream.history()).unwrap();
            assert!((&a.x[0] - &b.x[0]).amax() < 1e-12 && rel(&a.p[0], &b.p[0]) < 1e-12);
        } else if acc == Accumulation::Simpson {
            assert_eq!(f.history().len(), 6);
        }
    }
}

/// Closed-loop batch: the record's residuals are those of the uncorrected navigation; the
/// corrections it returns, propagated and summed, equal the open-loop batch's estimate.
#[test]
fn batch_closed_loop_corrections_sum_to_the_open_loop_estimate() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let (phi, q) = cv_model(1, 0.1, 0.2);
    let big_n = 60;
    let t: Vec<f64> = (1..=big_n).map(|k| k as f64 * 0.1).collect();
    let phi_seq: Vec<f64> = (0..big_n).flat_map(|_| rm(&phi)).collect();
    let (h, r) = (vec![1.0, 0.0], vec![0.5]);
    let zs: Vec<[f64; 1]> = (0..big_n / 5).map(|_| [randn(&mut rng) + 2.0]).collect();
    let meas: Vec<MeasurementRecord> = zs.iter().enumerate().map(|(j, z)| MeasurementRecord { epoch: 5 * (j + 1), z, h: &h, r: &r, label: "p" }).collect();
    for acc in [Accumulation::None, Accumulation::Simpson] {
        let rec = Record { t: &t, phi: &phi_seq, q_d: &rm(&q), measurements: meas.clone(), sequential: false, accumulation: acc };
        let mut open = KalmanFilter::new(0.0, DVector::zeros(2), DMatrix::identity(2, 2), opts()).unwrap();
        let mut closed = KalmanFilter::new(0.0, DVector::zeros(2), DMatrix::identity(2, 2), Options { feedback: Feedback::Closed, ..opts() }).unwrap();
        let o = run(&mut open, &rec).unwrap();
        let c = run(&mut closed, &rec).unwrap();
        let mut s = DVector::zeros(2);
        let mut last = 0;
        for (j, &ep) in c.epoch.iter().enumerate() {
            for _ in last..ep {
                s = &phi * s;
            }
            last = ep;
            s += DVector::from_column_slice(&c.corrections[2 * j..2 * j + 2]);
            let xo = DVector::from_column_slice(&o.x_post[2 * j..2 * j + 2]);
            assert!((&s - &xo).amax() < 1e-12 * xo.amax().max(1.0), "{acc:?} epoch {ep}");
        }
        assert_eq!(closed.x().amax(), 0.0);
        assert!(rel(closed.p(), open.p()) < 1e-14);
    }
}

// ---------------------------------------------------------------- consistency (Monte Carlo)

/// 2-D constant-velocity model with known truth, 100 Monte Carlo runs: the run-averaged NEES
/// (filter and smoother) and NIS lie in their two-sided 95 % χ² bands at ≥ 90 % of the epochs
/// (95 % expected), their grand means in the 99.9 % band of the grand total, and the smoother's
/// RMS error is below the filter's.
#[test]
fn monte_carlo_nis_nees_consistency() {
    let (runs, big_n, dt) = (100usize, 100usize, 1.0);
    let (phi, q) = cv_model(2, dt, 0.05);
    let n = 4;
    let h = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    let r = DMatrix::identity(2, 2) * 4.0;
    let p0 = DMatrix::from_diagonal(&DVector::from_column_slice(&[25.0, 25.0, 1.0, 1.0]));
    let lq = q.clone().cholesky().unwrap().l();
    let lp = p0.clone().cholesky().unwrap().l();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let mut nees_f = vec![0.0; big_n + 1];
    let mut nees_s = vec![0.0; big_n + 1];
    let mut nis = vec![0.0; big_n + 1];
    let (mut se_f, mut se_s) = (0.0, 0.0);
    for _ in 0..runs {
        let mut xt = &lp * DVector::from_fn(n, |_, _| randn(&mut rng)); // truth, x̂0 = 0
        let mut f = KalmanFilter::new(0.0, DVector::zeros(n), p0.clone(), Options { history: true, ..opts() }).unwrap();
        let mut truth = vec![xt.clone()];
        for k in 0..=big_n {
            if k > 0 {
                xt = &phi * &xt + &lq * DVector::from_fn(n, |_, _| randn(&mut rng));
                f.predict_to(k as f64 * dt, &rm(&phi), &rm(&q)).unwrap();
                truth.push(xt.clone());
            }
            let z = &h * &xt + DVector::from_fn(2, |_, _| 2.0 * randn(&mut rng));
            let o = f.update(k as f64 * dt, &z, &h, &r, "p").unwrap();
            nis[k] += o.nis / runs as f64;
            let e = f.x() - &xt;
            nees_f[k] += (e.transpose() * f.p().clone().try_inverse().unwrap() * &e)[0] / runs as f64;
            se_f += e.norm_squared();
        }
        let s = smooth(f.history()).unwrap();
        for k in 0..=big_n {
            let e = &s.x[k] - &truth[k];
            nees_s[k] += (e.transpose() * s.p[k].clone().try_inverse().unwrap() * &e)[0] / runs as f64;
            se_s += e.norm_squared();
        }
    }
    let band = |dof: usize| (chi2_quantile(0.025, runs * dof).unwrap() / runs as f64, chi2_quantile(0.975, runs * dof).unwrap() / runs as f64);
    let inside = |v: &[f64], (lo, hi): (f64, f64)| v.iter().filter(|&&x| x >= lo && x <= hi).count() as f64 / v.len() as f64;
    let (fr_nees, fr_nis, fr_s) = (inside(&nees_f, band(n)), inside(&nis, band(2)), inside(&nees_s, band(n)));
    assert!(fr_nees >= 0.9 && fr_nis >= 0.9 && fr_s >= 0.9, "NEES {fr_nees} NIS {fr_nis} smoother NEES {fr_s}");
    let total = runs * (big_n + 1);
    for (v, dof) in [(&nees_f, n), (&nis, 2)] {
        let mean: f64 = v.iter().sum::<f64>() / (big_n + 1) as f64;
        let (lo, hi) = (chi2_quantile(0.0005, total * dof).unwrap() / total as f64, chi2_quantile(0.9995, total * dof).unwrap() / total as f64);
        assert!(mean >= lo && mean <= hi, "grand mean {mean} outside [{lo}, {hi}]");
    }
    // smoothed NEES is not χ²-independent over time; its grand mean must still be ≈ n
    let mean_s: f64 = nees_s.iter().sum::<f64>() / (big_n + 1) as f64;
    assert!((mean_s - n as f64).abs() < 0.25, "smoother NEES mean {mean_s}");
    let (rms_f, rms_s) = ((se_f / total as f64).sqrt(), (se_s / total as f64).sqrt());
    assert!(rms_s < 0.9 * rms_f, "smoother RMS {rms_s} vs filter {rms_f}");
}

// ---------------------------------------------------------------- UD

/// UD (Thornton + Bierman) equals the Joseph filter on a well-conditioned 12-state problem with
/// full Q_d and full R, to 1e-10 relative.
#[test]
fn ud_equals_joseph_when_well_conditioned() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    let n = 12;
    let p0 = spd(n, 0.5, &mut rng);
    let x0 = DVector::from_fn(n, |_, _| randn(&mut rng));
    let mut kf = KalmanFilter::new(0.0, x0.clone(), p0.clone(), opts()).unwrap();
    let mut ud = UdFilter::new(0.0, x0, &p0).unwrap();
    for k in 1..=60 {
        let phi = DMatrix::identity(n, n) + DMatrix::from_fn(n, n, |_, _| 0.05 * randn(&mut rng));
        let q = spd(n, 0.01, &mut rng) * 0.01;
        let t = k as f64;
        kf.predict_to(t, &rm(&phi), &rm(&q)).unwrap();
        ud.predict_to(t, &rm(&phi), &rm(&q)).unwrap();
        let m = 1 + k % 4;
        let h = DMatrix::from_fn(m, n, |_, _| randn(&mut rng));
        let r = spd(m, 0.2, &mut rng);
        let z = DVector::from_fn(m, |_, _| randn(&mut rng));
        kf.update(t, &z, &h, &r, "m").unwrap();
        ud.update(t, &z, &h, &r).unwrap();
        let e = rel(&ud.p(), kf.p());
        assert!(e < 1e-10, "k {k}: P rel {e}");
        assert!((ud.x() - kf.x()).amax() < 1e-10 * kf.x().amax().max(1.0), "k {k}");
    }
}

/// Exact posterior of the ill-conditioned example below, from the information form
/// `P = (I + Hᵀ H / δ²)⁻¹` in 60-digit arithmetic (mpmath 1.3, `mp.dps = 60`).
fn ill_conditioned_exact(d: f64) -> DMatrix<f64> {
    let v: [f64; 6] = if d == 1e-6 {
        [0.62500009375007031246, -0.37499990624992968754, -0.250000062499921875, 0.62500009375007031246, -0.250000062499921875, 0.49999987500003125002]
    } else {
        [0.62500000093750000703, -0.37499999906249999297, -0.25000000062499999219, 0.62500000093750000703, -0.25000000062499999219, 0.49999999875000000313]
    };
    DMatrix::from_row_slice(3, 3, &[v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5]])
}

/// The classic ill-conditioned update (Dyer & McReynolds 1969; Grewal & Andrews, *Kalman
/// Filtering*, the ill-conditioned example of the square-root chapter): P0 = I (3 states), two
/// very precise measurements `H = [[1, 1, 1], [1, 1, 1 + δ]]`, `R = δ² I`. The exact posterior
/// has eigenvalues ≈ 1, 0.75 and δ²/6.
///
/// * δ = 1e-6, batch update: the plain form `(I − KH) P` has a **negative eigenvalue**
///   (−2.9e-11; exact +1.7e-13): it is no longer a covariance. Joseph stays positive definite
///   (error 1e-8), UD is right to 3e-11.
/// * δ = 1e-8 (δ² below float64's ε relative to 1): the batch forms are refused (`H P Hᵀ + R` is
///   singular in float64); as sequential scalars, Joseph and plain both give a P wrong in the
///   first digit (variance of state 3: 0.40 and 0.58 instead of 0.50), their smallest eigenvalue
///   at round-off (1e-16, exact 1.7e-17). UD keeps D > 0 and P right to 1e-8.
///
/// We did not find a case in this example where our Joseph form gets a negative eigenvalue;
/// a Joseph implementation that forms `A = I − K H` explicitly (NumPy, `A @ P @ A.T + K R Kᵀ`)
/// gets a negative variance (−1.2) at δ = 1e-8.
#[test]
fn ud_keeps_positive_definiteness_where_covariance_forms_fail() {
    let eig_min = |p: &DMatrix<f64>| p.clone().symmetric_eigen().eigenvalues.min();
    let z = DVector::zeros(2);
    let h = |d: f64| DMatrix::from_row_slice(2, 3, &[1.0, 1.0, 1.0, 1.0, 1.0, 1.0 + d]);
    let filter = |form| KalmanFilter::new(0.0, DVector::zeros(3), DMatrix::identity(3, 3), Options { form, ..opts() }).unwrap();
    let ud_run = |d: f64| {
        let mut ud = UdFilter::new(0.0, DVector::zeros(3), &DMatrix::identity(3, 3)).unwrap();
        ud.update(0.0, &z, &h(d), &(DMatrix::identity(2, 2) * (d * d))).unwrap();
        assert!(ud.d().iter().all(|&v| v > 0.0), "D {:?}", ud.d());
        ud
    };
    // δ = 1e-6: the plain batch form loses positive definiteness
    let d = 1e-6;
    let exact = ill_conditioned_exact(d);
    let r = DMatrix::identity(2, 2) * (d * d);
    let mut plain = filter(UpdateForm::Plain);
    plain.update(0.0, &z, &h(d), &r, "m").unwrap();
    let mut joseph = filter(UpdateForm::Joseph);
    joseph.update(0.0, &z, &h(d), &r, "m").unwrap();
    assert!(eig_min(plain.p()) < -1e-12, "plain min eigenvalue {}", eig_min(plain.p()));
    assert!(eig_min(joseph.p()) > 0.0 && rel(joseph.p(), &exact) < 1e-7);
    assert!(rel(&ud_run(d).p(), &exact) < 1e-9);
    // δ = 1e-8: batch refused; sequential covariance forms wrong in the first digit; UD right
    let d = 1e-8;
    let exact = ill_conditioned_exact(d);
    let e = filter(UpdateForm::Joseph).update(0.0, &z, &h(d), &(DMatrix::identity(2, 2) * (d * d)), "m").unwrap_err().to_string();
    assert!(e.contains("not positive definite"), "{e}");
    for form in [UpdateForm::Joseph, UpdateForm::Plain] {
        let mut f = filter(form);
        f.update_sequential(0.0, &z, &h(d), &[d * d, d * d], "m").unwrap();
        assert!(rel(f.p(), &exact) > 0.1, "{form:?} was accurate: {}", f.p());
    }
    let e = rel(&ud_run(d).p(), &exact);
    assert!(e < 1e-7, "UD P rel error {e}");
}

// ---------------------------------------------------------------- measurement models

fn nav_true() -> NavState {
    let c = dcm_from_euler(&Euler { roll: 0.1, pitch: -0.2, yaw: 2.0 });
    NavState { lat: 0.7, lon: 0.2, alt: 120.0, v_n: [10.0, -3.0, 0.5], q_nb: quat_from_dcm(&c) }
}

/// The estimated state with error x (δr NED m, δv m/s, φ rad) relative to the truth.
fn perturbed(truth: &NavState, x: &[f64]) -> NavState {
    let r = Ellipsoid::WGS84.radii(truth.lat).unwrap();
    let c_true = schuler::attitude::dcm_from_quat(truth.q_nb);
    let c_est = dcm_from_rotvec(&Vector3::new(-x[6], -x[7], -x[8])) * c_true; // c_true = exp(φ) c_est
    NavState {
        lat: truth.lat + x[0] / (r.r_meridian + truth.alt),
        lon: truth.lon + x[1] / ((r.r_transverse + truth.alt) * truth.lat.cos()),
        alt: truth.alt - x[2],
        v_n: [truth.v_n[0] + x[3], truth.v_n[1] + x[4], truth.v_n[2] + x[5]],
        q_nb: quat_from_dcm(&c_est),
    }
}

/// `H` equals the central finite difference of the residual with respect to the error state,
/// and the residual vanishes at zero error (noise-free measurement of the truth).
fn check_model(model: &dyn MeasurementModel, n: usize, eps: &[f64; 3], tol: f64) {
    let truth = nav_true();
    let m0 = model.evaluate(&truth, n).unwrap();
    assert!(m0.z.amax() < 1e-9, "{}: z(0) = {}", m0.label, m0.z);
    for i in 0..9 {
        let e = eps[i / 3];
        let mut xp = vec![0.0; 9];
        let mut xm = vec![0.0; 9];
        xp[i] = e;
        xm[i] = -e;
        let zp = model.evaluate(&perturbed(&truth, &xp), n).unwrap().z;
        let zm = model.evaluate(&perturbed(&truth, &xm), n).unwrap().z;
        let col = (zp - zm) / (2.0 * e);
        for j in 0..col.len() {
            assert!((col[j] - m0.h[(j, i)]).abs() < tol, "{} H[{j},{i}] = {} vs FD {}", m0.label, m0.h[(j, i)], col[j]);
        }
    }
    assert!(m0.h.columns(9, n - 9).iter().all(|&v| v == 0.0));
}

#[test]
fn measurement_models_match_finite_differences() {
    let truth = nav_true();
    let c = schuler::attitude::dcm_from_quat(truth.q_nb);
    let l_b = [1.2, -0.4, 0.8];
    let w_b = [0.1, -0.05, 0.2];
    let l_n = c * Vector3::from(l_b);
    let r = Ellipsoid::WGS84.radii(truth.lat).unwrap();
    let pos = PositionFix {
        lat: truth.lat + l_n[0] / (r.r_meridian + truth.alt),
        lon: truth.lon + l_n[1] / ((r.r_transverse + truth.alt) * truth.lat.cos()),
        alt: truth.alt - l_n[2],
        sigma: [1.0, 1.0, 2.0],
        lever_arm_b: l_b,
    };
    let u_n = c * Vector3::from(w_b).cross(&Vector3::from(l_b));
    let vel = VelocityFix { v_n: [truth.v_n[0] + u_n[0], truth.v_n[1] + u_n[1], truth.v_n[2] + u_n[2]], sigma: [0.1; 3], lever_arm_b: l_b, w_ib_b: w_b };
    let att = AttitudeFix { c_nb: c, sigma: [1e-3; 3] };
    let e = schuler::attitude::euler_from_dcm(&c);
    let hdg = HeadingFix { yaw: e.yaw, sigma: 1e-2 };
    let hgt = HeightFix { alt: truth.alt, sigma: 0.5 };
    let eps = [1e-2, 1e-3, 1e-6];
    check_model(&pos, 15, &eps, 1e-6);
    check_model(&vel, 15, &eps, 1e-8);
    check_model(&att, 15, &eps, 1e-8);
    check_model(&hdg, 15, &eps, 1e-8);
    check_model(&hgt, 15, &eps, 1e-9);
    let still = NavState { v_n: [0.0; 3], ..truth };
    let zupt = ZeroVelocity { sigma: [0.01; 3] };
    let m = zupt.evaluate(&still, 9).unwrap();
    assert_eq!(m.z.amax(), 0.0);
    let moved = zupt.evaluate(&perturbed(&still, &[0.0, 0.0, 0.0, 0.3, -0.2, 0.1, 0.0, 0.0, 0.0]), 9).unwrap();
    assert!((&moved.h * DVector::from_column_slice(&[0.0, 0.0, 0.0, 0.3, -0.2, 0.1, 0.0, 0.0, 0.0]) - &moved.z).amax() < 1e-15);
    assert_eq!(m.r, DMatrix::identity(3, 3) * 1e-4);
    // refusals name the argument
    let err = PositionFix { sigma: [0.0, 1.0, 1.0], ..pos }.evaluate(&truth, 15).unwrap_err().to_string();
    assert!(err.contains("`sigma`"), "{err}");
    let err = pos.evaluate(&truth, 6).unwrap_err().to_string();
    assert!(err.contains("`n_states`"), "{err}");
    let err = AttitudeFix { c_nb: Matrix3::from_element(f64::NAN), sigma: [1e-3; 3] }.evaluate(&truth, 9).unwrap_err().to_string();
    assert!(err.contains("`c_nb`"), "{err}");
}

/// A 9-state filter with a position fix removes a known position error (sign check end to end).
#[test]
fn position_fix_estimates_the_error_with_the_right_sign() {
    let truth = nav_true();
    let x_err = [3.0, -2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let est = perturbed(&truth, &x_err);
    let fix = PositionFix { lat: truth.lat, lon: truth.lon, alt: truth.alt, sigma: [0.01; 3], lever_arm_b: [0.0; 3] };
    let mut f = KalmanFilter::new(0.0, DVector::zeros(9), DMatrix::identity(9, 9) * 100.0, opts()).unwrap();
    f.update_measurement(0.0, &fix.evaluate(&est, 9).unwrap()).unwrap();
    for i in 0..3 {
        assert!((f.x()[i] - x_err[i]).abs() < 1e-4, "{}", f.x());
    }
    let mut g = KalmanFilter::new(0.0, DVector::zeros(9), DMatrix::identity(9, 9) * 100.0, opts()).unwrap();
    g.update_model(0.0, &fix, &est).unwrap();
    assert_eq!(g.x(), f.x());
}

// ---------------------------------------------------------------- kernel timing (not a test)

/// Times `P ← Φ P Φᵀ + Q` for the 21-state INS-like Φ of `benchmarks/bench_filter.py` (its
/// sparsity, arbitrary values): the filter's sparse kernel, nalgebra dense `DMatrix`, and
/// nalgebra `SMatrix<f64, 21, 21>`. Run:
/// `cargo test -p schuler --release --test estimation_filter -- --ignored --nocapture`.
#[test]
#[ignore = "a timing run that prints microseconds per prediction, not a test: run it by hand with --ignored --nocapture"]
fn time_covariance_kernels() {
    use nalgebra::SMatrix;
    use schuler::estimation::kalman::{propagate_covariance, Scratch};
    use std::time::Instant;
    let n = 21;
    let mut f = DMatrix::<f64>::zeros(n, n);
    let blocks: [(usize, usize); 9] = [(0, 3), (3, 0), (3, 6), (3, 12), (3, 18), (6, 6), (6, 9), (6, 15), (9, 9)];
    for (k, &(r, c)) in blocks.iter().enumerate() {
        for i in 0..3 {
            for j in 0..3 {
                let diag_only = matches!((r, c), (0, 3) | (3, 0) | (9, 9));
                if !diag_only || i == j {
                    f[(r + i, c + j)] = 0.1 + 0.01 * (k * 9 + i * 3 + j) as f64;
                }
            }
        }
    }
    for i in 12..15 {
        f[(i, i)] = -1e-4;
    }
    let fd = &f * 0.01;
    let phi = DMatrix::identity(n, n) + &fd + &fd * &fd * 0.5;
    let nnz = phi.iter().filter(|&&v| v != 0.0).count();
    let q = DMatrix::from_diagonal_element(n, n, 1e-8);
    let a = DMatrix::from_fn(n, n, |i, j| ((i * 3 + j) as f64).sin());
    let p0 = &a * a.transpose() + DMatrix::identity(n, n);
    let reps = 200_000;
    let (phi_rm, q_rm) = (to_row_major(&phi), to_row_major(&q));
    let dense_phi: Vec<f64> = phi_rm.iter().map(|&v| if v == 0.0 { 1e-300 } else { v }).collect();
    let mut s = Scratch::new(n);
    // one step of each against the plain product
    let want = &phi * &p0 * phi.transpose() + &q;
    for ph in [&phi_rm, &dense_phi] {
        let mut p = p0.clone();
        propagate_covariance(&mut p, ph, &q_rm, &mut s);
        assert!(rel(&p, &want) < 1e-13);
    }
    // the P is reset every 100 steps (Φ's growth would overflow over 200 000)
    let time = |ph: &Vec<f64>, s: &mut Scratch| {
        let mut p = p0.clone();
        let t0 = Instant::now();
        for k in 0..reps {
            if k % 100 == 0 {
                p.copy_from(&p0);
            }
            propagate_covariance(&mut p, ph, &q_rm, s);
        }
        t0.elapsed().as_secs_f64() / reps as f64
    };
    let sparse = time(&phi_rm, &mut s);
    let dense = time(&dense_phi, &mut s);
    let sphi = SMatrix::<f64, 21, 21>::from_column_slice(phi.as_slice());
    let sq = SMatrix::<f64, 21, 21>::from_column_slice(q.as_slice());
    let sp0 = SMatrix::<f64, 21, 21>::from_column_slice(p0.as_slice());
    let mut sp = sp0;
    let t0 = Instant::now();
    for k in 0..reps {
        if k % 100 == 0 {
            sp = sp0;
        }
        sp = sphi * sp * sphi.transpose() + sq;
    }
    let fixed = t0.elapsed().as_secs_f64() / reps as f64;
    assert!(sp.iter().all(|v| v.is_finite()));
    // the error model of `estimation::error_model` (21 states), Φ from `discretize::transition`
    use schuler::estimation::discretize::transition;
    use schuler::estimation::error_model::{ErrorModel, NominalState};
    use schuler::estimation::state::{BiasModel, BlockKind, StateLayout};
    let layout = StateLayout::nav()
        .with(BlockKind::GyroBias(BiasModel::RandomWalk))
        .and_then(|l| l.with(BlockKind::AccelBias(BiasModel::RandomWalk)))
        .and_then(|l| l.with(BlockKind::GyroScale))
        .and_then(|l| l.with(BlockKind::AccelScale))
        .unwrap();
    let model = ErrorModel::new(layout, schuler::strapdown::VerticalChannel::Free, 0.7, 100.0).unwrap();
    let nom = NominalState {
        lat: 0.7,
        alt: 100.0,
        v_n: Vector3::new(50.0, 20.0, 0.0),
        c_nb: dcm_from_euler(&Euler { roll: 0.1, pitch: 0.05, yaw: 1.0 }),
        f_b: Vector3::new(0.3, 0.2, -9.8),
        w_b: Vector3::new(1e-3, 2e-3, 1e-2),
    };
    let phi_em = transition(&model.f(&nom).unwrap(), 0.01).unwrap();
    let nnz_em = phi_em.iter().filter(|&&v| v != 0.0).count();
    let em_rm = to_row_major(&phi_em);
    let mut pe = p0.clone();
    propagate_covariance(&mut pe, &em_rm, &q_rm, &mut s);
    assert!(rel(&pe, &(&phi_em * &p0 * phi_em.transpose() + &q)) < 1e-13);
    let em = time(&em_rm, &mut s);
    println!("error_model Φ (21 states, moving): non-zeros {nnz_em}/441, sparse kernel {:.2} us", em * 1e6);
    println!("Phi non-zeros {nnz}/441; per predict: sparse kernel {:.2} us, dense DMatrix {:.2} us, SMatrix<21,21> {:.2} us", sparse * 1e6, dense * 1e6, fixed * 1e6);
}
