//! Radii of curvature of the ellipsoid and the latitude / longitude / height rates they imply
//! (seed §3.5.3.3, Eqs. 3.10–3.16).
//!
//! With e² = (a² − b²)/a² and geodetic latitude φ:
//!
//! - meridional radius r_M = a(1 − e²)/(1 − e² sin²φ)^{3/2} (Eq. 3.11; Eq. 3.10 writes the same
//!   numerator as b²/a, which equals a(1 − e²): both printed forms are right);
//! - transverse (prime-vertical) radius r_T = a/√(1 − e² sin²φ) (Eq. 3.14);
//! - dφ/dt = v_N/(r_M + h) (Eq. 3.12), dλ/dt = v_E/((r_T + h) cos φ) (Eq. 3.15), dh/dt = −v_D
//!   (h up, v_D down).
//!
//! The longitude rate is singular on the polar axis; it is refused there (use a wander-azimuth
//! frame, [`crate::earth::local_frames`]).

use crate::earth::Ellipsoid;
use crate::error::{check_finite, check_latitude, check_len, check_n_rows, Error, Result};

/// Distance from the polar axis, m, below which the longitude rate (and the vertical transport
/// rate, ∝ tan φ) is refused as undefined. At `lat = ±FRAC_PI_2` in f64, cos φ ≈ 6e-17 and the
/// distance is ≈ 4e-10 m, so the exact pole is refused.
pub const POLE_AXIS_DISTANCE_MIN: f64 = 1e-6;

/// Meridional and transverse radii of curvature at one latitude, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Radii {
    /// Meridional radius r_M (north–south curvature), m.
    pub r_meridian: f64,
    /// Transverse (prime-vertical, east–west) radius r_T, m.
    pub r_transverse: f64,
}

/// Rates of the geodetic coordinates for a velocity resolved in NED.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatLonRates {
    /// dφ/dt, rad/s.
    pub lat_rate: f64,
    /// dλ/dt, rad/s.
    pub lon_rate: f64,
    /// dh/dt (height up), m/s.
    pub alt_rate: f64,
}

impl Ellipsoid {
    /// Radii of curvature at geodetic latitude `lat` (rad, in [−π/2, π/2]), m
    /// (Eqs. 3.11 and 3.14).
    pub fn radii(&self, lat: f64) -> Result<Radii> {
        check_latitude("lat", lat)?;
        Ok(self.radii_unchecked(lat))
    }

    /// [`Ellipsoid::radii`] without the latitude check, for callers that checked already.
    pub(crate) fn radii_unchecked(&self, lat: f64) -> Radii {
        let e2 = self.e2();
        let s = lat.sin();
        let w2 = 1.0 - e2 * s * s;
        let w = w2.sqrt();
        let r_transverse = self.a / w;
        Radii {
            r_meridian: r_transverse * (1.0 - e2) / w2,
            r_transverse,
        }
    }

    /// Geodetic coordinate rates from the NED velocity `v_n` = [v_N, v_E, v_D] (m/s) at
    /// latitude `lat` (rad) and height `alt` (m above the ellipsoid): Eqs. 3.12, 3.15 and
    /// dh/dt = −v_D.
    ///
    /// Errors: `lat` outside [−π/2, π/2]; `alt` at or below −r_M (curvature centre); a point
    /// closer than [`POLE_AXIS_DISTANCE_MIN`] to the polar axis (longitude rate undefined).
    pub fn latlon_rates(&self, lat: f64, alt: f64, v_n: [f64; 3]) -> Result<LatLonRates> {
        let (rm_h, rt_h) = self.curvature_distances(lat, alt)?;
        check_finite("v_n", &v_n)?;
        let axis = rt_h * lat.cos();
        check_off_axis(axis, lat)?;
        Ok(LatLonRates {
            lat_rate: v_n[0] / rm_h,
            lon_rate: v_n[1] / axis,
            alt_rate: -v_n[2],
        })
    }

    /// (r_M + h, r_T + h), m, after checking `lat`, `alt` and that both are positive.
    pub(crate) fn curvature_distances(&self, lat: f64, alt: f64) -> Result<(f64, f64)> {
        check_latitude("lat", lat)?;
        check_finite("alt", &[alt])?;
        let r = self.radii_unchecked(lat);
        let rm_h = r.r_meridian + alt;
        if rm_h <= 0.0 {
            return Err(Error::OutOfRange {
                arg: "alt",
                message: format!(
                    "height {alt} m puts the point at or beyond the meridional centre of curvature (r_M = {} m)",
                    r.r_meridian
                ),
            });
        }
        Ok((rm_h, r.r_transverse + alt))
    }

    /// Batched [`Ellipsoid::radii`]: `lat` holds n latitudes, `out` receives n rows
    /// [r_M, r_T] (row-major n×2).
    pub fn radii_batch(&self, lat: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("out", out, lat.len() * 2)?;
        for (phi, o) in lat.iter().zip(out.chunks_exact_mut(2)) {
            let r = self.radii(*phi)?;
            o[0] = r.r_meridian;
            o[1] = r.r_transverse;
        }
        Ok(())
    }

    /// Batched [`Ellipsoid::latlon_rates`]: n latitudes, n heights, n×3 `v_n`; `out` receives
    /// n rows [dφ/dt, dλ/dt, dh/dt].
    pub fn latlon_rates_batch(&self, lat: &[f64], alt: &[f64], v_n: &[f64], out: &mut [f64]) -> Result<()> {
        let n = lat.len();
        check_len("alt", alt, n)?;
        check_n_rows("v_n", v_n, 3, n)?;
        check_len("out", out, 3 * n)?;
        for i in 0..n {
            let v = [v_n[3 * i], v_n[3 * i + 1], v_n[3 * i + 2]];
            let r = self.latlon_rates(lat[i], alt[i], v)?;
            out[3 * i..3 * i + 3].copy_from_slice(&[r.lat_rate, r.lon_rate, r.alt_rate]);
        }
        Ok(())
    }
}

/// Refuses a point on (or within [`POLE_AXIS_DISTANCE_MIN`] of) the polar axis.
pub(crate) fn check_off_axis(axis_distance: f64, lat: f64) -> Result<()> {
    if axis_distance.abs() < POLE_AXIS_DISTANCE_MIN {
        Err(Error::OutOfRange {
            arg: "lat",
            message: format!(
                "longitude rate and vertical transport rate are undefined on the polar axis (lat = {lat} rad, {axis_distance} m from the axis); use a wander-azimuth frame"
            ),
        })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. 3.10 (b²/a numerator) and Eq. 3.11 (a(1 − e²)) agree.
    #[test]
    fn eq_3_10_equals_eq_3_11() {
        let e = Ellipsoid::WGS84;
        for deg in [0.0_f64, 30.0, 45.0, 60.0, 90.0] {
            let s = deg.to_radians().sin();
            let w = (1.0 - e.e2() * s * s).powf(1.5);
            let r310 = e.b() * e.b() / (e.a * w);
            let r = e.radii(deg.to_radians()).unwrap();
            assert!((r.r_meridian - r310).abs() < 1e-6, "{deg}: {} vs {r310}", r.r_meridian);
        }
    }

    #[test]
    fn pole_longitude_rate_is_refused() {
        let e = Ellipsoid::WGS84;
        assert!(e.latlon_rates(std::f64::consts::FRAC_PI_2, 0.0, [1.0, 1.0, 0.0]).is_err());
        assert!(e.latlon_rates(1.6, 0.0, [1.0, 1.0, 0.0]).is_err());
    }
}
