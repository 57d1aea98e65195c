//! Exact normal gravity of a level ellipsoid (Somigliana–Pizzetti theory), WGS84 by default.
//!
//! The normal potential `U = V0 + Φ` is the potential of the rotating level ellipsoid whose
//! surface is the equipotential `U = U0` (Heiskanen & Moritz 1967, §2-7/2-8, Eqs. 2-61..2-88;
//! Hofmann-Wellenhof & Moritz, *Physical Geodesy* 2006, §2.7–2.9). It is closed form in the
//! ellipsoidal-harmonic coordinates `(u, β)` defined by
//! `R = √(u² + E²) cos β`, `Z = u sin β` (`R` distance from the rotation axis, `E` the linear
//! eccentricity):
//!
//! ```text
//! V0(u, β) = GM atan(E/u)/E + ½ ω²a² (q(u)/q0) (sin²β − 1/3)        gravitation (mass only)
//! Φ(R)     = ½ ω² R²                                                 centrifugal
//! q(u)     = ½ [(1 + 3u²/E²) atan(E/u) − 3u/E],   q0 = q(b)
//! ```
//!
//! Nothing is expanded in height: the field is exact at any point outside the focal disk, so it
//! holds from −1 km to orbit to round-off (~1e-15 relative). Below the ellipsoid it is the
//! analytic continuation of the exterior field (as in GeographicLib), not the physical field.
//!
//! Numerical care: `q(u)` and `q'(u)` are differences of nearly equal terms when `E/u` is small
//! (`E/u ≈ 0.082` on the WGS84 surface; the closed form of `q` loses ~5 digits there), so both
//! are evaluated from their alternating power series in `s = (E/u)²` for `s < 0.1` and from the
//! closed form beyond. The series were derived from `atan z = Σ (−1)^k z^(2k+1)/(2k+1)`:
//!
//! ```text
//! q(u)  = z³ Σ_{k≥1} (−1)^(k+1) 2k s^(k−1) / ((2k+1)(2k+3))      z = E/u, s = z²
//! q'(u) = s  Σ_{k≥1} (−1)^(k+1) 6  s^(k−1) / ((2k+1)(2k+3))       q' := −((u²+E²)/E) dq/du
//! ```
//!
//! Sign conventions: geodesy's positive potential (`U > 0`, `γ = +∇U`). Vectors in NED
//! (`[north, east, down]`, down positive, so `γ_down ≈ +9.8 m/s²`) or in ECEF. The normal
//! gravity vector off the ellipsoid is not along the ellipsoid normal: its north component is
//! zero on the ellipsoid and at the poles and equator, and elsewhere about
//! `−8.1e-6 m/s² · sin 2φ` per km of height: negative (toward the equator) in the northern
//! hemisphere above the ellipsoid, positive below it, antisymmetric about the equator. (Level
//! surfaces above the ellipsoid are more flattened than the surfaces h = const, because their
//! spacing ΔU/γ is largest where γ is smallest, at the equator; GeographicLib agrees.)

use std::sync::LazyLock;

use crate::attitude::sincos::sin_cos;
use crate::earth::geodetic::hypot;
use crate::earth::wgs84::Ellipsoid;
use crate::error::{check_finite, check_latitude, check_len, check_rows, Error, Result};

/// The normal gravity field of a rotating level ellipsoid: the four defining constants plus the
/// derived quantities (γ_e, γ_p, k, m, J2, U0) computed once in [`NormalGravity::new`].
///
/// Use [`NormalGravity::wgs84`] for WGS84 (NIMA TR8350.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalGravity {
    ellipsoid: Ellipsoid,
    b: f64,
    e2: f64,
    /// Linear eccentricity E = √(a² − b²), m.
    lin_ecc: f64,
    /// ω² a², m²/s².
    aomega2: f64,
    /// q(b)/e'³ (the series factor of q0).
    qs0: f64,
    /// q'(b)/e'² (the series factor of q0').
    hs0: f64,
    gamma_e: f64,
    gamma_p: f64,
    u0: f64,
}

static WGS84_NORMAL_GRAVITY: LazyLock<NormalGravity> =
    LazyLock::new(|| NormalGravity::new(Ellipsoid::WGS84).expect("WGS84 constants are valid"));

