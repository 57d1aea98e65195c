"""WGS84 ellipsoid geometry and frames: radii of curvature, geodetic <-> ECEF, local tangent
(NED / ENU) coordinates, ECI / ECEF / NED / wander-azimuth rotations and the earth and transport
rates (seed §3.5, §3.6.3.1). The numerics are in the Rust core; this module checks inputs,
broadcasts leading dimensions and reshapes.

Conventions (see ``docs/earth.md``): angles in rad, heights in m above the ellipsoid (up
positive), NED down positive. A matrix ``c_ne`` maps ECEF-resolved vectors into NED:
``v_n = c_ne @ v_e``. Longitudes come back in (-pi, pi].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from schuler import _core
from schuler._validate import FloatArray, as_array, broadcast_rows, check_latitude

__all__ = [
    "WGS84_A",
    "WGS84_F",
    "WGS84_GM",
    "WGS84_OMEGA_IE",
    "radii",
    "latlon_rates",
    "lla_to_ecef",
    "ecef_to_lla",
    "geocentric_latitude",
    "dcm_ecef_to_ned",
    "dcm_ecef_to_enu",
    "ecef_to_ned",
    "ned_to_ecef",
    "ecef_to_enu",
    "enu_to_ecef",
    "lla_to_ned",
    "ned_to_lla",
    "lla_to_enu",
    "enu_to_lla",
    "dcm_eci_to_ecef",
    "dcm_wander_to_ned",
    "earth_rate_n",
    "transport_rate_n",
    "transport_rate_w",
]

#: Semi-major axis of WGS84, m (NIMA TR8350.2).
WGS84_A: float = _core.WGS84_A
#: Flattening of WGS84, 1/298.257223563 (NIMA TR8350.2).
WGS84_F: float = _core.WGS84_F
#: Earth's gravitational constant GM with atmosphere, m^3/s^2 (NIMA TR8350.2).
WGS84_GM: float = _core.WGS84_GM
#: Earth rotation rate omega_ie, rad/s (NIMA TR8350.2).
WGS84_OMEGA_IE: float = _core.WGS84_OMEGA_IE


def _lat(name: str, value: Any) -> FloatArray:
    arr = as_array(name, value)
    check_latitude(name, arr)
    return arr


def _split(rows: FloatArray, lead: tuple[int, ...]) -> tuple[FloatArray, ...]:
    return tuple(np.ascontiguousarray(rows[:, k]).reshape(lead) for k in range(rows.shape[1]))


def radii(lat: Any) -> tuple[FloatArray, FloatArray]:
    """Meridional and transverse radii of curvature of WGS84 (seed Eqs. 3.11, 3.14).

    Parameters
    ----------
    lat : array_like, shape (...)
        Geodetic latitude, rad, in [-pi/2, pi/2].

    Returns
    -------
    r_meridian, r_transverse : ndarray, shape (...)
        r_M = a(1 - e^2)/(1 - e^2 sin^2 lat)^(3/2) and r_T = a/sqrt(1 - e^2 sin^2 lat), m.
    """
    phi = _lat("lat", lat)
    lead, (flat,) = broadcast_rows(phi, trailing=((),))
    out = _core.radii(flat)
    r_m, r_t = _split(out, lead)
    return r_m, r_t


def latlon_rates(lat: Any, alt: Any, v_n: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Rates of latitude, longitude and height for a NED velocity (seed Eqs. 3.12, 3.15).

    Parameters
    ----------
    lat : array_like, shape (...)
        Geodetic latitude, rad. Points on the polar axis are refused (longitude rate undefined).
    alt : array_like, shape (...)
        Height above the ellipsoid, m.
    v_n : array_like, shape (..., 3)
        Velocity relative to the earth resolved in NED [v_N, v_E, v_D], m/s.

    Returns
    -------
    lat_rate, lon_rate, alt_rate : ndarray, shape (...)
        v_N/(r_M + h) rad/s, v_E/((r_T + h) cos lat) rad/s, -v_D m/s.
    """
    phi, h, v = _lat("lat", lat), as_array("alt", alt), as_array("v_n", v_n, (3,))
    lead, (phi, h, v) = broadcast_rows(phi, h, v, trailing=((), (), (3,)))
    return _split(_core.latlon_rates(phi, h, v), lead)  # type: ignore[return-value]


