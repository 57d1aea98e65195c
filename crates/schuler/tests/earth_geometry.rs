//! WGS84 geometry: radii of curvature, geodetic <-> ECEF, local frames and frame rates, each
//! against an independent computation written here (parametric ellipse, foot-point Newton
//! iteration, finite differences of the frames along a trajectory).

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use schuler::earth::geodetic::Geodetic;
use schuler::earth::local_frames::{
    dcm_ecef_to_enu, dcm_ecef_to_ned, dcm_eci_to_ecef, dcm_wander_to_ned, LocalCartesian, LocalOp,
};
use schuler::earth::Ellipsoid;
use schuler::Error;
use std::f64::consts::{FRAC_PI_2, PI};

const E: Ellipsoid = Ellipsoid::WGS84;

/// Reduced (parametric) latitude β of geodetic latitude φ: tan β = (b/a) tan φ.
fn reduced(lat: f64) -> f64 {
    ((1.0 - E.f) * lat.sin()).atan2(lat.cos())
}

/// Independent forward: surface point of the parametric ellipse (a cosβ, b sinβ) plus h along
/// the normal (cosφ, sinφ), turned by the longitude.
fn forward_parametric(lat: f64, lon: f64, alt: f64) -> [f64; 3] {
    let beta = reduced(lat);
    let r = E.a * beta.cos() + alt * lat.cos();
    let z = E.b() * beta.sin() + alt * lat.sin();
    [r * lon.cos(), r * lon.sin(), z]
}

/// Independent inverse: Newton iteration on the foot point in reduced latitude β, minimising
/// the distance from (R, Z) to (a cosβ, b sinβ); valid outside the evolute.
fn inverse_newton(p: [f64; 3]) -> (f64, f64, f64) {
    let (a, b) = (E.a, E.b());
    let e2lin = a * a - b * b;
    let r = p[0].hypot(p[1]);
    let z = p[2];
    let mut beta = (a * z).atan2(b * r);
    for _ in 0..50 {
        let (s, c) = beta.sin_cos();
        let g = a * r * s - b * z * c - e2lin * s * c;
        let dg = a * r * c + b * z * s - e2lin * (c * c - s * s);
        let step = g / dg;
        beta -= step;
        if step.abs() < 1e-17 {
            break;
        }
    }
    let (s, c) = beta.sin_cos();
    let lat = (a * s).atan2(b * c);
    let alt = (r - a * c) * lat.cos() + (z - b * s) * lat.sin();
    (lat, p[1].atan2(p[0]), alt)
}

fn wrap_diff(d: f64) -> f64 {
    (d + PI).rem_euclid(2.0 * PI) - PI
}

