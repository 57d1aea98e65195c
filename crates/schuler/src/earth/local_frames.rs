//! Rotations between the earth frames and the local-level frames, local tangent coordinates,
//! and the rotation rates of the local-level frames (seed §3.5.1, §3.6.3.1).
//!
//! Frames: `i` ECI, `e` ECEF, `n` NED (north, east, down at the point), ENU (east, north, up),
//! `w` wander-azimuth (NED turned about down by the wander angle α). A matrix `c_ne` maps
//! e-resolved vectors into n: v_n = c_ne · v_e, and c_en = c_neᵀ.
//!
//! Sign conventions (derivations in `docs/earth.md`):
//! - c_ne rows are the n axes resolved in e: north = [−sφcλ, −sφsλ, cφ], east = [−sλ, cλ, 0],
//!   down = [−cφcλ, −cφsλ, −sφ].
//! - ECI → ECEF: θ = θ0 + ω_ie t is the earth rotation angle (ECEF x axis east of the ECI x axis
//!   by θ), c_ei = R3(θ) = [[cθ, sθ, 0], [−sθ, cθ, 0], [0, 0, 1]], v_e = c_ei · v_i.
//! - Wander angle α: from north to the wander x axis, positive toward east (right-handed about
//!   down): x_w = cα·N + sα·E. c_nw = [[cα, −sα, 0], [sα, cα, 0], [0, 0, 1]], v_n = c_nw · v_w.
//!   The seed (§3.5.1, "rotated from ENU through α about the local vertical") measures its α in
//!   ENU about up; that α is a rotation of the opposite sense about the opposite axis, so the
//!   two agree as angles from the reference axis but not in which axis is the reference.
//! - Earth rate w_ie_n = ω[cφ, 0, −sφ]; transport rate w_en_n = [v_E/(r_T+h), −v_N/(r_M+h),
//!   −v_E tanφ/(r_T+h)], the rate of n relative to e: ċ_ne = −[w_en_n×] c_ne.
//! - Wander-azimuth mechanization: the w frame does not turn about its vertical relative to the
//!   earth (ρ_z = 0), so α̇ = v_E tanφ/(r_T+h) and w_ew_w = [c_wn·(horizontal w_en_n); 0].

use crate::earth::geodetic::Geodetic;
use crate::earth::radii::check_off_axis;
use crate::earth::Ellipsoid;
use crate::error::{check_finite, check_latitude, check_len, check_n_rows, check_rows, Error, Result};
use nalgebra::{Matrix3, Vector3};

/// c_ne (v_n = c_ne · v_e) at geodetic latitude `lat` and longitude `lon` (rad).
pub fn dcm_ecef_to_ned(lat: f64, lon: f64) -> Result<Matrix3<f64>> {
    check_latitude("lat", lat)?;
    check_finite("lon", &[lon])?;
    Ok(c_ne_unchecked(lat, lon))
}

fn c_ne_unchecked(lat: f64, lon: f64) -> Matrix3<f64> {
    let (sp, cp) = lat.sin_cos();
    let (sl, cl) = lon.sin_cos();
    Matrix3::new(
        -sp * cl, -sp * sl, cp, //
        -sl, cl, 0.0, //
        -cp * cl, -cp * sl, -sp,
    )
}

/// ENU ← NED axis permutation: v_enu = P · v_ned = [v_E, v_N, −v_D] (P is its own inverse).
fn ned_to_enu(v: Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v[1], v[0], -v[2])
}

/// c_enu,e (v_enu = c · v_e) at geodetic `lat`, `lon` (rad): rows east, north, up in e.
pub fn dcm_ecef_to_enu(lat: f64, lon: f64) -> Result<Matrix3<f64>> {
    let c = dcm_ecef_to_ned(lat, lon)?;
    Ok(Matrix3::from_rows(&[c.row(1).into_owned(), c.row(0).into_owned(), -c.row(2)]))
}

/// c_ei (v_e = c_ei · v_i) for the earth rotation angle θ = `theta0` + ω·`t` (rad, s, rad/s).
pub fn dcm_eci_to_ecef(t: f64, theta0: f64, omega: f64) -> Result<Matrix3<f64>> {
    check_finite("t", &[t])?;
    check_finite("theta0", &[theta0])?;
    let (s, c) = (theta0 + omega * t).sin_cos();
    Ok(Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0))
}

/// c_nw (v_n = c_nw · v_w) for the wander angle `alpha` (rad, from north to the wander x axis,
/// positive toward east, i.e. right-handed about down).
pub fn dcm_wander_to_ned(alpha: f64) -> Result<Matrix3<f64>> {
    check_finite("alpha", &[alpha])?;
    let (s, c) = alpha.sin_cos();
    Ok(Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0))
}

