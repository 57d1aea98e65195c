//! The covariance time update `P ← Φ P Φᵀ + Q_d` and the transition product `Φ_acc ← Φ Φ_acc`,
//! with Φ read as a row-major slice (the layout NumPy hands over, no transposing copy).
//!
//! An INS transition matrix `Φ ≈ I + F Δt` is mostly zeros (the 21-state model of
//! `benchmarks/bench_filter.py` has 72–123 non-zeros of 441). When fewer than half the entries
//! of Φ are non-zero the products run over the non-zero list (`Σ nnz · n` multiply-adds for
//! `Φ P`, half that for `(Φ P) Φᵀ`, which is symmetric, instead of `2 n³`); otherwise they are
//! dense nalgebra products. Both give the same numbers up to summation order (tested), and
//! skipping exact zeros is exact for any Φ. Measured per 21-state prediction
//! (`time_covariance_kernels` in `tests/estimation_filter.rs`): sparse 1.8–2.1 µs, dense
//! `DMatrix` 3.1 µs, `SMatrix<f64, 21, 21>` 2.8 µs, so no const-generic path was added; the
//! transition of `error_model`'s 21-state F (193 non-zeros) takes 2.2 µs.

use nalgebra::DMatrix;

/// Reused buffers of one filter (no allocation per epoch).
#[derive(Debug, Clone)]
pub struct Scratch {
    /// Non-zeros of Φ: (row, column, value), grouped by row.
    nz: Vec<(usize, usize, f64)>,
    /// Flat row-major positions of the zeros of the last pattern.
    zeros: Vec<u32>,
    /// Dimension the pattern is for (0: none yet).
    pattern_n: usize,
    m: DMatrix<f64>,
    mt: DMatrix<f64>,
    phi: DMatrix<f64>,
}

impl Scratch {
    pub fn new(n: usize) -> Scratch {
        Scratch { nz: Vec::with_capacity(n * n), zeros: Vec::with_capacity(n * n), pattern_n: 0, m: DMatrix::zeros(n, n), mt: DMatrix::zeros(n, n), phi: DMatrix::zeros(n, n) }
    }

    /// Collects the non-zeros of row-major `phi`; true when sparse enough for the list path.
    /// The pattern of the previous Φ is reused when every entry that was zero still is (one
    /// read per zero, one value copy per non-zero; an entry that became zero stays listed
    /// with value 0, which is exact, until a quarter of the list is zero); otherwise the
    /// pattern is rebuilt (branch-free: every
    /// entry is written, the count advances only on a non-zero).
    #[inline(always)]
    fn sparse(&mut self, phi: &[f64], n: usize) -> bool {
        if self.pattern_n == n && self.zeros.iter().all(|&z| phi[z as usize] == 0.0) {
            let mut c = 0;
            for e in self.nz.iter_mut() {
                e.2 = phi[e.0 * n + e.1];
                c += (e.2 != 0.0) as usize;
            }
            // keep the pattern unless a quarter of it has become zero
            if 4 * c >= 3 * self.nz.len() {
                return 2 * self.nz.len() < n * n;
            }
        }
        self.nz.resize(n * n, (0, 0, 0.0));
        self.zeros.resize(n * n, 0);
        let (mut c, mut z) = (0, 0);
        for i in 0..n {
            for (k, &a) in phi[i * n..(i + 1) * n].iter().enumerate() {
                self.nz[c] = (i, k, a);
                self.zeros[z] = (i * n + k) as u32;
                let nonzero = (a != 0.0) as usize;
                c += nonzero;
                z += 1 - nonzero;
            }
        }
        self.nz.truncate(c);
        self.zeros.truncate(z);
        self.pattern_n = n;
        2 * c < n * n
    }
}

/// `dst[:, i] = Σ_k Φ_ik · src[:, k]` over the non-zeros (grouped by row i, as collected):
/// column by column in blocks of 8 rows held in registers, so each multiply-add loads one
/// value and nothing is stored until the block is done (twice as fast as column axpys).
/// With `UPPER` (a symmetric result) column i is formed only in rows `0..=i` (rounded up to
/// the block) and the rest is filled by [`mirror_upper`]: half the multiply-adds. `UPPER` is a
/// constant, so each use compiles to its own loop.
#[inline(always)]
fn combine<const UPPER: bool>(nz: &[(usize, usize, f64)], src: &[f64], dst: &mut [f64], n: usize) {
    dst.fill(0.0);
    let mut start = 0;
    while start < nz.len() {
        let i = nz[start].0;
        let mut end = start + 1;
        while end < nz.len() && nz[end].0 == i {
            end += 1;
        }
        let row = &nz[start..end];
        let out = &mut dst[i * n..(i + 1) * n];
        let rows = if UPPER { i + 1 } else { n };
        let mut base = 0;
        while base < rows && base + 8 <= n {
            let mut acc = [0.0f64; 8];
            for &(_, k, a) in row {
                let s: &[f64; 8] = src[k * n + base..k * n + base + 8].try_into().expect("8 values");
                for t in 0..8 {
                    acc[t] += a * s[t];
                }
            }
            out[base..base + 8].copy_from_slice(&acc);
            base += 8;
        }
        if base < rows {
            let w = n - base;
            let mut acc = [0.0f64; 8];
            for &(_, k, a) in row {
                for (t, s) in src[k * n + base..k * n + n].iter().enumerate() {
                    acc[t] += a * s;
                }
            }
            out[base..].copy_from_slice(&acc[..w]);
        }
        start = end;
    }
}

