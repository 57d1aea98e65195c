//! Circular error probable (seed §3.8.2): the radius of the horizontal circle centred at the
//! true position that holds half of the horizontal position errors.

use crate::earth::geodetic::Geodetic;
use crate::earth::local_frames::dcm_ecef_to_ned;
use crate::earth::Ellipsoid;
use crate::error::{check_finite, check_len, check_n_rows, check_rows, Error, Result};

/// `√(2 ln 2)` ≈ 1.177 410 022 515 47: CEP / σ of a zero-mean isotropic 2-D Gaussian
/// (the radius r with `1 − exp(−r²/2σ²) = ½`).
pub const CEP_ISOTROPIC_FACTOR: f64 = 1.177_410_022_515_474_7;

/// Refuses an empty set (CEP of nothing is undefined).
fn check_nonempty(arg: &'static str, n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::Shape {
            arg,
            expected: "at least one value".into(),
            got: "none".into(),
        });
    }
    Ok(())
}

/// Refuses negative radii (a radius is a distance, m).
fn check_radii(arg: &'static str, radii: &[f64]) -> Result<()> {
    check_finite(arg, radii)?;
    match radii.iter().position(|r| r.is_sign_negative() && *r != 0.0) {
        Some(i) => Err(Error::OutOfRange {
            arg,
            message: format!("radii must be >= 0 m, got {} at index {i}", radii[i]),
        }),
        None => Ok(()),
    }
}

