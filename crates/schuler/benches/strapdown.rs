//! Strapdown throughput: NED mechanization, two-sample coning and sculling (previous
//! interval, 1 sub-sample), batch API and streaming `Navigator::step`, 100 Hz level flight with
//! a perfect altimeter. Reported as elements (samples) per second:
//! `cargo bench -p schuler --bench strapdown`.
//!
//! Instruction counts (the machine is shared, wall time is noisy): with
//! `SCHULER_STRAPDOWN_ONCE` set to `batch`, `batch_every1`, `into_every1` (the Python binding's
//! path: rows into caller-owned arrays plus the Euler pass), `step` or `none`, the binary builds
//! the same inputs, runs that form once over `N` samples and exits, so
//! `(Ir(form) − Ir(none)) / N` under `valgrind --tool=callgrind` is the cost per step
//! (recipe in `docs/strapdown.md`, Problem 3.14).

use criterion::{Criterion, Throughput};
use schuler::attitude::Quat;
use schuler::earth::normal_gravity::NormalGravity;
use schuler::earth::Ellipsoid;
use schuler::strapdown::{euler_rows, integrate, integrate_into, output_rows, Coning, Config, NavState, Navigator, SolutionRows, VerticalChannel};
use std::hint::black_box;

const N: usize = 200_000;
const DT: f64 = 0.01;
const ALT: f64 = 100.0;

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

struct Data {
    th: Vec<f64>,
    dv: Vec<f64>,
    altim: Vec<f64>,
    init: NavState,
    cfg: Config,
}

impl Data {
    fn new() -> Data {
        let (th, dv) = inputs(N, DT, 0.7, ALT);
        let init = NavState { lat: 0.7, lon: 0.2, alt: ALT, v_n: [100.0, 20.0, 0.0], q_nb: Quat::IDENTITY };
        // vertical channel held by a perfect altimeter (free, it would diverge within the run and
        // the benchmark would measure a vehicle falling through the earth)
        let cfg = Config { coning: Coning::TwoSample, vertical: VerticalChannel::Altimeter { tau: 100.0 }, ..Config::default() };
        Data { th, dv, altim: vec![ALT; N], init, cfg }
    }

    fn batch(&self, output_every: usize) -> usize {
        integrate(self.cfg, self.init, &[DT], &self.th, &self.dv, Some(&self.altim), output_every, false).unwrap().len()
    }

    /// What the Python binding runs: rows written into caller-owned arrays, then the Euler pass.
    fn into_arrays(&self, output_every: usize) -> f64 {
        let rows = output_rows(N, 1, output_every);
        let (mut t, mut lat, mut lon, mut alt, mut v, mut q) = (vec![0.0; rows], vec![0.0; rows], vec![0.0; rows], vec![0.0; rows], vec![0.0; 3 * rows], vec![0.0; 4 * rows]);
        let mut out = SolutionRows { t: &mut t, lat: &mut lat, lon: &mut lon, alt: &mut alt, v_n: &mut v, q_nb: &mut q };
        integrate_into(self.cfg, self.init, &[DT], &self.th, &self.dv, Some(&self.altim), output_every, &mut out).unwrap();
        let (mut r, mut p, mut y) = (vec![0.0; rows], vec![0.0; rows], vec![0.0; rows]);
        euler_rows(&q, &mut r, &mut p, &mut y);
        r[rows - 1] + lat[rows - 1]
    }

    fn streaming(&self) -> f64 {
        let mut nav = Navigator::new(self.cfg, self.init).unwrap();
        for k in 0..N {
            nav.step_with_altimeter(DT, &self.th[3 * k..3 * k + 3], &self.dv[3 * k..3 * k + 3], Some(ALT)).unwrap();
        }
        nav.time()
    }
}

fn main() {
    let data = Data::new();
    if let Ok(mode) = std::env::var("SCHULER_STRAPDOWN_ONCE") {
        match mode.as_str() {
            "batch" => drop(black_box(data.batch(100))),
            "batch_every1" => drop(black_box(data.batch(1))),
            "into_every1" => drop(black_box(data.into_arrays(1))),
            "step" => drop(black_box(data.streaming())),
            "none" => {}
            _ => panic!("unknown mode {mode}; expected batch, batch_every1, into_every1, step or none"),
        }
        return;
    }
    let mut c = Criterion::default().sample_size(10).configure_from_args();
    let mut g = c.benchmark_group("strapdown");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("ned_two_sample_batch_every100", |b| b.iter(|| data.batch(100)));
    g.bench_function("ned_two_sample_batch_every1", |b| b.iter(|| data.batch(1)));
    g.bench_function("ned_two_sample_into_arrays_every1_with_euler", |b| b.iter(|| data.into_arrays(1)));
    g.bench_function("ned_two_sample_streaming_step", |b| b.iter(|| data.streaming()));
    g.finish();
    c.final_summary();
}
