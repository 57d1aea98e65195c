"""EGM96 geoid heights (seed §3.5.3.2 "Geoid Models", Fig. 3.6).

The geoid height (undulation) ``N`` is the height of the EGM96 geoid above the WGS84 ellipsoid,
in metres. Ellipsoidal height ``h`` (GNSS) and orthometric height ``H`` (above the geoid, "above
mean sea level") are related by ``h = H + N``.

The package ships EGM96 on a 10-arc-minute grid (``schuler/data/egm96_10min.npz``, provenance in
``schuler/data/README.md``), loaded once on first use; the Rust core interpolates it. Measured
accuracy against exact EGM96 harmonic synthesis: ``python -m schuler.earth.geoid`` (needs the
repository's ``../shared`` reference vectors) and ``docs/geoid.md``.
"""

from __future__ import annotations

import functools
import importlib.resources
from typing import Any, Literal

import numpy as np

from schuler import _core
from schuler._validate import FloatArray, as_array, broadcast_rows, check_latitude

__all__ = ["geoid_height", "ellipsoidal_to_orthometric", "orthometric_to_ellipsoidal", "egm96_grid"]

Method = Literal["cubic", "bilinear"]
_METHODS = ("cubic", "bilinear")
_GRID_FILE = "egm96_10min.npz"


@functools.cache
def egm96_grid() -> _core.GeoidGrid:
    """Returns the shipped EGM96 10' grid as a core :class:`schuler._core.GeoidGrid` (loaded once).

    Rows run from the south pole to the north pole, columns from -180 deg east over one turn;
    node values are N in m (EGM96, rounded to 1 cm).
    """
    resource = importlib.resources.files("schuler").joinpath("data", _GRID_FILE)
    with resource.open("rb") as fh, np.load(fh) as data:
        # Mixed second differences of integer centimetres: two cumulative sums decode them.
        n_units = np.cumsum(np.cumsum(data["n_d2_cm"].astype(np.int32), axis=0), axis=1)
        values = np.ascontiguousarray(n_units * float(data["unit_m"]), dtype=np.float64)
        return _core.GeoidGrid(
            values,
            lat0=np.radians(float(data["lat0_deg"])),
            lon0=np.radians(float(data["lon0_deg"])),
            dlat=np.radians(float(data["dlat_deg"])),
            dlon=np.radians(float(data["dlon_deg"])),
        )


def _check_method(method: Any) -> str:
    if not isinstance(method, str) or method not in _METHODS:
        raise ValueError(f"`method` must be one of {_METHODS}, got {method!r}")
    return method


def _positions(lat: Any, lon: Any, *extra: tuple[str, Any]) -> tuple[tuple[int, ...], list[FloatArray]]:
    """Checks lat (rad, |lat| <= pi/2), lon (rad) and extra height arrays (m), broadcasts them and
    returns the common shape and the flattened 1-D arrays."""
    lat_a = as_array("lat", lat)
    check_latitude("lat", lat_a)
    arrays = [lat_a, as_array("lon", lon)] + [as_array(name, value) for name, value in extra]
    try:
        shape, flat = broadcast_rows(*arrays, trailing=((),) * len(arrays))
    except ValueError:
        names = ", ".join(["lat", "lon"] + [name for name, _ in extra])
        shapes = ", ".join(str(a.shape) for a in arrays)
        raise ValueError(f"`{names}` must broadcast to a common shape, got shapes {shapes}") from None
    return shape, flat