def lla_to_ecef(lat: Any, lon: Any, alt: Any) -> FloatArray:
    """ECEF position of geodetic coordinates on WGS84.

    Parameters
    ----------
    lat, lon : array_like, shape (...)
        Geodetic latitude (in [-pi/2, pi/2]) and longitude, rad.
    alt : array_like, shape (...)
        Height above the ellipsoid, m.

    Returns
    -------
    r_e : ndarray, shape (..., 3)
        ECEF position [x, y, z], m.
    """
    phi, lam, h = _lat("lat", lat), as_array("lon", lon), as_array("alt", alt)
    lead, (phi, lam, h) = broadcast_rows(phi, lam, h, trailing=((), (), ()))
    out = _core.lla_to_ecef(np.stack([phi, lam, h], axis=-1))
    return out.reshape(lead + (3,))


def ecef_to_lla(r_e: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Geodetic coordinates of an ECEF position, exact everywhere (Vermeille 2011 closed form).

    Inside the evolute (within ~43 km of the centre) the nearest surface point is returned; the
    centre maps to the north pole at height -b.

    Parameters
    ----------
    r_e : array_like, shape (..., 3)
        ECEF position, m.

    Returns
    -------
    lat, lon, alt : ndarray, shape (...)
        Geodetic latitude, rad; longitude in (-pi, pi], rad (0 on the polar axis); height, m.
    """
    r = as_array("r_e", r_e, (3,))
    lead, (r,) = broadcast_rows(r, trailing=((3,),))
    return _split(_core.ecef_to_lla(r), lead)  # type: ignore[return-value]


def geocentric_latitude(lat: Any, alt: Any = 0.0) -> FloatArray:
    """Geocentric latitude (angle of the position vector to the equator) of a geodetic point.

    Parameters
    ----------
    lat : array_like, shape (...)
        Geodetic latitude, rad.
    alt : array_like, shape (...), default 0
        Height above the ellipsoid, m. At 0: tan(psi) = (1 - e^2) tan(lat).

    Returns
    -------
    psi : ndarray, shape (...)
        Geocentric latitude, rad.
    """
    phi, h = _lat("lat", lat), as_array("alt", alt)
    lead, (phi, h) = broadcast_rows(phi, h, trailing=((), ()))
    return _core.geocentric_latitude(phi, h).reshape(lead)


def _dcm_lat_lon(fn: Any, lat: Any, lon: Any) -> FloatArray:
    phi, lam = _lat("lat", lat), as_array("lon", lon)
    lead, (phi, lam) = broadcast_rows(phi, lam, trailing=((), ()))
    return fn(np.stack([phi, lam], axis=-1)).reshape(lead + (3, 3))


def dcm_ecef_to_ned(lat: Any, lon: Any) -> FloatArray:
    """Rotation c_ne from ECEF to NED at a geodetic position: ``v_n = c_ne @ v_e``.

    Rows are north, east, down resolved in ECEF:
    [-sin(lat)cos(lon), -sin(lat)sin(lon), cos(lat)], [-sin(lon), cos(lon), 0],
    [-cos(lat)cos(lon), -cos(lat)sin(lon), -sin(lat)].

    Parameters
    ----------
    lat, lon : array_like, shape (...)
        Geodetic latitude and longitude, rad.

    Returns
    -------
    c_ne : ndarray, shape (..., 3, 3)
    """
    return _dcm_lat_lon(_core.dcm_ecef_to_ned, lat, lon)


def dcm_ecef_to_enu(lat: Any, lon: Any) -> FloatArray:
    """Rotation from ECEF to ENU at a geodetic position: ``v_enu = c @ v_e``.

    Parameters
    ----------
    lat, lon : array_like, shape (...)
        Geodetic latitude and longitude, rad.

    Returns
    -------
    c : ndarray, shape (..., 3, 3)
        Rows east, north, up resolved in ECEF.
    """
    return _dcm_lat_lon(_core.dcm_ecef_to_enu, lat, lon)


def _local(op: str, x_name: str, x: Any, lat0: Any, lon0: Any, alt0: Any) -> tuple[tuple[int, ...], FloatArray]:
    xa = as_array(x_name, x, (3,))
    o = [_lat("lat0", lat0), as_array("lon0", lon0), as_array("alt0", alt0)]
    if all(a.ndim == 0 for a in o):
        lead, (xf,) = broadcast_rows(xa, trailing=((3,),))
        origin = np.array([[float(a) for a in o]])
    else:
        lead, (xf, *parts) = broadcast_rows(xa, *o, trailing=((3,), (), (), ()))
        origin = np.stack(parts, axis=-1)
    return lead, _core.local_tangent(op, origin, xf)


def _lla_rows(lat: Any, lon: Any, alt: Any) -> FloatArray:
    phi, lam, h = _lat("lat", lat), as_array("lon", lon), as_array("alt", alt)
    lead, (phi, lam, h) = broadcast_rows(phi, lam, h, trailing=((), (), ()))
    return np.stack([phi, lam, h], axis=-1).reshape(lead + (3,))


def ecef_to_ned(r_e: Any, *, lat0: Any, lon0: Any, alt0: Any) -> FloatArray:
    """NED coordinates about a geodetic origin: ``r_ned = c_ne(lat0, lon0) @ (r_e - r0_e)``.

    Exact (no flat-earth approximation). The origin arguments broadcast with ``r_e``.

    Parameters
    ----------
    r_e : array_like, shape (..., 3)
        ECEF position, m.
    lat0, lon0, alt0 : array_like, shape (...)
        Origin: geodetic latitude, longitude (rad) and height (m).

    Returns
    -------
    r_ned : ndarray, shape (..., 3)
        North, east, down, m.
    """
    lead, out = _local("ecef_to_ned", "r_e", r_e, lat0, lon0, alt0)
    return out.reshape(lead + (3,))


def ned_to_ecef(r_ned: Any, *, lat0: Any, lon0: Any, alt0: Any) -> FloatArray:
    """ECEF position of NED coordinates about a geodetic origin: ``r_e = r0_e + c_ne.T @ r_ned``.

    Parameters
    ----------
    r_ned : array_like, shape (..., 3)
        North, east, down, m.
    lat0, lon0, alt0 : array_like, shape (...)
        Origin: geodetic latitude, longitude (rad) and height (m).

    Returns
    -------
    r_e : ndarray, shape (..., 3)
        ECEF position, m.
    """
    lead, out = _local("ned_to_ecef", "r_ned", r_ned, lat0, lon0, alt0)
    return out.reshape(lead + (3,))


def ecef_to_enu(r_e: Any, *, lat0: Any, lon0: Any, alt0: Any) -> FloatArray:
    """ENU coordinates about a geodetic origin (exact); see :func:`ecef_to_ned`.

    Returns
    -------
    r_enu : ndarray, shape (..., 3)
        East, north, up, m.
    """
    lead, out = _local("ecef_to_enu", "r_e", r_e, lat0, lon0, alt0)
    return out.reshape(lead + (3,))


def enu_to_ecef(r_enu: Any, *, lat0: Any, lon0: Any, alt0: Any) -> FloatArray:
    """ECEF position of ENU coordinates (m) about a geodetic origin; see :func:`ned_to_ecef`.

    Returns
    -------
    r_e : ndarray, shape (..., 3)
        ECEF position, m.
    """
    lead, out = _local("enu_to_ecef", "r_enu", r_enu, lat0, lon0, alt0)
    return out.reshape(lead + (3,))


def lla_to_ned(lat: Any, lon: Any, alt: Any, *, lat0: Any, lon0: Any, alt0: Any) -> FloatArray:
    """NED coordinates (m) of geodetic points about a geodetic origin (exact, via ECEF).

    Parameters
    ----------
    lat, lon, alt : array_like, shape (...)
        Point: rad, rad, m.
    lat0, lon0, alt0 : array_like, shape (...)
        Origin: rad, rad, m.

    Returns
    -------
    r_ned : ndarray, shape (..., 3)
    """
    lead, out = _local("lla_to_ned", "lla", _lla_rows(lat, lon, alt), lat0, lon0, alt0)
    return out.reshape(lead + (3,))


def ned_to_lla(r_ned: Any, *, lat0: Any, lon0: Any, alt0: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Geodetic coordinates of NED coordinates (m) about a geodetic origin (exact).

    Returns
    -------
    lat, lon, alt : ndarray, shape (...)
        rad, rad in (-pi, pi], m.
    """
    lead, out = _local("ned_to_lla", "r_ned", r_ned, lat0, lon0, alt0)
    return _split(out, lead)  # type: ignore[return-value]


def lla_to_enu(lat: Any, lon: Any, alt: Any, *, lat0: Any, lon0: Any, alt0: Any) -> FloatArray:
    """ENU coordinates (m) of geodetic points about a geodetic origin (exact, via ECEF).

    Returns
    -------
    r_enu : ndarray, shape (..., 3)
    """
    lead, out = _local("lla_to_enu", "lla", _lla_rows(lat, lon, alt), lat0, lon0, alt0)
    return out.reshape(lead + (3,))


def enu_to_lla(r_enu: Any, *, lat0: Any, lon0: Any, alt0: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Geodetic coordinates of ENU coordinates (m) about a geodetic origin (exact).

    Returns
    -------
    lat, lon, alt : ndarray, shape (...)
    """
    lead, out = _local("enu_to_lla", "r_enu", r_enu, lat0, lon0, alt0)
    return _split(out, lead)  # type: ignore[return-value]


def dcm_eci_to_ecef(t: Any, *, theta0: float = 0.0) -> FloatArray:
    """Rotation c_ei from ECI to ECEF: ``v_e = c_ei @ v_i``, by theta = theta0 + omega_ie t.

    c_ei = [[cos, sin, 0], [-sin, cos, 0], [0, 0, 1]] of theta: the ECEF x axis lies at right
    ascension theta (east of the ECI x axis) at time t.

    Parameters
    ----------
    t : array_like, shape (...)
        Time since the epoch where theta = theta0, s.
    theta0 : float
        Earth rotation angle at t = 0, rad.

    Returns
    -------
    c_ei : ndarray, shape (..., 3, 3)
    """
    ta = as_array("t", t)
    th = as_array("theta0", theta0)
    if th.ndim != 0:
        raise ValueError(f"`theta0` must be a scalar (rad), got shape {th.shape}")
    lead, (tf,) = broadcast_rows(ta, trailing=((),))
    return _core.dcm_eci_to_ecef(tf, float(th)).reshape(lead + (3, 3))


def dcm_wander_to_ned(alpha: Any) -> FloatArray:
    """Rotation c_nw from the wander-azimuth frame to NED: ``v_n = c_nw @ v_w``.

    The wander angle alpha is measured from north to the wander x axis, positive toward east
    (right-handed about down): x_w = cos(alpha) N + sin(alpha) E, z_w = down.
    c_nw = [[cos, -sin, 0], [sin, cos, 0], [0, 0, 1]].

    Parameters
    ----------
    alpha : array_like, shape (...)
        Wander angle, rad.

    Returns
    -------
    c_nw : ndarray, shape (..., 3, 3)
    """
    a = as_array("alpha", alpha)
    lead, (af,) = broadcast_rows(a, trailing=((),))
    return _core.dcm_wander_to_ned(af).reshape(lead + (3, 3))


def earth_rate_n(lat: Any) -> FloatArray:
    """Earth rotation rate resolved in NED: w_ie_n = omega_ie [cos(lat), 0, -sin(lat)], rad/s.

    Parameters
    ----------
    lat : array_like, shape (...)
        Geodetic latitude, rad.

    Returns
    -------
    w_ie_n : ndarray, shape (..., 3)
    """
    phi = _lat("lat", lat)
    lead, (phi,) = broadcast_rows(phi, trailing=((),))
    return _core.earth_rate_n(phi).reshape(lead + (3,))


def transport_rate_n(lat: Any, alt: Any, v_n: Any) -> FloatArray:
    """Transport rate w_en_n, the rotation rate of NED relative to ECEF resolved in NED:
    [v_E/(r_T + h), -v_N/(r_M + h), -v_E tan(lat)/(r_T + h)] rad/s, so that
    d(c_ne)/dt = -[w_en_n x] c_ne. Refused on the polar axis.

    Parameters
    ----------
    lat : array_like, shape (...)
        Geodetic latitude, rad.
    alt : array_like, shape (...)
        Height above the ellipsoid, m.
    v_n : array_like, shape (..., 3)
        NED velocity relative to the earth, m/s.

    Returns
    -------
    w_en_n : ndarray, shape (..., 3)
    """
    phi, h, v = _lat("lat", lat), as_array("alt", alt), as_array("v_n", v_n, (3,))
    lead, (phi, h, v) = broadcast_rows(phi, h, v, trailing=((), (), (3,)))
    return _core.transport_rate_n(phi, h, v).reshape(lead + (3,))


def transport_rate_w(lat: Any, alt: Any, alpha: Any, v_w: Any) -> FloatArray:
    """Wander-azimuth transport rate w_ew_w (rad/s): the horizontal part of w_en_n rotated into
    the wander frame, ``c_nw.T @ w_en_n``, with the vertical component 0 (wander-azimuth
    mechanization: the frame does not turn about the vertical relative to the earth; then
    d(alpha)/dt = v_E tan(lat)/(r_T + h)). Defined at the poles.

    Parameters
    ----------
    lat : array_like, shape (...)
        Geodetic latitude, rad.
    alt : array_like, shape (...)
        Height above the ellipsoid, m.
    alpha : array_like, shape (...)
        Wander angle, rad (see :func:`dcm_wander_to_ned`).
    v_w : array_like, shape (..., 3)
        Velocity relative to the earth resolved in the wander frame, m/s.

    Returns
    -------
    w_ew_w : ndarray, shape (..., 3)
    """
    phi, h, a = _lat("lat", lat), as_array("alt", alt), as_array("alpha", alpha)
    v = as_array("v_w", v_w, (3,))
    lead, (phi, h, a, v) = broadcast_rows(phi, h, a, v, trailing=((), (), (), (3,)))
    return _core.transport_rate_w(phi, h, a, v).reshape(lead + (3,))