fn skew(w: [f64; 3]) -> Matrix3<f64> {
    Matrix3::new(0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (Vector3::from(a) - Vector3::from(b)).norm()
}

const LATS_DEG: [f64; 11] = [-90.0, -89.999999, -60.0, -45.0, -1e-9, 0.0, 10.0, 45.0, 71.3, 89.9999999, 90.0];
const LONS_DEG: [f64; 7] = [-180.0, -179.999999, -90.0, 0.0, 33.3, 179.9999999, 180.0];
const ALTS: [f64; 8] = [-5000.0, -1.0, 0.0, 1.0, 1000.0, 1e5, 2.02e7, 3.6e7];

#[test]
fn radii_match_curvature_of_the_parametric_ellipse() {
    // Meridian ellipse (a cosβ, b sinβ): κ = ab / (a² sin²β + b² cos²β)^{3/2}. The transverse
    // radius is the length of the normal from the surface to the polar axis: r_T = a cosβ / cosφ.
    let (a, b) = (E.a, E.b());
    for i in 0..=180 {
        let lat = (i as f64 - 90.0).to_radians();
        let beta = reduced(lat);
        let (s, c) = beta.sin_cos();
        let r_m = (a * a * s * s + b * b * c * c).powf(1.5) / (a * b);
        let r = E.radii(lat).unwrap();
        assert!((r.r_meridian - r_m).abs() < 1e-6, "lat {lat}: r_M {} vs {r_m}", r.r_meridian);
        if lat.cos() > 1e-3 {
            let r_t = a * c / lat.cos();
            assert!((r.r_transverse - r_t).abs() < 1e-6, "lat {lat}: r_T {} vs {r_t}", r.r_transverse);
        }
    }
    // At the poles the two radii agree: a²/b.
    let pole = E.radii(FRAC_PI_2).unwrap();
    assert!((pole.r_transverse - a * a / b).abs() < 1e-6);
    assert!((pole.r_meridian - a * a / b).abs() < 1e-6);
}

#[test]
fn meridional_radius_matches_circle_through_three_ellipse_points() {
    // Purely numerical: the circle through three nearby meridian points (±Δβ = 1e-3) has the
    // osculating radius up to O(Δβ²·e²) ≈ 1e-8 relative plus rounding (a few mm): 0.1 m.
    for deg in [0.0_f64, 20.0, 45.0, 70.0, 89.0] {
        let lat = deg.to_radians();
        let beta = reduced(lat);
        let pt = |bb: f64| Vector3::new(E.a * bb.cos(), E.b() * bb.sin(), 0.0);
        let (p1, p2, p3) = (pt(beta - 1e-3), pt(beta), pt(beta + 1e-3));
        let (u, v, w) = ((p2 - p1).norm(), (p3 - p2).norm(), (p3 - p1).norm());
        let circ = u * v * w / (2.0 * (p2 - p1).cross(&(p3 - p1)).norm());
        let r = E.radii(lat).unwrap().r_meridian;
        assert!((circ - r).abs() < 0.1, "{deg}: circle {circ} vs r_M {r}");
    }
}

#[test]
fn latitude_rates_follow_eq_3_12_and_3_15() {
    let (lat, alt) = (0.6_f64, 1234.0);
    let r = E.radii(lat).unwrap();
    let rates = E.latlon_rates(lat, alt, [100.0, -50.0, 3.0]).unwrap();
    assert!((rates.lat_rate - 100.0 / (r.r_meridian + alt)).abs() < 1e-20);
    assert!((rates.lon_rate + 50.0 / ((r.r_transverse + alt) * lat.cos())).abs() < 1e-20);
    assert_eq!(rates.alt_rate, -3.0);
}

#[test]
fn forward_matches_parametric_construction_everywhere() {
    for &la in &LATS_DEG {
        for &lo in &LONS_DEG {
            for &h in &ALTS {
                let (lat, lon) = (la.to_radians(), lo.to_radians());
                let p = E.lla_to_ecef(Geodetic { lat, lon, alt: h }).unwrap();
                let q = forward_parametric(lat, lon, h);
                assert!(dist(p, q) < 1e-6, "{la} {lo} {h}: {p:?} vs {q:?}");
            }
        }
    }
}

#[test]
fn inverse_round_trip_and_newton_oracle_from_minus_5_km_to_geostationary() {
    let mut worst = (0.0_f64, 0.0_f64);
    for &la in &LATS_DEG {
        for &lo in &LONS_DEG {
            for &h in &ALTS {
                let (lat, lon) = (la.to_radians(), lo.to_radians());
                let p = E.lla_to_ecef(Geodetic { lat, lon, alt: h }).unwrap();
                let g = E.ecef_to_lla(p).unwrap();
                assert!((g.lat - lat).abs() < 1e-11, "{la} {lo} {h}: lat {}", g.lat);
                assert!((g.alt - h).abs() < 1e-6, "{la} {lo} {h}: alt {}", g.alt);
                if la.abs() < 90.0 {
                    assert!(wrap_diff(g.lon - lon).abs() < 1e-11, "{la} {lo} {h}: lon {}", g.lon);
                }
                assert!(g.lon > -PI && g.lon <= PI);
                let (olat, olon, oalt) = inverse_newton(p);
                assert!((g.lat - olat).abs() < 1e-11 && (g.alt - oalt).abs() < 1e-6, "{la} {lo} {h}: oracle");
                assert!(wrap_diff(g.lon - olon).abs() < 1e-11);
                worst = (worst.0.max((g.lat - lat).abs()), worst.1.max((g.alt - h).abs()));
            }
        }
    }
    eprintln!("worst round trip: lat {:.3e} rad, alt {:.3e} m", worst.0, worst.1);
}

#[test]
fn inverse_near_the_centre_returns_a_valid_foot_point() {
    // Inside the evolute the nearest surface point is returned; the round trip must still hold.
    let pts = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1000.0, 0.0, 0.0],
        [100.0, 200.0, 300.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [42000.0, 0.0, 1e-3],
        [42000.0, 0.0, -1e-3],
        [1e4, -1e4, -5e3],
        [3e6, 1e5, 1e5],
    ];
    for p in pts {
        let g = E.ecef_to_lla(p).unwrap();
        let q = E.lla_to_ecef(g).unwrap();
        assert!(dist(p, q) < 1e-6, "{p:?} -> {g:?} -> {q:?}");
        if p[2] != 0.0 {
            assert_eq!(g.lat.signum(), p[2].signum(), "{p:?}: the foot point is on the same side");
        }
    }
    let g = E.ecef_to_lla([0.0, 0.0, 0.0]).unwrap();
    assert!((g.lat - FRAC_PI_2).abs() < 1e-15 && (g.alt + E.b()).abs() < 1e-8);
}