def geoid_height(lat: Any, lon: Any, *, method: Method = "cubic") -> FloatArray:
    """EGM96 geoid height ``N``: height of the geoid above the WGS84 ellipsoid.

    Parameters
    ----------
    lat : array_like
        Geodetic latitude, rad, in [-pi/2, pi/2].
    lon : array_like
        Longitude east, rad, any finite value (wraps modulo 2 pi); broadcasts against ``lat``.
    method : {"cubic", "bilinear"}
        Interpolation of the shipped 10' grid: 4x4 Lagrange cubic (default, a few cm from exact
        EGM96) or bilinear (~0.2 m worst case).

    Returns
    -------
    ndarray
        ``N`` in m, with the broadcast shape of ``lat`` and ``lon`` (0-d for scalars).
        Orthometric height: ``H = h - N``.

    Raises
    ------
    ValueError
        For NaN/inf, |lat| > pi/2, shapes that do not broadcast or an unknown ``method``.
    """
    m = _check_method(method)
    shape, (la, lo) = _positions(lat, lon)
    return egm96_grid().heights(la, lo, m).reshape(shape)


def ellipsoidal_to_orthometric(lat: Any, lon: Any, h: Any, *, method: Method = "cubic") -> FloatArray:
    """Orthometric height ``H = h - N(lat, lon)`` (m above the EGM96 geoid) from ellipsoidal
    height ``h`` (m above the WGS84 ellipsoid).

    Parameters
    ----------
    lat, lon : array_like
        Geodetic latitude in [-pi/2, pi/2] and longitude east, rad.
    h : array_like
        Height above the WGS84 ellipsoid, m. All three broadcast together.
    method : {"cubic", "bilinear"}
        Interpolation of the geoid grid (see :func:`geoid_height`).

    Returns
    -------
    ndarray
        ``H`` in m, broadcast shape of the inputs.
    """
    m = _check_method(method)
    shape, (la, lo, x) = _positions(lat, lon, ("h", h))
    return egm96_grid().ellipsoidal_to_orthometric(la, lo, x, m).reshape(shape)


def orthometric_to_ellipsoidal(lat: Any, lon: Any, height_msl: Any, *, method: Method = "cubic") -> FloatArray:
    """Ellipsoidal height ``h = H + N(lat, lon)`` (m above the WGS84 ellipsoid) from orthometric
    height ``H`` (``height_msl``, m above the EGM96 geoid); the inverse of
    :func:`ellipsoidal_to_orthometric`.

    Parameters
    ----------
    lat, lon : array_like
        Geodetic latitude in [-pi/2, pi/2] and longitude east, rad.
    height_msl : array_like
        Height above the EGM96 geoid, m. All three broadcast together.
    method : {"cubic", "bilinear"}
        Interpolation of the geoid grid (see :func:`geoid_height`).

    Returns
    -------
    ndarray
        ``h`` in m, broadcast shape of the inputs.
    """
    m = _check_method(method)
    shape, (la, lo, x) = _positions(lat, lon, ("height_msl", height_msl))
    return egm96_grid().orthometric_to_ellipsoidal(la, lo, x, m).reshape(shape)


def _reference_points() -> Any:
    """The 200 EGM96 reference points of ``../shared/vectors`` (deg, deg east 0..360, m) or None."""
    from pathlib import Path

    # The checkout (editable install: python/schuler/earth/geoid.py), else the working directory.
    candidates = [Path(__file__).resolve().parents[3], Path.cwd()]
    paths = [c.parent / "shared" / "vectors" / "geoid_heights_egm96_egm2008.csv" for c in candidates]
    path = next((p for p in paths if p.is_file()), None)
    if path is None:
        return None
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    return path, table[:, 0], table[:, 1], table[:, 3]


def _main() -> None:
    """Prints the accuracy of both interpolators against exact EGM96 values."""
    ref = _reference_points()
    if ref is None:
        print("../shared/vectors/geoid_heights_egm96_egm2008.csv not found (run from a checkout beside ../shared)")
        return
    path, lat_deg, lon_deg, n_exact = ref
    print(f"EGM96 10' grid vs exact harmonic synthesis at {n_exact.size} points ({path.name})")
    for method in _METHODS:
        err = geoid_height(np.radians(lat_deg), np.radians(lon_deg), method=method) - n_exact  # type: ignore[arg-type]
        print(f"  {method:8s} max |error| {np.abs(err).max():.4f} m   RMS {np.sqrt(np.mean(err**2)):.4f} m")


if __name__ == "__main__":
    _main()
