"""Units of IMU-log columns: what a declared unit means and its factor to SI.

A unit is one of the names below (case-insensitive for the long forms; ``g``/``mg``/``ug`` are
standard gravity ``g0 = 9.80665 m/s^2``, the datasheet convention, not local gravity), or a
scaled unit ``<number>*<unit>`` for raw counts: ``1e-6*rad`` says one count is 1 µrad,
``0.05*deg/s`` one count is 0.05 deg/s, ``counts`` alone is refused (a scale is needed).

Time columns take ``s``, ``ms``, ``us`` (``µs``), ``ns``, or ``iso`` for ISO 8601 text
timestamps (also detected from the data); ``unix`` is an alias of ``s`` for documentation.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

__all__ = ["G0", "Unit", "parse_unit", "DIMENSION_OF_KIND"]

#: Standard gravity, m/s^2 (CGPM 1901; the ``g`` of accelerometer datasheets).
G0 = 9.80665
_DEG = math.pi / 180.0

# name -> (dimension, factor to SI)
_UNITS: dict[str, tuple[str, float]] = {
    # time
    "s": ("time", 1.0), "sec": ("time", 1.0), "unix": ("time", 1.0), "ms": ("time", 1e-3), "us": ("time", 1e-6),
    "µs": ("time", 1e-6), "ns": ("time", 1e-9), "iso": ("time", 1.0),
    # angle (gyro increments, truth angles)
    "rad": ("angle", 1.0), "radians": ("angle", 1.0), "mrad": ("angle", 1e-3), "urad": ("angle", 1e-6),
    "µrad": ("angle", 1e-6), "deg": ("angle", _DEG), "degrees": ("angle", _DEG), "arcsec": ("angle", _DEG / 3600.0),
    # angular rate
    "rad/s": ("rate", 1.0), "rad/sec": ("rate", 1.0), "mrad/s": ("rate", 1e-3), "deg/s": ("rate", _DEG),
    "dps": ("rate", _DEG), "deg/h": ("rate", _DEG / 3600.0), "deg/hr": ("rate", _DEG / 3600.0), "rad/h": ("rate", 1.0 / 3600.0),
    # velocity (accelerometer increments, truth velocities)
    "m/s": ("velocity", 1.0), "mm/s": ("velocity", 1e-3), "ft/s": ("velocity", 0.3048), "g*s": ("velocity", G0),
    # specific force
    "m/s^2": ("accel", 1.0), "g": ("accel", G0), "mg": ("accel", G0 * 1e-3), "ug": ("accel", G0 * 1e-6),
    "µg": ("accel", G0 * 1e-6), "ft/s^2": ("accel", 0.3048), "gal": ("accel", 0.01), "cm/s^2": ("accel", 0.01),
    # length and plain numbers
    "m": ("length", 1.0), "km": ("length", 1e3), "ft": ("length", 0.3048), "1": ("none", 1.0),
}
_ALIASES = {"m/s2": "m/s^2", "ms^-2": "m/s^2", "ms-2": "m/s^2", "m/s/s": "m/s^2", "ms^-1": "m/s", "m/sec": "m/s",
            "deg/sec": "deg/s", "°": "deg", "°/s": "deg/s", "°/h": "deg/h", "-": "1", "": "1", "bits": "1",
            "ft/s2": "ft/s^2", "cm/s2": "cm/s^2", "gs": "g*s", "g.s": "g*s", "g s": "g*s"}

#: Dimension each kind of IMU-log column must have (``gyro`` either angle or rate).
DIMENSION_OF_KIND = {"dtheta": "angle", "theta": "angle", "w": "rate", "dv": "velocity", "f": "accel", "t": "time"}


@dataclass(frozen=True)
class Unit:
    """A parsed unit: ``dimension`` (time, angle, rate, velocity, accel, length, none),
    ``factor`` to SI (value_SI = value_file * factor), the ``text`` as declared, and ``iso``
    for ISO 8601 timestamps."""

    text: str
    dimension: str
    factor: float
    iso: bool = False

    @property
    def is_si(self) -> bool:
        return self.factor == 1.0 and not self.iso


def _canonical(text: str) -> str:
    u = text.strip().replace("²", "^2").replace("**", "^").replace("μ", "µ")
    u = re.sub(r"\s+", "", u)
    low = u.lower()
    if low in ("µg", "ug", "mg", "g", "µs", "us", "ms", "ns", "s"):
        return low
    return _ALIASES.get(low, low)


def parse_unit(text: str, *, what: str = "unit") -> Unit:
    """The :class:`Unit` of ``text``; ``ValueError`` naming ``what`` for an unknown unit."""
    raw = str(text)
    m = re.fullmatch(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*\*\s*(.+)", raw)
    scale = 1.0
    body = raw
    if m:
        scale = float(m.group(1))
        body = m.group(2)
        if not (math.isfinite(scale) and scale != 0.0):
            raise ValueError(f"{what} {raw!r}: the count scale must be a finite non-zero number")
    key = _canonical(body)
    if key in ("counts", "count", "lsb"):
        raise ValueError(f"{what} {raw!r}: raw counts need their scale, e.g. '1e-6*rad' (one count = 1 µrad) or '0.01*deg/s'")
    if key not in _UNITS:
        known = ", ".join(sorted({k for k in _UNITS if k.isascii()}))
        raise ValueError(f"{what} {raw!r} is not a known unit; known: {known}; raw counts as '<scale>*<unit>'")
    dim, factor = _UNITS[key]
    if key == "iso" and m:
        raise ValueError(f"{what} {raw!r}: ISO timestamps take no scale")
    return Unit(text=raw.strip(), dimension=dim, factor=scale * factor, iso=key == "iso")
