//! Allan-family deviations (overlapping and non-overlapping Allan, modified Allan, overlapping
//! and non-overlapping Hadamard, time, total), computed from the phase (integrated rate) in O(N)
//! per averaging factor.
//!
//! Definitions (NIST SP1065 eqs. 11, 14, 18), with `N` phase points `x_i`, `τ = m·dt`:
//!
//! ```text
//! AVAR(τ)  = Σ_{i=0}^{N-2m-1} (x_{i+2m} − 2x_{i+m} + x_i)²                      / (2 τ² (N−2m))
//! MVAR(τ)  = Σ_{j=0}^{N-3m}   (Σ_{i=j}^{j+m-1} x_{i+2m} − 2x_{i+m} + x_i)²      / (2 m² τ² (N−3m+1))
//! HVAR(τ)  = Σ_{i=0}^{N-3m-1} (x_{i+3m} − 3x_{i+2m} + 3x_{i+m} − x_i)²          / (6 τ² (N−3m))
//! TVAR(τ)  = τ²/3 · MVAR(τ)                                                          (eq. 17)
//! TOTVAR(τ) = Σ_{i=1}^{N-2} (x*_{i−m} − 2x_i + x*_{i+m})²                          / (2 τ² (N−2))
//! ```
//!
//! with `x*` the phase reflected about both ends (eq. 25, [`Deviation::Total`]); the
//! non-overlapping AVAR and HVAR sum over the starts `0, m, 2m, …` only. The parabolic
//! variance ([`Deviation::Parabolic`]) and the standard deviation of window means are
//! documented at their sums below.
//!
//! For rate samples `y_k` (rad/s, m/s², …) the phase is `x_0 = 0`, `x_{k+1} = x_k + y_k·dt`, so
//! `(x_{i+m} − x_i)/τ` is the mean rate over `[i·dt, i·dt + τ)` and the deviations come out in
//! the units of `y`.

use super::row_sums;
use crate::error::{Error, Result};

/// Which deviation to compute (NIST SP1065 §5.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Deviation {
    /// Overlapping Allan deviation (second difference of the phase, every start).
    Allan,
    /// Modified Allan deviation (second difference of phase averaged over `m` starts).
    Modified,
    /// Overlapping Hadamard deviation (third difference of the phase; insensitive to a rate ramp).
    Hadamard,
    /// Non-overlapping Allan deviation (starts `0, m, 2m, …`; the original definition).
    AllanNonOverlapping,
    /// Non-overlapping Hadamard deviation (starts `0, m, 2m, …`).
    HadamardNonOverlapping,
    /// Time deviation `TDEV = τ/√3 · MDEV` (phase units: rad, m/s, s).
    Time,
    /// Total deviation: overlapping Allan of the phase extended by reflection at both ends.
    Total,
    /// Parabolic deviation (Vernotte et al. 2016): least-squares frequency estimates over
    /// adjacent windows, overlapping; equals the Allan deviation at m = 1.
    Parabolic,
    /// Sample standard deviation (N−1 denominator) of the means over non-overlapping windows.
    StdDev,
    /// Hadamard total deviation (SP1065 §5.2.14), without bias correction; HDEV at m = 1.
    HadamardTotal,
}

