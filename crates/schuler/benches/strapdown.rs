//! Strapdown throughput: NED mechanization, two-sample coning and sculling (previous
//! interval, 1 sub-sample), batch API and streaming `Navigator::step`, 100 Hz level flight.
//! Reported as elements (samples) per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use schuler::attitude::Quat;
use schuler::earth::normal_gravity::NormalGravity;
use schuler::earth::Ellipsoid;
use schuler::strapdown::{integrate, Coning, Config, NavState, Navigator, VerticalChannel};

/// Level flight at 100 m/s: the at-rest increments at the start (earth rate, gravity) plus
/// zero-mean wobbles of ±3 mrad and ±0.3 m/s², so the state stays realistic for the whole run.
fn inputs(n: usize, dt: f64, lat: f64, alt: f64) -> (Vec<f64>, Vec<f64>) {
    let w = Ellipsoid::WGS84.earth_rate_n(lat).unwrap();
    let g = NormalGravity::wgs84().gravity_n(lat, alt).unwrap();
    let (mut th, mut dv) = (Vec::with_capacity(3 * n), Vec::with_capacity(3 * n));
    for k in 0..n {
        let t = k as f64 * dt;
        th.extend_from_slice(&[(w[0] + 1e-3 * (0.3 * t).sin()) * dt, 2e-3 * (0.7 * t).cos() * dt, (w[2] + 1e-3 * (0.2 * t).cos()) * dt]);
        dv.extend_from_slice(&[(-g[0] + 0.3 * (0.1 * t).sin()) * dt, 0.2 * (0.05 * t).cos() * dt, -g[2] * dt]);
    }
    (th, dv)
}

fn bench(c: &mut Criterion) {
    let n = 200_000;
    let dt = 0.01;
    let (th, dv) = inputs(n, dt, 0.7, 100.0);
    let init = NavState { lat: 0.7, lon: 0.2, alt: 100.0, v_n: [100.0, 20.0, 0.0], q_nb: Quat::IDENTITY };
    // vertical channel held by a perfect altimeter (free, it would diverge within the run and
    // the benchmark would measure a vehicle falling through the earth)
    let cfg = Config { coning: Coning::TwoSample, vertical: VerticalChannel::Altimeter { tau: 100.0 }, ..Config::default() };
    let altim = vec![100.0; n];
    let mut g = c.benchmark_group("strapdown");
    g.throughput(Throughput::Elements(n as u64));
    g.sample_size(10);
    g.bench_function("ned_two_sample_batch_every100", |b| {
        b.iter(|| integrate(cfg, init, &[dt], &th, &dv, Some(&altim), 100, false).unwrap())
    });
    g.bench_function("ned_two_sample_batch_every1", |b| b.iter(|| integrate(cfg, init, &[dt], &th, &dv, Some(&altim), 1, false).unwrap()));
    g.bench_function("ned_two_sample_streaming_step", |b| {
        b.iter(|| {
            let mut nav = Navigator::new(cfg, init).unwrap();
            for k in 0..n {
                nav.step_with_altimeter(dt, &th[3 * k..3 * k + 3], &dv[3 * k..3 * k + 3], Some(100.0)).unwrap();
            }
            nav.time()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