#[test]
fn regression_subnormal_q_near_the_equatorial_plane() {
    // z ≈ 1e-150 m made q = (1 − e²)(z/a)² subnormal and the closed form lost every digit
    // (round trip off by 4.95 m at (0, 1, 1e-150); GeographicLib 2.1.2 CartConvert too).
    let vals = [0.0, 1e-300, 1e-200, 1e-160, 1e-155, 1e-152, 1e-150, 1e-140, 1e-100, 1e-50, 1e-5, 1.0, 1e3, 4e4, 4.3e4, 1e5];
    for &r in &vals {
        for &z in &vals {
            for sz in [1.0, -1.0] {
                let p = [r, 0.0, sz * z];
                let g = E.ecef_to_lla(p).unwrap();
                let q = E.lla_to_ecef(g).unwrap();
                assert!(dist(p, q) < 1e-6, "{p:?} -> {g:?} -> {q:?}");
            }
        }
    }
}

#[test]
fn longitude_range_is_minus_pi_exclusive_to_pi_inclusive() {
    for y in [0.0, -0.0] {
        let g = E.ecef_to_lla([-7e6, y, 1.0]).unwrap();
        assert_eq!(g.lon, PI, "y = {y}");
    }
    let g = E.ecef_to_lla([-7e6, -1e-3, 1.0]).unwrap();
    assert!(g.lon < -PI + 1e-9 && g.lon > -PI);
}

