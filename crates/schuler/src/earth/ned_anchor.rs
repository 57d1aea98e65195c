//! The latitude-only earth quantities of a NED navigator ([`NedPoint`]) near an anchor
//! latitude φ0, by short series in `δ = φ − φ0` instead of a `sin_cos`, a square root and two
//! divisions per step. A strapdown step moves the latitude by ~1e-7 rad, so hundreds of steps
//! share one exact evaluation ([`Ellipsoid::ned_point`]) and each adds a correction whose
//! truncation is below 1e-19 (relative): the values agree with `ned_point` to a few ulp (tests
//! below), with no error carried from step to step (each step is a function of the anchor and
//! its own δ only). Leaving `|δ| ≤` [`NED_ANCHOR_RADIUS`] re-anchors at the new latitude.
//!
//! Series (the remainders are the first omitted terms at `|δ| = 2e-5`):
//! - `sin δ = δ − δ³/6` (`δ⁵/120 ≤ 2.7e-26`), `cos δ − 1 = −δ²/2` (`δ⁴/24 ≤ 6.7e-21`), then
//!   `sin φ − sin φ0 = c0 sin δ + s0 (cos δ − 1)`, `cos φ − cos φ0 = c0 (cos δ − 1) − s0 sin δ`;
//! - `w = 1 − e² sin²φ = w0 (1 + ε)`, `ε = −e² (s − s0)(s + s0)/w0`, `|ε| ≤ 2e²|δ|/w0 ≤ 2.7e-7`;
//!   `r_T = r_T0 (1 + ε)^(−1/2) = r_T0 (1 − ε/2 + 3ε²/8)` (`5|ε|³/16 ≤ 6.2e-21`) and
//!   `r_M = r_M0 (1 + ε)^(−3/2) = r_M0 (1 − 3ε/2 + 15ε²/8)` (`35|ε|³/16 ≤ 4.3e-20`).

use crate::earth::nav_rates::NedPoint;
use crate::earth::Ellipsoid;
use crate::error::Result;

/// Largest |φ − φ0| (rad, ≈ 130 m north) evaluated from the anchor; farther, the anchor moves.
pub const NED_ANCHOR_RADIUS: f64 = 2e-5;

/// [`NedPoint`] evaluation about a moving anchor latitude (module notes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NedAnchor {
    /// The exact quantities at the anchor φ0 (`lat` NaN before the first evaluation).
    p0: NedPoint,
    /// `−e²/w0`, `w0 = 1 − e² sin²φ0`.
    k_eps: f64,
    /// Earth rotation rate ω, rad/s.
    omega: f64,
}

impl Default for NedAnchor {
    fn default() -> Self {
        NedAnchor::new()
    }
}

impl NedAnchor {
    /// No anchor yet: the first [`NedAnchor::point`] evaluates exactly and anchors there.
    pub const fn new() -> NedAnchor {
        let p0 = NedPoint { lat: f64::NAN, sin_lat: 0.0, cos_lat: 0.0, r_meridian: 0.0, r_transverse: 0.0, w_ie_n: [0.0; 3] };
        NedAnchor { p0, k_eps: 0.0, omega: 0.0 }
    }

    /// The anchor latitude φ0, rad (NaN before the first evaluation).
    pub fn anchor_lat(&self) -> f64 {
        self.p0.lat
    }

    /// [`Ellipsoid::ned_point`] at `lat` (rad), to a few ulp, from the anchor when
    /// `|lat − φ0| ≤` [`NED_ANCHOR_RADIUS`], else exactly (re-anchoring there). Always the same
    /// `ell`.
    ///
    /// Errors: `lat` outside [−π/2, π/2] (or NaN).
    #[inline(always)]
    pub fn point(&mut self, ell: &Ellipsoid, lat: f64) -> Result<NedPoint> {
        // NaN-safe: no anchor yet (φ0 NaN) and a NaN latitude both take the exact path. At the
        // new anchor δ = 0 and the series below return its exact values unchanged (±0 terms).
        if !((lat - self.p0.lat).abs() <= NED_ANCHOR_RADIUS && lat.abs() <= std::f64::consts::FRAC_PI_2) {
            self.reanchor(ell, lat)?;
        }
        let p0 = &self.p0;
        let d = lat - p0.lat;
        let (s0, c0) = (p0.sin_lat, p0.cos_lat);
        let d2 = d * d;
        let sin_d = d - d * d2 * (1.0 / 6.0);
        let cos_d_m1 = -0.5 * d2;
        let ds = c0 * sin_d + s0 * cos_d_m1;
        let dc = c0 * cos_d_m1 - s0 * sin_d;
        let (s, c) = (s0 + ds, c0 + dc);
        let eps = self.k_eps * ds * (s + s0);
        let r_transverse = p0.r_transverse + p0.r_transverse * eps * (-0.5 + 0.375 * eps);
        let r_meridian = p0.r_meridian + p0.r_meridian * eps * (-1.5 + 1.875 * eps);
        Ok(NedPoint { lat, sin_lat: s, cos_lat: c, r_meridian, r_transverse, w_ie_n: [self.omega * c, 0.0, -self.omega * s] })
    }

