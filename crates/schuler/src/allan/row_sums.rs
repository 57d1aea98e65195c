//! Sums of squared phase differences for long averaging factors that are multiples of
//! [`ROW_STRIDE`], evaluated on a row layout of the phase so that every factor reuses data from
//! cache.
//!
//! Write a start index as `i = b·W + j` (`W` = [`ROW_STRIDE`], `0 ≤ j < W`) and put the phase in
//! rows `q_j[b] = x[b·W + j]`. For `m = k·W` the terms of the Allan sum become
//!
//! ```text
//! x_{i+2m} − 2x_{i+m} + x_i = q_j[b+2k] − 2 q_j[b+k] + q_j[b],
//! ```
//!
//! a second difference at lag `k` along one row: the same terms as the direct sum, only visited
//! row by row. A row holds `N/W` values (781 KB for N = 1e8), so it stays in the core's L2
//! cache while every such factor runs over it, where the direct order streams three windows
//! `m` apart per factor from memory (about 3× slower per factor for m ≳ 65 536 on this
//! project's machines, `benchmarks/bench_allan.py`). The rows are gathered [`ROW_GROUP`] at a
//! time into one buffer of `N·ROW_GROUP/W` values (N bytes for the defaults).

use super::dev::{neumaier, select_kernel};

/// Row stride `W` of the layout: factors `m = k·W` (k ≥ [`ROW_MIN_LAG`]) take this path.
pub const ROW_STRIDE: usize = 1024;
/// Smallest lag along a row: shorter factors fit the tiled direct order's cache tiles anyway.
pub const ROW_MIN_LAG: usize = 4;
/// Rows gathered per pass over the phase (a 1 KB contiguous run per column).
const ROW_GROUP: usize = 128;

/// Whether factor `m` is evaluated on the row layout.
pub(crate) fn uses_rows(m: usize) -> bool {
    m.is_multiple_of(ROW_STRIDE) && m / ROW_STRIDE >= ROW_MIN_LAG
}

/// Σ_i of the squared order-2 (`x_{i+2m} − 2x_{i+m} + x_i`) or order-3 differences over every
/// valid start `i` (`i + order·m < x.len()`), for factors `m` that all satisfy [`uses_rows`].
pub(crate) fn sum_sq_rows(x: &[f64], m: &[usize], order: usize) -> Vec<f64> {
    debug_assert!(m.iter().all(|&v| uses_rows(v)));
    let n = x.len();
    let kernel = select_kernel();
    let cols = n.div_ceil(ROW_STRIDE);
    let mut total = vec![0.0; m.len()];
    let mut comp = vec![0.0; m.len()];
    if m.is_empty() {
        return total;
    }
    let mut rows = vec![0.0; ROW_GROUP * cols];
    for j0 in (0..ROW_STRIDE.min(n)).step_by(ROW_GROUP) {
        let g = ROW_GROUP.min(n - j0).min(ROW_STRIDE - j0);
        gather_rows(x, j0, g, cols, &mut rows);
        for r in 0..g {
            // row j holds the columns b with b·W + j < n
            let len = (n - (j0 + r)).div_ceil(ROW_STRIDE);
            let row = &rows[r * cols..r * cols + len];
            for (t, &mt) in m.iter().enumerate() {
                let k = mt / ROW_STRIDE;
                // start b is valid iff b·W + j + order·k·W < n, i.e. b + order·k < len
                let count = len.saturating_sub(order * k);
                if count > 0 {
                    neumaier(&mut total[t], &mut comp[t], kernel(row, 0, count, k, order));
                }
            }
        }
    }
    total.iter().zip(&comp).map(|(t, c)| t + c).collect()
}

/// `rows[r·cols + b] = x[b·W + j0 + r]` for `r < g` and every column `b` inside `x`.
///
/// Eight columns at a time, so each destination cache line is written whole and the eight
/// source pages stay in the TLB across the `g` rows.
fn gather_rows(x: &[f64], j0: usize, g: usize, cols: usize, rows: &mut [f64]) {
    let n = x.len();
    // columns whose whole run x[b·W + j0 .. b·W + j0 + g] lies inside x
    let full = if n >= j0 + g { ((n - j0 - g) / ROW_STRIDE + 1).min(cols) } else { 0 };
    let mut b0 = 0;
    while b0 + 8 <= full {
        for r in 0..g {
            let dst = &mut rows[r * cols + b0..r * cols + b0 + 8];
            for (c, d) in dst.iter_mut().enumerate() {
                *d = x[(b0 + c) * ROW_STRIDE + j0 + r];
            }
        }
        b0 += 8;
    }
    for b in b0..cols {
        for r in 0..g {
            if let Some(&v) = x.get(b * ROW_STRIDE + j0 + r) {
                rows[r * cols + b] = v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A phase record with structure at every scale: a random walk plus a slow sine.
    fn phase(n: usize) -> Vec<f64> {
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut acc = 0.0;
        (0..n)
            .map(|i| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                acc += (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                acc + 3.0 * (i as f64 * 1e-4).sin()
            })
            .collect()
    }

    /// The plain definition, summed in start order (an independent evaluation).
    fn direct(x: &[f64], m: usize, order: usize) -> f64 {
        (0..x.len() - order * m)
            .map(|i| {
                let d = if order == 2 {
                    x[i + 2 * m] - 2.0 * x[i + m] + x[i]
                } else {
                    x[i + 3 * m] - 3.0 * x[i + 2 * m] + 3.0 * x[i + m] - x[i]
                };
                d * d
            })
            .sum()
    }

    /// Lengths that are not multiples of the stride (short last column, rows of unequal
    /// length), factors from the smallest lag to the largest valid one, both orders.
    #[test]
    fn row_sums_match_the_definition() {
        for n in [4 * ROW_STRIDE * 2 + 1, 300_001, 9 * ROW_STRIDE * 3 + 517] {
            let x = phase(n);
            for order in [2, 3] {
                let kmax = (n - 1) / (order * ROW_STRIDE);
                let m: Vec<usize> = (ROW_MIN_LAG..=kmax).step_by(7.max(kmax / 9)).chain([kmax]).filter(|&k| k >= ROW_MIN_LAG).map(|k| k * ROW_STRIDE).collect();
                let got = sum_sq_rows(&x, &m, order);
                for (&mt, g) in m.iter().zip(&got) {
                    let want = direct(&x, mt, order);
                    assert!((g / want - 1.0).abs() < 1e-12, "n {n} order {order} m {mt}: {g} vs {want}");
                }
            }
        }
    }

    #[test]
    fn which_factors_use_rows() {
        assert!(uses_rows(ROW_MIN_LAG * ROW_STRIDE));
        assert!(uses_rows(100 * ROW_STRIDE));
        assert!(!uses_rows((ROW_MIN_LAG - 1) * ROW_STRIDE));
        assert!(!uses_rows(100 * ROW_STRIDE + 1));
    }
}
