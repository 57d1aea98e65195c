//! Criterion benchmarks of the batched attitude and earth kernels (items per second).
//! `cargo bench -p schuler --bench kernels`. The Python-side table is `python -m schuler.bench`.
//!
//! Instruction counts (the machine is shared, wall time is noisy): with `SCHULER_KERNEL_ONCE`
//! set to a kernel name (or `none`), the binary builds the same inputs, runs that kernel once
//! over `N` items and exits, so that
//! `(Ir(kernel) − Ir(none)) / N` under `valgrind --tool=callgrind` is the cost per item
//! (`scripts`-free recipe in `docs/performance.md`).

use criterion::{BenchmarkId, Criterion, Throughput};
use schuler::attitude::batch;
use schuler::earth::normal_gravity::NormalGravity;
use schuler::earth::Ellipsoid;
use std::hint::black_box;

const N: usize = 100_000;

/// Deterministic pseudo-random numbers in [0, 1) (a small LCG: benchmarks need no statistics).
fn uniform(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        })
        .collect()
}

fn scaled(n: usize, seed: u64, lo: f64, hi: f64) -> Vec<f64> {
    uniform(n, seed)
        .into_iter()
        .map(|u| lo + (hi - lo) * u)
        .collect()
}

/// Inputs of every kernel (the same in the criterion and the instruction-count modes).
struct Data {
    roll: Vec<f64>,
    pitch: Vec<f64>,
    yaw: Vec<f64>,
    dcm: Vec<f64>,
    quat: Vec<f64>,
    rv: Vec<f64>,
    omega: Vec<f64>,
    lat: Vec<f64>,
    alt: Vec<f64>,
    lla: Vec<f64>,
    r_e: Vec<f64>,
}

impl Data {
    fn new() -> Data {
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
        let lat = scaled(N, 5, -1.57, 1.57);
        let lon = scaled(N, 6, -std::f64::consts::PI, std::f64::consts::PI);
        let alt = scaled(N, 7, -1000.0, 100_000.0);
        let lla: Vec<f64> = (0..N).flat_map(|k| [lat[k], lon[k], alt[k]]).collect();
        let mut r_e = vec![0.0; 3 * N];
        Ellipsoid::WGS84.lla_to_ecef_batch(&lla, &mut r_e).unwrap();
        Data {
            roll,
            pitch,
            yaw,
            dcm,
            quat,
            rv,
            omega,
            lat,
            alt,
            lla,
            r_e,
        }
    }
}

/// Output buffers, one per row width.
struct Out {
    o9: Vec<f64>,
    o4: Vec<f64>,
    o3: Vec<f64>,
}

type Kernel = fn(&Data, &mut Out);

/// (group, name, kernel): every batched kernel benchmarked, on `N` items.
const KERNELS: &[(&str, &str, Kernel)] = &[
    ("attitude", "dcm_from_euler", |d, o| {
        batch::dcm_from_euler_batch(&d.roll, &d.pitch, &d.yaw, &mut o.o9).unwrap()
    }),
    ("attitude", "quat_from_dcm", |d, o| {
        batch::quat_from_dcm_batch(&d.dcm, &mut o.o4).unwrap()
    }),
    ("attitude", "dcm_from_quat", |d, o| {
        batch::dcm_from_quat_batch(&d.quat, &mut o.o9).unwrap()
    }),
    ("attitude", "quat_from_rotvec", |d, o| {
        batch::quat_from_rotvec_batch(&d.rv, &mut o.o4).unwrap()
    }),
    ("attitude", "rotvec_from_quat", |d, o| {
        batch::rotvec_from_quat_batch(&d.quat, &mut o.o3).unwrap()
    }),
    ("attitude", "quat_multiply", |d, o| {
        batch::quat_multiply_batch(&d.quat, &d.quat, &mut o.o4).unwrap()
    }),
    ("attitude", "bortz_rate", |d, o| {
        batch::bortz_rate_batch(&d.rv, &d.omega, &mut o.o3).unwrap()
    }),
    ("earth", "lla_to_ecef", |d, o| {
        Ellipsoid::WGS84
            .lla_to_ecef_batch(&d.lla, &mut o.o3)
            .unwrap()
    }),
    ("earth", "ecef_to_lla", |d, o| {
        Ellipsoid::WGS84
            .ecef_to_lla_batch(&d.r_e, &mut o.o3)
            .unwrap()
    }),
    ("earth", "normal_gravity_n", |d, o| {
        NormalGravity::wgs84()
            .gravity_n_batch(&d.lat, &d.alt, &mut o.o3)
            .unwrap()
    }),
    ("earth", "normal_gravitation_e", |d, o| {
        NormalGravity::wgs84()
            .gravitation_e_batch(&d.r_e, &mut o.o3)
            .unwrap()
    }),
];

fn outputs() -> Out {
    Out {
        o9: vec![0.0; 9 * N],
        o4: vec![0.0; 4 * N],
        o3: vec![0.0; 3 * N],
    }
}

fn criterion_run(c: &mut Criterion, data: &Data) {
    let mut out = outputs();
    for group in ["attitude", "earth"] {
        let mut g = c.benchmark_group(group);
        g.throughput(Throughput::Elements(N as u64));
        for (_, name, k) in KERNELS.iter().filter(|k| k.0 == group) {
            g.bench_function(BenchmarkId::new(*name, N), |b| {
                b.iter(|| k(black_box(data), &mut out))
            });
        }
        g.finish();
    }
}

fn main() {
    let data = Data::new();
    if let Ok(name) = std::env::var("SCHULER_KERNEL_ONCE") {
        let mut out = outputs();
        match KERNELS.iter().find(|k| k.1 == name) {
            Some((_, _, k)) => k(black_box(&data), &mut out),
            None if name == "none" => {}
            None => panic!("unknown kernel {name}"),
        }
        black_box(&out);
        return;
    }
    let mut c = Criterion::default()
        .sample_size(20)
        .measurement_time(std::time::Duration::from_secs(2))
        .configure_from_args();
    criterion_run(&mut c, &data);
    c.final_summary();
}
