//! Gravitation of the earth from its mass alone (no centrifugal term) in ECEF, truncated after
//! the J2 zonal term, plus the gravity vector (gravitation + centrifugal) of the same model and
//! the centrifugal acceleration `−ω×(ω×r)` of a rotating frame (seed §3.4.2.3, Eq. 3.8).
//!
//! The J2 potential (positive convention, `g = +∇V`), with `r = |r_e|` and `sin ψ = z/r`:
//!
//! ```text
//! V(r_e) = GM/r · [1 − J2 (a/r)² (3 sin²ψ − 1)/2]
//! g_x = −GM x/r³ · [1 + 3/2 J2 (a/r)² (1 − 5 z²/r²)]     (g_y alike with y)
//! g_z = −GM z/r³ · [1 + 3/2 J2 (a/r)² (3 − 5 z²/r²)]
//! ```
//!
//! For the exact gravitation of the WGS84 level ellipsoid (all its zonal terms) use
//! [`crate::earth::normal_gravity::NormalGravity::gravitation_e`]; the two differ by the J4 and
//! higher terms, at most ~3e-5 m/s² near the surface.

use crate::earth::wgs84::{WGS84_A, WGS84_GM, WGS84_OMEGA_IE};
use crate::error::{check_finite, check_len, check_rows, Error, Result};

/// Fully normalized second-degree zonal coefficient C̄2,0 of the WGS84 ellipsoid's normal
/// gravitational potential, dimensionless (NIMA TR8350.2 Table 3.4 / 3.1 of the 1997 edition:
/// −0.484166774985e-3). Not the EGM96 value of the real earth (−0.484165371736e-3).
pub const WGS84_C20: f64 = -0.484_166_774_985e-3;

/// Dynamical form factor J2 = −√5 · C̄2,0 of WGS84, dimensionless (1.082629821313305e-3).
pub const WGS84_J2: f64 = 1.082_629_821_313_305e-3;

/// Smallest accepted distance from the earth's centre, m: the model is singular at r = 0 and
/// meaningless deep inside the earth; this bound only keeps the arithmetic finite.
pub const MIN_RADIUS: f64 = 1.0;

/// A point mass plus the J2 zonal term, rotating at `omega` about the ECEF z axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct J2Gravity {
    /// Gravitational constant GM, m³/s².
    pub gm: f64,
    /// Reference radius a of the J2 coefficient, m.
    pub a: f64,
    /// Unnormalized J2, dimensionless.
    pub j2: f64,
    /// Rotation rate of the ECEF frame about its z axis, rad/s (used by `gravity_e` only).
    pub omega: f64,
}

impl J2Gravity {
    /// WGS84: GM, a, ω of NIMA TR8350.2 Table 3.1 and J2 = −√5 C̄2,0 ([`WGS84_J2`]).
    pub const WGS84: J2Gravity = J2Gravity { gm: WGS84_GM, a: WGS84_A, j2: WGS84_J2, omega: WGS84_OMEGA_IE };

    fn radius(r_e: &[f64; 3]) -> Result<f64> {
        check_finite("r_e", r_e)?;
        let r = (r_e[0] * r_e[0] + r_e[1] * r_e[1] + r_e[2] * r_e[2]).sqrt();
        if r < MIN_RADIUS {
            return Err(Error::OutOfRange {
                arg: "r_e",
                message: format!("|r_e| must be at least {MIN_RADIUS} m (gravitation is singular at the centre), got {r} m"),
            });
        }
        Ok(r)
    }

    /// Gravitational potential V (positive convention), m²/s², at ECEF position `r_e` (m);
    /// mass only, no centrifugal potential.
    pub fn potential(&self, r_e: &[f64; 3]) -> Result<f64> {
        let r = Self::radius(r_e)?;
        let sin2 = (r_e[2] / r).powi(2);
        Ok(self.gm / r * (1.0 - self.j2 * (self.a / r).powi(2) * (1.5 * sin2 - 0.5)))
    }

    /// Gravitational acceleration (mass only, **no** centrifugal) in ECEF, m/s², at ECEF
    /// position `r_e` (m): the gradient of [`J2Gravity::potential`].
    pub fn gravitation_e(&self, r_e: &[f64; 3]) -> Result<[f64; 3]> {
        let r = Self::radius(r_e)?;
        let [x, y, z] = *r_e;
        let k = self.gm / (r * r * r);
        let c = 1.5 * self.j2 * (self.a / r).powi(2);
        let z2 = 5.0 * (z / r).powi(2);
        let fxy = -k * (1.0 + c * (1.0 - z2));
        Ok([fxy * x, fxy * y, -k * z * (1.0 + c * (3.0 - z2))])
    }