/// A local tangent (NED / ENU) Cartesian frame with its origin on or above the ellipsoid:
/// r_ned = c_ne · (r_e − r0_e), exact (no flat-earth approximation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalCartesian {
    ellipsoid: Ellipsoid,
    r0_e: Vector3<f64>,
    c_ne: Matrix3<f64>,
}

impl LocalCartesian {
    /// The local frame whose origin is the geodetic point `origin` (`lat0`, `lon0`, `alt0`).
    pub fn new(ellipsoid: &Ellipsoid, origin: Geodetic) -> Result<Self> {
        check_latitude("lat0", origin.lat)?;
        check_finite("lon0", &[origin.lon])?;
        check_finite("alt0", &[origin.alt])?;
        Ok(Self {
            ellipsoid: *ellipsoid,
            r0_e: Vector3::from(ellipsoid.lla_to_ecef_unchecked(origin)),
            c_ne: c_ne_unchecked(origin.lat, origin.lon),
        })
    }

    /// c_ne of the origin (v_n = c_ne · v_e).
    pub fn c_ne(&self) -> Matrix3<f64> {
        self.c_ne
    }

    /// NED position (m) of the ECEF point `r_e` (m).
    pub fn ecef_to_ned(&self, r_e: [f64; 3]) -> Result<[f64; 3]> {
        check_finite("r_e", &r_e)?;
        Ok((self.c_ne * (Vector3::from(r_e) - self.r0_e)).into())
    }

    /// ECEF position (m) of the NED point `r_ned` (m): r_e = r0_e + c_neᵀ · r_ned.
    pub fn ned_to_ecef(&self, r_ned: [f64; 3]) -> Result<[f64; 3]> {
        check_finite("r_ned", &r_ned)?;
        Ok((self.r0_e + self.c_ne.transpose() * Vector3::from(r_ned)).into())
    }

    /// ENU position (m) of the ECEF point `r_e` (m).
    pub fn ecef_to_enu(&self, r_e: [f64; 3]) -> Result<[f64; 3]> {
        check_finite("r_e", &r_e)?;
        Ok(ned_to_enu(self.c_ne * (Vector3::from(r_e) - self.r0_e)).into())
    }

    /// ECEF position (m) of the ENU point `r_enu` (m).
    pub fn enu_to_ecef(&self, r_enu: [f64; 3]) -> Result<[f64; 3]> {
        check_finite("r_enu", &r_enu)?;
        Ok((self.r0_e + self.c_ne.transpose() * ned_to_enu(Vector3::from(r_enu))).into())
    }

    /// NED position (m) of the geodetic point `p`.
    pub fn lla_to_ned(&self, p: Geodetic) -> Result<[f64; 3]> {
        self.ecef_to_ned(self.ellipsoid.lla_to_ecef(p)?)
    }

    /// Geodetic point of the NED position `r_ned` (m).
    pub fn ned_to_lla(&self, r_ned: [f64; 3]) -> Result<Geodetic> {
        self.ellipsoid.ecef_to_lla(self.ned_to_ecef(r_ned)?)
    }

    /// ENU position (m) of the geodetic point `p`.
    pub fn lla_to_enu(&self, p: Geodetic) -> Result<[f64; 3]> {
        self.ecef_to_enu(self.ellipsoid.lla_to_ecef(p)?)
    }

    /// Geodetic point of the ENU position `r_enu` (m).
    pub fn enu_to_lla(&self, r_enu: [f64; 3]) -> Result<Geodetic> {
        self.ellipsoid.ecef_to_lla(self.enu_to_ecef(r_enu)?)
    }

    /// Applies `op` to one row of three values.
    pub fn apply(&self, op: LocalOp, x: [f64; 3]) -> Result<[f64; 3]> {
        let lla = |x: [f64; 3]| Geodetic { lat: x[0], lon: x[1], alt: x[2] };
        let row = |g: Geodetic| [g.lat, g.lon, g.alt];
        match op {
            LocalOp::EcefToNed => self.ecef_to_ned(x),
            LocalOp::NedToEcef => self.ned_to_ecef(x),
            LocalOp::EcefToEnu => self.ecef_to_enu(x),
            LocalOp::EnuToEcef => self.enu_to_ecef(x),
            LocalOp::LlaToNed => self.lla_to_ned(lla(x)),
            LocalOp::NedToLla => self.ned_to_lla(x).map(row),
            LocalOp::LlaToEnu => self.lla_to_enu(lla(x)),
            LocalOp::EnuToLla => self.enu_to_lla(x).map(row),
        }
    }
}

