//! Geodetic coordinates (latitude φ, longitude λ, height h above the ellipsoid) and
//! earth-centred earth-fixed Cartesian coordinates r_e (seed §3.5.1).
//!
//! - Forward (closed form): with N = r_T = a/√(1 − e² sin²φ),
//!   x = (N + h) cos φ cos λ, y = (N + h) cos φ sin λ, z = (N(1 − e²) + h) sin φ.
//! - Inverse: the closed form of Vermeille (2011), *An analytical method to transform
//!   geocentric into geodetic coordinates*, J. Geodesy 85:105–117, arranged as in C. F. F.
//!   Karney's GeographicLib `Geocentric::IntReverse` (sign choices that avoid cancellation and a
//!   limit for points inside the evolute on the equatorial plane). It is exact to rounding for
//!   every finite point, the centre included: a point inside the evolute gets the nearest
//!   surface point (at the centre: the north pole, h = −b). Longitude is returned in (−π, π];
//!   on the polar axis it is 0.

use crate::earth::radii::check_len;
use crate::earth::Ellipsoid;
use crate::error::{check_finite, check_latitude, check_rows, Result};
use std::f64::consts::PI;

/// A geodetic position on an ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geodetic {
    /// Geodetic latitude φ, rad, in [−π/2, π/2] (angle of the ellipsoid normal to the equator).
    pub lat: f64,
    /// Longitude λ, rad, east positive, in (−π, π] when produced by this module.
    pub lon: f64,
    /// Height h above the ellipsoid along the normal, m (up positive).
    pub alt: f64,
}

impl Geodetic {
    /// Checks that the latitude is in [−π/2, π/2] and every value finite.
    pub fn check(&self) -> Result<()> {
        check_latitude("lat", self.lat)?;
        check_finite("lon", &[self.lon])?;
        check_finite("alt", &[self.alt])
    }
}

impl Ellipsoid {
    /// ECEF position r_e (m) of the geodetic point `p`.
    pub fn lla_to_ecef(&self, p: Geodetic) -> Result<[f64; 3]> {
        p.check()?;
        Ok(self.lla_to_ecef_unchecked(p))
    }

    pub(crate) fn lla_to_ecef_unchecked(&self, p: Geodetic) -> [f64; 3] {
        let (s, c) = p.lat.sin_cos();
        let (sl, cl) = p.lon.sin_cos();
        let n = self.a / (1.0 - self.e2() * s * s).sqrt();
        let rho = (n + p.alt) * c;
        [rho * cl, rho * sl, (n * (1.0 - self.e2()) + p.alt) * s]
    }

    /// Geodetic coordinates of the ECEF point `r_e` (m); exact for every finite point (see the
    /// module notes for the method and the convention inside the evolute).
    pub fn ecef_to_lla(&self, r_e: [f64; 3]) -> Result<Geodetic> {
        check_finite("r_e", &r_e)?;
        Ok(self.ecef_to_lla_unchecked(r_e))
    }

    pub(crate) fn ecef_to_lla_unchecked(&self, r_e: [f64; 3]) -> Geodetic {
        let [x, y, z] = r_e;
        let r = x.hypot(y);
        let (slam, clam) = if r != 0.0 { (y / r, x / r) } else { (0.0, 1.0) };
        let mut lon = slam.atan2(clam);
        if lon == -PI {
            lon = PI; // atan2(−0, −1) = −π; the range is (−π, π]
        }
        let (sphi, cphi, alt) = self.vermeille(r, z);
        Geodetic { lat: sphi.atan2(cphi), lon, alt }
    }