impl Deviation {
    /// Every deviation and the name the bindings use for it.
    pub const NAMES: [(&'static str, Deviation); 10] = [
        ("adev", Self::Allan),
        ("mdev", Self::Modified),
        ("hdev", Self::Hadamard),
        ("adev_nonoverlapping", Self::AllanNonOverlapping),
        ("hdev_nonoverlapping", Self::HadamardNonOverlapping),
        ("tdev", Self::Time),
        ("totdev", Self::Total),
        ("pdev", Self::Parabolic),
        ("stddev", Self::StdDev),
        ("htotdev", Self::HadamardTotal),
    ];

    /// Parses one of the names in [`Deviation::NAMES`].
    pub fn from_name(arg: &'static str, name: &str) -> Result<Self> {
        match Self::NAMES.iter().find(|(n, _)| *n == name) {
            Some(&(_, kind)) => Ok(kind),
            None => {
                let all: Vec<&str> = Self::NAMES.iter().map(|(n, _)| *n).collect();
                Err(Error::OutOfRange { arg, message: format!("expected one of {}, got {name:?}", all.join(", ")) })
            }
        }
    }

    /// Order of the phase difference: 3 for the Hadamard deviations, else 2.
    pub fn order(self) -> usize {
        match self {
            Self::Hadamard | Self::HadamardNonOverlapping | Self::HadamardTotal => 3,
            _ => 2,
        }
    }

    /// Whether consecutive terms start one sample apart (`false`: `m` apart).
    pub fn overlapping(self) -> bool {
        !matches!(self, Self::AllanNonOverlapping | Self::HadamardNonOverlapping)
    }

    /// Largest averaging factor usable with `n_phase` phase points (at least one term).
    pub fn max_m(self, n_phase: usize) -> usize {
        match self {
            Self::Allan | Self::AllanNonOverlapping | Self::Total | Self::Parabolic | Self::StdDev => n_phase.saturating_sub(1) / 2,
            Self::Modified | Self::Time | Self::Hadamard | Self::HadamardNonOverlapping | Self::HadamardTotal => n_phase.saturating_sub(1) / 3,
        }
    }

    /// Number of squared terms averaged at factor `m`: `N−2m` (Allan, parabolic), `N−3m+1`
    /// (modified, time), `N−3m`, `⌊(N−1)/m⌋ − 1`, `⌊(N−1)/m⌋ − 2` (non-overlapping), `N−2`
    /// (total), `⌊(N−1)/m⌋` windows (standard deviation), `N−3m` subsequences (Hadamard total);
    /// 0 if invalid.
    pub fn terms(self, n_phase: usize, m: usize) -> usize {
        if m == 0 || m > self.max_m(n_phase) {
            return 0;
        }
        match self {
            Self::Allan | Self::Parabolic => n_phase - 2 * m,
            Self::StdDev => (n_phase - 1) / m,
            Self::Modified | Self::Time => n_phase + 1 - 3 * m,
            Self::Hadamard | Self::HadamardTotal => n_phase - 3 * m,
            Self::AllanNonOverlapping => (n_phase - 1) / m - 1,
            Self::HadamardNonOverlapping => (n_phase - 1) / m - 2,
            Self::Total => n_phase - 2,
        }
    }
}

/// Refuses `dt` that is not finite and positive.
pub(crate) fn check_dt(dt: f64) -> Result<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(Error::OutOfRange {
            arg: "dt",
            message: format!("sampling interval must be finite and > 0 s, got {dt}"),
        })
    }
}

/// Refuses averaging factors outside `1..=max_m` for `n_phase` phase points.
fn check_m(kind: Deviation, n_phase: usize, m: &[usize]) -> Result<()> {
    let max = kind.max_m(n_phase);
    if max == 0 {
        let need = if kind.max_m(3) >= 1 { 3 } else { 4 }; // 2m+1 or 3m+1 points at m = 1
        return Err(Error::Shape {
            arg: "samples",
            expected: format!("at least {need} phase points ({} rate samples)", need - 1),
            got: format!("{n_phase} phase points"),
        });
    }
    match m.iter().find(|&&v| v == 0 || v > max) {
        None => Ok(()),
        Some(bad) => Err(Error::OutOfRange {
            arg: "taus",
            message: format!("averaging factor m = tau/dt must lie in 1..={max} for {n_phase} phase points, got {bad}"),
        }),
    }
}

/// Lanes of independent accumulators: lets the compiler vectorise the sums of squares.
const LANES: usize = 16;
/// Block length over which the lanes are summed before a compensated add into the total.
const BLOCK: usize = 1 << 12;

/// Neumaier-compensated `total += v`.
#[inline]
pub(super) fn neumaier(total: &mut f64, comp: &mut f64, v: f64) {
    let t = *total + v;
    if total.abs() >= v.abs() {
        *comp += (*total - t) + v;
    } else {
        *comp += (v - t) + *total;
    }
    *total = t;
}

