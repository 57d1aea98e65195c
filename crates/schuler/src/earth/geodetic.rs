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

use crate::attitude::sincos::sin_cos;
use crate::earth::Ellipsoid;
use crate::error::{check_finite, check_latitude, check_len, check_rows, Result};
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
        let (s, c) = sin_cos(p.lat);
        let (sl, cl) = sin_cos(p.lon);
        let (rho, z) = self.meridian_rz(s, c, p.alt);
        [rho * cl, rho * sl, z]
    }

    /// Meridian-plane coordinates (R, Z), m, of the point at height `alt` (m) whose geodetic
    /// latitude has sine `sin_lat` and cosine `cos_lat`: R = (N + h) cos φ from the rotation
    /// axis, Z = (N(1 − e²) + h) sin φ above the equator. Takes the sine and cosine so that
    /// callers that also need them (normal gravity's NED projection) compute them once.
    pub(crate) fn meridian_rz(&self, sin_lat: f64, cos_lat: f64, alt: f64) -> (f64, f64) {
        let e2 = self.e2();
        let n = self.a / (1.0 - e2 * sin_lat * sin_lat).sqrt();
        ((n + alt) * cos_lat, (n * (1.0 - e2) + alt) * sin_lat)
    }

    /// Geodetic coordinates of the ECEF point `r_e` (m); exact for every finite point (see the
    /// module notes for the method and the convention inside the evolute).
    pub fn ecef_to_lla(&self, r_e: [f64; 3]) -> Result<Geodetic> {
        check_finite("r_e", &r_e)?;
        Ok(self.ecef_to_lla_unchecked(r_e))
    }

    pub(crate) fn ecef_to_lla_unchecked(&self, r_e: [f64; 3]) -> Geodetic {
        let [x, y, z] = r_e;
        let r = hypot(x, y);
        // atan2(y, x) directly (no division by r: one rounding fewer); the polar axis gives 0.
        let mut lon = if r != 0.0 { y.atan2(x) } else { 0.0 };
        if lon == -PI {
            lon = PI; // atan2(−0, −1) = −π; the range is (−π, π]
        }
        let (sphi, cphi, alt) = self.vermeille(r, z);
        // cos φ ≥ 0 always (+0 at the poles, where the ratio is ±inf and atan gives ±π/2), so
        // atan of the ratio is atan2 at half the cost; the quotient's rounding moves φ by at
        // most 2⁻⁵⁴ rad.
        Geodetic { lat: (sphi / cphi).atan(), lon, alt }
    }

    /// Vermeille's closed form in the meridian plane: (sin φ, cos φ, h) (unnormalised sine and
    /// cosine) for the point at distance `r` from the axis and height `z` above the equator.
    fn vermeille(&self, r: f64, z: f64) -> (f64, f64, f64) {
        let a = self.a;
        let e2 = self.e2();
        let e2m = 1.0 - e2;
        let e4 = e2 * e2;
        let dist = hypot(r, z);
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
            let h = hypot(zz, xx);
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
            let t = cbrt(t3);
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
        let hh = hypot(z / k, r / k2);
        let alt = (1.0 - e2m / k) * hypot(d, z);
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

/// `√(x² + y²)` without the cost of libm's `hypot` (~50 instructions, correctly scaled for
/// every input) where the squares can neither overflow nor lose digits to underflow: the larger
/// of `|x|, |y|` within [1e-150, 1e150]. There the plain form is within 1.5 ulp; outside it
/// (and for NaN/inf) falls back to `f64::hypot`.
#[inline]
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    let m = x.abs().max(y.abs());
    if m > 1e-150 && m < 1e150 {
        (x * x + y * y).sqrt()
    } else {
        x.hypot(y)
    }
}

