"""WGS84 normal gravity, gravitation and centrifugal acceleration.

*Gravity* includes the centrifugal acceleration of the earth's rotation; *gravitation* is the
attraction of the mass alone. Every function says which one it returns.

- :func:`gravity_n` -- exact normal gravity of the WGS84 level ellipsoid in NED (closed form in
  ellipsoidal-harmonic coordinates, Somigliana-Pizzetti; agrees with GeographicLib's
  ``NormalGravity`` to ~1e-14 m/s^2 from -1 km to 100 km and beyond).
- :func:`normal_gravity_surface` -- Somigliana's formula on the ellipsoid.
- :func:`gravitation_e`, :func:`gravity_e` -- point mass + J2 model in ECEF, for ECEF/ECI
  mechanizations; :func:`normal_gravitation_e` -- the exact normal gravitation in ECEF.
- :func:`centrifugal_acceleration` -- ``-omega x (omega x r)``.
- :func:`normal_gravity_constants` -- gamma_e, gamma_p, k, m, J2, J4, J6, U0 of WGS84.

Angles in radians, heights in metres above the ellipsoid, NED vectors ``[north, east, down]``
with down positive. All inputs broadcast over leading dimensions.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from schuler import _core
from schuler._validate import FloatArray, as_array, broadcast_rows, check_latitude

__all__ = [
    "centrifugal_acceleration",
    "gravitation_e",
    "gravity_e",
    "gravity_n",
    "normal_gravitation_e",
    "normal_gravity_constants",
    "normal_gravity_surface",
]


def _broadcast(names: tuple[str, ...], *arrays: FloatArray, trailing: tuple[tuple[int, ...], ...]) -> tuple[tuple[int, ...], list[FloatArray]]:
    try:
        return broadcast_rows(*arrays, trailing=trailing)
    except ValueError:
        shapes = ", ".join(f"`{n}` {a.shape}" for n, a in zip(names, arrays))
        raise ValueError(f"leading dimensions do not broadcast: {shapes}") from None


def gravity_n(lat: Any, alt: Any) -> FloatArray:
    """WGS84 normal gravity in NED, centrifugal acceleration **included**.

    Exact closed form (gravitation of the level ellipsoid plus centrifugal), valid at any height;
    not a series in height.

    Parameters
    ----------
    lat : array_like, shape (...)
        Geodetic latitude, rad, in [-pi/2, pi/2].
    alt : array_like, shape (...)
        Height above the WGS84 ellipsoid, m. Broadcasts with ``lat``.

    Returns
    -------
    g_n : ndarray, shape (..., 3)
        ``[north, east, down]``, m/s^2. Down is positive (about +9.8); east is 0. The north
        component is 0 on the ellipsoid, at the poles and on the equator; elsewhere it is about
        ``-8.1e-6 m/s^2 * sin(2 lat)`` per km of height (negative, toward the equator, in the
        northern hemisphere above the ellipsoid).
    """
    lat_a = as_array("lat", lat)
    alt_a = as_array("alt", alt)
    check_latitude("lat", lat_a)
    lead, (la, al) = _broadcast(("lat", "alt"), lat_a, alt_a, trailing=((), ()))
    return _core.normal_gravity_n(la, al).reshape(lead + (3,))


def normal_gravity_surface(lat: Any) -> FloatArray:
    """Normal gravity magnitude on the WGS84 ellipsoid (h = 0) by Somigliana's formula,
    centrifugal acceleration **included**.

    ``gamma = (a gamma_e cos^2 lat + b gamma_p sin^2 lat) / sqrt(a^2 cos^2 lat + b^2 sin^2 lat)``

    Parameters
    ----------
    lat : array_like, shape (...)
        Geodetic latitude, rad.

    Returns
    -------
    gamma : ndarray, shape (...)
        m/s^2 (9.7803253359 at the equator, 9.8321849379 at the poles).
    """
    lat_a = as_array("lat", lat)
    check_latitude("lat", lat_a)
    flat = np.ascontiguousarray(lat_a.reshape(-1))
    return _core.normal_gravity_surface(flat).reshape(lat_a.shape)


def _ecef_rows(name: str, r_e: Any) -> tuple[tuple[int, ...], FloatArray]:
    arr = as_array(name, r_e, (3,))
    lead, (rows,) = broadcast_rows(arr, trailing=((3,),))
    return lead, rows


def gravitation_e(r_e: Any) -> FloatArray:
    """Gravitational acceleration of the WGS84 point mass + J2 model in ECEF, centrifugal
    acceleration **not** included (for ECI/ECEF mechanizations).

    ``V = GM/r (1 - J2 (a/r)^2 (3 z^2/r^2 - 1)/2)``, ``J2 = -sqrt(5) C20 = 1.082629821313e-3``.

    Parameters
    ----------
    r_e : array_like, shape (..., 3)
        ECEF position, m (|r_e| >= 1 m).

    Returns
    -------
    g_e : ndarray, shape (..., 3)
        m/s^2, ECEF.
    """
    lead, rows = _ecef_rows("r_e", r_e)
    return _core.j2_gravitation_e(rows).reshape(lead + (3,))


def gravity_e(r_e: Any) -> FloatArray:
    """Gravity of the WGS84 J2 model in ECEF: :func:`gravitation_e` **plus** the centrifugal
    acceleration ``-w_ie x (w_ie x r_e) = w_ie^2 [x, y, 0]``. Differs from the exact normal
    gravity by the J4 and higher terms (at most 1.2e-4 m/s^2 near the surface).

    Parameters
    ----------
    r_e : array_like, shape (..., 3)
        ECEF position, m.

    Returns
    -------
    g_e : ndarray, shape (..., 3)
        m/s^2, ECEF.
    """
    lead, rows = _ecef_rows("r_e", r_e)
    return _core.j2_gravity_e(rows).reshape(lead + (3,))


def normal_gravitation_e(r_e: Any) -> FloatArray:
    """Exact gravitation of the WGS84 level ellipsoid (all zonal terms) in ECEF, centrifugal
    acceleration **not** included. Normal gravity in ECEF is this plus ``w_ie^2 [x, y, 0]``.

    Parameters
    ----------
    r_e : array_like, shape (..., 3)
        ECEF position, m; must not lie on the focal disk (z = 0, x^2 + y^2 <= 521854^2 m^2).

    Returns
    -------
    g_e : ndarray, shape (..., 3)
        m/s^2, ECEF.
    """
    lead, rows = _ecef_rows("r_e", r_e)
    return _core.normal_gravitation_e(rows).reshape(lead + (3,))


def centrifugal_acceleration(omega: Any, r: Any) -> FloatArray:
    """Centrifugal acceleration ``-omega x (omega x r)`` of a point in a rotating frame.

    Magnitude ``|omega|^2 rho`` with rho the distance from the rotation axis (seed Eq. 3.8,
    ``a = omega^2 r``): 3 rad/s at 1 m gives 9 m/s^2 (about 1 g).

    Parameters
    ----------
    omega : array_like, shape (..., 3)
        Rotation rate vector, rad/s.
    r : array_like, shape (..., 3)
        Position relative to a point on the rotation axis, m, in the same frame as ``omega``.
        Broadcasts with ``omega``.

    Returns
    -------
    a : ndarray, shape (..., 3)
        m/s^2, pointing away from the axis.
    """
    w = as_array("omega", omega, (3,))
    p = as_array("r", r, (3,))
    lead, (wr, pr) = _broadcast(("omega", "r"), w, p, trailing=((3,), (3,)))
    return _core.centrifugal_acceleration(wr, pr).reshape(lead + (3,))


def normal_gravity_constants() -> dict[str, float]:
    """Derived constants of the WGS84 normal gravity field (NIMA TR8350.2 Table 3.4 notation).

    Returns
    -------
    dict
        ``gamma_e``, ``gamma_p`` (m/s^2, normal gravity at equator and poles), ``k`` (Somigliana's
        constant), ``m`` (w^2 a^2 b / GM), ``j2``, ``j4``, ``j6`` (zonal coefficients of the
        normal gravitational potential, unnormalized), ``u0`` (normal potential on the
        ellipsoid, m^2/s^2).
    """
    return dict(_core.normal_gravity_constants())