/// Σ (c_i − 2 b_i + a_i)² over equal-length slices.
#[inline(always)]
fn block_sum_d2(a: &[f64], b: &[f64], c: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let (a8, b8, c8) = (a.chunks_exact(LANES), b.chunks_exact(LANES), c.chunks_exact(LANES));
    let (ar, br, cr) = (a8.remainder(), b8.remainder(), c8.remainder());
    for ((a, b), c) in a8.zip(b8).zip(c8) {
        for j in 0..LANES {
            let d = c[j] - 2.0 * b[j] + a[j];
            acc[j] += d * d;
        }
    }
    for ((a, b), c) in ar.iter().zip(br).zip(cr) {
        let d = c - 2.0 * b + a;
        acc[0] += d * d;
    }
    acc.iter().sum()
}

/// Σ (d_i − 3 c_i + 3 b_i − a_i)² over equal-length slices.
#[inline(always)]
fn block_sum_d3(a: &[f64], b: &[f64], c: &[f64], d: &[f64]) -> f64 {
    let mut acc = [0.0f64; LANES];
    let (a8, b8, c8, d8) = (a.chunks_exact(LANES), b.chunks_exact(LANES), c.chunks_exact(LANES), d.chunks_exact(LANES));
    let (ar, br, cr, dr) = (a8.remainder(), b8.remainder(), c8.remainder(), d8.remainder());
    for (((a, b), c), d) in a8.zip(b8).zip(c8).zip(d8) {
        for j in 0..LANES {
            let e = d[j] - 3.0 * c[j] + 3.0 * b[j] - a[j];
            acc[j] += e * e;
        }
    }
    for (((a, b), c), d) in ar.iter().zip(br).zip(cr).zip(dr) {
        let e = d - 3.0 * c + 3.0 * b - a;
        acc[0] += e * e;
    }
    acc.iter().sum()
}

/// Σ_i (x_{i+2m} − 2x_{i+m} + x_i)² (order 2) or Σ_i (x_{i+3m} − 3x_{i+2m} + 3x_{i+m} − x_i)²
/// (order 3) over every valid start i, for every factor in `m` at once.
///
/// The loops run tile of starts outer, factor inner: the tile `x[s..s+BLOCK]` is read from
/// memory once and reused from cache by every factor, and for small factors the shifted tiles
/// overlap it too, so a grid of ~100 factors costs far fewer than 100 passes over memory.
fn sum_sq_tiled(x: &[f64], m: &[usize], order: usize) -> Vec<f64> {
    let kernel = select_kernel();
    let mut total = vec![0.0; m.len()];
    let mut comp = vec![0.0; m.len()];
    let mut s = 0;
    while s < x.len() {
        let mut any = false;
        for (t, &mt) in m.iter().enumerate() {
            let len = x.len() - order * mt;
            if s >= len {
                continue;
            }
            any = true;
            let e = (s + BLOCK).min(len);
            let v = kernel(x, s, e, mt, order);
            neumaier(&mut total[t], &mut comp[t], v);
        }
        if !any {
            break;
        }
        s += BLOCK;
    }
    total.iter().zip(&comp).map(|(t, c)| t + c).collect()
}

/// Block sum for starts `s..e` at factor `m` of the given difference order.
pub(super) type Kernel = fn(&[f64], usize, usize, usize, usize) -> f64;

#[inline(always)]
fn kernel_generic(x: &[f64], s: usize, e: usize, m: usize, order: usize) -> f64 {
    if order == 2 {
        block_sum_d2(&x[s..e], &x[s + m..e + m], &x[s + 2 * m..e + 2 * m])
    } else {
        block_sum_d3(&x[s..e], &x[s + m..e + m], &x[s + 2 * m..e + 2 * m], &x[s + 3 * m..e + 3 * m])
    }
}

