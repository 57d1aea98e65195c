"""WGS84 geometry and frames through the Python API, against independent oracles: closed forms
written here in NumPy, pymap3d's published test values, GeographicLib 2.1.2 `CartConvert`
(tests/data/geographiclib_cartconvert.csv, made by scripts/oracles/geographiclib_cartconvert.py)
and the figures printed in the seed chapter (§3.5.1, §3.5.2, §3.5.3.3)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from schuler import earth

A = 6378137.0  # NIMA TR8350.2 Table 3.1, typed here independently of the core
INV_F = 298.257223563
F = 1.0 / INV_F
B = A * (1.0 - F)
E2 = F * (2.0 - F)
DATA = Path(__file__).parent / "data" / "geographiclib_cartconvert.csv"
PYMAP3D = Path(__file__).resolve().parents[2] / "shared" / "vectors" / "pymap3d_test_values.json"


def wrap(d: np.ndarray) -> np.ndarray:
    return (d + np.pi) % (2 * np.pi) - np.pi


# --- constants --------------------------------------------------------------------------------


def test_constants_come_from_the_core_and_match_tr8350() -> None:
    assert earth.WGS84_A == A
    assert abs(1.0 / earth.WGS84_F - INV_F) < 1e-9
    assert earth.WGS84_GM == 3.986004418e14
    assert earth.WGS84_OMEGA_IE == 7.292115e-5


# --- radii ------------------------------------------------------------------------------------


def test_radii_match_parametric_ellipse_curvature() -> None:
    lat = np.radians(np.linspace(-90, 90, 721))
    r_m, r_t = earth.radii(lat)
    beta = np.arctan2(B * np.sin(lat), A * np.cos(lat))  # reduced latitude
    r_m_ref = (A**2 * np.sin(beta) ** 2 + B**2 * np.cos(beta) ** 2) ** 1.5 / (A * B)
    np.testing.assert_allclose(r_m, r_m_ref, rtol=0, atol=1e-6)
    ok = np.cos(lat) > 1e-3  # r_T = length of the normal from the surface to the polar axis
    np.testing.assert_allclose(r_t[ok], (A * np.cos(beta) / np.cos(lat))[ok], rtol=0, atol=1e-6)
    np.testing.assert_allclose(r_t[[0, -1]], A * A / B, rtol=0, atol=1e-6)


def test_radii_by_numerical_differentiation_of_the_ellipse() -> None:
    # Curvature of (a cos b, b sin b) from finite differences (step 1e-4): O(h^2) ~ 1e-9 relative.
    lat = np.radians(np.array([0.0, 15.0, 45.0, 75.0, 90.0]))
    beta = np.arctan2(B * np.sin(lat), A * np.cos(lat))
    h = 1e-4
    x = lambda t: A * np.cos(t)  # noqa: E731
    z = lambda t: B * np.sin(t)  # noqa: E731
    dx, dz = (x(beta + h) - x(beta - h)) / (2 * h), (z(beta + h) - z(beta - h)) / (2 * h)
    ddx = (x(beta + h) - 2 * x(beta) + x(beta - h)) / h**2
    ddz = (z(beta + h) - 2 * z(beta) + z(beta - h)) / h**2
    rho = (dx**2 + dz**2) ** 1.5 / np.abs(dx * ddz - dz * ddx)
    np.testing.assert_allclose(earth.radii(lat)[0], rho, rtol=0, atol=0.1)


def test_latlon_rates_eq_3_12_3_15_and_pole_refusal() -> None:
    lat, alt, v = 0.4, 2500.0, np.array([120.0, -30.0, 4.0])
    r_m, r_t = earth.radii(lat)
    dlat, dlon, dalt = earth.latlon_rates(lat, alt, v)
    assert abs(dlat - 120.0 / (r_m + alt)) < 1e-20
    assert abs(dlon + 30.0 / ((r_t + alt) * np.cos(lat))) < 1e-20
    assert dalt == -4.0
    with pytest.raises(ValueError, match="polar axis"):
        earth.latlon_rates(np.pi / 2, 0.0, v)


# --- seed figures -----------------------------------------------------------------------------


def _radius_statistics() -> dict[str, tuple[float, float, float, float]]:
    """(mean, min, max) per radius, with the mean weighted by cos(lat) over [0, pi/2]."""
    lat = np.linspace(0.0, np.pi / 2, 200001)
    r_m, r_t = earth.radii(lat)
    r_g = np.linalg.norm(earth.lla_to_ecef(lat, 0.0, 0.0), axis=-1)
    w = np.cos(lat)
    out = {}
    for name, r in (("geocentric", r_g), ("meridional", r_m), ("transverse", r_t)):
        mean = np.trapezoid(r * w, lat) / np.trapezoid(w, lat)
        out[name] = (mean, r.min(), r.max(), np.trapezoid(r, lat) / (np.pi / 2))
    return out


@pytest.mark.parametrize(
    ("name", "mean_km", "dmin_km", "dmax_km", "pmin", "pmax"),
    [
        ("geocentric", 6371, -14.3, 7.1, -0.22, 0.11),
        ("meridional", 6357, -21.3, 42.8, -0.33, 0.67),
        ("transverse", 6385, -7.1, 14.3, -0.11, 0.22),
    ],
)
def test_seed_radius_statistics_are_cos_latitude_weighted_means(
    name: str, mean_km: float, dmin_km: float, dmax_km: float, pmin: float, pmax: float
) -> None:
    # §3.5.3.3 prints "mean" radii; the printed numbers are reproduced by the cos(lat)-weighted
    # mean (area weight of a sphere), not by the plain latitude average (meridional: 6367.4 km,
    # the rectifying radius). For r_M the weighted mean is exactly b (int r_M cos = z at pole).
    mean, lo, hi, plain = _radius_statistics()[name]
    assert abs(mean / 1e3 - mean_km) < 0.5
    assert abs((lo - mean) / 1e3 - dmin_km) < 0.05
    assert abs((hi - mean) / 1e3 - dmax_km) < 0.05
    # Percentages: the seed truncates; -21.31/6356.75 = -0.3353 % prints as -0.33 % (rounds to
    # -0.34 %), so the percentage test allows one unit in the last printed place.
    assert abs(100 * (lo - mean) / mean - pmin) < 0.01
    assert abs(100 * (hi - mean) / mean - pmax) < 0.01
    if name == "meridional":
        assert abs(mean - B) < 1e-3
        assert abs(plain / 1e3 - 6357) > 10  # the plain average does not give the printed mean
        # Extremes exactly: a(1 - e^2) at the equator, a/sqrt(1 - e^2) at the poles.
        assert abs(lo - A * (1 - E2)) < 1e-6 and abs(hi - A / np.sqrt(1 - E2)) < 1e-6


def test_meridional_percentage_misprint_pinned() -> None:
    mean, lo, _, _ = _radius_statistics()["meridional"]
    pct = 100 * (lo - mean) / mean
    assert round(pct, 2) == -0.34  # the seed prints -0.33 %


def test_largest_geodetic_minus_geocentric_latitude() -> None:
    res = minimize_scalar(
        lambda p: -(p - float(earth.geocentric_latitude(p))), bounds=(0.1, 1.5), method="bounded", options={"xatol": 1e-10}
    )
    found = -res.fun
    closed = np.arctan(E2 / (2 * np.sqrt(1 - E2)))
    assert abs(found - closed) < 1e-13
    assert abs(np.degrees(found) - 0.1924) < 5e-5  # seed: ~0.1924 deg (§3.5.1: "12 arc minutes")
    assert abs(np.degrees(res.x) - np.degrees(np.arctan(1 / np.sqrt(1 - E2)))) < 1e-4  # 45.096 deg
    # At height h the geocentric latitude is that of the ECEF point.
    lat, h = np.array([0.3, -1.1, 0.9]), np.array([1e4, 3.6e7, -5e3])
    r = earth.lla_to_ecef(lat, 0.0, h)
    np.testing.assert_allclose(earth.geocentric_latitude(lat, h), np.arctan2(r[:, 2], r[:, 0]), rtol=0, atol=1e-15)


def test_earth_rate_in_deg_per_hour_and_arcsec_per_second() -> None:
    dph = np.degrees(earth.WGS84_OMEGA_IE) * 3600
    arcsec_s = np.degrees(earth.WGS84_OMEGA_IE) * 3600
    assert round(dph, 5) == 15.04107  # Problem 3.7 (d): ~15.0411 arcsec/s
    assert round(arcsec_s, 4) == 15.0411
    # §3.5.2 prints "about 15.04109 deg/h" and 7,292,115,167e-14 rad/s (IS-GPS-200's
    # 7.2921151467e-5 with a digit lost); both rates give 15.04107 deg/h, not 15.04109.
    assert round(np.degrees(7.292115167e-5) * 3600, 5) == 15.04107
    assert round(np.degrees(7.2921151467e-5) * 3600, 5) == 15.04107
    np.testing.assert_allclose(earth.earth_rate_n(0.0), [earth.WGS84_OMEGA_IE, 0, 0], atol=1e-20)


# --- geodetic <-> ECEF ------------------------------------------------------------------------


def _forward_parametric(lat: np.ndarray, lon: np.ndarray, h: np.ndarray) -> np.ndarray:
    lat, lon, h = np.broadcast_arrays(lat, lon, h)
    beta = np.arctan2(B * np.sin(lat), A * np.cos(lat))
    r = A * np.cos(beta) + h * np.cos(lat)
    return np.stack([r * np.cos(lon), r * np.sin(lon), B * np.sin(beta) + h * np.sin(lat)], axis=-1)


def test_forward_and_inverse_on_a_grid_with_poles_and_antimeridian() -> None:
    lat = np.radians([-90, -89.99999, -45, 0, 1e-9, 30, 89.9999999, 90])[:, None, None]
    lon = np.radians([-180, -179.9999999, 0, 77, 180])[None, :, None]
    h = np.array([-5000, 0, 1, 1e3, 1e5, 2.02e7, 3.6e7])[None, None, :]
    r = earth.lla_to_ecef(lat, lon, h)
    assert r.shape == (8, 5, 7, 3)
    np.testing.assert_allclose(r, _forward_parametric(lat, lon, h), rtol=0, atol=1e-6)
    la, lo, al = earth.ecef_to_lla(r)
    la_b, h_b = np.broadcast_to(lat, la.shape), np.broadcast_to(h, al.shape)
    assert np.max(np.abs(la - la_b)) < 1e-11
    assert np.max(np.abs(al - h_b)) < 1e-6
    off_pole = np.abs(la_b) < np.pi / 2
    assert np.max(np.abs(wrap(lo - lon))[off_pole]) < 1e-11
    assert np.all((lo > -np.pi) & (lo <= np.pi))


def _cartconvert() -> list[dict[str, str]]:
    with DATA.open() as fh:
        return list(csv.DictReader(fh))


def test_forward_against_geographiclib() -> None:
    rows = [r for r in _cartconvert() if r["direction"] == "forward"]
    lla = np.array([[float(r["lat_deg"]), float(r["lon_deg"]), float(r["alt_m"])] for r in rows])
    ref = np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows])
    got = earth.lla_to_ecef(np.radians(lla[:, 0]), np.radians(lla[:, 1]), lla[:, 2])
    assert len(rows) > 400
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6)


def test_inverse_against_geographiclib_including_centre_and_interior() -> None:
    rows = [r for r in _cartconvert() if r["direction"] == "reverse"]
    xyz = np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows])
    ref = np.array([[float(r["lat_deg"]), float(r["lon_deg"]), float(r["alt_m"])] for r in rows])
    lat, lon, alt = earth.ecef_to_lla(xyz)
    assert len(rows) > 150
    np.testing.assert_allclose(lat, np.radians(ref[:, 0]), rtol=0, atol=1e-11)
    np.testing.assert_allclose(alt, ref[:, 2], rtol=0, atol=1e-6)
    np.testing.assert_allclose(wrap(lon - np.radians(ref[:, 1])), 0.0, rtol=0, atol=1e-11)
    # GeographicLib returns -180 deg for y = -0; this library returns +180 (range (-pi, pi]).
    assert earth.ecef_to_lla([-A, -0.0, 0.0])[1] == np.pi


def _pymap3d() -> dict:
    if not PYMAP3D.exists():
        pytest.skip(f"pymap3d vectors not found at {PYMAP3D} (the `shared` folder beside the checkout)")
    return json.loads(PYMAP3D.read_text())


def test_pymap3d_geodetic_ecef() -> None:
    d = _pymap3d()
    for case in d["geodetic2ecef"]:
        la, lo, h = case["lla"]
        got = earth.lla_to_ecef(np.radians(la), np.radians(lo), h)
        # pymap3d prints some coordinates to 5 decimals (10 um), so 1e-5 m is its precision.
        np.testing.assert_allclose(got, case["xyz"], rtol=0, atol=1e-5, err_msg=str(case))
    for case in d["ecef2geodetic"]:
        if "INSIDE evolute" in case.get("note", ""):
            continue  # pymap3d's lat = 0 convention there differs; GeographicLib's is tested above
        lat, lon, alt = earth.ecef_to_lla(case["xyz"])
        la, lo, h = case["lla"]
        assert abs(lat - np.radians(la)) < 1e-11, case
        assert abs(wrap(lon - np.radians(lo))) < 1e-11, case
        assert abs(alt - h) < 1e-6, case


def test_pymap3d_radii_of_curvature() -> None:
    rc = _pymap3d()["rcurve"]
    r_m, r_t = earth.radii(np.radians([0.0, 45.0, 90.0]))
    assert abs(r_m[0] - rc["meridian(0)"]) < 1e-3  # printed to 1 mm
    assert abs(r_m[1] - rc["meridian(45)"]) < 1e-4
    assert abs(r_m[2] - rc["meridian(90)"]) < 1e-4
    assert abs(r_t[2] - rc["transverse(90)"]) < 1e-4
    assert abs(r_t[0] - rc["transverse(0)"]) < 1e-6
    assert abs(r_t[1] * np.cos(np.radians(45.0)) - rc["parallel(45)"]) < 1e-6


def _aer_to_enu(az_deg: float, el_deg: float, rng: float) -> np.ndarray:
    az, el = np.radians(az_deg), np.radians(el_deg)
    return rng * np.array([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)])


def test_pymap3d_enu_cases() -> None:
    d = _pymap3d()
    c = d["aer2enu"][0]
    np.testing.assert_allclose(_aer_to_enu(*c["aer"]), c["enu"], rtol=0, atol=1e-4)  # printed 0.1 mm
    c = d["aer2ecef"][0]
    la, lo, h = c["lla0"]
    got = earth.enu_to_ecef(_aer_to_enu(*c["aer"]), lat0=np.radians(la), lon0=np.radians(lo), alt0=h)
    np.testing.assert_allclose(got, c["xyz"], rtol=0, atol=1e-5)  # printed to 10 um
    c = d["aer2geodetic"][0]
    la, lo, h = c["lla0"]
    lat, lon, alt = earth.enu_to_lla(_aer_to_enu(*c["aer"]), lat0=np.radians(la), lon0=np.radians(lo), alt0=h)
    assert abs(np.degrees(lat) - c["lla"][0]) < 1e-10  # printed to 1e-10 deg
    assert abs(np.degrees(lon) - c["lla"][1]) < 1e-5  # printed to 1e-5 deg
    assert abs(alt - c["lla"][2]) < 1e-6
    # NED is the same point with axes permuted.
    ned = earth.lla_to_ned(lat, lon, alt, lat0=np.radians(la), lon0=np.radians(lo), alt0=h)
    e, n, u = _aer_to_enu(*c["aer"])
    np.testing.assert_allclose(ned, [n, e, -u], rtol=0, atol=1e-8)
    c = d["ecef2enuv"][0]
    v = earth.dcm_ecef_to_enu(np.radians(c["lat0"]), np.radians(c["lon0"])) @ np.array(c["vxyz"], float)
    np.testing.assert_allclose(v, c["venu"], rtol=0, atol=1e-12)


# --- frames -----------------------------------------------------------------------------------


def test_c_ne_is_the_textbook_matrix_and_a_rotation() -> None:
    lat, lon = np.array([0.3, -1.2, np.pi / 2]), np.array([2.0, -0.4, 0.1])
    c = earth.dcm_ecef_to_ned(lat, lon)
    sp, cp, sl, cl = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    ref = np.array([[-sp * cl, -sp * sl, cp], [-sl, cl, 0 * cl], [-cp * cl, -cp * sl, -sp]]).transpose(2, 0, 1)
    np.testing.assert_allclose(c, ref, rtol=0, atol=1e-16)
    np.testing.assert_allclose(c @ np.swapaxes(c, -1, -2), np.broadcast_to(np.eye(3), c.shape), atol=1e-15)
    # The down axis is minus the ellipsoid normal: r_e moves along -down when h increases.
    dr = earth.lla_to_ecef(lat, lon, 1.0) - earth.lla_to_ecef(lat, lon, 0.0)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", c, dr), [[0, 0, -1]] * 3, atol=1e-8)
    # Earth rate is the polar axis seen in NED.
    np.testing.assert_allclose(c @ [0, 0, earth.WGS84_OMEGA_IE], earth.earth_rate_n(lat), atol=1e-20)
    enu = earth.dcm_ecef_to_enu(lat, lon)
    np.testing.assert_allclose(enu, c[:, [1, 0, 2]] * np.array([1, 1, -1])[:, None], atol=1e-16)


def test_eci_to_ecef_sign() -> None:
    t = np.array([0.0, 3600.0, -100.0])
    c = earth.dcm_eci_to_ecef(t, theta0=0.25)
    th = 0.25 + earth.WGS84_OMEGA_IE * t
    # The ECEF x axis in ECI is at right ascension theta: c_ie @ x = [cos, sin, 0].
    np.testing.assert_allclose(np.swapaxes(c, -1, -2)[:, :, 0], np.stack([np.cos(th), np.sin(th), 0 * th], -1), atol=1e-15)
    # A star fixed in ECI drifts westward (negative about z) in ECEF.
    v_e = earth.dcm_eci_to_ecef(1000.0) @ [1.0, 0.0, 0.0]
    assert v_e[1] < 0


def test_wander_dcm_and_transport_rates() -> None:
    c = earth.dcm_wander_to_ned(0.5)
    np.testing.assert_allclose(c @ [1, 0, 0], [np.cos(0.5), np.sin(0.5), 0], atol=1e-16)
    lat, alt, v_n = 0.7, 300.0, np.array([40.0, -25.0, 2.0])
    w_en = earth.transport_rate_n(lat, alt, v_n)
    dlat, dlon, _ = earth.latlon_rates(lat, alt, v_n)
    # Independent identity: w_en_n = [lon_rate cos(lat), -lat_rate, -lon_rate sin(lat)].
    np.testing.assert_allclose(w_en, [dlon * np.cos(lat), -dlat, -dlon * np.sin(lat)], rtol=0, atol=1e-20)
    w_w = earth.transport_rate_w(lat, alt, 0.5, c.T @ v_n)
    np.testing.assert_allclose(w_w[:2], (c.T @ w_en)[:2], rtol=0, atol=1e-20)
    assert w_w[2] == 0.0
    assert np.all(np.isfinite(earth.transport_rate_w(np.pi / 2, 0.0, 1.0, [10.0, 5.0, 0.0])))
    with pytest.raises(ValueError, match="polar axis"):
        earth.transport_rate_n(-np.pi / 2, 0.0, v_n)


# --- local tangent ----------------------------------------------------------------------------


def test_local_tangent_broadcasts_origins_and_is_exact() -> None:
    lat0 = np.array([0.1, 0.7, -1.2])
    r = earth.lla_to_ecef(lat0 + 0.01, 0.5, 1000.0)
    ned = earth.ecef_to_ned(r, lat0=lat0, lon0=0.5, alt0=0.0)
    for k in range(3):
        c = earth.dcm_ecef_to_ned(lat0[k], 0.5)
        np.testing.assert_allclose(ned[k], c @ (r[k] - earth.lla_to_ecef(lat0[k], 0.5, 0.0)), atol=1e-9)
    assert np.all(ned[:, 0] > 0) and np.all(np.abs(ned[:, 1]) < 1e-6)
    np.testing.assert_allclose(earth.ned_to_ecef(ned, lat0=lat0, lon0=0.5, alt0=0.0), r, atol=1e-8)
    up = earth.lla_to_enu(0.7, 0.5, 1250.0, lat0=0.7, lon0=0.5, alt0=250.0)
    np.testing.assert_allclose(up, [0, 0, 1000.0], atol=1e-9)


# --- properties -------------------------------------------------------------------------------

lats = st.floats(-np.pi / 2, np.pi / 2)
lons = st.floats(-np.pi, np.pi)
alts = st.floats(-5000.0, 3.6e7)


@settings(max_examples=200, deadline=None)
@given(lats, lons, alts)
def test_prop_lla_round_trip(lat: float, lon: float, alt: float) -> None:
    la, lo, al = earth.ecef_to_lla(earth.lla_to_ecef(lat, lon, alt))
    assert abs(la - lat) < 1e-11 and abs(al - alt) < 1e-6
    assert abs(wrap(lo - lon)) * np.cos(lat) < 1e-11


@settings(max_examples=200, deadline=None)
@given(st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 1e-3), st.floats(0.0, 7.63))
def test_prop_ecef_round_trip_from_centre_to_geostationary(u: tuple[float, float, float], lg: float) -> None:
    p = np.array(u) / np.linalg.norm(u) * 10**lg
    la, lo, al = earth.ecef_to_lla(p)
    assert -np.pi < lo <= np.pi
    np.testing.assert_allclose(earth.lla_to_ecef(la, lo, al), p, rtol=0, atol=1e-6)


@settings(max_examples=100, deadline=None)
@given(lats, lons, st.floats(-5000, 1e5), st.tuples(*[st.floats(-1e6, 1e6)] * 3))
def test_prop_ned_enu_round_trips(lat0: float, lon0: float, alt0: float, x: tuple[float, float, float]) -> None:
    o = dict(lat0=lat0, lon0=lon0, alt0=alt0)
    np.testing.assert_allclose(earth.ecef_to_ned(earth.ned_to_ecef(x, **o), **o), x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(earth.ecef_to_enu(earth.enu_to_ecef(x, **o), **o), x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(earth.lla_to_ned(*earth.ned_to_lla(x, **o), **o), x, rtol=0, atol=1e-6)
    np.testing.assert_allclose(earth.lla_to_enu(*earth.enu_to_lla(x, **o), **o), x, rtol=0, atol=1e-6)


# --- input checks -----------------------------------------------------------------------------


def test_bad_input_is_refused_naming_the_argument() -> None:
    with pytest.raises(ValueError, match=r"`lat` must lie in \[-pi/2, pi/2\]"):
        earth.radii(2.0)
    with pytest.raises(ValueError, match="`lat` must be finite"):
        earth.lla_to_ecef(np.nan, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"`r_e` must have shape \(\.\.\., 3\), got \(4, 2\)"):
        earth.ecef_to_lla(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="`lat0` must lie"):
        earth.ecef_to_ned([1.0, 2.0, 3.0], lat0=-1.6, lon0=0.0, alt0=0.0)
    with pytest.raises(ValueError, match="`v_n` must have shape"):
        earth.transport_rate_n(0.1, 0.0, [1.0, 2.0])
    with pytest.raises(ValueError, match="`alt` must be finite"):
        earth.latlon_rates(0.1, np.inf, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="`theta0` must be a scalar"):
        earth.dcm_eci_to_ecef(0.0, theta0=np.zeros(2))
    with pytest.raises(TypeError, match="`alpha`"):
        earth.dcm_wander_to_ned("north")
    with pytest.raises(ValueError):
        earth.lla_to_ecef(np.zeros(3), np.zeros(4), 0.0)  # shapes do not broadcast