/// Length of the coefficient tables (more than the 18 terms [`alternating_series`] uses).
const SERIES_TERMS: usize = 40;

/// The coefficients `c(k)`, k = 1..=40, of the q series, `2k / ((2k+1)(2k+3))`, and of the q'
/// series, `6 / ((2k+1)(2k+3))`, evaluated once at compile time (the same IEEE operations as at
/// run time, so the sums are unchanged; the loop no longer divides per term).
const Q_COEFFS: [f64; SERIES_TERMS] = series_coeffs(false);
const QP_COEFFS: [f64; SERIES_TERMS] = series_coeffs(true);

const fn series_coeffs(prime: bool) -> [f64; SERIES_TERMS] {
    let mut c = [0.0; SERIES_TERMS];
    let mut i = 0;
    while i < SERIES_TERMS {
        let k = (i + 1) as f64;
        let num = if prime { 6.0 } else { 2.0 * k };
        c[i] = num / ((2.0 * k + 1.0) * (2.0 * k + 3.0));
        i += 1;
    }
    c
}

/// `q(u)/z³` with `z = E/u`, as a function of `s = z²` (see the module docs).
fn q_scaled(s: f64) -> f64 {
    if s < 0.1 {
        alternating_series(s, &Q_COEFFS)
    } else {
        let z = s.sqrt();
        0.5 * ((1.0 + 3.0 / s) * z.atan() - 3.0 / z) / (s * z)
    }
}

/// `q'(u)/z²` with `z = E/u`, as a function of `s = z²` (see the module docs).
fn qp_scaled(s: f64) -> f64 {
    if s < 0.1 {
        alternating_series(s, &QP_COEFFS)
    } else {
        let z = s.sqrt();
        (3.0 * (1.0 + 1.0 / s) * (1.0 - z.atan() / z) - 1.0) / s
    }
}

/// `Σ_{k≥1} (−1)^(k+1) c(k) s^(k−1)` for `0 ≤ s < 0.1` (`coeffs[k − 1] = c(k)`) by Horner's
/// rule over a fixed number of terms: the first omitted term is below `s^m c(m+1)`, < 1e-18 of
/// the sum (`c(k) ≤ c(1)`) with m = 9 terms for `s < 0.0081` (every point above −1 km on
/// WGS84: s = e'² = 0.0067 on the surface, smaller above) and m = 18 up to 0.1. No per-term
/// test or branch: 9 multiply-adds instead of a loop that checked convergence term by term.
fn alternating_series(s: f64, coeffs: &[f64; SERIES_TERMS]) -> f64 {
    let m = if s < 0.0081 { 9 } else { 18 };
    let mut acc = coeffs[m - 1];
    for &c in coeffs[..m - 1].iter().rev() {
        acc = c - s * acc;
    }
    acc
}

/// Gravitational part of the normal field at one meridian-plane point. The potential is
/// finished only on request ([`NormalGravity::potential`]): its `atan` is a fifth of the cost
/// of a point and the acceleration alone does not need it.
struct Gravitation {
    /// Ellipsoidal coordinate u, m.
    u: f64,
    /// The rotational-flattening part of V0, `½ ω²a² (q/q0)(sin²β − 1/3)`, m²/s².
    v0_flattening: f64,
    /// Component along the outward direction away from the axis (R), m/s².
    g_r: f64,
    /// Component along the rotation axis (Z, north), m/s².
    g_z: f64,
}