fn kernel_baseline(x: &[f64], s: usize, e: usize, m: usize, order: usize) -> f64 {
    kernel_generic(x, s, e, m, order)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn kernel_avx2_inner(x: &[f64], s: usize, e: usize, m: usize, order: usize) -> f64 {
    kernel_generic(x, s, e, m, order)
}

#[cfg(target_arch = "x86_64")]
fn kernel_avx2(x: &[f64], s: usize, e: usize, m: usize, order: usize) -> f64 {
    // SAFETY: only selected by `select_kernel` after the CPU reported AVX2 and FMA.
    unsafe { kernel_avx2_inner(x, s, e, m, order) }
}

/// The widest kernel this CPU runs (same arithmetic, wider vectors: results agree to rounding).
pub(super) fn select_kernel() -> Kernel {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            return kernel_avx2;
        }
    }
    kernel_baseline
}

/// Σ_j (Σ_{i=j}^{j+m−1} d_i)² with `d_i = x_{i+2m} − 2x_{i+m} + x_i`, j in 0..=N−3m.
///
/// The inner window sum slides by one add and one subtract per step; it is recomputed from
/// scratch every `max(m, 2^16)` steps so rounding cannot random-walk over 1e8 samples, at an
/// extra cost of at most one pass.
fn sum_sq_modified(x: &[f64], m: usize) -> f64 {
    let count = x.len() + 1 - 3 * m;
    let d = |i: usize| x[i + 2 * m] - 2.0 * x[i + m] + x[i];
    let period = m.max(1 << 16);
    let (mut total, mut comp) = (0.0, 0.0);
    let mut block = 0.0;
    let mut inner = 0.0;
    for j in 0..count {
        if j % period == 0 {
            inner = (j..j + m).map(d).sum();
        } else {
            inner += d(j + m - 1) - d(j - 1);
        }
        block += inner * inner;
        if j % BLOCK == BLOCK - 1 {
            neumaier(&mut total, &mut comp, block);
            block = 0.0;
        }
    }
    neumaier(&mut total, &mut comp, block);
    total + comp
}

/// Deviations at averaging factors `m` from `x.len()` phase points sampled every `dt` seconds.
///
/// `x` is phase (the time integral of the rate: rad for a gyro, m/s for an accelerometer, s for
/// a clock); the result is in phase units per second (rad/s, m/s², fractional frequency), one
/// value per entry of `m`. Errors: `dt` not > 0, too few points, `m` outside `1..=max_m`, NaN.
pub fn deviation_from_phase(kind: Deviation, x: &[f64], dt: f64, m: &[usize]) -> Result<Vec<f64>> {
    check_dt(dt)?;
    crate::error::check_finite("phase", x)?;
    check_m(kind, x.len(), m)?;
    Ok(devs_unchecked(kind, x, dt, m))
}

/// Σ of the squared order-2 or order-3 differences for every factor in `m`: factors that are
/// multiples of the row stride on the row layout ([`super::row_sums`]), the rest tiled. The
/// two orders visit the same terms; only the rounding of the sum differs.
fn sum_sq(x: &[f64], m: &[usize], order: usize) -> Vec<f64> {
    let (rows, tiled): (Vec<usize>, Vec<usize>) = (0..m.len()).partition(|&t| row_sums::uses_rows(m[t]));
    let pick = |idx: &[usize]| idx.iter().map(|&t| m[t]).collect::<Vec<_>>();
    let mut out = vec![0.0; m.len()];
    for (idx, sums) in [(&tiled, sum_sq_tiled(x, &pick(&tiled), order)), (&rows, row_sums::sum_sq_rows(x, &pick(&rows), order))] {
        for (&t, v) in idx.iter().zip(sums) {
            out[t] = v;
        }
    }
    out
}

/// Compensated Σ of `term(j)` over `j in 0..count`, in blocks.
fn sum_terms(count: usize, mut term: impl FnMut(usize) -> f64) -> f64 {
    let (mut total, mut comp) = (0.0, 0.0);
    let mut s = 0;
    while s < count {
        let e = (s + BLOCK).min(count);
        neumaier(&mut total, &mut comp, (s..e).map(&mut term).sum());
        s = e;
    }
    total + comp
}

