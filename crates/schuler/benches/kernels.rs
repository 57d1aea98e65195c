//! Criterion benchmarks of the batched attitude and earth kernels (items per second).
//! `cargo bench -p schuler --bench kernels`. The Python-side table is `python -m schuler.bench`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use schuler::attitude::batch;
use schuler::earth::normal_gravity::NormalGravity;
use schuler::earth::Ellipsoid;

const N: usize = 100_000;

/// Deterministic pseudo-random numbers in [0, 1) (a small LCG: benchmarks need no statistics).
fn uniform(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

fn scaled(n: usize, seed: u64, lo: f64, hi: f64) -> Vec<f64> {
    uniform(n, seed).into_iter().map(|u| lo + (hi - lo) * u).collect()
}

fn attitude(c: &mut Criterion) {
    let roll = scaled(N, 1, -3.1, 3.1);
    let pitch = scaled(N, 2, -1.5, 1.5);
    let yaw = scaled(N, 3, -3.1, 3.1);
    let mut dcm = vec![0.0; 9 * N];
    batch::dcm_from_euler_batch(&roll, &pitch, &yaw, &mut dcm).unwrap();
    let mut quat = vec![0.0; 4 * N];
    batch::quat_from_dcm_batch(&dcm, &mut quat).unwrap();
    let mut rv = vec![0.0; 3 * N];
    batch::rotvec_from_quat_batch(&quat, &mut rv).unwrap();
    let omega = scaled(3 * N, 4, -1.0, 1.0);

    let mut g = c.benchmark_group("attitude");
    g.throughput(Throughput::Elements(N as u64));
    let mut out9 = vec![0.0; 9 * N];
    let mut out4 = vec![0.0; 4 * N];
    let mut out3 = vec![0.0; 3 * N];
    g.bench_function(BenchmarkId::new("dcm_from_euler", N), |b| {
        b.iter(|| batch::dcm_from_euler_batch(&roll, &pitch, &yaw, &mut out9).unwrap())
    });
    g.bench_function(BenchmarkId::new("quat_from_dcm", N), |b| {
        b.iter(|| batch::quat_from_dcm_batch(&dcm, &mut out4).unwrap())
    });
    g.bench_function(BenchmarkId::new("dcm_from_quat", N), |b| {
        b.iter(|| batch::dcm_from_quat_batch(&quat, &mut out9).unwrap())
    });
    g.bench_function(BenchmarkId::new("rotvec_from_quat", N), |b| {
        b.iter(|| batch::rotvec_from_quat_batch(&quat, &mut out3).unwrap())
    });
    g.bench_function(BenchmarkId::new("quat_multiply", N), |b| {
        b.iter(|| batch::quat_multiply_batch(&quat, &quat, &mut out4).unwrap())
    });
    g.bench_function(BenchmarkId::new("bortz_rate", N), |b| {
        b.iter(|| batch::bortz_rate_batch(&rv, &omega, &mut out3).unwrap())
    });
    g.finish();
}

fn earth(c: &mut Criterion) {
    let wgs84 = Ellipsoid::WGS84;
    let lat = scaled(N, 5, -1.57, 1.57);
    let lon = scaled(N, 6, -3.14, 3.14);
    let alt = scaled(N, 7, -1000.0, 100_000.0);
    let lla: Vec<f64> = (0..N).flat_map(|k| [lat[k], lon[k], alt[k]]).collect();
    let mut r_e = vec![0.0; 3 * N];
    wgs84.lla_to_ecef_batch(&lla, &mut r_e).unwrap();
    let gravity = NormalGravity::wgs84();

    let mut g = c.benchmark_group("earth");
    g.throughput(Throughput::Elements(N as u64));
    let mut out3 = vec![0.0; 3 * N];
    g.bench_function(BenchmarkId::new("lla_to_ecef", N), |b| {
        b.iter(|| wgs84.lla_to_ecef_batch(&lla, &mut out3).unwrap())
    });
    g.bench_function(BenchmarkId::new("ecef_to_lla", N), |b| {
        b.iter(|| wgs84.ecef_to_lla_batch(&r_e, &mut out3).unwrap())
    });
    g.bench_function(BenchmarkId::new("normal_gravity_n", N), |b| {
        b.iter(|| gravity.gravity_n_batch(&lat, &alt, &mut out3).unwrap())
    });
    g.bench_function(BenchmarkId::new("normal_gravitation_e", N), |b| {
        b.iter(|| gravity.gravitation_e_batch(&r_e, &mut out3).unwrap())
    });
    g.finish();
}

criterion_group! {
    name = kernels;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(2));
    targets = attitude, earth
}
criterion_main!(kernels);
