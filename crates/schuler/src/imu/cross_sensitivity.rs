//! Cross sensitivities and environment (seed §3.4.2.2, §3.4.2.3): terms added to a sensor's
//! output that depend on the *other* inertial quantity, on the sensor's position in the
//! cluster, on temperature, and the output range.
//!
//! All vectors are body-frame (`_b`), rates in rad/s, specific force in m/s², lengths in m.

/// Quadratic products `[ox², oy², oz², ox·oy, oy·oz, oz·ox]` of a body vector, the regressors of
/// the g² (anisoelastic) sensitivity of gyros: `δω_i = Σ_j G2_ij q_j(f_b)`.
#[inline]
pub fn quadratic_products(o: &[f64; 3]) -> [f64; 6] {
    [o[0] * o[0], o[1] * o[1], o[2] * o[2], o[0] * o[1], o[1] * o[2], o[2] * o[0]]
}

/// `a × b`.
#[inline]
pub fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Extra specific force at an accelerometer displaced by `r_b` (m) from the cluster reference
/// point of a rigid body turning at `w_ib_b` with angular acceleration `wdot_b`:
/// `f_i = f_ref + ω × (ω × r) + ω̇ × r`.
///
/// Eq. 3.8 (`a = ω² r_i`) is the magnitude of the centrifugal term for `r` perpendicular to
/// `ω`; the *sensed* specific force is centripetal, `ω × (ω × r) = −ω² r_⊥`, so an input
/// axis pointing away from the rotation axis reads `−ω² r_i`.
#[inline]
pub fn lever_arm_force(w_ib_b: &[f64; 3], wdot_b: &[f64; 3], r_b: &[f64; 3]) -> [f64; 3] {
    let wr = cross(w_ib_b, r_b);
    let c = cross(w_ib_b, &wr);
    let t = cross(wdot_b, r_b);
    [c[0] + t[0], c[1] + t[1], c[2] + t[2]]
}

/// Hinge angular-acceleration error of a pendulous accelerometer (§3.4.2.3):
/// `δf = Δ_hinge · (h · ω̇)`, `h` the unit hinge axis (body frame), `Δ_hinge` (m) the offset of
/// the proof mass from the hinge line.
#[inline]
pub fn hinge_error(wdot_b: &[f64; 3], hinge_axis_b: &[f64; 3], offset: f64) -> f64 {
    offset * (hinge_axis_b[0] * wdot_b[0] + hinge_axis_b[1] * wdot_b[1] + hinge_axis_b[2] * wdot_b[2])
}

/// Clamps `y` to `[−range, range]`; returns the clamped value and whether it saturated.
#[inline]
pub fn saturate(y: f64, range: f64) -> (f64, bool) {
    if y > range {
        (range, true)
    } else if y < -range {
        (-range, true)
    } else {
        (y, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centrifugal_matches_eq_3_8_magnitude_with_centripetal_sign() {
        // ω = 3 rad/s about z, r = 1 m along x: |a| = ω² r = 9 m/s² ≈ 1 g (seed's example).
        let f = lever_arm_force(&[0.0, 0.0, 3.0], &[0.0; 3], &[1.0, 0.0, 0.0]);
        assert!((f[0] + 9.0).abs() < 1e-15 && f[1].abs() < 1e-15 && f[2].abs() < 1e-15);
        // Component along ω does not feel it: r along z.
        let f = lever_arm_force(&[0.0, 0.0, 3.0], &[0.0; 3], &[0.0, 0.0, 1.0]);
        assert!(f.iter().all(|v| v.abs() < 1e-15));
    }

    #[test]
    fn hinge_error_reaches_one_g_for_seed_example() {
        // Δ = 1 cm, ω̇ = 1e3 rad/s² about the hinge: 10 m/s² ≈ 1 g (§3.4.2.3).
        assert!((hinge_error(&[1e3, 0.0, 0.0], &[1.0, 0.0, 0.0], 0.01) - 10.0).abs() < 1e-12);
    }
}
