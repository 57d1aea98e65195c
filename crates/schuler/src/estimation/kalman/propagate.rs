//! The covariance time update `P ← Φ P Φᵀ + Q_d` and the transition product `Φ_acc ← Φ Φ_acc`,
//! with Φ read as a row-major slice (the layout NumPy hands over, no transposing copy).
//!
//! An INS transition matrix `Φ ≈ I + F Δt` is mostly zeros (the 21-state model of
//! `benchmarks/bench_filter.py` has ~100 non-zeros of 441). When fewer than half the entries of
//! Φ are non-zero the products run over the non-zero list (`Σ nnz · n` multiply-adds instead of
//! `n³`); otherwise they are dense nalgebra products. Both give the same numbers up to
//! summation order (tested), and skipping exact zeros is exact for any Φ.

use nalgebra::DMatrix;

/// Reused buffers of one filter (no allocation per epoch).
#[derive(Debug, Clone)]
pub struct Scratch {
    /// Non-zeros of Φ: (row, column, value).
    nz: Vec<(usize, usize, f64)>,
    m: DMatrix<f64>,
    mt: DMatrix<f64>,
    phi: DMatrix<f64>,
}

impl Scratch {
    pub fn new(n: usize) -> Scratch {
        Scratch { nz: Vec::with_capacity(n * n), m: DMatrix::zeros(n, n), mt: DMatrix::zeros(n, n), phi: DMatrix::zeros(n, n) }
    }

    /// Collects the non-zeros of row-major `phi`; true when sparse enough for the list path.
    fn sparse(&mut self, phi: &[f64], n: usize) -> bool {
        self.nz.clear();
        for i in 0..n {
            for k in 0..n {
                let a = phi[i * n + k];
                if a != 0.0 {
                    self.nz.push((i, k, a));
                }
            }
        }
        2 * self.nz.len() < n * n
    }
}

/// `p ← Φ p Φᵀ + q` (q row-major, symmetric; `p` symmetric on entry and exit).
pub fn propagate_covariance(p: &mut DMatrix<f64>, phi: &[f64], q: &[f64], s: &mut Scratch) {
    let n = p.nrows();
    if s.sparse(phi, n) {
        // Mt = (Φ P)ᵀ: column i of Mt is row i of Φ P = Σ_k Φ_ik P[k, :] = Σ_k Φ_ik P[:, k] (P symmetric)
        s.mt.fill(0.0);
        for &(i, k, a) in &s.nz {
            let (src, dst) = (k * n, i * n);
            let (ps, ms) = (p.as_slice(), s.mt.as_mut_slice());
            for r in 0..n {
                ms[dst + r] += a * ps[src + r];
            }
        }
        s.mt.transpose_to(&mut s.m);
        // R = M Φᵀ is symmetric, so column i of R = row i of R = Σ_k Φ_ik M[:, k]
        p.fill(0.0);
        for &(i, k, a) in &s.nz {
            let (src, dst) = (k * n, i * n);
            let (ms, ps) = (s.m.as_slice(), p.as_mut_slice());
            for r in 0..n {
                ps[dst + r] += a * ms[src + r];
            }
        }
    } else {
        // column-major Φ from row-major data: the transpose of the slice read column-major
        s.phi.copy_from_slice(phi);
        s.phi.transpose_mut();
        s.phi.mul_to(p, &mut s.m);
        s.m.mul_to(&s.phi.transpose(), p);
    }
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (p[(i, j)] + p[(j, i)]) + 0.5 * (q[i * n + j] + q[j * n + i]);
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
        p[(j, j)] += q[j * n + j];
    }
}

/// `acc_t ← (Φ acc)ᵀ` where `acc_t` holds `accᵀ` (column i = row i of acc).
pub fn accumulate_transition(acc_t: &mut DMatrix<f64>, phi: &[f64], s: &mut Scratch) {
    let n = acc_t.nrows();
    if s.sparse(phi, n) {
        s.mt.fill(0.0);
        for &(i, k, a) in &s.nz {
            let (src, dst) = (k * n, i * n);
            let (xs, ms) = (acc_t.as_slice(), s.mt.as_mut_slice());
            for r in 0..n {
                ms[dst + r] += a * xs[src + r];
            }
        }
        std::mem::swap(acc_t, &mut s.mt);
    } else {
        s.phi.copy_from_slice(phi);
        s.phi.transpose_mut();
        // (Φ A)ᵀ = Aᵀ Φᵀ
        acc_t.mul_to(&s.phi.transpose(), &mut s.mt);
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