/// `p ← Φ p Φᵀ + q` (q row-major, symmetric; `p` symmetric on entry and exit). Runs in the
/// AVX encoding when the CPU has it (no FMA: bit-identical to the SSE2 path).
pub fn propagate_covariance(p: &mut DMatrix<f64>, phi: &[f64], q: &[f64], s: &mut Scratch) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU reported AVX
        return unsafe { propagate_avx(p, phi, q, s) };
    }
    propagate_body(p, phi, q, s)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn propagate_avx(p: &mut DMatrix<f64>, phi: &[f64], q: &[f64], s: &mut Scratch) {
    propagate_body(p, phi, q, s)
}

#[inline(always)]
fn propagate_body(p: &mut DMatrix<f64>, phi: &[f64], q: &[f64], s: &mut Scratch) {
    let n = p.nrows();
    if s.sparse(phi, n) {
        // Mt = (Φ P)ᵀ: column i of Mt is row i of Φ P = Σ_k Φ_ik P[k, :] = Σ_k Φ_ik P[:, k] (P symmetric)
        combine::<false>(&s.nz, p.as_slice(), s.mt.as_mut_slice(), n);
        s.mt.transpose_to(&mut s.m);
        // R = M Φᵀ is symmetric, so column i of R = row i of R = Σ_k Φ_ik M[:, k]
        // only the upper triangle (rows ≤ column), the lower one mirrored with q added
        combine::<true>(&s.nz, s.m.as_slice(), p.as_mut_slice(), n);
        let ps = p.as_mut_slice();
        for j in 0..n {
            for i in 0..j {
                let (a, b) = (j * n + i, i * n + j); // (i, j) and (j, i) column-major
                let v = ps[a] + 0.5 * (q[a] + q[b]);
                ps[a] = v;
                ps[b] = v;
            }
            ps[j * n + j] += q[j * n + j];
        }
    } else {
        // column-major Φ from row-major data: the transpose of the slice read column-major
        s.phi.copy_from_slice(phi);
        s.phi.transpose_mut();
        s.phi.mul_to(p, &mut s.m);
        s.phi.transpose_mut();
        s.m.mul_to(&s.phi, p);
        // symmetrize and add q (row-major; its transpose read column-major, hence the average)
        let ps = p.as_mut_slice();
        for j in 0..n {
            for i in 0..j {
                let (a, b) = (j * n + i, i * n + j);
                let v = 0.5 * (ps[a] + ps[b]) + 0.5 * (q[a] + q[b]);
                ps[a] = v;
                ps[b] = v;
            }
            ps[j * n + j] += q[j * n + j];
        }
    }
}

/// `acc_t ← (Φ acc)ᵀ` where `acc_t` holds `accᵀ` (column i = row i of acc); AVX when present.
pub fn accumulate_transition(acc_t: &mut DMatrix<f64>, phi: &[f64], s: &mut Scratch) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU reported AVX
        return unsafe { accumulate_avx(acc_t, phi, s) };
    }
    accumulate_body(acc_t, phi, s)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn accumulate_avx(acc_t: &mut DMatrix<f64>, phi: &[f64], s: &mut Scratch) {
    accumulate_body(acc_t, phi, s)
}

#[inline(always)]
fn accumulate_body(acc_t: &mut DMatrix<f64>, phi: &[f64], s: &mut Scratch) {
    let n = acc_t.nrows();
    if s.sparse(phi, n) {
        combine::<false>(&s.nz, acc_t.as_slice(), s.mt.as_mut_slice(), n);
        std::mem::swap(acc_t, &mut s.mt);
    } else {
        s.phi.copy_from_slice(phi);
        s.phi.transpose_mut();
        // (Φ A)ᵀ = Aᵀ Φᵀ
        s.phi.transpose_mut();
        acc_t.mul_to(&s.phi, &mut s.mt);
        std::mem::swap(acc_t, &mut s.mt);
    }
}

/// Row-major copy of a column-major matrix.
pub fn to_row_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize, sparse: bool) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let phi = DMatrix::from_fn(n, n, |i, j| {
            if sparse && (i * 7 + j * 3) % 5 != 0 && i != j {
                0.0
            } else {
                ((i * n + j) as f64 * 0.37).sin() + if i == j { 1.0 } else { 0.0 }
            }
        });
        let a = DMatrix::from_fn(n, n, |i, j| ((i + 2 * j) as f64 * 0.11).cos());
        let p = &a * a.transpose() + DMatrix::identity(n, n);
        let q = DMatrix::from_diagonal_element(n, n, 0.01);
        (phi, p, q)
    }

    #[test]
    fn sparse_and_dense_paths_equal_the_plain_product() {
        for sparse in [true, false] {
            let (phi, p0, q) = sample(9, sparse);
            let want = &phi * &p0 * phi.transpose() + &q;
            let mut p = p0.clone();
            let mut s = Scratch::new(9);
            propagate_covariance(&mut p, &to_row_major(&phi), &to_row_major(&q), &mut s);
            assert!((&p - &want).amax() < 1e-12 * want.amax(), "sparse {sparse}");
            let mut acc_t = p0.transpose();
            accumulate_transition(&mut acc_t, &to_row_major(&phi), &mut s);
            let want = &phi * &p0;
            assert!((acc_t.transpose() - want).amax() < 1e-12);
        }
    }
}
