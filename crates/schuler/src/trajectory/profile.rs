//! Smooth ramps: the quintic smoothstep `s(u) = 10u³ − 15u⁴ + 6u⁵` on u ∈ [0, 1]
//! (s(0) = 0, s(1) = 1, s′ and s″ zero at both ends), used to join segments so that a ramped
//! quantity is C² and its integral C³.

/// `(S(u), s(u), s′(u), s″(u))` with `S(u) = ∫_0^u s`, saturated outside [0, 1]:
/// for u < 0 all zero; for u > 1, `S = u − 1/2`, `s = 1`, `s′ = s″ = 0`.
pub fn smoothstep(u: f64) -> (f64, f64, f64, f64) {
    if u <= 0.0 {
        (0.0, 0.0, 0.0, 0.0)
    } else if u >= 1.0 {
        (u - 0.5, 1.0, 0.0, 0.0)
    } else {
        let u2 = u * u;
        let u3 = u2 * u;
        let big = u3 * u * (2.5 - u * (3.0 - u));
        let s = u3 * (10.0 - u * (15.0 - 6.0 * u));
        let ds = 30.0 * u2 * (1.0 - u) * (1.0 - u);
        let dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u);
        (big, s, ds, dds)
    }
}

/// A quantity whose RATE ramps from `r0` to `r1` over `[t0, t0 + tau]` (then holds `r1`),
/// starting from value `x0` at `t0`. `tau = 0` is a step in the rate (a kink in the value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateRamp {
    pub t0: f64,
    pub tau: f64,
    pub x0: f64,
    pub r0: f64,
    pub r1: f64,
}

impl RateRamp {
    /// `(x, ẋ, ẍ)` at time `t ≥ t0`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let dt = t - self.t0;
        let dr = self.r1 - self.r0;
        if self.tau <= 0.0 {
            return (self.x0 + self.r1 * dt, self.r1, 0.0);
        }
        let (big, s, ds, _) = smoothstep(dt / self.tau);
        (self.x0 + self.r0 * dt + dr * self.tau * big, self.r0 + dr * s, dr * ds / self.tau)
    }
}

/// A quantity whose VALUE ramps from `x0` to `x1` over `[t0, t0 + tau]` (then holds `x1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueRamp {
    pub t0: f64,
    pub tau: f64,
    pub x0: f64,
    pub x1: f64,
}

impl ValueRamp {
    /// `(x, ẋ)` at time `t ≥ t0`.
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let dx = self.x1 - self.x0;
        if self.tau <= 0.0 {
            return (self.x1, 0.0);
        }
        let (_, s, ds, _) = smoothstep((t - self.t0) / self.tau);
        (self.x0 + dx * s, dx * ds / self.tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// S′ = s, s′ and s″ are the derivatives (central differences), and the ends are flat.
    #[test]
    fn smoothstep_derivatives() {
        let h = 1e-5;
        for u in [0.1, 0.3, 0.5, 0.77, 0.95] {
            let (bp, sp, dp, _) = smoothstep(u + h);
            let (bm, sm, dm, _) = smoothstep(u - h);
            let (_, s, ds, dds) = smoothstep(u);
            assert!(((bp - bm) / (2.0 * h) - s).abs() < 1e-9);
            assert!(((sp - sm) / (2.0 * h) - ds).abs() < 1e-8);
            assert!(((dp - dm) / (2.0 * h) - dds).abs() < 1e-7);
        }
        assert_eq!(smoothstep(1.0), (0.5, 1.0, 0.0, 0.0));
        let (b, s, _, _) = smoothstep(1.0 - 1e-12);
        assert!((b - 0.5).abs() < 1e-11 && (s - 1.0).abs() < 1e-11);
    }
}