impl NormalGravity {
    /// Builds the normal field of the level ellipsoid `ellipsoid` (a, f, GM, ω).
    ///
    /// Refuses (with [`Error::OutOfRange`]) a non-positive or non-finite `a` or `gm`, a flattening
    /// outside `[0, 1)` (prolate ellipsoids are not supported) and a non-finite `omega`.
    pub fn new(ellipsoid: Ellipsoid) -> Result<Self> {
        let Ellipsoid { a, f, gm, omega } = ellipsoid;
        let bad = |arg: &'static str, message: String| Err(Error::OutOfRange { arg, message });
        if !(a.is_finite() && a > 0.0) {
            return bad("a", format!("semi-major axis must be positive and finite, got {a} m"));
        }
        if !(f.is_finite() && (0.0..1.0).contains(&f)) {
            return bad("f", format!("flattening must lie in [0, 1), got {f}"));
        }
        if !(gm.is_finite() && gm > 0.0) {
            return bad("gm", format!("GM must be positive and finite, got {gm} m^3/s^2"));
        }
        if !omega.is_finite() {
            return bad("omega", format!("rotation rate must be finite, got {omega} rad/s"));
        }
        let b = ellipsoid.b();
        let e2 = ellipsoid.e2();
        let lin_ecc = ellipsoid.linear_eccentricity();
        let ep2 = (lin_ecc / b).powi(2);
        let qs0 = q_scaled(ep2);
        let hs0 = qp_scaled(ep2);
        let aomega2 = (omega * a).powi(2);
        let m = aomega2 * b / gm;
        // e' q0'/q0 = (e'² hs0)·e' / (e'³ qs0) = hs0/qs0: no division by e' (sphere-safe).
        let ratio = hs0 / qs0;
        // Somigliana–Pizzetti: H&M Eqs. 2-73 (γ_e, γ_p), 2-61 (U0).
        let gamma_e = gm / (a * b) * (1.0 - m - m / 6.0 * ratio);
        let gamma_p = gm / (a * a) * (1.0 + m / 3.0 * ratio);
        let u0 = gm * atan_over(lin_ecc, b) + aomega2 / 3.0;
        Ok(NormalGravity { ellipsoid, b, e2, lin_ecc, aomega2, qs0, hs0, gamma_e, gamma_p, u0 })
    }