/// Sample median of `values` (reordered in place): the middle value for odd n, the mean of
/// the two middle values for even n.
fn median_in_place(values: &mut [f64]) -> f64 {
    let n = values.len();
    let mid = n / 2;
    let (_, upper, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
    let upper = *upper;
    if n % 2 == 1 {
        return upper;
    }
    // The largest of the lower half is the other middle value.
    let lower = values[..mid]
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    0.5 * (lower + upper)
}

/// CEP (m) of the horizontal error radii `radii` (m, ≥ 0): their sample median, i.e. the radius
/// with as many errors inside as outside (§3.8.2). Odd n: the middle radius; even n: the mean
/// of the two middle radii. Allocates one copy of `radii`.
pub fn cep(radii: &[f64]) -> Result<f64> {
    check_nonempty("radii", radii.len())?;
    check_radii("radii", radii)?;
    let mut work = radii.to_vec();
    Ok(median_in_place(&mut work))
}

/// CEP(t) across Monte Carlo runs: `radii` holds `n_runs` rows of `n_times` radii (m, row
/// major, one row per run, the same time grid in every row); `out[j]` (len `n_times`) gets
/// the sample median of column j. One scratch buffer of `n_runs` values.
pub fn cep_over_time(radii: &[f64], n_runs: usize, out: &mut [f64]) -> Result<()> {
    check_nonempty("n_runs", n_runs)?;
    let n_times = out.len();
    check_n_rows("radii", radii, n_times.max(1), n_runs)?;
    if n_times == 0 {
        return Ok(());
    }
    check_radii("radii", radii)?;
    let mut column = vec![0.0; n_runs];
    for (j, o) in out.iter_mut().enumerate() {
        for (k, c) in column.iter_mut().enumerate() {
            *c = radii[k * n_times + j];
        }
        *o = median_in_place(&mut column);
    }
    Ok(())
}

/// CEP (m) of a zero-mean isotropic 2-D Gaussian of standard deviation `sigma` (m) per axis:
/// `σ √(2 ln 2)` (the Rayleigh median).
pub fn cep_isotropic(sigma: f64) -> Result<f64> {
    check_finite("sigma", &[sigma])?;
    if sigma < 0.0 {
        return Err(Error::OutOfRange {
            arg: "sigma",
            message: format!("must be >= 0 m, got {sigma}"),
        });
    }
    Ok(CEP_ISOTROPIC_FACTOR * sigma)
}

/// Probability that a zero-mean 2-D normal with principal σ's `s1 ≥ s2` lies within radius `r`.
///
/// In polar coordinates `P(r) = (1/2π σ1σ2) ∫ (1 − exp(−r² a(θ)/2)) / a(θ) dθ`,
/// `a = cos²θ/σ1² + sin²θ/σ2²`; the substitution `tan θ = q tan φ` (`q = σ2/σ1`) cancels the
/// `1/a` weight and leaves the Craig-type form
/// `P(r) = 1 − (1/2π) ∫₀^{2π} exp(−r² / (2σ1² (cos²φ + q² sin²φ))) dφ`
/// (at q = 1 the Rayleigh `1 − exp(−r²/2σ²)`, at q = 0 Craig's `1 − 2Q(r/σ1)`). The integrand
/// is smooth and periodic, so the midpoint rule over a quarter period (its symmetry) converges
/// geometrically: 128 nodes reach 1e-15 for every q (tested against the limits).
fn p_within(r: f64, s1: f64, q: f64) -> f64 {
    const N: usize = 128;
    let k = r * r / (2.0 * s1 * s1);
    let mut sum = 0.0;
    for j in 0..N {
        let phi = (j as f64 + 0.5) * std::f64::consts::FRAC_PI_2 / N as f64;
        let (sn, cs) = phi.sin_cos();
        let d = cs * cs + q * q * sn * sn;
        if d > 0.0 {
            sum += (-k / d).exp();
        }
    }
    1.0 - sum / N as f64
}

/// Exact CEP (m) of a zero-mean 2-D normal distribution with principal standard deviations
/// `sigma_major ≥ sigma_minor ≥ 0` (m): the radius r with `P(|e| ≤ r) = 1/2` ([`p_within`]),
/// by bisection to 1e-13 relative. Limits: `σ √(2 ln 2)` for a circle, `0.6744897 σ1` for a
/// line (`Φ⁻¹(3/4)`); the 0.5887 (σ1 + σ2) rule of [`cep_gaussian`] is 12.7 % low at σ2 = 0.
pub fn cep_normal(sigma_major: f64, sigma_minor: f64) -> Result<f64> {
    check_finite("sigma_major", &[sigma_major])?;
    check_finite("sigma_minor", &[sigma_minor])?;
    if !(sigma_minor >= 0.0 && sigma_major >= sigma_minor) {
        return Err(Error::OutOfRange {
            arg: "sigma_minor",
            message: format!("need sigma_major >= sigma_minor >= 0 m, got {sigma_major} and {sigma_minor}"),
        });
    }
    if sigma_major == 0.0 {
        return Ok(0.0);
    }
    let q = sigma_minor / sigma_major;
    // CEP / σ1 lies in [Φ⁻¹(3/4), √(2 ln 2)] ⊂ [0.6, 1.2].
    let (mut lo, mut hi) = (0.6 * sigma_major, 1.2 * sigma_major);
    while hi - lo > 1e-13 * hi {
        let mid = 0.5 * (lo + hi);
        if p_within(mid, sigma_major, q) < 0.5 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// Gaussian approximation of the CEP of a set of 2-D errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianCep {
    /// Larger principal RMS σ_1 (m): √ of the larger eigenvalue of `(1/n) Σ e eᵀ`.
    pub sigma_major: f64,
    /// Smaller principal RMS σ_2 (m).
    pub sigma_minor: f64,
    /// `0.5887 (σ_1 + σ_2)` (m), the usual approximation (exactly `σ √(2 ln 2)` when σ_1 = σ_2,
    /// within about 3 % of the Gaussian CEP for σ_2/σ_1 ≥ 0.3; worse for thin ellipses, where
    /// it tends to 0.589 σ_1 instead of 0.674 σ_1).
    pub cep: f64,
}

/// Gaussian-approximation CEP of the horizontal errors `errors_ne` (n rows of [north, east], m).
///
/// The second-moment matrix is taken about the origin (the true position), not about the
/// sample mean, so a common bias counts as spread, as it does for the sample-median CEP.
pub fn cep_gaussian(errors_ne: &[f64]) -> Result<GaussianCep> {
    let n = check_rows("errors_ne", errors_ne, 2)?;
    check_nonempty("errors_ne", n)?;
    check_finite("errors_ne", errors_ne)?;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for e in errors_ne.chunks_exact(2) {
        sxx += e[0] * e[0];
        sxy += e[0] * e[1];
        syy += e[1] * e[1];
    }
    let inv = 1.0 / n as f64;
    let (a, b, c) = (sxx * inv, sxy * inv, syy * inv);
    // Eigenvalues of [[a, b], [b, c]]: m ± √(d² + b²) with m the mean, d the half difference.
    let m = 0.5 * (a + c);
    let r = (0.5 * (a - c)).hypot(b);
    let sigma_major = (m + r).max(0.0).sqrt();
    let sigma_minor = (m - r).max(0.0).sqrt();
    Ok(GaussianCep {
        sigma_major,
        sigma_minor,
        cep: 0.5 * CEP_ISOTROPIC_FACTOR * (sigma_major + sigma_minor),
    })
}

/// Horizontal errors of estimated geodetic positions against the truth: for each row,
/// `[e_N, e_E]` = the first two components of `c_ne(true) · (r_e(est) − r_e(true))` (m), the
/// estimate's offset from the true point resolved in the truth's local NED frame.
///
/// `lla` and `lla_true`: n rows of [lat (rad), lon (rad), alt (m)] on `ellipsoid`;
/// `out`: n rows of [north, east], m. Exact (no small-angle approximation), so the radius
/// `hypot(e_N, e_E)` is the horizontal part of the chord between the two points.
pub fn horizontal_errors(
    ellipsoid: &Ellipsoid,
    lla: &[f64],
    lla_true: &[f64],
    out: &mut [f64],
) -> Result<()> {
    let n = check_rows("lla", lla, 3)?;
    check_n_rows("lla_true", lla_true, 3, n)?;
    check_len("out", out, 2 * n)?;
    for ((p, q), o) in lla
        .chunks_exact(3)
        .zip(lla_true.chunks_exact(3))
        .zip(out.chunks_exact_mut(2))
    {
        let est = ellipsoid.lla_to_ecef(Geodetic {
            lat: p[0],
            lon: p[1],
            alt: p[2],
        })?;
        let tru = ellipsoid.lla_to_ecef(Geodetic {
            lat: q[0],
            lon: q[1],
            alt: q[2],
        })?;
        let c_ne = dcm_ecef_to_ned(q[0], q[1])?;
        let d = nalgebra::Vector3::new(est[0] - tru[0], est[1] - tru[1], est[2] - tru[2]);
        let e_n = c_ne * d;
        o[0] = e_n[0];
        o[1] = e_n[1];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact normal CEP at its closed-form limits (circle: the Rayleigh median; line:
    /// Φ⁻¹(3/4) σ, 0.6744897501960817) and between them, monotone in σ2.
    #[test]
    fn cep_normal_limits_and_monotone() {
        let circle = cep_normal(2.0, 2.0).unwrap();
        assert!((circle - 2.0 * (2.0 * std::f64::consts::LN_2).sqrt()).abs() < 1e-12, "{circle}");
        let line = cep_normal(3.0, 0.0).unwrap();
        assert!((line - 3.0 * 0.674_489_750_196_081_7).abs() < 1e-12, "{line}");
        let mut prev = line / 3.0;
        for k in 1..=20 {
            let c = cep_normal(1.0, k as f64 / 20.0).unwrap();
            assert!(c > prev, "not monotone at q = {}", k as f64 / 20.0);
            prev = c;
        }
        assert!(cep_normal(1.0, 2.0).is_err() && cep_normal(f64::NAN, 0.0).is_err());
        assert_eq!(cep_normal(0.0, 0.0).unwrap(), 0.0);
    }

    #[test]
    fn isotropic_factor_is_the_rayleigh_median() {
        // 1 − exp(−r²/2) = 1/2 at r = √(2 ln 2).
        let r = CEP_ISOTROPIC_FACTOR;
        assert!((1.0 - (-0.5 * r * r).exp() - 0.5).abs() < 1e-16);
        assert!((r - (2.0 * std::f64::consts::LN_2).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn median_odd_and_even() {
        assert_eq!(cep(&[3.0, 1.0, 2.0]).unwrap(), 2.0);
        assert_eq!(cep(&[4.0, 1.0, 3.0, 2.0]).unwrap(), 2.5);
        assert_eq!(cep(&[7.0]).unwrap(), 7.0);
        assert!(cep(&[]).is_err());
        assert!(cep(&[1.0, -1.0]).is_err());
        assert!(cep(&[1.0, f64::NAN]).is_err());
    }

    #[test]
    fn over_time_takes_column_medians() {
        // 3 runs x 2 times.
        let radii = [1.0, 10.0, 3.0, 30.0, 2.0, 20.0];
        let mut out = [0.0; 2];
        cep_over_time(&radii, 3, &mut out).unwrap();
        assert_eq!(out, [2.0, 20.0]);
        assert!(cep_over_time(&radii, 4, &mut out).is_err());
    }

    #[test]
    fn gaussian_principal_axes_of_a_rotated_set() {
        // Points ±(3, 0) and ±(0, 1) rotated by 30°: σ_1² = 4.5, σ_2² = 0.5 about the origin.
        let (s, c) = 30f64.to_radians().sin_cos();
        let pts = [(3.0, 0.0), (-3.0, 0.0), (0.0, 1.0), (0.0, -1.0)];
        let e: Vec<f64> = pts
            .iter()
            .flat_map(|&(x, y)| [c * x - s * y, s * x + c * y])
            .collect();
        let g = cep_gaussian(&e).unwrap();
        assert!((g.sigma_major - 4.5f64.sqrt()).abs() < 1e-14);
        assert!((g.sigma_minor - 0.5f64.sqrt()).abs() < 1e-14);
        assert!(
            (g.cep - 0.5 * CEP_ISOTROPIC_FACTOR * (4.5f64.sqrt() + 0.5f64.sqrt())).abs() < 1e-14
        );
    }

    #[test]
    fn horizontal_errors_of_small_offsets_match_the_radii() {
        // 1e-6 rad of latitude is R_M·1e-6 m north; of longitude R_T cos φ·1e-6 m east.
        let e = Ellipsoid::WGS84;
        let lat = 45f64.to_radians();
        let r = e.radii(lat).unwrap();
        let (r_m, r_t) = (r.r_meridian, r.r_transverse);
        let truth = [lat, 0.3, 100.0, lat, 0.3, 100.0];
        let est = [lat + 1e-6, 0.3, 100.0, lat, 0.3 + 1e-6, 100.0];
        let mut out = [0.0; 4];
        horizontal_errors(&e, &est, &truth, &mut out).unwrap();
        // Chord vs arc differ by O(R·1e-18); curvature of the offset by O(R·1e-12) down.
        assert!((out[0] - (r_m + 100.0) * 1e-6).abs() < 1e-6, "{}", out[0]);
        assert!(out[1].abs() < 1e-6);
        assert!(
            (out[3] - (r_t + 100.0) * lat.cos() * 1e-6).abs() < 1e-6,
            "{}",
            out[3]
        );
        // The parallel curves towards the polar axis: a chord of length d along it points
        // north by d² tan φ / (2 (R_T + h)) (≈ 1.6e-6 m here); ECEF rounding ~1e-9 m.
        let d = out[3];
        assert!(
            (out[2] - d * d * lat.tan() / (2.0 * (r_t + 100.0))).abs() < 1e-8,
            "{}",
            out[2]
        );
    }
}