/// Σ over the non-overlapping starts `0, m, 2m, …` of the squared order-2 or order-3 difference.
fn sum_sq_strided(x: &[f64], m: usize, order: usize, count: usize) -> f64 {
    sum_terms(count, |j| {
        let i = j * m;
        let d = if order == 2 {
            x[i + 2 * m] - 2.0 * x[i + m] + x[i]
        } else {
            x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i]
        };
        d * d
    })
}

/// Σ_{i=1}^{N−2} (x*_{i−m} − 2x_i + x*_{i+m})² with the phase reflected about both ends
/// (SP1065 eq. 25): `x*_{−j} = 2x_0 − x_j`, `x*_{N−1+j} = 2x_{N−1} − x_{N−1−j}`, `1 ≤ j ≤ N−2`.
fn sum_sq_total(x: &[f64], m: usize) -> f64 {
    let n = x.len();
    let (first, last) = (x[0], x[n - 1]);
    let ext = |i: isize| -> f64 {
        if i < 0 {
            2.0 * first - x[(-i) as usize]
        } else if i as usize >= n {
            2.0 * last - x[2 * (n - 1) - i as usize]
        } else {
            x[i as usize]
        }
    };
    let m = m as isize;
    sum_terms(n - 2, |j| {
        let i = j as isize + 1;
        let d = ext(i - m) - 2.0 * x[i as usize] + ext(i + m);
        d * d
    })
}

/// Σ_{i<N−2m} S_i² with `S_i = Σ_{k<m} ((m−1)/2 − k)(x_{i+k} − x_{i+k+m})`, the parabolic
/// variance's sum (Vernotte et al. 2016, eq. 11; `m ≥ 2`).
///
/// With `u_j = x_j − x_{j+m}` and the window sum `W_i = Σ_{k<m} u_{i+k}`, shifting the
/// window lowers every weight by one: `S_{i+1} = S_i − c_0 u_i + c_m u_{i+m} + W_{i+1}`
/// (`c_k = (m−1)/2 − k`), O(1) per start. `S` and `W` are recomputed from scratch every
/// `max(m, 2^16)` starts so rounding cannot random-walk along the record.
fn sum_sq_parabolic(x: &[f64], m: usize) -> f64 {
    let count = x.len() - 2 * m;
    let u = |j: usize| x[j] - x[j + m];
    let c = |k: usize| (m as f64 - 1.0) / 2.0 - k as f64;
    let period = m.max(1 << 16);
    let (mut s, mut w) = (0.0f64, 0.0f64);
    let (mut total, mut comp, mut block) = (0.0, 0.0, 0.0);
    for i in 0..count {
        if i % period == 0 {
            s = (0..m).map(|k| c(k) * u(i + k)).sum();
            w = (1..=m).map(|k| u(i + k)).sum();
        } else {
            // here s, w hold S_{i−1}, W_i
            s = s - c(0) * u(i - 1) + c(m) * u(i - 1 + m) + w;
            w = w - u(i) + u(i + m);
        }
        block += s * s;
        if i % BLOCK == BLOCK - 1 {
            neumaier(&mut total, &mut comp, block);
            block = 0.0;
        }
    }
    neumaier(&mut total, &mut comp, block);
    total + comp
}

/// Σ_k (ȳ_k − ȳ)² over the ⌊(N−1)/m⌋ means `ȳ_k = (x_{(k+1)m} − x_{km})/τ` of non-overlapping
/// windows, in rate units squared.
fn sum_sq_window_means(x: &[f64], m: usize, tau: f64) -> f64 {
    let count = (x.len() - 1) / m;
    let mean = (x[count * m] - x[0]) / (count as f64 * tau);
    sum_terms(count, |k| {
        let d = (x[(k + 1) * m] - x[k * m]) / tau - mean;
        d * d
    })
}

