"""WGS84 normal gravity, J2 gravitation and centrifugal acceleration through the Python API,
against GeographicLib 2.1.2 (committed CSV from scripts/oracles/gravity_normal.sh), 40-digit
mpmath constants (scripts/oracles/gravity_constants.py), NIMA TR8350.2 printed values,
numerical gradients of potentials written here, and the seed's centrifugal example."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from schuler.earth import (
    centrifugal_acceleration,
    gravitation_e,
    gravity_e,
    gravity_n,
    normal_gravitation_e,
    normal_gravity_constants,
    normal_gravity_surface,
)

DATA = Path(__file__).parent / "data"
GM = 3.986004418e14  # m^3/s^2, NIMA TR8350.2 Table 3.1
A = 6378137.0  # m
OMEGA = 7.292115e-5  # rad/s
E2 = (1 / 298.257223563) * (2 - 1 / 298.257223563)


def read_csv(name: str) -> dict[str, np.ndarray]:
    """Columns of a committed CSV with leading ``#`` provenance lines and a header row."""
    lines = [ln for ln in (DATA / name).read_text().splitlines() if not ln.startswith("#")]
    header = lines[0].split(",")
    cols = list(zip(*(ln.split(",") for ln in lines[1:])))
    return {h: np.array(c) for h, c in zip(header, cols)}


def geographiclib() -> dict[str, np.ndarray]:
    return {k: v.astype(np.float64) for k, v in read_csv("gravity_normal_geographiclib.csv").items()}


def ecef_lon0(lat: np.ndarray, h: np.ndarray) -> np.ndarray:
    """ECEF of (lat, lon=0, h), written here so the test does not depend on the geodesy module."""
    lat, h = np.broadcast_arrays(lat, h)
    n = A / np.sqrt(1 - E2 * np.sin(lat) ** 2)
    return np.stack([(n + h) * np.cos(lat), np.zeros_like(lat), (n * (1 - E2) + h) * np.sin(lat)], axis=-1)


def test_gravity_n_matches_geographiclib_per_component() -> None:
    d = geographiclib()
    g = gravity_n(d["lat_rad"], d["h"])
    assert g.shape == (len(d["h"]), 3)
    near = d["h"] >= -1e5  # the -1 km..100 km grid and random points; the rest are deep points
    assert near.sum() == 290
    assert np.max(np.abs(g[near, 0] - d["gn"][near])) <= 1e-9
    assert np.max(np.abs(g[near, 2] - d["gd"][near])) <= 1e-9
    deep = ~near
    assert np.max(np.abs(g[deep, 2] / d["gd"][deep] - 1)) <= 1e-12
    assert np.all(g[:, 1] == 0.0)


def test_normal_gravitation_and_somigliana_match_geographiclib() -> None:
    d = geographiclib()
    r = np.stack([d["x"], d["y"], d["z"]], axis=-1)
    gam = normal_gravitation_e(r)
    ref = np.stack([d["gx"], d["gy"], d["gz"]], axis=-1)
    near = d["h"] >= -1e5
    assert np.max(np.abs(gam - ref)[near]) <= 1e-9
    assert np.max(np.abs(gam - ref)[~near] / np.abs(ref[~near]).max(axis=1, keepdims=True)) <= 1e-12
    assert np.max(np.abs(normal_gravity_surface(d["lat_rad"]) - d["gs"])) <= 1e-12


def test_constants_against_tr8350_and_mpmath() -> None:
    c = normal_gravity_constants()
    t = read_csv("gravity_constants_mpmath.csv")
    mp = dict(zip(t["name"], t["value"].astype(np.float64)))
    for name, rtol in [("gamma_e", 1e-15), ("gamma_p", 1e-15), ("k", 1e-12), ("m", 1e-15), ("j2", 1e-14), ("j4", 1e-12), ("u0", 1e-15)]:
        assert abs(c[name] / float(mp[name]) - 1) < rtol, name
    # NIMA TR8350.2 Table 3.4, to the printed digits (gamma_p and k: see the Rust test; the
    # printed last digits are not the rounded exact values).
    assert abs(c["gamma_e"] - 9.7803253359) <= 0.5e-10
    assert abs(c["gamma_p"] - 9.8321849378) <= 1e-10
    assert abs(c["m"] - 0.00344978650684) <= 0.5e-14
    assert abs(c["u0"] - 62636851.7146) <= 0.5e-4
    assert abs(-c["j2"] / np.sqrt(5) - (-0.484166774985e-3)) <= 0.5e-15
    assert abs(c["k"] - 0.00193185265241) <= 6e-14


def test_surface_values_and_vertical_at_poles_and_equator() -> None:
    c = normal_gravity_constants()
    lat = np.array([-np.pi / 2, 0.0, np.pi / 2])
    np.testing.assert_allclose(normal_gravity_surface(lat), [c["gamma_p"], c["gamma_e"], c["gamma_p"]], rtol=0, atol=1e-14)
    for h in (-1000.0, 0.0, 1e5):
        g = gravity_n(lat, h)
        assert np.max(np.abs(g[:, 0])) < 1e-14
    lats = np.linspace(-np.pi / 2, np.pi / 2, 37)
    g0 = gravity_n(lats, 0.0)
    np.testing.assert_allclose(g0[:, 2], normal_gravity_surface(lats), rtol=0, atol=1e-13)
    # Above the ellipsoid in the north, gravity leans toward the equator (documented sign).
    assert gravity_n(0.7, 1e4)[0] < 0 < gravity_n(-0.7, 1e4)[0]


