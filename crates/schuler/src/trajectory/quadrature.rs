#![allow(clippy::needless_range_loop)]
//! Gauss–Legendre quadrature on [0, 1] and the matching collocation (implicit Runge–Kutta)
//! coefficients. One set of `s` nodes serves two purposes per step of length `h`:
//! the quadrature `∫ f ≈ h Σ b_j f(t0 + c_j h)` (exact for polynomials of degree 2s − 1) and the
//! Gauss collocation method of order 2s for the position ODE, whose stage values are the
//! positions at those same nodes.

/// Gauss–Legendre nodes `c` (ascending, in (0, 1)), weights `b` (Σ b = 1) and collocation
/// matrix `a` (row-major s×s, `a_ij = ∫_0^{c_i} ℓ_j(τ) dτ` with ℓ_j the Lagrange basis on `c`).
#[derive(Debug, Clone, PartialEq)]
pub struct GaussLegendre {
    /// Nodes on [0, 1].
    pub c: Vec<f64>,
    /// Weights on [0, 1], summing to 1.
    pub b: Vec<f64>,
    /// Collocation matrix, row-major `s × s`.
    pub a: Vec<f64>,
}

/// Legendre polynomial P_n(x) and its derivative, by the three-term recurrence.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let nf = n as f64;
    (p1, nf * (x * p1 - p0) / (x * x - 1.0))
}

/// Nodes and weights on [0, 1] (Newton iteration on P_s from the Chebyshev-like first guess).
fn nodes_weights(s: usize) -> (Vec<f64>, Vec<f64>) {
    let mut c = vec![0.0; s];
    let mut b = vec![0.0; s];
    for i in 0..s {
        // i-th root of P_s in descending x, mapped so that c ascends.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (s as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(s, x);
            let dx = p / dp;
            x -= dx;
            if dx.abs() < 1e-17 {
                break;
            }
        }
        let (_, dp) = legendre(s, x);
        c[s - 1 - i] = 0.5 * (1.0 - x);
        b[s - 1 - i] = 1.0 / ((1.0 - x * x) * dp * dp);
    }
    (c, b)
}

impl GaussLegendre {
    /// The `s`-node rule, 1 ≤ s ≤ 32 (callers pass a validated count).
    pub fn new(s: usize) -> GaussLegendre {
        let s = s.clamp(1, 32);
        let (c, b) = nodes_weights(s);
        let mut a = vec![0.0; s * s];
        // a_ij = ∫_0^{c_i} ℓ_j: ℓ_j has degree s − 1, so the s-node rule on [0, c_i] is exact.
        for i in 0..s {
            for j in 0..s {
                let mut sum = 0.0;
                for k in 0..s {
                    let tau = c[i] * c[k];
                    let mut l = 1.0;
                    for m in 0..s {
                        if m != j {
                            l *= (tau - c[m]) / (c[j] - c[m]);
                        }
                    }
                    sum += b[k] * l;
                }
                a[i * s + j] = c[i] * sum;
            }
        }
        GaussLegendre { c, b, a }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.c.len()
    }

    /// Never empty (at least one node); present for API completeness.
    pub fn is_empty(&self) -> bool {
        self.c.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact for monomials up to degree 2s − 1, and the collocation rows integrate
    /// polynomials of degree s − 1 exactly: Σ_j a_ij c_j^k = c_i^{k+1}/(k+1).
    #[test]
    fn exactness() {
        for s in [1usize, 2, 5, 8, 12] {
            let g = GaussLegendre::new(s);
            for k in 0..2 * s {
                let q: f64 = g.c.iter().zip(&g.b).map(|(c, b)| b * c.powi(k as i32)).sum();
                assert!((q - 1.0 / (k as f64 + 1.0)).abs() < 1e-15, "s {s} k {k}: {q}");
            }
            for i in 0..s {
                for k in 0..s {
                    let q: f64 = (0..s).map(|j| g.a[i * s + j] * g.c[j].powi(k as i32)).sum();
                    let exact = g.c[i].powi(k as i32 + 1) / (k as f64 + 1.0);
                    assert!((q - exact).abs() < 1e-15, "s {s} i {i} k {k}");
                }
            }
        }
    }
}