    /// The WGS84 normal field (NIMA TR8350.2), built once.
    pub fn wgs84() -> &'static NormalGravity {
        &WGS84_NORMAL_GRAVITY
    }

    /// The defining constants of this field.
    pub fn ellipsoid(&self) -> Ellipsoid {
        self.ellipsoid
    }

    /// Normal gravity on the equator γ_e, m/s² (WGS84: 9.7803253359, TR8350.2 Table 3.4).
    pub fn gamma_e(&self) -> f64 {
        self.gamma_e
    }

    /// Normal gravity at the poles γ_p, m/s² (WGS84 exact 9.83218493786; TR8350.2 Table 3.4
    /// prints 9.8321849378, truncated rather than rounded in its last digit).
    pub fn gamma_p(&self) -> f64 {
        self.gamma_p
    }

    /// Somigliana's constant k = (b γ_p − a γ_e)/(a γ_e), dimensionless.
    pub fn k(&self) -> f64 {
        let a = self.ellipsoid.a;
        (self.b * self.gamma_p - a * self.gamma_e) / (a * self.gamma_e)
    }

    /// m = ω² a² b / GM, dimensionless.
    pub fn m(&self) -> f64 {
        self.aomega2 * self.b / self.ellipsoid.gm
    }

    /// Normal potential on the ellipsoid U0, m²/s² (positive convention).
    pub fn u0(&self) -> f64 {
        self.u0
    }

    /// Dynamical form factor J2 of the normal field (H&M Eq. 2-90), dimensionless;
    /// the fully normalized coefficient is C̄2,0 = −J2/√5.
    pub fn j2(&self) -> f64 {
        // J2 = e²/3 (1 − 2 m e'/(15 q0)), with m e'/q0 = m/(e'² qs0) and e²/e'² = (b/a)².
        let m = self.m();
        let ba2 = (self.b / self.ellipsoid.a).powi(2);
        self.e2 / 3.0 - 2.0 / 45.0 * m * ba2 / self.qs0
    }

    /// Even zonal coefficient J_2n of the normal field (H&M Eq. 2-92), n ≥ 1, dimensionless:
    /// `J_2n = (−1)^(n+1) 3 e^(2n) / ((2n+1)(2n+3)) · (1 − n + 5n J2/e²)`. Returns 0 for n = 0.
    pub fn j2n(&self, n: u32) -> f64 {
        if n == 0 {
            return 0.0;
        }
        if n == 1 {
            return self.j2();
        }
        let nf = n as f64;
        let sign = if n % 2 == 1 { 1.0 } else { -1.0 };
        sign * 3.0 * self.e2.powi(n as i32) / ((2.0 * nf + 1.0) * (2.0 * nf + 3.0))
            * (1.0 - nf + 5.0 * nf * self.j2() / self.e2)
    }

    /// Gravitational (mass-only) part of the normal field at meridian-plane point (R ≥ 0, Z), m.
    fn gravitation_rz(&self, r: f64, z: f64) -> Result<Gravitation> {
        let e = self.lin_ecc;
        let e2 = e * e;
        // u² from R² + Z² = u² + E² cos²β... solved as the positive root (H&M Eq. 6-8), with the
        // P < 0 branch rearranged so that it does not cancel.
        let p = r * r + z * z - e2;
        let disc = hypot(p, 2.0 * e * z);
        let u2 = if p >= 0.0 { 0.5 * (p + disc) } else { 2.0 * e2 * z * z / (disc - p) };
        let u = u2.sqrt();
        if !(u > 0.0 && u.is_finite()) {
            return Err(Error::OutOfRange {
                arg: "r_e",
                message: format!(
                    "point (R = {r} m, Z = {z} m) lies on the focal disk of the ellipsoid, where the normal field is singular"
                ),
            });
        }
        let ue2 = u2 + e2;
        let ue = ue2.sqrt();
        // β from tan β = Z √(u²+E²) / (R u), normalized so that R = 0 gives cos β = 0 exactly.
        let (sb, cb) = {
            let (ys, xs) = (z * ue, r * u);
            let h = hypot(ys, xs);
            (ys / h, xs / h)
        };
        let invw = ue / (u2 + e2 * sb * sb).sqrt(); // 1/w, H&M Eq. 2-63
        let s = e2 / u2;
        let bu = self.b / u;
        let q_ratio = bu * bu * bu * q_scaled(s) / self.qs0; // q(u)/q0
        // ω²a² E q'(u)/q0 = ω²a² b³ qp_scaled(s) / (u² qs0): E cancels.
        let qp_term = self.aomega2 * self.b * bu * bu * qp_scaled(s) / self.qs0;
        let ang = 0.5 * (sb * sb - 1.0 / 3.0);
        let gm = self.ellipsoid.gm;
        let v0_flattening = self.aomega2 * q_ratio * ang;
        // Components along the unit vectors e_u and e_β (H&M Eq. 2-88 without the centrifugal
        // terms): γ_u = (1/w) ∂V0/∂u, γ_β = (1/(w√(u²+E²))) ∂V0/∂β.
        let g_u = -invw / ue2 * (gm + qp_term * ang);
        let g_b = self.aomega2 * q_ratio * sb * cb * invw / ue;
        // e_u = (1/w)((u/√(u²+E²)) cos β, sin β), e_β = (1/w)(−sin β, (u/√(u²+E²)) cos β).
        let t = u / ue;
        Ok(Gravitation {
            u,
            v0_flattening,
            g_r: invw * (t * cb * g_u - sb * g_b),
            g_z: invw * (sb * g_u + t * cb * g_b),
        })
    }

    /// Gravitational potential V0 (m²/s², positive) of the point `g` was evaluated at:
    /// `GM atan(E/u)/E` plus the flattening term.
    fn potential(&self, g: &Gravitation) -> f64 {
        self.ellipsoid.gm * atan_over(self.lin_ecc, g.u) + g.v0_flattening
    }

    /// Normal gravity `g_n = [north, east, down]` (m/s², down positive, east always 0) and the
    /// normal potential U (m²/s², positive) at geodetic latitude `lat` (rad) and ellipsoidal
    /// height `h` (m). Includes the centrifugal acceleration of the earth's rotation.
    pub fn gravity_n_and_potential(&self, lat: f64, h: f64) -> Result<([f64; 3], f64)> {
        let (g_n, g, r) = self.gravity_n_parts(lat, h)?;
        let w2 = self.ellipsoid.omega * self.ellipsoid.omega;
        Ok((g_n, self.potential(&g) + 0.5 * w2 * r * r))
    }

    /// `g_n`, the gravitational parts and R (m) at (`lat`, `h`), after checking both.
    fn gravity_n_parts(&self, lat: f64, h: f64) -> Result<([f64; 3], Gravitation, f64)> {
        check_latitude("lat", lat)?;
        check_finite("alt", &[h])?;
        let (sl, cl) = sin_cos(lat); // once: for (R, Z) and for the NED projection
        let (r, z) = self.ellipsoid.meridian_rz(sl, cl, h);
        let g = self.gravitation_rz(r, z)?;
        let w2 = self.ellipsoid.omega * self.ellipsoid.omega;
        let gr = g.g_r + w2 * r; // + centrifugal ω² R, outward from the axis
        // NED at geodetic latitude: north = (−sin φ, cos φ), up = (cos φ, sin φ) in (R, Z).
        let north = -sl * gr + cl * g.g_z;
        let down = -(cl * gr + sl * g.g_z);
        Ok(([north, 0.0, down], g, r))
    }

    /// Normal gravity `g_n = [north, east, down]` in NED, m/s², down positive (≈ +9.8), at
    /// geodetic latitude `lat` (rad) and ellipsoidal height `h` (m). Gravitation of the level
    /// ellipsoid **plus** centrifugal acceleration. Exact (closed form) at any height; see the
    /// module docs for the sign of the north component.
    pub fn gravity_n(&self, lat: f64, h: f64) -> Result<[f64; 3]> {
        Ok(self.gravity_n_parts(lat, h)?.0)
    }

    /// Normal gravitation (mass only, **no** centrifugal) in ECEF at `r_e` (m), m/s²,
    /// and the gravitational potential V0, m²/s² (positive convention).
    pub fn gravitation_e_and_potential(&self, r_e: &[f64; 3]) -> Result<([f64; 3], f64)> {
        let (g_e, g) = self.gravitation_e_parts(r_e)?;
        Ok((g_e, self.potential(&g)))
    }

    /// Gravitation in ECEF and its parts at `r_e` (m), after checking it.
    fn gravitation_e_parts(&self, r_e: &[f64; 3]) -> Result<([f64; 3], Gravitation)> {
        check_finite("r_e", r_e)?;
        let r = hypot(r_e[0], r_e[1]);
        let g = self.gravitation_rz(r, r_e[2])?;
        let (cl, sl) = if r > 0.0 { (r_e[0] / r, r_e[1] / r) } else { (1.0, 0.0) };
        Ok(([g.g_r * cl, g.g_r * sl, g.g_z], g))
    }

    /// Normal gravitation (mass only, **no** centrifugal) in ECEF at `r_e` (m), m/s²: the
    /// exact gravitation of the WGS84 level ellipsoid, for ECEF/ECI mechanizations.
    pub fn gravitation_e(&self, r_e: &[f64; 3]) -> Result<[f64; 3]> {
        Ok(self.gravitation_e_parts(r_e)?.0)
    }

    /// Normal gravity in ECEF at `r_e` (m), m/s²: normal gravitation **plus** the centrifugal
    /// acceleration `−ω×(ω×r) = ω² [x, y, 0]`.
    pub fn gravity_e(&self, r_e: &[f64; 3]) -> Result<[f64; 3]> {
        let g = self.gravitation_e(r_e)?;
        let w2 = self.ellipsoid.omega * self.ellipsoid.omega;
        Ok([g[0] + w2 * r_e[0], g[1] + w2 * r_e[1], g[2]])
    }

    /// Normal gravity magnitude on the ellipsoid (h = 0) at geodetic latitude `lat` (rad), m/s²,
    /// by Somigliana's closed formula (H&M Eq. 2-78), centrifugal included:
    /// `γ = (a γ_e cos²φ + b γ_p sin²φ) / √(a² cos²φ + b² sin²φ)`.
    pub fn surface_gravity(&self, lat: f64) -> Result<f64> {
        check_latitude("lat", lat)?;
        let (s, c) = lat.sin_cos();
        let a = self.ellipsoid.a;
        let b = self.b;
        Ok((a * self.gamma_e * c * c + b * self.gamma_p * s * s) / (a * a * c * c + b * b * s * s).sqrt())
    }

    /// Batched [`NormalGravity::gravity_n`]: `lat` (rad) and `h` (m) of length n, `out` of
    /// length 3n receives row-major NED rows `[north, east, down]`, m/s². Allocates nothing.
    pub fn gravity_n_batch(&self, lat: &[f64], h: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("alt", h, lat.len())?;
        check_len("out", out, 3 * lat.len())?;
        check_finite("lat", lat)?;
        check_finite("alt", h)?;
        for ((row, &la), &hi) in out.chunks_exact_mut(3).zip(lat).zip(h) {
            row.copy_from_slice(&self.gravity_n(la, hi)?);
        }
        Ok(())
    }

    /// Batched [`NormalGravity::surface_gravity`]: `out[i] = γ(lat[i])`, m/s². Allocates nothing.
    pub fn surface_gravity_batch(&self, lat: &[f64], out: &mut [f64]) -> Result<()> {
        check_len("out", out, lat.len())?;
        for (o, &la) in out.iter_mut().zip(lat) {
            *o = self.surface_gravity(la)?;
        }
        Ok(())
    }

    /// Batched [`NormalGravity::gravitation_e`] (no centrifugal): `r_e` row-major (n, 3) in m,
    /// `out` (n, 3) in m/s². Allocates nothing.
    pub fn gravitation_e_batch(&self, r_e: &[f64], out: &mut [f64]) -> Result<()> {
        let n = check_rows("r_e", r_e, 3)?;
        check_len("out", out, 3 * n)?;
        for (row, r) in out.chunks_exact_mut(3).zip(r_e.chunks_exact(3)) {
            row.copy_from_slice(&self.gravitation_e(&[r[0], r[1], r[2]])?);
        }
        Ok(())
    }
}