/// A conversion between ECEF / geodetic and local tangent coordinates; geodetic rows are
/// [φ, λ, h] (rad, rad, m), the others [x, y, z] in m.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LocalOp {
    EcefToNed,
    NedToEcef,
    EcefToEnu,
    EnuToEcef,
    LlaToNed,
    NedToLla,
    LlaToEnu,
    EnuToLla,
}

/// Writes a 3×3 matrix as 9 row-major values.
fn write_rows(m: &Matrix3<f64>, out: &mut [f64]) {
    for i in 0..3 {
        for j in 0..3 {
            out[3 * i + j] = m[(i, j)];
        }
    }
}

/// Fills n row-major 3×3 matrices from n inputs of `width` values each.
fn dcm_batch(
    arg: &'static str,
    input: &[f64],
    width: usize,
    out: &mut [f64],
    f: impl Fn(&[f64]) -> Result<Matrix3<f64>>,
) -> Result<()> {
    let n = check_rows(arg, input, width)?;
    check_len("out", out, 9 * n)?;
    for (x, o) in input.chunks_exact(width).zip(out.chunks_exact_mut(9)) {
        write_rows(&f(x)?, o);
    }
    Ok(())
}

/// Batched [`dcm_ecef_to_ned`]: n rows [φ, λ] in, n row-major c_ne (n×9) out.
pub fn dcm_ecef_to_ned_batch(lat_lon: &[f64], out: &mut [f64]) -> Result<()> {
    dcm_batch("lat_lon", lat_lon, 2, out, |x| dcm_ecef_to_ned(x[0], x[1]))
}

/// Batched [`dcm_ecef_to_enu`]: n rows [φ, λ] in, n row-major matrices (n×9) out.
pub fn dcm_ecef_to_enu_batch(lat_lon: &[f64], out: &mut [f64]) -> Result<()> {
    dcm_batch("lat_lon", lat_lon, 2, out, |x| dcm_ecef_to_enu(x[0], x[1]))
}

/// Batched [`dcm_eci_to_ecef`]: n times in, n row-major c_ei (n×9) out.
pub fn dcm_eci_to_ecef_batch(t: &[f64], theta0: f64, omega: f64, out: &mut [f64]) -> Result<()> {
    dcm_batch("t", t, 1, out, |x| dcm_eci_to_ecef(x[0], theta0, omega))
}

/// Batched [`dcm_wander_to_ned`]: n wander angles in, n row-major c_nw (n×9) out.
pub fn dcm_wander_to_ned_batch(alpha: &[f64], out: &mut [f64]) -> Result<()> {
    dcm_batch("alpha", alpha, 1, out, |x| dcm_wander_to_ned(x[0]))
}

impl Ellipsoid {
    /// Earth rate resolved in NED at geodetic latitude `lat` (rad): w_ie_n = ω[cφ, 0, −sφ],
    /// rad/s (= c_ne · [0, 0, ω]).
    pub fn earth_rate_n(&self, lat: f64) -> Result<[f64; 3]> {
        check_latitude("lat", lat)?;
        let (s, c) = lat.sin_cos();
        Ok([self.omega * c, 0.0, -self.omega * s])
    }

    /// Transport rate w_en_n (rad/s), the rotation rate of NED relative to ECEF resolved in NED,
    /// for the NED velocity `v_n` (m/s) at `lat` (rad), `alt` (m):
    /// [v_E/(r_T+h), −v_N/(r_M+h), −v_E tanφ/(r_T+h)]; ċ_ne = −[w_en_n×] c_ne.
    /// Refused on the polar axis (the down component is undefined there).
    pub fn transport_rate_n(&self, lat: f64, alt: f64, v_n: [f64; 3]) -> Result<[f64; 3]> {
        let (rm_h, rt_h) = self.curvature_distances(lat, alt)?;
        check_finite("v_n", &v_n)?;
        check_off_axis(rt_h * lat.cos(), lat)?;
        Ok([v_n[1] / rt_h, -v_n[0] / rm_h, -v_n[1] * lat.tan() / rt_h])
    }

    /// Wander-angle rate α̇ (rad/s) of the wander-azimuth mechanization (ρ_z = 0):
    /// α̇ = v_E tanφ/(r_T+h) = λ̇ sinφ, with `v_n` the NED velocity (m/s). Refused on the axis.
    pub fn wander_angle_rate(&self, lat: f64, alt: f64, v_n: [f64; 3]) -> Result<f64> {
        Ok(-self.transport_rate_n(lat, alt, v_n)?[2])
    }

