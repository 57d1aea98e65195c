//! Earth rate, transport rate and geodetic coordinate rates of a NED navigator evaluated
//! together at one latitude: one `sin_cos`, one radii evaluation and one set of checks per
//! step, for the strapdown hot loop. The values agree with the single-purpose functions
//! ([`Ellipsoid::earth_rate_n`], [`Ellipsoid::transport_rate_n`], [`Ellipsoid::latlon_rates`],
//! [`Ellipsoid::radii`]) to a few ulp (tests below); those stay the reference.

use crate::attitude::sincos::sin_cos;
use crate::earth::radii::{check_off_axis, LatLonRates};
use crate::earth::Ellipsoid;
use crate::error::{check_latitude, Error, Result};

/// Latitude-only earth quantities at a point of a NED navigator (see [`Ellipsoid::ned_point`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NedPoint {
    /// Geodetic latitude φ, rad.
    pub lat: f64,
    /// sin φ.
    pub sin_lat: f64,
    /// cos φ.
    pub cos_lat: f64,
    /// Meridional radius r_M, m (Eq. 3.11).
    pub r_meridian: f64,
    /// Transverse radius r_T, m (Eq. 3.14).
    pub r_transverse: f64,
    /// Earth rate resolved in NED, `w_ie_n = ω [cos φ, 0, −sin φ]`, rad/s.
    pub w_ie_n: [f64; 3],
}

/// Transport rate and geodetic rates for one height and NED velocity at a [`NedPoint`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NedRates {
    /// Transport rate `w_en_n = [v_E/(r_T+h), −v_N/(r_M+h), −v_E tan φ/(r_T+h)]`, rad/s
    /// (`ċ_ne = −[w_en_n×] c_ne`).
    pub w_en_n: [f64; 3],
    /// dφ/dt = v_N/(r_M+h), dλ/dt = v_E/((r_T+h) cos φ), dh/dt = −v_D.
    pub rates: LatLonRates,
}

impl Ellipsoid {
    /// The latitude-only quantities at geodetic latitude `lat` (rad): sin/cos, both radii of
    /// curvature and the earth rate, from one `sin_cos`.
    ///
    /// Errors: `lat` outside [−π/2, π/2] (or NaN).
    pub fn ned_point(&self, lat: f64) -> Result<NedPoint> {
        check_latitude("lat", lat)?;
        let (s, c) = sin_cos(lat);
        // r_T = a/√(1 − e² sin²φ), r_M = r_T (1 − e²)/(1 − e² sin²φ): the forms of radii.rs
        let e2 = self.e2();
        let w2 = 1.0 - e2 * s * s;
        let r_transverse = self.a / w2.sqrt();
        Ok(NedPoint {
            lat,
            sin_lat: s,
            cos_lat: c,
            r_meridian: r_transverse * (1.0 - e2) / w2,
            r_transverse,
            w_ie_n: [self.omega * c, 0.0, -self.omega * s],
        })
    }
}

impl NedPoint {
    /// Transport rate and geodetic rates at height `alt` (m) for the NED velocity `v_n` (m/s):
    /// three divisions. `w_en_n[2] = −λ̇ sin φ` (= `−v_E tan φ/(r_T+h)` without the tangent).
    ///
    /// Errors: `alt` not finite or at/below the meridional centre of curvature; a point closer
    /// than [`crate::earth::radii::POLE_AXIS_DISTANCE_MIN`] to the polar axis; a non-finite
    /// `v_n`.
    #[inline]
    pub fn rates(&self, alt: f64, v_n: [f64; 3]) -> Result<NedRates> {
        let rm_h = self.r_meridian + alt;
        let rt_h = self.r_transverse + alt;
        // one test for NaN/inf in alt or v_n and for a height beyond the curvature centre
        if !(rm_h > 0.0 && rt_h.is_finite() && (v_n[0] + v_n[1] + v_n[2]).is_finite()) {
            return Err(Error::OutOfRange {
                arg: "alt",
                message: format!(
                    "height {alt} m must be finite and above the meridional centre of curvature (r_M = {} m), v_n {v_n:?} finite",
                    self.r_meridian
                ),
            });
        }
        let axis = rt_h * self.cos_lat;
        check_off_axis(axis, self.lat)?;
        let lat_rate = v_n[0] / rm_h;
        let lon_rate = v_n[1] / axis;
        Ok(NedRates {
            w_en_n: [v_n[1] / rt_h, -lat_rate, -lon_rate * self.sin_lat],
            rates: LatLonRates { lat_rate, lon_rate, alt_rate: -v_n[2] },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `|a − b| ≤ ulps · ε · scale` component-wise (`scale` the vector's largest magnitude).
    fn close(a: &[f64], b: &[f64], ulps: f64, what: &str) {
        let scale = b.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= ulps * f64::EPSILON * scale, "{what}: {a:?} vs {b:?}");
        }
    }

    /// Agreement with the single-purpose functions over latitudes, heights and velocities.
    #[test]
    fn agrees_with_the_reference_functions() {
        let e = Ellipsoid::WGS84;
        for i in 0..=180 {
            let lat = (-89.99 + i as f64 * (179.98 / 180.0)).to_radians();
            let p = e.ned_point(lat).unwrap();
            let r = e.radii(lat).unwrap();
            close(&[p.r_meridian, p.r_transverse], &[r.r_meridian, r.r_transverse], 2.0, "radii");
            close(&p.w_ie_n, &e.earth_rate_n(lat).unwrap(), 2.0, "earth rate"); // sin φ within 1 ulp of libm, then one product
            for (alt, v) in [(0.0, [100.0, -30.0, 2.0]), (-400.0, [-5.0, 250.0, -20.0]), (1.2e4, [0.3, 0.0, 0.0]), (3e5, [7e3, 1e3, 50.0])] {
                let q = p.rates(alt, v).unwrap();
                close(&q.w_en_n, &e.transport_rate_n(lat, alt, v).unwrap(), 4.0, "transport rate");
                let l = e.latlon_rates(lat, alt, v).unwrap();
                close(&[q.rates.lat_rate], &[l.lat_rate], 1.0, "lat rate");
                close(&[q.rates.lon_rate], &[l.lon_rate], 2.0, "lon rate");
                assert_eq!(q.rates.alt_rate, l.alt_rate);
            }
        }
    }

    /// The same refusals as the reference functions.
    #[test]
    fn refuses_what_the_reference_functions_refuse() {
        let e = Ellipsoid::WGS84;
        assert!(e.ned_point(1.6).is_err() && e.ned_point(f64::NAN).is_err());
        let pole = e.ned_point(std::f64::consts::FRAC_PI_2).unwrap();
        assert!(pole.rates(0.0, [1.0, 1.0, 0.0]).is_err());
        assert!(e.latlon_rates(std::f64::consts::FRAC_PI_2, 0.0, [1.0, 1.0, 0.0]).is_err());
        let p = e.ned_point(0.5).unwrap();
        assert!(p.rates(f64::NAN, [1.0, 0.0, 0.0]).is_err());
        assert!(p.rates(0.0, [1.0, f64::INFINITY, 0.0]).is_err());
        assert!(p.rates(-7e6, [1.0, 0.0, 0.0]).is_err());
        assert!(e.transport_rate_n(0.5, -7e6, [1.0, 0.0, 0.0]).is_err());
    }
}
