//! WGS84 normal gravity, J2 gravitation and centrifugal acceleration against independent oracles:
//! GeographicLib 2.1.2 `NormalGravity` (committed CSV, `scripts/oracles/gravity_normal.sh`),
//! a 40-digit mpmath evaluation of the constants (`scripts/oracles/gravity_constants.py`),
//! NIMA TR8350.2 printed values, numerical gradients of potentials written here, and the seed's
//! centrifugal example (§3.4.2.3).

use std::collections::HashMap;

use schuler::earth::gravitation::{
    centrifugal_acceleration, centrifugal_acceleration_batch, gravitation_e, gravity_e, J2Gravity, WGS84_J2,
};
use schuler::earth::normal_gravity::{normal_gravity_n, normal_gravity_surface, NormalGravity};
use schuler::earth::{WGS84_A, WGS84_GM, WGS84_OMEGA_IE};
use schuler::Error;

const PI_2: f64 = std::f64::consts::FRAC_PI_2;

fn data(name: &str) -> String {
    let path = format!("{}/../../tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Rows of a CSV with `#` comments and a header, as name → value maps.
fn csv_rows(name: &str) -> Vec<HashMap<String, f64>> {
    let text = data(name);
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_owned).collect();
    lines
        .map(|l| header.iter().cloned().zip(l.split(',').map(|v| v.parse::<f64>().unwrap())).collect())
        .collect()
}

fn mpmath_constants() -> HashMap<String, f64> {
    let text = data("gravity_constants_mpmath.csv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("name"))
        .map(|l| {
            let (k, v) = l.split_once(',').unwrap();
            (k.to_owned(), v.parse().unwrap())
        })
        .collect()
}

/// ECEF of (lat, lon = 0, h): written here so the tests do not depend on `earth::geodetic`.
fn ecef_lon0(lat: f64, h: f64) -> [f64; 3] {
    let e2 = wgs84_e2();
    let (s, c) = lat.sin_cos();
    let n = WGS84_A / (1.0 - e2 * s * s).sqrt();
    [(n + h) * c, 0.0, (n * (1.0 - e2) + h) * s]
}

fn wgs84_e2() -> f64 {
    schuler::earth::Ellipsoid::WGS84.e2()
}

/// |γ − GeographicLib| ≤ 1e-9 m/s² per NED component on the grid (15 latitudes including both
/// poles, ±1e-7°, the equator × h ∈ {−1, 0, 1, 10, 50, 100} km) and 200 random points
/// (−1 km ≤ h ≤ 100 km); relative 1e-12 at 18 deep points (h down to −5700 km).
#[test]
fn normal_gravity_matches_geographiclib_to_1e_9() {
    let ng = NormalGravity::wgs84();
    let (mut max_n, mut max_d, mut max_u) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut max_deep = 0.0_f64;
    for row in csv_rows("gravity_normal_geographiclib.csv") {
        let (g, u) = ng.gravity_n_and_potential(row["lat_rad"], row["h"]).unwrap();
        if row["h"] < -1e5 {
            // Deep points (closed-form branch, (E/u)² ≥ 0.1; |γ| up to ~500 m/s²): relative.
            let scale = row["gd"].abs().max(row["gn"].abs());
            max_deep = max_deep.max((g[0] - row["gn"]).abs().max((g[2] - row["gd"]).abs()) / scale);
            max_deep = max_deep.max(((u - row["u"]) / row["u"]).abs());
            continue;
        }
        max_n = max_n.max((g[0] - row["gn"]).abs());
        max_d = max_d.max((g[2] - row["gd"]).abs());
        max_u = max_u.max((u - row["u"]).abs());
        assert_eq!(g[1], 0.0);
    }
    println!("max |dgamma_north| = {max_n:e}, |dgamma_down| = {max_d:e} m/s^2, |dU| = {max_u:e} m^2/s^2; deep relative {max_deep:e}");
    assert!(max_deep <= 1e-12, "deep {max_deep:e}");
    assert!(max_n <= 1e-9, "north {max_n:e}");
    assert!(max_d <= 1e-9, "down {max_d:e}");
    // U ≈ 6.3e7 m²/s²: 1e-7 is ~10 ulp.
    assert!(max_u <= 1e-7, "U {max_u:e}");
}

/// Normal gravitation in ECEF (no centrifugal) and Somigliana's surface value vs GeographicLib
/// `V0(X, Y, Z)` and `SurfaceGravity(lat)`.
#[test]
fn normal_gravitation_and_surface_match_geographiclib() {
    let ng = NormalGravity::wgs84();
    let (mut max_g, mut max_s) = (0.0_f64, 0.0_f64);
    for row in csv_rows("gravity_normal_geographiclib.csv") {
        let g = ng.gravitation_e(&[row["x"], row["y"], row["z"]]).unwrap();
        // Absolute 1e-9 m/s² down to −1 km; relative 1e-12 for the deep (|γ| ≫ 10) points.
        let scale = if row["h"] < -1e5 { 1e-3 * row["gz"].abs().max(row["gx"].abs()) } else { 1.0 };
        for (gi, key) in g.iter().zip(["gx", "gy", "gz"]) {
            max_g = max_g.max((gi - row[key]).abs() / scale);
        }
        max_s = max_s.max((ng.surface_gravity(row["lat_rad"]).unwrap() - row["gs"]).abs());
    }
    println!("max |dGamma_e| = {max_g:e} (deep points: relative x 1e3), |dgamma_surface| = {max_s:e} m/s^2");
    assert!(max_g <= 1e-9, "{max_g:e}");
    assert!(max_s <= 1e-12, "{max_s:e}");
}

/// The derived constants against the 40-digit evaluation (to ~ulp) and against the digits
/// NIMA TR8350.2 (3rd ed., Amendment 1, 2000) Table 3.4 prints.
#[test]
fn derived_constants_match_tr8350_and_mpmath() {
    let ng = NormalGravity::wgs84();
    let mp = mpmath_constants();
    let rel = |x: f64, y: f64| ((x - y) / y).abs();
    assert!(rel(ng.gamma_e(), mp["gamma_e"]) < 1e-15, "{}", ng.gamma_e());
    assert!(rel(ng.gamma_p(), mp["gamma_p"]) < 1e-15, "{}", ng.gamma_p());
    assert!(rel(ng.k(), mp["k"]) < 1e-12, "{}", ng.k());
    assert!(rel(ng.m(), mp["m"]) < 1e-15, "{}", ng.m());
    assert!(rel(ng.j2(), mp["j2"]) < 1e-14, "{}", ng.j2());
    assert!(rel(ng.j2n(2), mp["j4"]) < 1e-12, "{}", ng.j2n(2));
    assert!(rel(ng.j2n(3), mp["j6"]) < 1e-10, "{}", ng.j2n(3));
    assert!(rel(ng.u0(), mp["u0"]) < 1e-15, "{}", ng.u0());

    // TR8350.2 printed values: half a unit of the last printed digit...
    assert!((ng.gamma_e() - 9.780_325_335_9).abs() <= 0.5e-10, "gamma_e {}", ng.gamma_e());
    assert!((ng.m() - 0.003_449_786_506_84).abs() <= 0.5e-14, "m {}", ng.m());
    assert!((ng.u0() - 62_636_851.714_6).abs() <= 0.5e-4, "U0 {}", ng.u0());
    assert!((-ng.j2() / 5f64.sqrt() - (-0.484_166_774_985e-3)).abs() <= 0.5e-15, "C20 {}", -ng.j2() / 5f64.sqrt());
    // ...except two values whose printed last digits are not the rounded exact values:
    // γ_p = 9.83218493786 prints as 9.8321849378 (truncated: off by 0.63 in the last digit) and
    // k = 0.001931852652458 prints as 0.00193185265241 (off by 4.8 in the last digit, 2.5e-11
    // relative; effect on γ ≤ 5e-13 m/s²). The mpmath checks above pin the exact values.
    assert!((ng.gamma_p() - 9.832_184_937_8).abs() <= 1e-10, "gamma_p {}", ng.gamma_p());
    assert!((ng.k() - 0.001_931_852_652_41).abs() <= 6e-14, "k {}", ng.k());
    assert!((WGS84_J2 - ng.j2()).abs() < 1e-17, "literal J2 {WGS84_J2} vs normal-field J2 {}", ng.j2());
}

/// On the ellipsoid the exact field equals Somigliana's formula, is normal to the surface
/// (north component 0) and the potential is U0 — two independent formulas agreeing.
#[test]
fn surface_field_is_somigliana_and_equipotential() {
    let ng = NormalGravity::wgs84();
    for i in 0..=180 {
        let lat = (i as f64 - 90.0).to_radians();
        let (g, u) = ng.gravity_n_and_potential(lat, 0.0).unwrap();
        let gs = ng.surface_gravity(lat).unwrap();
        assert!((g[2] - gs).abs() < 1e-13, "lat {lat}: {} vs {gs}", g[2]);
        assert!(g[0].abs() < 1e-13, "lat {lat}: north {}", g[0]);
        assert!((u - ng.u0()).abs() < 6e-8, "lat {lat}: U {u} vs {}", ng.u0());
    }
    assert!((ng.surface_gravity(0.0).unwrap() - ng.gamma_e()).abs() < 1e-15);
    assert!((ng.surface_gravity(PI_2).unwrap() - ng.gamma_p()).abs() < 1e-15);
    assert!((ng.surface_gravity(-PI_2).unwrap() - ng.gamma_p()).abs() < 1e-15);
    assert!((normal_gravity_surface(0.3).unwrap() - ng.surface_gravity(0.3).unwrap()).abs() == 0.0);
}

/// Hard cases: at the poles and on the equator the field is vertical at every height; the
/// north component off the surface has the documented sign (negative = toward the equator in
/// the northern hemisphere above the ellipsoid) and is antisymmetric about the equator.
#[test]
fn north_component_signs_and_symmetry() {
    for h in [-1000.0, 0.0, 1000.0, 1e4, 5e4, 1e5] {
        for lat in [-PI_2, 0.0, PI_2] {
            let g = normal_gravity_n(lat, h).unwrap();
            assert!(g[0].abs() < 1e-14, "lat {lat} h {h}: north {}", g[0]);
        }
        let gp = normal_gravity_n(0.7, h).unwrap();
        let gm = normal_gravity_n(-0.7, h).unwrap();
        assert!((gp[0] + gm[0]).abs() < 1e-15 && (gp[2] - gm[2]).abs() < 1e-14);
        // Level surfaces above the ellipsoid are more flattened than the surfaces h = const
        // (their spacing ΔU/γ is larger where γ is smaller, at the equator), so gravity leans
        // toward the equator above the ellipsoid and toward the pole below it.
        if h != 0.0 {
            assert_eq!(gp[0] < 0.0, h > 0.0, "h {h}: north {}", gp[0]);
        }
    }
    let g = normal_gravity_n(45f64.to_radians(), 1e4).unwrap();
    println!("gamma_n(45 deg, 10 km) = {g:?}");
}

/// 5-point central difference of a scalar field along axis `i` at `p`, step `h`:
/// truncation error h⁴ f⁽⁵⁾/30 ≈ 0 here; rounding ≈ 1.5 ulp(V)/h.
fn gradient(f: &dyn Fn([f64; 3]) -> f64, p: [f64; 3], h: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (i, o) in out.iter_mut().enumerate() {
        let at = |k: f64| {
            let mut q = p;
            q[i] += k * h;
            f(q)
        };
        *o = (8.0 * (at(1.0) - at(-1.0)) - (at(2.0) - at(-2.0))) / (12.0 * h);
    }
    out
}

fn test_points() -> Vec<[f64; 3]> {
    let mut pts = Vec::new();
    for (lat_deg, lon_deg, h) in
        [(0.0, 0.0, 0.0), (37.0, 20.0, 1e3), (-63.0, -140.0, 5e4), (89.0, 10.0, 1e5), (-12.0, 100.0, -1e3), (50.0, 170.0, 3e7)]
    {
        let p = ecef_lon0(f64::to_radians(lat_deg), h);
        let (s, c) = f64::to_radians(lon_deg).sin_cos();
        pts.push([p[0] * c, p[0] * s, p[2]]);
    }
    pts
}

/// J2 gravitation vs the numerical gradient of the J2 potential written independently here.
/// Rounding of V ≈ 6e7 m²/s² (ulp 7.5e-9) over a 100 m step gives ≲ 2e-10 m/s²; tolerance 1e-9.
#[test]
fn j2_gravitation_is_gradient_of_j2_potential() {
    let v = |p: [f64; 3]| {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let s = p[2] / r;
        WGS84_GM / r * (1.0 - 1.082_629_821_313e-3 * (WGS84_A / r).powi(2) * (3.0 * s * s - 1.0) / 2.0)
    };
    for p in test_points() {
        let num = gradient(&v, p, 100.0);
        let g = gravitation_e(&p).unwrap();
        for i in 0..3 {
            assert!((g[i] - num[i]).abs() < 1e-9, "at {p:?}: {g:?} vs {num:?}");
        }
        assert!((J2Gravity::WGS84.potential(&p).unwrap() - v(p)).abs() < 1e-7);
        let gg = gravity_e(&p).unwrap();
        let w2 = WGS84_OMEGA_IE * WGS84_OMEGA_IE;
        assert_eq!(gg, [g[0] + w2 * p[0], g[1] + w2 * p[1], g[2]]);
    }
}

/// The exact normal gravitation is the gradient of its own potential V0 (checks the
/// ellipsoidal-coordinate projection independently of GeographicLib).
#[test]
fn normal_gravitation_is_gradient_of_normal_potential() {
    let ng = NormalGravity::wgs84();
    let v = |p: [f64; 3]| ng.gravitation_e_and_potential(&p).unwrap().1;
    for p in test_points() {
        let num = gradient(&v, p, 100.0);
        let g = ng.gravitation_e(&p).unwrap();
        for i in 0..3 {
            assert!((g[i] - num[i]).abs() < 1e-9, "at {p:?}: {g:?} vs {num:?}");
        }
    }
}

/// Normal gravity minus (J2 gravitation + centrifugal): what is left is the J4 term of the
/// normal field (J4 = −2.37e-6), checked against the numerical gradient of the J4 potential
/// `V4 = −GM/r J4 (a/r)⁴ P4(sin ψ)`; the remainder is the J6 term (≲ 5e-7 m/s² at the surface).
#[test]
fn normal_minus_j2_is_the_j4_term() {
    let ng = NormalGravity::wgs84();
    let j4 = ng.j2n(2);
    let v4 = |p: [f64; 3]| {
        let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        let s = p[2] / r;
        let p4 = (35.0 * s.powi(4) - 30.0 * s * s + 3.0) / 8.0;
        -WGS84_GM / r * j4 * (WGS84_A / r).powi(4) * p4
    };
    let (mut max_diff, mut max_rest) = (0.0_f64, 0.0_f64);
    for i in 0..=36 {
        let lat = (i as f64 * 5.0 - 90.0).to_radians();
        for h in [-1000.0, 0.0, 1e4, 1e5] {
            let p = ecef_lon0(lat, h);
            let exact = ng.gravity_e(&p).unwrap();
            let j2 = gravity_e(&p).unwrap();
            let d4 = gradient(&v4, p, 1000.0);
            for k in 0..3 {
                max_diff = max_diff.max((exact[k] - j2[k]).abs());
                max_rest = max_rest.max((exact[k] - j2[k] - d4[k]).abs());
            }
        }
    }
    println!("max |normal - (J2 + centrifugal)| = {max_diff:e} m/s^2; minus J4 term: {max_rest:e}");
    // J4 size: radial (n+1) GM/b² |J4| = 5 · 9.86 · 2.37e-6 = 1.17e-4 m/s² at the poles.
    assert!(max_diff < 1.3e-4 && max_diff > 5e-5, "{max_diff:e}");
    // J6 size: 7 · GM/b² · J6 = 4.2e-7 m/s² radially (the tangential part is of the same size).
    assert!(max_rest < 5e-7, "{max_rest:e}");
    // Far from the earth the difference falls off like (a/r)⁶/r²·J4: 1e-10 at r = 10 a.
    let far = ng.gravitation_e(&[4.0 * WGS84_A, 3.0 * WGS84_A, 5.0 * WGS84_A]).unwrap();
    let far_j2 = gravitation_e(&[4.0 * WGS84_A, 3.0 * WGS84_A, 5.0 * WGS84_A]).unwrap();
    let dfar = (0..3).map(|k| (far[k] - far_j2[k]).abs()).fold(0.0, f64::max);
    println!("at r = 7.07 a: |normal - J2| = {dfar:e}");
    assert!(dfar < 1e-9, "{dfar:e}");
}

/// ECEF normal gravity equals the NED vector rotated into ECEF (lon = 0: north = (−sinφ, 0,
/// cosφ), down = (−cosφ, 0, −sinφ)).
#[test]
fn normal_gravity_e_is_gravity_n_rotated() {
    let ng = NormalGravity::wgs84();
    for lat_deg in [-90.0, -33.0, 0.0, 12.0, 71.0, 90.0] {
        let lat = f64::to_radians(lat_deg);
        for h in [-1000.0, 0.0, 1e5] {
            let g_n = ng.gravity_n(lat, h).unwrap();
            let g_e = ng.gravity_e(&ecef_lon0(lat, h)).unwrap();
            let (s, c) = lat.sin_cos();
            let expect = [-s * g_n[0] - c * g_n[2], 0.0, c * g_n[0] - s * g_n[2]];
            for k in 0..3 {
                assert!((g_e[k] - expect[k]).abs() < 1e-13, "{lat_deg} {h}: {g_e:?} vs {expect:?}");
            }
        }
    }
}

/// Seed §3.4.2.3, Eq. 3.8 `a = ω² r`: ω ≈ 3 rad/s gives 9 m/s² at 1 m ("about 1 g": 0.918 g,
/// within 10 % of g0 = 9.80665) and 0.009 m/s² at 1 mm ("0.001 g": 0.000918 g). The vector
/// form −ω×(ω×r) keeps only the distance from the axis and points away from it.
#[test]
fn seed_centrifugal_example() {
    const G0: f64 = 9.806_65;
    let w = [0.0, 0.0, 3.0];
    let a1 = centrifugal_acceleration(&w, &[1.0, 0.0, 0.0]);
    assert!((a1[0] - 9.0).abs() < 1e-15 && a1[1] == 0.0 && a1[2] == 0.0, "{a1:?}");
    assert!((a1[0] / G0 - 1.0).abs() < 0.1, "{} g", a1[0] / G0);
    let a2 = centrifugal_acceleration(&w, &[0.0, 1e-3, 0.0]);
    assert!((a2[1] - 9e-3).abs() < 1e-17, "{a2:?}");
    assert!((a2[1] / G0 / 1e-3 - 1.0).abs() < 0.1, "{} g", a2[1] / G0);
    // Axial offset changes nothing; tilted axis: |a| = |ω|² ρ, a ⟂ ω.
    let a3 = centrifugal_acceleration(&w, &[1.0, 0.0, 7.0]);
    assert_eq!(a3, a1);
    let w4 = [1.0, 2.0, 2.0]; // |ω| = 3
    let r4 = [2.0, -1.0, 0.5];
    let a4 = centrifugal_acceleration(&w4, &r4);
    let wr = (w4[0] * r4[0] + w4[1] * r4[1] + w4[2] * r4[2]) / 3.0;
    let rho2 = r4.iter().map(|x| x * x).sum::<f64>() - wr * wr;
    let norm = a4.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((norm - 9.0 * rho2.sqrt()).abs() < 1e-13);
    assert!((a4[0] * w4[0] + a4[1] * w4[1] + a4[2] * w4[2]).abs() < 1e-13);
    // Earth: ω_ie² a at the equator = 0.0339 m/s², the centrifugal part of γ_e.
    let ae = centrifugal_acceleration(&[0.0, 0.0, WGS84_OMEGA_IE], &[WGS84_A, 0.0, 0.0]);
    assert!((ae[0] - 0.033_915_705_977).abs() < 1e-12, "{ae:?}");
}

/// Batches equal loops of single calls and refuse bad input with the argument's name.
#[test]
fn batches_equal_loops_and_refuse_bad_input() {
    let ng = NormalGravity::wgs84();
    let lat = [0.1, -1.2, PI_2, 0.0];
    let h = [0.0, 5e4, -1000.0, 1e5];
    let mut out = [0.0; 12];
    ng.gravity_n_batch(&lat, &h, &mut out).unwrap();
    for i in 0..4 {
        assert_eq!(&out[3 * i..3 * i + 3], &ng.gravity_n(lat[i], h[i]).unwrap());
    }
    let mut s = [0.0; 4];
    ng.surface_gravity_batch(&lat, &mut s).unwrap();
    assert_eq!(s[1], ng.surface_gravity(lat[1]).unwrap());
    let r: Vec<f64> = test_points().concat();
    let mut g = vec![0.0; r.len()];
    J2Gravity::WGS84.gravitation_e_batch(&r, &mut g).unwrap();
    assert_eq!(&g[3..6], &gravitation_e(&[r[3], r[4], r[5]]).unwrap());
    J2Gravity::WGS84.gravity_e_batch(&r, &mut g).unwrap();
    assert_eq!(&g[3..6], &gravity_e(&[r[3], r[4], r[5]]).unwrap());
    ng.gravitation_e_batch(&r, &mut g).unwrap();
    assert_eq!(&g[3..6], &ng.gravitation_e(&[r[3], r[4], r[5]]).unwrap());
    let w = [0.0, 0.0, 3.0, 1.0, 2.0, 2.0];
    let p = [1.0, 0.0, 0.0, 2.0, -1.0, 0.5];
    let mut c = [0.0; 6];
    centrifugal_acceleration_batch(&w, &p, &mut c).unwrap();
    assert_eq!(&c[3..], &centrifugal_acceleration(&[1.0, 2.0, 2.0], &[2.0, -1.0, 0.5]));

    let arg = |e: Error| match e {
        Error::Shape { arg, .. } | Error::NonFinite { arg, .. } | Error::OutOfRange { arg, .. } => arg,
        Error::NoConvergence { what, .. } => what,
    };
    assert_eq!(arg(ng.gravity_n(1.6, 0.0).unwrap_err()), "lat");
    assert_eq!(arg(ng.gravity_n(f64::NAN, 0.0).unwrap_err()), "lat");
    assert_eq!(arg(ng.gravity_n(0.0, f64::INFINITY).unwrap_err()), "alt");
    assert_eq!(arg(ng.surface_gravity(-1.6).unwrap_err()), "lat");
    assert_eq!(arg(ng.gravity_n_batch(&lat, &h[..3], &mut out).unwrap_err()), "alt");
    assert_eq!(arg(ng.gravity_n_batch(&lat, &h, &mut out[..6]).unwrap_err()), "out");
    assert_eq!(arg(gravitation_e(&[0.0, 0.0, 0.0]).unwrap_err()), "r_e");
    assert_eq!(arg(gravitation_e(&[f64::NAN, 0.0, 7e6]).unwrap_err()), "r_e");
    assert_eq!(arg(ng.gravitation_e(&[1e5, 0.0, 0.0]).unwrap_err()), "r_e"); // focal disk
    assert_eq!(arg(J2Gravity::WGS84.gravitation_e_batch(&r[..4], &mut g).unwrap_err()), "r_e");
    assert_eq!(arg(centrifugal_acceleration_batch(&w, &p[..3], &mut c).unwrap_err()), "r");
    assert_eq!(arg(centrifugal_acceleration_batch(&w, &[f64::NAN; 6], &mut c).unwrap_err()), "r");
}