#[test]
fn geocentric_latitude_max_difference_is_the_closed_form() {
    // tan ψ = (1 − e²) tan φ at h = 0; φ − ψ peaks at tan φ = 1/√(1 − e²) with
    // tan(φ − ψ) = e²/(2√(1 − e²)). Found here by golden-section search.
    let diff = |phi: f64| phi - E.geocentric_latitude(phi, 0.0).unwrap();
    let (mut lo, mut hi) = (0.1_f64, 1.5_f64);
    let g = (5.0_f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if diff(m1) > diff(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let e2 = E.e2();
    let closed = (e2 / (2.0 * (1.0 - e2).sqrt())).atan();
    let found = diff(0.5 * (lo + hi));
    assert!((found - closed).abs() < 1e-13, "{found} vs {closed}");
    assert!((found.to_degrees() - 0.1924).abs() < 5e-5, "seed: about 0.1924 deg");
    let peak = (1.0 / (1.0 - e2).sqrt()).atan();
    assert!((0.5 * (lo + hi) - peak).abs() < 1e-6);
    // At height h, independently from the parametric construction.
    for (lat, h) in [(0.3_f64, 1e4), (-1.2, 3.6e7), (0.9, -5000.0)] {
        let q = forward_parametric(lat, 0.0, h);
        let psi = q[2].atan2(q[0]);
        assert!((E.geocentric_latitude(lat, h).unwrap() - psi).abs() < 1e-14);
    }
}

#[test]
fn c_ne_rows_are_the_directions_of_increasing_lat_lon_and_down() {
    for &(lat, lon) in &[(0.0, 0.0), (0.7, -2.0), (-1.3, 3.1), (1.5, 0.4)] {
        let c = dcm_ecef_to_ned(lat, lon).unwrap();
        let d = 1e-7;
        let fd = |dl: f64, dn: f64| {
            let p = Vector3::from(forward_parametric(lat + dl, lon + dn, 0.0));
            let m = Vector3::from(forward_parametric(lat - dl, lon - dn, 0.0));
            (p - m).normalize()
        };
        let north = fd(d, 0.0);
        let east = fd(0.0, d);
        let down = north.cross(&east).normalize(); // N × E = D (right-handed)
        let rows = [north, east, down];
        for k in 0..3 {
            assert!((c.row(k).transpose() - rows[k]).norm() < 1e-7, "row {k} at {lat},{lon}");
        }
        assert!((c * c.transpose() - Matrix3::identity()).norm() < 1e-15);
        assert!((c.determinant() - 1.0).abs() < 1e-15);
        let enu = dcm_ecef_to_enu(lat, lon).unwrap();
        let p = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        assert!((enu - p * c).norm() < 1e-16);
    }
}

/// A smooth trajectory: (lat, lon, alt) and their time derivatives.
fn trajectory(t: f64) -> ([f64; 3], [f64; 3]) {
    let lat = 0.8 + 2e-4 * t + 1e-6 * t * t;
    let lon = -1.0 + 3e-4 * t;
    let alt = 500.0 + 20.0 * t;
    ([lat, lon, alt], [2e-4 + 2e-6 * t, 3e-4, 20.0])
}

fn v_n_of(t: f64) -> [f64; 3] {
    let ([lat, _, alt], [dlat, dlon, dalt]) = trajectory(t);
    let r = E.radii(lat).unwrap();
    [dlat * (r.r_meridian + alt), dlon * (r.r_transverse + alt) * lat.cos(), -dalt]
}

#[test]
fn transport_rate_is_the_rate_of_c_ne_along_a_trajectory() {
    // ċ_ne = −[w_en_n×] c_ne, checked by a central difference of c_ne(lat(t), lon(t)).
    let c_at = |t: f64| {
        let ([lat, lon, _], _) = trajectory(t);
        dcm_ecef_to_ned(lat, lon).unwrap()
    };
    for t0 in [0.0, 10.0, 50.0] {
        let dt = 1e-3;
        let cdot = (c_at(t0 + dt) - c_at(t0 - dt)) / (2.0 * dt);
        let ([lat, _, alt], [dlat, dlon, dalt]) = trajectory(t0);
        let v = v_n_of(t0);
        let w = E.transport_rate_n(lat, alt, v).unwrap();
        let model = -skew(w) * c_at(t0);
        assert!((cdot - model).norm() < 1e-12, "t0 {t0}: {}", (cdot - model).norm());
        let rates = E.latlon_rates(lat, alt, v).unwrap();
        assert!((rates.lat_rate - dlat).abs() < 1e-18 && (rates.lon_rate - dlon).abs() < 1e-18);
        assert!((rates.alt_rate - dalt).abs() < 1e-12);
    }
}

#[test]
fn wander_transport_rate_is_the_rate_of_c_we_with_zero_vertical() {
    // c_we = c_wn(α) c_ne, α̇ from the wander-azimuth mechanization; ċ_we = −[w_ew_w×] c_we.
    let t0 = 20.0;
    let ([lat0, _, alt0], _) = trajectory(t0);
    let v_n = v_n_of(t0);
    let alpha0 = 0.7;
    let alpha_dot = E.wander_angle_rate(lat0, alt0, v_n).unwrap();
    let c_we_at = |t: f64| {
        let ([lat, lon, _], _) = trajectory(t);
        let alpha = alpha0 + alpha_dot * (t - t0);
        dcm_wander_to_ned(alpha).unwrap().transpose() * dcm_ecef_to_ned(lat, lon).unwrap()
    };
    let dt = 1e-3;
    let cdot = (c_we_at(t0 + dt) - c_we_at(t0 - dt)) / (2.0 * dt);
    let c_nw = dcm_wander_to_ned(alpha0).unwrap();
    let v_w: [f64; 3] = (c_nw.transpose() * Vector3::from(v_n)).into();
    let w = E.transport_rate_w(lat0, alt0, alpha0, v_w).unwrap();
    assert_eq!(w[2], 0.0);
    let model = -skew(w) * c_we_at(t0);
    assert!((cdot - model).norm() < 1e-12, "{}", (cdot - model).norm());
    // Horizontal part is w_en_n rotated into w.
    let w_n = E.transport_rate_n(lat0, alt0, v_n).unwrap();
    let rot: [f64; 3] = (c_nw.transpose() * Vector3::from(w_n)).into();
    assert!((rot[0] - w[0]).abs() < 1e-18 && (rot[1] - w[1]).abs() < 1e-18);
}

#[test]
fn wander_transport_rate_is_finite_and_alpha_free_at_the_pole() {
    let v_w = [30.0, -40.0, 0.0];
    let at_pole = E.transport_rate_w(FRAC_PI_2, 100.0, 0.3, v_w).unwrap();
    let other_alpha = E.transport_rate_w(FRAC_PI_2, 100.0, -2.0, v_w).unwrap();
    let near = E.transport_rate_w(FRAC_PI_2 - 1e-9, 100.0, 0.3, v_w).unwrap();
    let r = E.a * E.a / E.b() + 100.0;
    for k in 0..3 {
        assert!((at_pole[k] - other_alpha[k]).abs() < 1e-18);
        assert!((at_pole[k] - near[k]).abs() < 1e-15);
    }
    assert!((at_pole[0] - v_w[1] / r).abs() < 1e-18 && (at_pole[1] + v_w[0] / r).abs() < 1e-18);
    assert!(E.transport_rate_n(FRAC_PI_2, 100.0, [30.0, -40.0, 0.0]).is_err());
}

#[test]
fn wander_dcm_turns_north_toward_east_for_positive_alpha() {
    let c_nw = dcm_wander_to_ned(0.5).unwrap();
    let x_w_in_n = c_nw * Vector3::x();
    assert!((x_w_in_n - Vector3::new(0.5_f64.cos(), 0.5_f64.sin(), 0.0)).norm() < 1e-16);
}

#[test]
fn eci_to_ecef_rotates_at_earth_rate_about_z() {
    let (t, th0) = (1234.5, 0.3);
    let c = dcm_eci_to_ecef(t, th0, E.omega).unwrap();
    let theta = th0 + E.omega * t;
    // The ECEF x axis, resolved in ECI, points at right ascension θ.
    let x_e_in_i = c.transpose() * Vector3::x();
    assert!((x_e_in_i - Vector3::new(theta.cos(), theta.sin(), 0.0)).norm() < 1e-15);
    // ċ_ei = −[w_ie_e×] c_ei with w_ie_e = [0, 0, ω].
    let dt = 1e-2;
    let cdot = (dcm_eci_to_ecef(t + dt, th0, E.omega).unwrap() - dcm_eci_to_ecef(t - dt, th0, E.omega).unwrap()) / (2.0 * dt);
    assert!((cdot + skew([0.0, 0.0, E.omega]) * c).norm() < 1e-14);
}

#[test]
fn earth_rate_matches_the_seed_figures() {
    // Problem 3.7 (d): ≈ 15.0411 arcsec/s; deg/h equals arcsec/s (3600/3600). The seed's
    // §3.5.2 text says "about 15.04109 deg/h": the WGS84 rate gives 15.041067, i.e. 15.04107.
    let dph = E.omega.to_degrees() * 3600.0;
    assert!((dph - 15.04107).abs() < 5e-6, "{dph}");
    assert!((dph - 15.04109).abs() > 1e-5, "the printed 15.04109 is a misprint");
    let w = E.earth_rate_n(0.0).unwrap();
    assert_eq!(w, [E.omega, 0.0, 0.0]);
}

#[test]
fn local_tangent_coordinates_are_exact() {
    let o = Geodetic { lat: 0.75, lon: -1.4, alt: 250.0 };
    let lc = LocalCartesian::new(&E, o).unwrap();
    // Straight up from the origin is −down.
    let up = lc.lla_to_ned(Geodetic { alt: 1250.0, ..o }).unwrap();
    assert!(dist(up, [0.0, 0.0, -1000.0]) < 1e-9, "{up:?}");
    // A point due north on the ellipsoid: its NED equals c_ne (r − r0) from the parametric form.
    let p = Geodetic { lat: 0.76, ..o };
    let r = Vector3::from(forward_parametric(p.lat, p.lon, p.alt)) - Vector3::from(forward_parametric(o.lat, o.lon, o.alt));
    let ned: [f64; 3] = (dcm_ecef_to_ned(o.lat, o.lon).unwrap() * r).into();
    assert!(dist(lc.lla_to_ned(p).unwrap(), ned) < 1e-6);
    assert!(ned[1].abs() < 1e-6 && ned[2] > 0.0, "north and below the tangent plane: {ned:?}");
    // Round trips.
    for x in [[1.0, 2.0, 3.0], [-5e5, 3e5, 2e4], [1e7, -1e7, 1e6]] {
        let back = lc.ecef_to_ned(lc.ned_to_ecef(x).unwrap()).unwrap();
        assert!(dist(back, x) < 1e-8);
        let back = lc.ecef_to_enu(lc.enu_to_ecef(x).unwrap()).unwrap();
        assert!(dist(back, x) < 1e-8);
        let ned = lc.lla_to_ned(lc.ned_to_lla(x).unwrap()).unwrap();
        assert!(dist(ned, x) < 1e-7);
        let enu = lc.lla_to_enu(lc.enu_to_lla(x).unwrap()).unwrap();
        assert!(dist(enu, x) < 1e-7);
        let a = lc.apply(LocalOp::EcefToEnu, lc.ned_to_ecef(x).unwrap()).unwrap();
        assert!(dist(a, [x[1], x[0], -x[2]]) < 1e-8);
    }
}

#[test]
fn bad_input_is_refused_with_the_argument_name() {
    let err = E.radii(1.6).unwrap_err();
    assert!(matches!(err, Error::OutOfRange { arg: "lat", .. }), "{err}");
    assert!(E.lla_to_ecef(Geodetic { lat: f64::NAN, lon: 0.0, alt: 0.0 }).is_err());
    assert!(matches!(E.ecef_to_lla([0.0, f64::INFINITY, 0.0]), Err(Error::NonFinite { arg: "r_e", .. })));
    assert!(matches!(E.latlon_rates(FRAC_PI_2, 0.0, [1.0; 3]), Err(Error::OutOfRange { arg: "lat", .. })));
    assert!(matches!(E.latlon_rates(0.0, -7e6, [1.0; 3]), Err(Error::OutOfRange { arg: "alt", .. })));
    let mut out = [0.0; 6];
    assert!(matches!(E.lla_to_ecef_batch(&[0.0; 5], &mut out), Err(Error::Shape { arg: "lla", .. })));
    assert!(matches!(
        E.local_tangent_batch(LocalOp::EcefToNed, &[0.0; 6], &[0.0; 9], &mut [0.0; 9]),
        Err(Error::Shape { arg: "origin", .. })
    ));
}

#[test]
fn batches_equal_loops() {
    let lla = [0.1, 0.2, 10.0, -1.5, 3.0, 3.6e7, FRAC_PI_2, -PI, -5000.0];
    let mut ecef = [0.0; 9];
    E.lla_to_ecef_batch(&lla, &mut ecef).unwrap();
    let mut back = [0.0; 9];
    E.ecef_to_lla_batch(&ecef, &mut back).unwrap();
    for i in 0..3 {
        let p = E.lla_to_ecef(Geodetic { lat: lla[3 * i], lon: lla[3 * i + 1], alt: lla[3 * i + 2] }).unwrap();
        assert_eq!(&ecef[3 * i..3 * i + 3], &p);
        let g = E.ecef_to_lla(p).unwrap();
        assert_eq!(&back[3 * i..3 * i + 3], &[g.lat, g.lon, g.alt]);
    }
    let origins = [0.1, 0.2, 10.0, -0.4, 1.0, 0.0, 0.9, -2.0, 100.0];
    let mut out = [0.0; 9];
    E.local_tangent_batch(LocalOp::EcefToNed, &origins, &ecef, &mut out).unwrap();
    for i in 0..3 {
        let o = Geodetic { lat: origins[3 * i], lon: origins[3 * i + 1], alt: origins[3 * i + 2] };
        let one = LocalCartesian::new(&E, o).unwrap().ecef_to_ned([ecef[3 * i], ecef[3 * i + 1], ecef[3 * i + 2]]).unwrap();
        assert_eq!(&out[3 * i..3 * i + 3], &one);
    }
}

proptest! {
    #[test]
    fn prop_geodetic_round_trip(lat in -FRAC_PI_2..=FRAC_PI_2, lon in -PI..PI, alt in -5000.0..3.6e7_f64) {
        let p = E.lla_to_ecef(Geodetic { lat, lon, alt }).unwrap();
        let g = E.ecef_to_lla(p).unwrap();
        prop_assert!((g.lat - lat).abs() < 1e-11);
        prop_assert!((g.alt - alt).abs() < 1e-6);
        prop_assert!(wrap_diff(g.lon - lon).abs() * lat.cos() < 1e-11);
        let (olat, _, oalt) = inverse_newton(p);
        prop_assert!((g.lat - olat).abs() < 1e-11 && (g.alt - oalt).abs() < 1e-6);
    }

    #[test]
    fn prop_ecef_round_trip_any_distance(x in -1.0..1.0_f64, y in -1.0..1.0_f64, z in -1.0..1.0_f64, lg in 0.0..7.63_f64) {
        let n = (x * x + y * y + z * z).sqrt();
        prop_assume!(n > 1e-3);
        let s = 10f64.powf(lg) / n;
        let p = [x * s, y * s, z * s];
        let g = E.ecef_to_lla(p).unwrap();
        prop_assert!(g.lon > -PI && g.lon <= PI);
        prop_assert!(g.lat.abs() <= FRAC_PI_2);
        let q = E.lla_to_ecef(g).unwrap();
        prop_assert!(dist(p, q) < 1e-6, "{:?} -> {:?}", p, q);
    }

    #[test]
    fn prop_ecef_round_trip_tiny_and_huge_coordinates(lr in -320.0..7.6_f64, lz in -320.0..7.6_f64, sr in any::<bool>(), sz in any::<bool>()) {
        let r = if sr { 10f64.powf(lr) } else { -10f64.powf(lr) };
        let z = if sz { 10f64.powf(lz) } else { -10f64.powf(lz) };
        let p = [r, 0.5 * r, z];
        let g = E.ecef_to_lla(p).unwrap();
        let q = E.lla_to_ecef(g).unwrap();
        prop_assert!(dist(p, q) < 1e-6, "{:?} -> {:?} -> {:?}", p, g, q);
    }

    #[test]
    fn prop_c_ne_is_a_rotation(lat in -FRAC_PI_2..=FRAC_PI_2, lon in -PI..PI) {
        let c = dcm_ecef_to_ned(lat, lon).unwrap();
        prop_assert!((c * c.transpose() - Matrix3::identity()).norm() < 1e-15);
        prop_assert!((c.determinant() - 1.0).abs() < 1e-15);
    }
}