/// Σ over the `N−3m` subsequences of `(1/6m) Σ_{i<6m} H_i²` for the Hadamard total variance
/// (SP1065 §5.2.14, `m ≥ 2`): each run of 3m rate values `y_k = (x_{k+1} − x_k)/τ0` loses its
/// linear drift (the half-average slope: the means of its first and last ⌊3m/2⌋ values over
/// their separation, 3m/2 or (3m+1)/2), is extended by uninverted even reflection to 9m values
/// `[z reversed, z, z reversed]`, and gives 6m Hadamard second differences `H_i = ȳ_{i+2m} −
/// 2ȳ_{i+m} + ȳ_i` of m-averages. O(m) per subsequence, so O(N·m) per factor: meant for the
/// records of frequency-standard work, not 1e8 samples at long τ.
fn sum_sq_hadamard_total(x: &[f64], m: usize, dt: f64) -> f64 {
    let len = 3 * m;
    let half = len / 2;
    let sep = if len.is_multiple_of(2) { half as f64 } else { (len + 1) as f64 / 2.0 };
    let mut z = vec![0.0; len];
    let mut prefix = vec![0.0; 9 * m + 1];
    sum_terms(x.len() - len, |n| {
        for (k, v) in z.iter_mut().enumerate() {
            *v = (x[n + k + 1] - x[n + k]) / dt;
        }
        let mean1 = z[..half].iter().sum::<f64>() / half as f64;
        let mean2 = z[len - half..].iter().sum::<f64>() / half as f64;
        let slope = (mean2 - mean1) / sep;
        for (k, v) in z.iter_mut().enumerate() {
            *v -= slope * k as f64;
        }
        // prefix sums of [z reversed, z, z reversed]
        let ext = |j: usize| if (len..2 * len).contains(&j) { z[j - len] } else { z[len - 1 - j % len] };
        for j in 0..9 * m {
            prefix[j + 1] = prefix[j] + ext(j);
        }
        let avg = |i: usize| (prefix[i + m] - prefix[i]) / m as f64;
        let s: f64 = (0..6 * m).map(|i| (avg(i + 2 * m) - 2.0 * avg(i + m) + avg(i)).powi(2)).sum();
        s / (6 * m) as f64
    })
}

/// Deviation values from checked inputs.
fn devs_unchecked(kind: Deviation, x: &[f64], dt: f64, m: &[usize]) -> Vec<f64> {
    let n = x.len();
    let sums = match kind {
        Deviation::Allan => sum_sq(x, m, 2),
        Deviation::Hadamard => sum_sq(x, m, 3),
        Deviation::Modified | Deviation::Time => m.iter().map(|&mt| sum_sq_modified(x, mt)).collect(),
        Deviation::AllanNonOverlapping | Deviation::HadamardNonOverlapping => {
            m.iter().map(|&mt| sum_sq_strided(x, mt, kind.order(), kind.terms(n, mt))).collect()
        }
        Deviation::Total => m.iter().map(|&mt| sum_sq_total(x, mt)).collect(),
        Deviation::Parabolic => m.iter().map(|&mt| if mt == 1 { sum_sq(x, &[1], 2)[0] } else { sum_sq_parabolic(x, mt) }).collect(),
        Deviation::StdDev => m.iter().map(|&mt| sum_sq_window_means(x, mt, mt as f64 * dt)).collect(),
        // at m = 1 the Hadamard total deviation is the Hadamard deviation (SP1065 Table 30)
        Deviation::HadamardTotal => m.iter().map(|&mt| if mt == 1 { sum_sq(x, &[1], 3)[0] } else { sum_sq_hadamard_total(x, mt, dt) }).collect(),
    };
    m.iter()
        .zip(sums)
        .map(|(&mt, sum)| {
            let tau = mt as f64 * dt;
            let terms = kind.terms(n, mt) as f64;
            let var = match kind {
                Deviation::Allan | Deviation::AllanNonOverlapping | Deviation::Total => sum / (2.0 * tau * tau * terms),
                Deviation::Modified => sum / (2.0 * (mt * mt) as f64 * tau * tau * terms),
                // TVAR = τ²/3 · MVAR
                Deviation::Time => sum / (6.0 * (mt * mt) as f64 * terms),
                Deviation::Hadamard | Deviation::HadamardNonOverlapping => sum / (6.0 * tau * tau * terms),
                // at m = 1 the parabolic variance is the Allan variance
                Deviation::Parabolic if mt == 1 => sum / (2.0 * tau * tau * terms),
                Deviation::Parabolic => 72.0 * sum / (terms * (mt as f64).powi(4) * tau * tau),
                Deviation::StdDev => sum / (terms - 1.0),
                Deviation::HadamardTotal if mt == 1 => sum / (6.0 * tau * tau * terms),
                // the sum already holds rate units squared (mean over i per subsequence)
                Deviation::HadamardTotal => sum / (6.0 * terms),
            };
            var.sqrt()
        })
        .collect()
}