    #[cold]
    #[inline(never)]
    fn reanchor(&mut self, ell: &Ellipsoid, lat: f64) -> Result<()> {
        let p = ell.ned_point(lat)?;
        let e2 = ell.e2();
        *self = NedAnchor { p0: p, k_eps: -e2 / (1.0 - e2 * p.sin_lat * p.sin_lat), omega: ell.omega };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each value within `ulps` ulp of the exact `ned_point` (angles and sin/cos against 1,
    /// radii relative), over latitudes from pole to pole and offsets across the whole radius.
    #[test]
    fn agrees_with_the_exact_point_across_the_radius() {
        let e = Ellipsoid::WGS84;
        let eps = f64::EPSILON;
        let mut worst = [0.0_f64; 4];
        for i in 0..=200 {
            let lat0 = (-90.0 + i as f64 * 0.9).to_radians().clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
            for j in -20..=20 {
                let lat = lat0 + j as f64 * (0.9999 * NED_ANCHOR_RADIUS / 20.0);
                if lat.abs() > std::f64::consts::FRAC_PI_2 {
                    continue;
                }
                let mut a = NedAnchor::new();
                assert_eq!(a.point(&e, lat0).unwrap(), e.ned_point(lat0).unwrap(), "the first call is exact");
                let p = a.point(&e, lat).unwrap();
                assert_eq!(a.anchor_lat(), lat0, "inside the radius the anchor stays");
                let x = e.ned_point(lat).unwrap();
                let errs = [
                    (p.sin_lat - x.sin_lat).abs() / eps,
                    (p.cos_lat - x.cos_lat).abs() / eps,
                    (p.r_meridian / x.r_meridian - 1.0).abs() / eps,
                    (p.r_transverse / x.r_transverse - 1.0).abs() / eps,
                ];
                for k in 0..4 {
                    worst[k] = worst[k].max(errs[k]);
                }
                for k in [0, 2] {
                    assert!((p.w_ie_n[k] - x.w_ie_n[k]).abs() <= 3.0 * eps * e.omega, "{lat}: {:?} vs {:?}", p.w_ie_n, x.w_ie_n);
                }
                assert_eq!(p.lat, lat);
            }
        }
        // sin_cos is within 1 ulp of libm and each side adds a few roundings
        assert!(worst.iter().all(|w| *w <= 3.0), "worst ulps [sin, cos, r_M, r_T] = {worst:?}");
    }

    /// Outside the radius it re-anchors (exact values there); bad latitudes are refused.
    #[test]
    fn reanchors_outside_the_radius_and_refuses_bad_latitudes() {
        let e = Ellipsoid::WGS84;
        let mut a = NedAnchor::new();
        a.point(&e, 0.7).unwrap();
        let lat = 0.7 + 1.0001 * NED_ANCHOR_RADIUS;
        assert_eq!(a.point(&e, lat).unwrap(), e.ned_point(lat).unwrap());
        assert_eq!(a.anchor_lat(), lat);
        assert!(a.point(&e, f64::NAN).is_err());
        let mut b = NedAnchor::new();
        b.point(&e, std::f64::consts::FRAC_PI_2).unwrap();
        assert!(b.point(&e, std::f64::consts::FRAC_PI_2 + 1e-6).is_err(), "past the pole inside the radius");
        assert!(b.point(&e, 1.6).is_err());
    }
}