/// Real cube root, error < 0.667 ulp, ~35 instructions (Rust's `f64::cbrt` is the correctly
/// rounded CORE-MATH port, ~140). The method of FreeBSD/musl `s_cbrt.c` (Sun Microsystems
/// 1993, B. Evans 2005): exponent/3 by integer arithmetic, a polynomial for 1/∛ to 23 bits,
/// rounded to 21 bits so that `t²` is exact, then one Newton step in double precision.
#[inline]
pub(crate) fn cbrt(x: f64) -> f64 {
    const B1: u32 = 715_094_163; // (1023 − 1023/3 − 0.03306235651) · 2²⁰
    const B2: u32 = 696_219_795; // (1023 − 1023/3 − 54/3 − 0.03306235651) · 2²⁰
    const P0: f64 = f64::from_bits(0x3FFE03E6_0F61E692); // 1.875_951_824_271_770_096_43
    const P1: f64 = f64::from_bits(0xBFFE28E0_92F02420); // -1.884_979_795_433_771_698_75
    const P2: f64 = f64::from_bits(0x3FF9F160_4A49D6C2); // 1.621_429_720_105_354_466_140
    const P3: f64 = f64::from_bits(0xBFE844CB_BEE751D9); // -0.758_397_934_778_766_047_437
    const P4: f64 = f64::from_bits(0x3FC2B000_D4E4EDD7); // 0.145_996_192_886_612_446_982
    let mut hx = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
    if hx >= 0x7ff0_0000 {
        return x + x; // NaN, ±inf
    }
    if hx < 0x0010_0000 {
        // zero or subnormal: scale by 2⁵⁴ first
        hx = (((x * f64::from_bits(0x4350_0000_0000_0000)).to_bits() >> 32) as u32) & 0x7fff_ffff;
        if hx == 0 {
            return x;
        }
        hx = hx / 3 + B2;
    } else {
        hx = hx / 3 + B1;
    }
    let mut t = f64::from_bits((x.to_bits() & (1u64 << 63)) | ((hx as u64) << 32));
    let r = (t * t) * (t / x);
    t *= (P0 + r * (P1 + r * P2)) + ((r * r) * r) * (P3 + r * P4);
    t = f64::from_bits((t.to_bits().wrapping_add(0x8000_0000)) & 0xffff_ffff_c000_0000);
    let s = t * t; // exact
    let r = x / s;
    let w = t + t;
    let r = (r - t) / (w + r);
    t + t * r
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

    /// Oracle: `f64::cbrt` (correctly rounded); within 1 ulp over 60 decades, signs, zero,
    /// subnormals and non-finite values.
    #[test]
    fn cbrt_within_one_ulp_of_correctly_rounded() {
        let mut x = 1e-310_f64;
        while x < 1e300 {
            for v in [x, -x, x * 1.2345678901, -x * 7.654321] {
                let (got, exact) = (cbrt(v), v.cbrt());
                assert!((got - exact).abs() <= exact.abs() * f64::EPSILON, "{v}: {got} vs {exact}");
            }
            x *= 1.37;
        }
        assert_eq!(cbrt(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(cbrt(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(cbrt(-27.0), -3.0);
        assert!(cbrt(f64::NAN).is_nan());
        assert_eq!(cbrt(f64::NEG_INFINITY), f64::NEG_INFINITY);
    }

    /// Oracle: `f64::hypot`; the fast form stays within 2 ulp, and extreme inputs fall back.
    #[test]
    fn hypot_matches_libm() {
        for (x, y) in [(3.0, 4.0), (1e-200, 1e-200), (1e200, -1e200), (6.4e6, 1e-3), (0.0, -0.0), (-2.5e-160, 1e-140)] {
            let (got, exact) = (hypot(x, y), f64::hypot(x, y));
            assert!((got - exact).abs() <= 2.0 * exact * f64::EPSILON, "{x} {y}: {got} vs {exact}");
        }
        assert!(hypot(f64::NAN, 1.0).is_nan() && hypot(f64::INFINITY, f64::NAN).is_infinite());
    }

    #[test]
    fn minus_180_longitude_comes_back_as_plus_180() {
        let e = Ellipsoid::WGS84;
        let g = e.ecef_to_lla([-6378137.0, -0.0, 0.0]).unwrap();
        assert_eq!(g.lon, PI);
    }
}