def _gradient(v, p: np.ndarray, h: float) -> np.ndarray:
    out = np.empty(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        out[i] = (8 * (v(p + e) - v(p - e)) - (v(p + 2 * e) - v(p - 2 * e))) / (12 * h)
    return out


def test_gravitation_e_is_gradient_of_j2_potential() -> None:
    j2 = 1.082629821313e-3

    def v(p: np.ndarray) -> float:
        r = float(np.linalg.norm(p))
        s = p[2] / r
        return GM / r * (1 - j2 * (A / r) ** 2 * (3 * s * s - 1) / 2)

    pts = np.array([[A, 0, 0], [3e6, -4e6, 4.2e6], [0, 0, 6.4e6], [1e7, 2e7, -3e7]])
    g = gravitation_e(pts)
    for p, gi in zip(pts, g):
        # 5-point stencil, 100 m step: rounding of V (ulp 7.5e-9 m^2/s^2) gives <= 2e-10 m/s^2.
        np.testing.assert_allclose(gi, _gradient(v, p, 100.0), rtol=0, atol=1e-9)
    ge = gravity_e(pts)
    np.testing.assert_allclose(ge - g, OMEGA**2 * pts * [1, 1, 0], rtol=0, atol=1e-15)


def test_j2_gravity_vs_exact_normal_gravity_is_j4_sized() -> None:
    lat = np.radians(np.arange(-90, 91, 5.0))
    r = ecef_lon0(lat[:, None], np.array([0.0, 1e5])[None, :])
    exact = normal_gravitation_e(r) + OMEGA**2 * r * [1, 1, 0]
    diff = np.abs(exact - gravity_e(r)).max()
    assert 5e-5 < diff < 1.3e-4  # J4 term: 5 GM/b^2 |J4| = 1.17e-4 m/s^2


def test_seed_centrifugal_example() -> None:
    # Seed §3.4.2.3 Eq. 3.8: omega = 3 rad/s -> about 1 g at 1 m (9 m/s^2 = 0.918 g, within
    # 10 % of g0 = 9.80665) and 0.001 g at 1 mm (0.009 m/s^2).
    a = centrifugal_acceleration([0, 0, 3.0], [[1.0, 0, 0], [0, 1e-3, 0]])
    np.testing.assert_allclose(a, [[9.0, 0, 0], [0, 9e-3, 0]], rtol=0, atol=1e-15)
    assert abs(a[0, 0] / 9.80665 - 1) < 0.1 and abs(a[1, 1] / 9.80665 / 1e-3 - 1) < 0.1


def test_broadcasting_shapes() -> None:
    g = gravity_n(np.zeros((4, 1)), np.zeros((1, 5)))
    assert g.shape == (4, 5, 3)
    assert gravity_n(0.1, 0.0).shape == (3,)
    assert normal_gravity_surface(np.zeros((2, 3))).shape == (2, 3)
    assert gravitation_e(np.full((2, 4, 3), 7e6)).shape == (2, 4, 3)
    assert centrifugal_acceleration(np.ones((5, 3)), [1.0, 2.0, 3.0]).shape == (5, 3)
    np.testing.assert_array_equal(gravity_n([0.3, 0.3], [10.0, 10.0])[1], gravity_n(0.3, 10.0))


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: gravity_n(2.0, 0.0), r"`lat` must lie in \[-pi/2, pi/2\]"),
        (lambda: gravity_n(np.nan, 0.0), r"`lat` must be finite"),
        (lambda: gravity_n(0.0, [0.0, np.inf]), r"`alt` must be finite"),
        (lambda: gravity_n(np.zeros(3), np.zeros(4)), r"`lat` \(3,\), `alt` \(4,\)"),
        (lambda: normal_gravity_surface(-1.6), r"`lat` must lie"),
        (lambda: gravitation_e(np.zeros((4, 2))), r"`r_e` must have shape \(\.\.\., 3\), got \(4, 2\)"),
        (lambda: gravitation_e([0.0, 0.0, 0.0]), r"`r_e` out of range"),
        (lambda: gravity_e([np.nan, 0.0, 7e6]), r"`r_e` must be finite"),
        (lambda: normal_gravitation_e([1e5, 0.0, 0.0]), r"`r_e` out of range: .*focal disk"),
        (lambda: centrifugal_acceleration([0, 0, 1.0], [1.0, 2.0]), r"`r` must have shape \(\.\.\., 3\)"),
    ],
)
def test_bad_input_names_the_argument(call, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call()


def test_non_numeric_input_is_a_type_error() -> None:
    with pytest.raises(TypeError, match="`lat`"):
        gravity_n("north", 0.0)