    /// Transport rate w_ew_w (rad/s) of the wander-azimuth frame relative to ECEF, resolved in
    /// w, for the wander-frame velocity `v_w` (m/s) at `lat` (rad), `alt` (m), wander angle
    /// `alpha` (rad): horizontal part c_wn·F·c_nw·v_w with F = [[0, 1/(r_T+h)],
    /// [−1/(r_M+h), 0]] (the horizontal w_en_n), vertical part 0 (wander-azimuth mechanization).
    /// Defined at the poles, where r_M = r_T and the result no longer depends on α.
    pub fn transport_rate_w(&self, lat: f64, alt: f64, alpha: f64, v_w: [f64; 3]) -> Result<[f64; 3]> {
        let (rm_h, rt_h) = self.curvature_distances(lat, alt)?;
        check_finite("alpha", &[alpha])?;
        check_finite("v_w", &v_w)?;
        let (s, c) = alpha.sin_cos();
        // v_n = c_nw v_w (horizontal), then ρ_n = F v_n, then ρ_w = c_wn ρ_n.
        let (v_north, v_east) = (c * v_w[0] - s * v_w[1], s * v_w[0] + c * v_w[1]);
        let (rho_north, rho_east) = (v_east / rt_h, -v_north / rm_h);
        Ok([c * rho_north + s * rho_east, -s * rho_north + c * rho_east, 0.0])
    }

    /// Batched [`Ellipsoid::earth_rate_n`]: n latitudes in, n×3 out.
    pub fn earth_rate_n_batch(&self, lat: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("out", out, 3 * lat.len())?;
        for (phi, o) in lat.iter().zip(out.chunks_exact_mut(3)) {
            o.copy_from_slice(&self.earth_rate_n(*phi)?);
        }
        Ok(())
    }

    /// Batched [`Ellipsoid::transport_rate_n`]: n latitudes, n heights, n×3 `v_n`; n×3 out.
    pub fn transport_rate_n_batch(&self, lat: &[f64], alt: &[f64], v_n: &[f64], out: &mut [f64]) -> Result<()> {
        let n = lat.len();
        check_len("alt", alt, n)?;
        check_n_rows("v_n", v_n, 3, n)?;
        check_len("out", out, 3 * n)?;
        for i in 0..n {
            let v = [v_n[3 * i], v_n[3 * i + 1], v_n[3 * i + 2]];
            out[3 * i..3 * i + 3].copy_from_slice(&self.transport_rate_n(lat[i], alt[i], v)?);
        }
        Ok(())
    }

    /// Batched [`Ellipsoid::transport_rate_w`]: n latitudes, heights, wander angles, n×3 `v_w`.
    pub fn transport_rate_w_batch(
        &self,
        lat: &[f64],
        alt: &[f64],
        alpha: &[f64],
        v_w: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let n = lat.len();
        check_len("alt", alt, n)?;
        check_len("alpha", alpha, n)?;
        check_n_rows("v_w", v_w, 3, n)?;
        check_len("out", out, 3 * n)?;
        for i in 0..n {
            let v = [v_w[3 * i], v_w[3 * i + 1], v_w[3 * i + 2]];
            out[3 * i..3 * i + 3].copy_from_slice(&self.transport_rate_w(lat[i], alt[i], alpha[i], v)?);
        }
        Ok(())
    }

    /// Batched local tangent conversion: `origin_lla` is one origin [φ0, λ0, h0] for all rows or
    /// n origins (n×3); `input` and `out` are n×3. See [`LocalOp`] for the row contents.
    pub fn local_tangent_batch(&self, op: LocalOp, origin_lla: &[f64], input: &[f64], out: &mut [f64]) -> Result<()> {
        let n = check_rows("input", input, 3)?;
        let n0 = check_rows("origin", origin_lla, 3)?;
        if n0 != 1 && n0 != n {
            return Err(Error::Shape {
                arg: "origin",
                expected: format!("1 or {n} rows of 3 [lat0, lon0, alt0]"),
                got: format!("{n0} rows"),
            });
        }
        check_len("out", out, 3 * n)?;
        let frame = |j: usize| {
            let o = &origin_lla[3 * j..3 * j + 3];
            LocalCartesian::new(self, Geodetic { lat: o[0], lon: o[1], alt: o[2] })
        };
        let single = if n0 == 1 { Some(frame(0)?) } else { None };
        for i in 0..n {
            let lc = match single {
                Some(lc) => lc,
                None => frame(i)?,
            };
            let x = [input[3 * i], input[3 * i + 1], input[3 * i + 2]];
            out[3 * i..3 * i + 3].copy_from_slice(&lc.apply(op, x)?);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn earth_rate_is_c_ne_times_polar_axis() {
        let e = Ellipsoid::WGS84;
        let (lat, lon) = (0.7_f64, -1.2_f64);
        let w = dcm_ecef_to_ned(lat, lon).unwrap() * Vector3::new(0.0, 0.0, e.omega);
        let w2 = e.earth_rate_n(lat).unwrap();
        for k in 0..3 {
            assert!((w[k] - w2[k]).abs() < 1e-20);
        }
    }
}
