"""The range of positions the earth model is stated valid for, one definition used by every
command, config file and library entry point that takes a position from a user.

* Height above the WGS84 ellipsoid: ``ALT_MIN <= alt <= ALT_MAX`` (m). The normal-gravity
  closed form is the field of the level ellipsoid *outside* its surface; continued downward it
  stays close to real gravity for a few km and then departs without bound (at -7000 km it gives
  -858 m/s^2). ``ALT_MIN = -20 km`` covers the deepest ocean trench (-11 km) and every geoid
  undulation (|N| < 110 m) with margin; ``ALT_MAX = 1000 km`` covers aircraft, missiles and low
  earth orbit, where the J2 gravitation model is still a good approximation.
* Longitude: degrees in ``[LON_MIN_DEG, LON_MAX_DEG] = [-180, 360]``, so both conventions
  ([-180, 180] and [0, 360)) are accepted everywhere alike; internally it is wrapped to
  [-180, 180).
* Latitude: degrees in [-90, 90].
"""

from __future__ import annotations

import math

__all__ = ["ALT_MIN", "ALT_MAX", "LON_MIN_DEG", "LON_MAX_DEG", "check_alt", "check_lat_deg", "check_lon_deg", "wrap_lon_deg"]

#: Lowest height above the WGS84 ellipsoid the earth model is stated valid for, m.
ALT_MIN = -20_000.0
#: Highest height above the WGS84 ellipsoid the earth model is stated valid for, m.
ALT_MAX = 1_000_000.0
#: Accepted longitude range, degrees (both the [-180, 180] and the [0, 360) convention).
LON_MIN_DEG = -180.0
LON_MAX_DEG = 360.0


def check_alt(alt: float, *, name: str = "alt") -> float:
    """``alt`` (m) if finite and within [ALT_MIN, ALT_MAX], else ``ValueError`` naming ``name``."""
    a = float(alt)
    if not math.isfinite(a):
        raise ValueError(f"`{name}` must be a finite height in m, got {alt!r}")
    if not ALT_MIN <= a <= ALT_MAX:
        raise ValueError(f"`{name}` = {a:g} m is outside the earth model's valid heights [{ALT_MIN:g}, {ALT_MAX:g}] m above the WGS84 ellipsoid")
    return a


def check_lat_deg(lat_deg: float, *, name: str = "lat_deg") -> float:
    """``lat_deg`` if finite and within [-90, 90] degrees, else ``ValueError`` naming ``name``."""
    x = float(lat_deg)
    if not math.isfinite(x) or not -90.0 <= x <= 90.0:
        raise ValueError(f"`{name}` must lie in [-90, 90] degrees, got {lat_deg!r}")
    return x


def check_lon_deg(lon_deg: float, *, name: str = "lon_deg") -> float:
    """``lon_deg`` if finite and within [LON_MIN_DEG, LON_MAX_DEG], else ``ValueError``."""
    x = float(lon_deg)
    if not math.isfinite(x) or not LON_MIN_DEG <= x <= LON_MAX_DEG:
        raise ValueError(f"`{name}` must lie in [{LON_MIN_DEG:g}, {LON_MAX_DEG:g}] degrees, got {lon_deg!r}")
    return x


def wrap_lon_deg(lon_deg: float) -> float:
    """Longitude wrapped to [-180, 180) degrees."""
    return (float(lon_deg) + 180.0) % 360.0 - 180.0