/// Mean of `n` values read through `get`, pairwise in blocks then compensated across blocks.
fn mean_strided(n: usize, get: impl Fn(usize) -> f64) -> f64 {
    let (mut total, mut comp) = (0.0, 0.0);
    let mut s = 0;
    while s < n {
        let e = (s + BLOCK).min(n);
        let mut acc = [0.0f64; LANES];
        let mut i = s;
        while i + LANES <= e {
            for (j, a) in acc.iter_mut().enumerate() {
                *a += get(i + j);
            }
            i += LANES;
        }
        for i in i..e {
            acc[0] += get(i);
        }
        neumaier(&mut total, &mut comp, acc.iter().sum());
        s = e;
    }
    (total + comp) / n as f64
}

/// Writes the phase of `n` rate samples read through `get` into `out` (length `n + 1`).
///
/// `out_0 = 0`, `out_{k+1} = out_k + (y_k − ȳ)·dt`. Subtracting the mean rate ȳ first only adds
/// a straight line to the phase, which every deviation here cancels exactly, and it keeps the
/// phase small so its rounding (≤ ½ ulp of |x|) stays far below the second differences even for
/// a large bias over 1e8 samples. The running sum is kept per block of 4096 plus a compensated
/// block base, so the error does not accumulate along the record.
///
/// Returns `false`, with `out` untouched, when the mean is not finite: a NaN or infinity in the
/// rate, or finite values so large that their sum overflows. The callers check finiteness
/// only then, saving a pass over long records.
#[must_use]
fn phase_into(n: usize, get: impl Fn(usize) -> f64, dt: f64, out: &mut [f64]) -> bool {
    // the mean as y_0 + mean(y − y_0): a constant record then has y_k − ȳ = 0 exactly and a
    // zero deviation (noise-free data), not one of 1e-30 from the rounding of Σy/n
    let y0 = if n > 0 { get(0) } else { 0.0 };
    let mean = y0 + mean_strided(n, |i| get(i) - y0);
    if !mean.is_finite() {
        return false;
    }
    out[0] = 0.0;
    let (mut base, mut comp) = (0.0, 0.0);
    for (b, chunk) in out[1..=n].chunks_mut(BLOCK).enumerate() {
        let start = base + comp;
        let mut local = 0.0;
        for (j, o) in chunk.iter_mut().enumerate() {
            local += (get(b * BLOCK + j) - mean) * dt;
            *o = start + local;
        }
        neumaier(&mut base, &mut comp, local);
    }
    true
}

/// The error behind a `false` from [`phase_into`]: the first NaN/infinity in `rate`, else the
/// overflow of its sum.
fn rate_error(rate: &[f64]) -> Error {
    match crate::error::check_finite("rate", rate) {
        Err(e) => e,
        Ok(()) => Error::OutOfRange { arg: "rate", message: "the sum of the rate samples overflows; scale the record down".into() },
    }
}

/// Phase `x` (length `n + 1`) of `n` rate samples `y` taken every `dt` seconds, with the mean
/// rate removed (see the module docs): `x_0 = 0`, `x_{k+1} = x_k + (y_k − ȳ)·dt`.
pub fn phase_from_rate(rate: &[f64], dt: f64) -> Result<Vec<f64>> {
    check_dt(dt)?;
    let mut x = vec![0.0; rate.len() + 1];
    if !phase_into(rate.len(), |i| rate[i], dt, &mut x) {
        return Err(rate_error(rate));
    }
    Ok(x)
}

