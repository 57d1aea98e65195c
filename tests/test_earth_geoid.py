"""EGM96 geoid heights: the shipped 10' grid interpolated by the core, against exact EGM96 values.

Oracle: 200 points of EGM96 geoid heights by exact spherical-harmonic synthesis, from
GeographicLib's GeoidHeights.dat test file (``../shared/vectors/geoid_heights_egm96_egm2008.csv``,
columns lat_deg, lon_deg east 0..360, N_egm84_m, N_egm96_m, N_egm2008_m).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from schuler import _core
from schuler.earth import ellipsoidal_to_orthometric, geoid_height, orthometric_to_ellipsoidal
from schuler.earth.geoid import egm96_grid

REFERENCE = Path(__file__).resolve().parents[1].parent / "shared" / "vectors" / "geoid_heights_egm96_egm2008.csv"


@pytest.fixture(scope="module")
def reference() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not REFERENCE.is_file():
        pytest.skip(f"EGM96 reference vectors not found at {REFERENCE} (a fresh clone has no ../shared)")
    table = np.loadtxt(REFERENCE, delimiter=",", skiprows=1)
    assert table.shape == (200, 5)
    return np.radians(table[:, 0]), np.radians(table[:, 1]), table[:, 3]


def _errors(reference: tuple[np.ndarray, np.ndarray, np.ndarray], method: str) -> tuple[float, float]:
    lat, lon, n_exact = reference
    err = geoid_height(lat, lon, method=method) - n_exact  # type: ignore[arg-type]
    return float(np.abs(err).max()), float(np.sqrt(np.mean(err**2)))


def test_cubic_within_5cm_max_and_1cm_rms_of_exact_egm96_at_200_points(reference) -> None:
    # Issue target: max 0.10 m, RMS 0.03 m; asserted with margin (the grid is itself rounded to 1 cm).
    max_err, rms = _errors(reference, "cubic")
    print(f"\nEGM96 10' grid, cubic:    max |error| {max_err:.4f} m, RMS {rms:.4f} m (200 points)")
    assert max_err <= 0.05
    assert rms <= 0.01


def test_bilinear_within_half_metre_and_worse_than_cubic_at_200_points(reference) -> None:
    # Bilinear error is O(h^2 N''): ~0.2 m at 10' in the steepest places; reported for comparison.
    max_err, rms = _errors(reference, "bilinear")
    cubic_max, cubic_rms = _errors(reference, "cubic")
    print(f"\nEGM96 10' grid, bilinear: max |error| {max_err:.4f} m, RMS {rms:.4f} m (200 points)")
    assert max_err <= 0.5
    assert rms <= 0.1
    assert cubic_max < max_err and cubic_rms < rms


def test_reference_longitudes_east_0_360_equal_minus_180_180(reference) -> None:
    lat, lon, _ = reference
    np.testing.assert_allclose(geoid_height(lat, lon), geoid_height(lat, lon - 2 * np.pi), rtol=0, atol=1e-9)


def test_grid_file_is_shipped_and_loaded_once_with_10_minute_layout() -> None:
    grid = egm96_grid()
    assert grid is egm96_grid()
    assert (grid.rows, grid.cols) == (1081, 2160)
    assert grid.lat0 == pytest.approx(-np.pi / 2, abs=1e-15)
    assert grid.lon0 == pytest.approx(-np.pi, abs=1e-15)
    assert grid.dlat == pytest.approx(np.radians(1 / 6), rel=1e-14)
    assert grid.dlon == pytest.approx(np.radians(1 / 6), rel=1e-14)


def test_poles_match_published_egm96_and_do_not_depend_on_longitude() -> None:
    # EGM96 (NGA ww15mgh.grd): N = +13.606 m at 90 N, -29.534 m at 90 S; grid rounded to 1 cm.
    lon = np.linspace(-7.0, 7.0, 29)
    for method in ("cubic", "bilinear"):
        north = geoid_height(np.pi / 2, lon, method=method)
        south = geoid_height(-np.pi / 2, lon, method=method)
        np.testing.assert_allclose(north, 13.606, rtol=0, atol=0.01)
        np.testing.assert_allclose(south, -29.534, rtol=0, atol=0.01)
        # One micro-radian off the pole the value stays within the pole's neighbourhood.
        near = geoid_height(np.pi / 2 - 1e-6, lon, method=method)
        np.testing.assert_allclose(near, 13.606, rtol=0, atol=0.01)


def test_longitude_wraps_and_is_continuous_across_plus_minus_180_and_0_360() -> None:
    lat = np.radians([-60.0, -5.0, 0.0, 33.0, 71.0])
    for method in ("cubic", "bilinear"):
        for seam in (np.pi, 0.0):
            # 1e-9 rad (6 mm) either side of the seam: N moves by far less than 1 mm.
            east = geoid_height(lat, seam + 1e-9, method=method)
            west = geoid_height(lat, seam - 1e-9, method=method)
            np.testing.assert_allclose(east, west, rtol=0, atol=1e-6)
        lon = np.radians(123.4)
        for turns in (-3, -1, 1, 2):
            np.testing.assert_allclose(
                geoid_height(lat, lon + turns * 2 * np.pi, method=method), geoid_height(lat, lon, method=method), rtol=0, atol=1e-9
            )
        np.testing.assert_allclose(geoid_height(lat, np.pi, method=method), geoid_height(lat, -np.pi, method=method), rtol=0, atol=1e-9)


def test_broadcasting_shapes_and_scalar() -> None:
    lat = np.radians([[10.0], [20.0], [-30.0]])
    lon = np.radians([0.0, 90.0, 180.0, 270.0])
    n = geoid_height(lat, lon)
    assert n.shape == (3, 4)
    for i in range(3):
        for j in range(4):
            assert n[i, j] == geoid_height(lat[i, 0], lon[j])
    scalar = geoid_height(0.1, 0.2)
    assert scalar.shape == ()
    assert geoid_height(np.zeros((0,)), 0.0).shape == (0,)


def test_orthometric_is_ellipsoidal_minus_geoid_height_and_round_trips(reference) -> None:
    lat, lon, n_exact = reference
    h = np.linspace(-1000.0, 100e3, lat.size)
    height_msl = ellipsoidal_to_orthometric(lat, lon, h)
    np.testing.assert_allclose(height_msl, h - n_exact, rtol=0, atol=0.05)  # H = h - N
    np.testing.assert_allclose(height_msl + geoid_height(lat, lon), h, rtol=0, atol=1e-9)
    np.testing.assert_allclose(orthometric_to_ellipsoidal(lat, lon, height_msl), h, rtol=0, atol=1e-9)
    # Broadcasting a scalar height over positions.
    assert ellipsoidal_to_orthometric(lat[:5], lon[:5], 0.0).shape == (5,)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"lat": 1.6, "lon": 0.0}, r"`lat` must lie in \[-pi/2, pi/2\] rad"),
        ({"lat": -2.0, "lon": 0.0}, r"`lat` must lie"),
        ({"lat": np.nan, "lon": 0.0}, r"`lat` must be finite"),
        ({"lat": 0.0, "lon": np.inf}, r"`lon` must be finite"),
        ({"lat": np.zeros(3), "lon": np.zeros(4)}, r"must broadcast to a common shape, got shapes \(3,\), \(4,\)"),
        ({"lat": 0.0, "lon": 0.0, "method": "spline"}, r"`method` must be one of \('cubic', 'bilinear'\), got 'spline'"),
    ],
)
def test_bad_input_is_refused_naming_the_argument(kwargs, pattern) -> None:
    with pytest.raises(ValueError, match=pattern):
        geoid_height(**kwargs)


def test_non_numeric_input_is_a_type_error() -> None:
    with pytest.raises(TypeError, match="`lon`"):
        geoid_height(0.0, "east")
    with pytest.raises(ValueError, match="`h` must be finite"):
        ellipsoidal_to_orthometric(0.0, 0.0, np.nan)
    with pytest.raises(ValueError, match="`height_msl` must be finite"):
        orthometric_to_ellipsoidal(0.0, 0.0, np.nan)


def test_core_grid_refuses_inconsistent_layouts_and_mismatched_lengths() -> None:
    values = np.zeros((19, 36))
    ok = {"lat0": -np.pi / 2, "lon0": 0.0, "dlat": np.pi / 18, "dlon": 2 * np.pi / 36}
    grid = _core.GeoidGrid(values, **ok)
    with pytest.raises(ValueError, match="`layout`.*dlat"):
        _core.GeoidGrid(values, **{**ok, "dlat": np.pi / 19})
    with pytest.raises(ValueError, match="`layout`.*cols"):
        _core.GeoidGrid(np.zeros((19, 35)), **{**ok, "dlon": 2 * np.pi / 35})
    with pytest.raises(ValueError, match="`values` must be finite"):
        _core.GeoidGrid(np.full((19, 36), np.nan), **ok)
    # Regression: a Fortran-ordered grid must be read row by row, not column by column.
    rng = np.random.default_rng(1)
    c_order = rng.normal(size=(19, 36)).round(3)
    f_order = np.asfortranarray(c_order)
    probe_lat, probe_lon = rng.uniform(-1.5, 1.5, 50), rng.uniform(-4.0, 4.0, 50)
    np.testing.assert_array_equal(
        _core.GeoidGrid(f_order, **ok).heights(probe_lat, probe_lon), _core.GeoidGrid(c_order, **ok).heights(probe_lat, probe_lon)
    )
    with pytest.raises(ValueError, match="`lon` must have length 3"):
        grid.heights(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="`method`"):
        grid.heights(np.zeros(3), np.zeros(3), "nearest")
    # A constant grid interpolates to the constant everywhere (both schemes, poles included).
    const = _core.GeoidGrid(np.full((19, 36), 7.25), **ok)
    lat = np.array([-np.pi / 2, -1.0, 0.0, 1.5, np.pi / 2])
    for method in ("cubic", "bilinear"):
        np.testing.assert_allclose(const.heights(lat, np.array([-9.0, 0.0, 3.0, 6.2, 100.0]), method), 7.25, rtol=0, atol=1e-12)