    /// Gravity in ECEF, m/s², at ECEF position `r_e` (m): J2 gravitation **plus** the centrifugal
    /// acceleration `−ω×(ω×r_e) = ω² [x, y, 0]` of the earth-fixed frame.
    pub fn gravity_e(&self, r_e: &[f64; 3]) -> Result<[f64; 3]> {
        let g = self.gravitation_e(r_e)?;
        let w2 = self.omega * self.omega;
        Ok([g[0] + w2 * r_e[0], g[1] + w2 * r_e[1], g[2]])
    }

    /// Batched [`J2Gravity::gravitation_e`] (no centrifugal): `r_e` row-major (n, 3) in m,
    /// `out` (n, 3) in m/s². Allocates nothing.
    pub fn gravitation_e_batch(&self, r_e: &[f64], out: &mut [f64]) -> Result<()> {
        self.batch(r_e, out, Self::gravitation_e)
    }

    /// Batched [`J2Gravity::gravity_e`] (centrifugal included): `r_e` (n, 3) in m, `out` (n, 3)
    /// in m/s². Allocates nothing.
    pub fn gravity_e_batch(&self, r_e: &[f64], out: &mut [f64]) -> Result<()> {
        self.batch(r_e, out, Self::gravity_e)
    }

    fn batch(&self, r_e: &[f64], out: &mut [f64], f: fn(&Self, &[f64; 3]) -> Result<[f64; 3]>) -> Result<()> {
        let n = check_rows("r_e", r_e, 3)?;
        check_len("out", out, 3 * n)?;
        for (row, r) in out.chunks_exact_mut(3).zip(r_e.chunks_exact(3)) {
            row.copy_from_slice(&f(self, &[r[0], r[1], r[2]])?);
        }
        Ok(())
    }
}

/// WGS84 J2 gravitation (mass only, **no** centrifugal) in ECEF, m/s², at `r_e` (m).
pub fn gravitation_e(r_e: &[f64; 3]) -> Result<[f64; 3]> {
    J2Gravity::WGS84.gravitation_e(r_e)
}

/// WGS84 J2 gravity in ECEF, m/s², at `r_e` (m): gravitation **plus** centrifugal `ω_ie² [x, y, 0]`.
pub fn gravity_e(r_e: &[f64; 3]) -> Result<[f64; 3]> {
    J2Gravity::WGS84.gravity_e(r_e)
}

/// Centrifugal acceleration `a = −ω×(ω×r) = |ω|² r − (ω·r) ω`, m/s², of a point at `r` (m)
/// from a rotation axis through the origin, in a frame rotating at `omega` (rad/s); both vectors
/// resolved in the same frame. Its magnitude is `|ω|² ρ` with ρ the distance from the axis —
/// the seed's Eq. 3.8 `a = ω² r_i` (about 1 g at ω = 3 rad/s, ρ = 1 m). Points away from the axis.
pub fn centrifugal_acceleration(omega: &[f64; 3], r: &[f64; 3]) -> [f64; 3] {
    let w2 = omega[0] * omega[0] + omega[1] * omega[1] + omega[2] * omega[2];
    let wr = omega[0] * r[0] + omega[1] * r[1] + omega[2] * r[2];
    [w2 * r[0] - wr * omega[0], w2 * r[1] - wr * omega[1], w2 * r[2] - wr * omega[2]]
}

/// Batched [`centrifugal_acceleration`]: `omega` and `r` row-major (n, 3) (rad/s, m), `out`
/// (n, 3) in m/s². Refuses NaN/inf and mismatched lengths. Allocates nothing.
pub fn centrifugal_acceleration_batch(omega: &[f64], r: &[f64], out: &mut [f64]) -> Result<()> {
    let n = check_rows("omega", omega, 3)?;
    check_rows("r", r, 3)?;
    check_len("r", r, omega.len())?;
    check_len("out", out, 3 * n)?;
    check_finite("omega", omega)?;
    check_finite("r", r)?;
    for ((row, w), p) in out.chunks_exact_mut(3).zip(omega.chunks_exact(3)).zip(r.chunks_exact(3)) {
        row.copy_from_slice(&centrifugal_acceleration(&[w[0], w[1], w[2]], &[p[0], p[1], p[2]]));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The J2 literal is −√5 · C̄2,0 of TR8350.2.
    #[test]
    fn j2_is_minus_sqrt5_c20() {
        assert!((WGS84_J2 + 5f64.sqrt() * WGS84_C20).abs() < 1e-18, "{}", -5f64.sqrt() * WGS84_C20);
    }
}