/// `atan(e/u)/e`, with its limit `1/u` for a sphere (e = 0).
fn atan_over(e: f64, u: f64) -> f64 {
    if e == 0.0 {
        1.0 / u
    } else {
        (e / u).atan() / e
    }
}

/// WGS84 normal gravity `g_n = [north, east, down]` (m/s², down positive) at geodetic
/// latitude `lat` (rad) and height `h` (m); gravitation plus centrifugal. See
/// [`NormalGravity::gravity_n`].
pub fn normal_gravity_n(lat: f64, h: f64) -> Result<[f64; 3]> {
    NormalGravity::wgs84().gravity_n(lat, h)
}

/// WGS84 normal gravity magnitude on the ellipsoid by Somigliana's formula, m/s²; `lat` in rad.
pub fn normal_gravity_surface(lat: f64) -> Result<f64> {
    NormalGravity::wgs84().surface_gravity(lat)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The series and closed forms of q and q' agree where they meet (s = 0.1), so the switch
    /// introduces no jump; below it the closed form is the inaccurate one.
    #[test]
    fn series_matches_closed_form_at_switch() {
        let s = 0.1_f64;
        let z = s.sqrt();
        let q_closed = 0.5 * ((1.0 + 3.0 / s) * z.atan() - 3.0 / z) / (s * z);
        let qp_closed = (3.0 * (1.0 + 1.0 / s) * (1.0 - z.atan() / z) - 1.0) / s;
        let q_ser = alternating_series(s, &Q_COEFFS);
        let qp_ser = alternating_series(s, &QP_COEFFS);
        // the tables hold exactly the coefficients the series formulas give
        for k in 1..=SERIES_TERMS {
            let kf = k as f64;
            assert_eq!(Q_COEFFS[k - 1], 2.0 * kf / ((2.0 * kf + 1.0) * (2.0 * kf + 3.0)));
            assert_eq!(QP_COEFFS[k - 1], 6.0 / ((2.0 * kf + 1.0) * (2.0 * kf + 3.0)));
        }
        assert!((q_closed / q_ser - 1.0).abs() < 1e-12, "{q_closed} {q_ser}");
        assert!((qp_closed / qp_ser - 1.0).abs() < 1e-12, "{qp_closed} {qp_ser}");
    }

    /// A sphere (f = 0, ω = 0) has the point-mass field GM/r² everywhere.
    #[test]
    fn sphere_without_rotation_is_point_mass() {
        let ng = NormalGravity::new(Ellipsoid { a: 6.4e6, f: 0.0, gm: 4e14, omega: 0.0 }).unwrap();
        let g = ng.gravitation_e(&[3e6, -4e6, 12e6]).unwrap();
        let r: f64 = 13e6;
        let expect = [-4e14 * 3e6 / r.powi(3), 4e14 * 4e6 / r.powi(3), -4e14 * 12e6 / r.powi(3)];
        for i in 0..3 {
            assert!((g[i] - expect[i]).abs() < 1e-15, "{g:?} vs {expect:?}");
        }
    }
}