/// Deviations of `k`-axis rate samples, row-major `(n, k)` in `rate`, at factors `m`.
///
/// Returns a row-major `(m.len(), k)` buffer in the units of the rate. One phase buffer of
/// `n + 1` values is reused for all axes.
pub fn deviation_from_rate(kind: Deviation, rate: &[f64], k: usize, dt: f64, m: &[usize]) -> Result<Vec<f64>> {
    check_dt(dt)?;
    if k == 0 {
        return Err(Error::Shape { arg: "rate", expected: "at least one column".into(), got: "0 columns".into() });
    }
    let n = crate::error::check_rows("rate", rate, k)?;
    check_m(kind, n + 1, m)?;
    let mut x = vec![0.0; n + 1];
    let mut out = vec![0.0; m.len() * k];
    for axis in 0..k {
        let ok = if k == 1 { phase_into(n, |i| rate[i], dt, &mut x) } else { phase_into(n, |i| rate[i * k + axis], dt, &mut x) };
        if !ok {
            return Err(rate_error(rate));
        }
        for (t, v) in devs_unchecked(kind, &x, dt, m).into_iter().enumerate() {
            out[t * k + axis] = v;
        }
    }
    Ok(out)
}

/// Deviations of `k`-axis phase data, row-major `(n, k)`, at factors `m`; `(m.len(), k)` out.
pub fn deviation_from_phase_rows(kind: Deviation, phase: &[f64], k: usize, dt: f64, m: &[usize]) -> Result<Vec<f64>> {
    check_dt(dt)?;
    if k == 0 {
        return Err(Error::Shape { arg: "phase", expected: "at least one column".into(), got: "0 columns".into() });
    }
    let n = crate::error::check_rows("phase", phase, k)?;
    crate::error::check_finite("phase", phase)?;
    check_m(kind, n, m)?;
    let mut out = vec![0.0; m.len() * k];
    if k == 1 {
        return Ok(devs_unchecked(kind, phase, dt, m));
    }
    let mut x = vec![0.0; n];
    for axis in 0..k {
        for (i, v) in x.iter_mut().enumerate() {
            *v = phase[i * k + axis];
        }
        for (t, v) in devs_unchecked(kind, &x, dt, m).into_iter().enumerate() {
            out[t * k + axis] = v;
        }
    }
    Ok(out)
}

/// Spacing of a default averaging-factor grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Grid {
    /// m = 1, 2, 4, 8, …
    Octave,
    /// m = round(10^(i/p)), duplicates removed: about `p` values per decade. From
    /// [`GRID_ROW_ROUNDING_FROM`] on, m is rounded to a multiple of
    /// [`row_sums::ROW_STRIDE`] instead (τ moves by at most 0.8 %), which lets those long
    /// factors run on the cache-friendly row layout.
    PerDecade(usize),
}

/// Factor from which [`Grid::PerDecade`] rounds to multiples of the row stride.
pub const GRID_ROW_ROUNDING_FROM: usize = 64 * row_sums::ROW_STRIDE;

/// Averaging factors from 1 to `kind.max_m(n_phase)` on the given grid, increasing.
pub fn m_grid(kind: Deviation, n_phase: usize, grid: Grid) -> Result<Vec<usize>> {
    let max = kind.max_m(n_phase);
    check_m(kind, n_phase, &[1])?;
    let mut out: Vec<usize> = Vec::new();
    match grid {
        Grid::Octave => {
            let mut m = 1usize;
            while m <= max {
                out.push(m);
                m *= 2;
            }
        }
        Grid::PerDecade(p) => {
            if p == 0 {
                return Err(Error::OutOfRange { arg: "per_decade", message: "must be at least 1".into() });
            }
            let mut i = 0u32;
            loop {
                let mut m = 10f64.powf(i as f64 / p as f64).round() as usize;
                if m >= GRID_ROW_ROUNDING_FROM {
                    let w = row_sums::ROW_STRIDE;
                    m = (m + w / 2) / w * w;
                }
                if m > max {
                    break;
                }
                if out.last() != Some(&m) {
                    out.push(m);
                }
                i += 1;
            }
        }
    }
    Ok(out)
}