    /// Vermeille's closed form in the meridian plane: (sin φ, cos φ, h) (unnormalised sine and
    /// cosine) for the point at distance `r` from the axis and height `z` above the equator.
    fn vermeille(&self, r: f64, z: f64) -> (f64, f64, f64) {
        let a = self.a;
        let e2 = self.e2();
        let e2m = 1.0 - e2;
        let e4 = e2 * e2;
        let dist = r.hypot(z);
        if dist > 2.0 * a / f64::EPSILON {
            // So far away that the earth is a point; avoids overflow below.
            return (z, r, dist);
        }
        // A |z| this small (< 1e-100 a) is the equatorial plane to far below rounding; zeroing
        // it keeps q = e²ᵐ(z/a)² out of the subnormal range, where the general formulas lose
        // every digit (z ≈ 1e-150 m gave metres of error; GeographicLib 2.1.2 has the same flaw).
        let z_sign = z;
        let z = if z.abs() < 1e-100 * a { 0.0 } else { z };
        let p = (r / a).powi(2);
        let q = e2m * (z / a).powi(2);
        let rr = (p + q - e4) / 6.0;
        if e4 * q == 0.0 && rr <= 0.0 {
            // On the equatorial plane inside the evolute: the limit of the general formulas
            // (k → 0 there gives 0/0): nearest surface point is off the plane.
            let zz = ((e4 - p) / e2m).sqrt();
            let xx = p.sqrt();
            let h = zz.hypot(xx);
            let sphi = if z_sign < 0.0 { -zz / h } else { zz / h };
            return (sphi, xx / h, -a * e2m * h / e2);
        }
        // S = r³·s and T = r·t avoid the division by r when r = 0.
        let s = e4 * p * q / 4.0;
        let r2 = rr * rr;
        let r3 = rr * r2;
        let disc = s * (2.0 * r3 + s);
        let mut u = rr;
        if disc >= 0.0 {
            let mut t3 = s + r3;
            // The sign of the root that maximises |T3| avoids cancellation.
            t3 += if t3 < 0.0 { -disc.sqrt() } else { disc.sqrt() };
            let t = t3.cbrt();
            u += t + if t != 0.0 { r2 / t } else { 0.0 };
        } else {
            // Three real roots; pick the one without cancellation (disc < 0 implies rr < 0).
            let ang = (-disc).sqrt().atan2(-(s + r3));
            u += 2.0 * rr * (ang / 3.0).cos();
        }
        let v = (u * u + e4 * q).sqrt(); // > 0
        let uv = if u < 0.0 { e4 * q / (v - u) } else { u + v }; // u + v, > 0, no cancellation
        let w = (e2 * (uv - q) / (2.0 * v)).max(0.0);
        let k = uv / ((uv + w * w).sqrt() + w);
        let k2 = k + e2;
        let d = k * r / k2;
        let hh = (z / k).hypot(r / k2);
        let alt = (1.0 - e2m / k) * d.hypot(z);
        ((z / k) / hh, (r / k2) / hh, alt)
    }

    /// Geocentric latitude ψ (rad) of the point at geodetic latitude `lat` and height `alt`
    /// (m): ψ = atan2((N(1 − e²) + h) sin φ, (N + h) cos φ); at h = 0, tan ψ = (1 − e²) tan φ.
    pub fn geocentric_latitude(&self, lat: f64, alt: f64) -> Result<f64> {
        check_latitude("lat", lat)?;
        check_finite("alt", &[alt])?;
        let r = self.lla_to_ecef_unchecked(Geodetic { lat, lon: 0.0, alt });
        Ok(r[2].atan2(r[0]))
    }

    /// Batched [`Ellipsoid::lla_to_ecef`]: n rows [φ, λ, h] in, n rows [x, y, z] out.
    pub fn lla_to_ecef_batch(&self, lla: &[f64], out: &mut [f64]) -> Result<()> {
        let n = check_rows("lla", lla, 3)?;
        check_len("out", out, 3 * n)?;
        for (p, o) in lla.chunks_exact(3).zip(out.chunks_exact_mut(3)) {
            o.copy_from_slice(&self.lla_to_ecef(Geodetic { lat: p[0], lon: p[1], alt: p[2] })?);
        }
        Ok(())
    }

    /// Batched [`Ellipsoid::ecef_to_lla`]: n rows [x, y, z] in, n rows [φ, λ, h] out.
    pub fn ecef_to_lla_batch(&self, r_e: &[f64], out: &mut [f64]) -> Result<()> {
        let n = check_rows("r_e", r_e, 3)?;
        check_len("out", out, 3 * n)?;
        for (p, o) in r_e.chunks_exact(3).zip(out.chunks_exact_mut(3)) {
            let g = self.ecef_to_lla([p[0], p[1], p[2]])?;
            o.copy_from_slice(&[g.lat, g.lon, g.alt]);
        }
        Ok(())
    }

    /// Batched [`Ellipsoid::geocentric_latitude`] over n latitudes and n heights.
    pub fn geocentric_latitude_batch(&self, lat: &[f64], alt: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("alt", alt, lat.len())?;
        check_len("out", out, lat.len())?;
        for i in 0..lat.len() {
            out[i] = self.geocentric_latitude(lat[i], alt[i])?;
        }
        Ok(())
    }
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_maps_to_north_pole_at_minus_b() {
        let e = Ellipsoid::WGS84;
        let g = e.ecef_to_lla([0.0, 0.0, 0.0]).unwrap();
        assert!((g.lat - PI / 2.0).abs() < 1e-15);
        assert!((g.alt + e.b()).abs() < 1e-8, "{}", g.alt);
    }

    #[test]
    fn minus_180_longitude_comes_back_as_plus_180() {
        let e = Ellipsoid::WGS84;
        let g = e.ecef_to_lla([-6378137.0, -0.0, 0.0]).unwrap();
        assert_eq!(g.lon, PI);
    }
}
