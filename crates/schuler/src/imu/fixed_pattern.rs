//! Fixed-pattern input/output errors of one sensor (seed §3.3.2, Fig. 3.3 b–e), as forward
//! models from the (already scaled) input `s` to the output, in the sensor's rate units.
//! Bias (Fig. 3.3a) is additive and applied by the simulator; quantization (3.3f) is in
//! [`crate::imu::quantization`].

/// Scale-factor sign asymmetry (Fig. 3.3d): `s · (1 + ½ a · sign(s))`, so the scale factors
/// for positive and negative inputs differ by `a` (dimensionless; `a = 1e-6 ·` ppm).
#[inline]
pub fn asymmetry(s: f64, a: f64) -> f64 {
    s * (1.0 + 0.5 * a * s.signum())
}

/// Polynomial nonlinearity (Fig. 3.3c) in forward form, `s + k2 s² + k3 s³`.
///
/// The seed's Eq. 3.7 writes the *compensation* polynomial `z_in = Σ a_i z_out^i`; this is the
/// forward (sensor) model whose inverse such a polynomial fits. Units: `k2` in 1/(rad/s) or
/// 1/(m/s²), `k3` in their squares.
#[inline]
pub fn nonlinearity(s: f64, k2: f64, k3: f64) -> f64 {
    s + s * s * (k2 + k3 * s)
}

/// Dead zone (Fig. 3.3e, stiction or RLG lock-in): zero output for `|s| < dz`, `s` outside.
#[inline]
pub fn dead_zone(s: f64, dz: f64) -> f64 {
    if s.abs() < dz {
        0.0
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn asymmetry_scale_factors_differ_by_a() {
        let a = 200e-6;
        let sp = asymmetry(2.0, a) / 2.0;
        let sn = asymmetry(-2.0, a) / -2.0;
        assert!((sp - sn - a).abs() < 1e-15);
        assert_eq!(asymmetry(0.0, a), 0.0);
    }

    #[test]
    fn dead_zone_and_nonlinearity_closed_forms() {
        assert_eq!(dead_zone(0.09, 0.1), 0.0);
        assert_eq!(dead_zone(-0.2, 0.1), -0.2);
        assert!((nonlinearity(3.0, 0.01, 0.001) - (3.0 + 0.09 + 0.027)).abs() < 1e-15);
    }
}
