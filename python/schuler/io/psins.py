"""Reader of PSINS-format IMU logs (``.imu`` text files of Yan Gongmin's PSINS toolbox).

Layout (from the file's own ``%`` header and established from the data, see below):

* ``%`` comment lines, then three header rows:
  1. ``pitch0 roll0 yaw0`` (deg) and ``VE0 VN0 VU0`` (m/s): the initial attitude and velocity in
     PSINS conventions (ENU navigation frame; yaw positive *counter-clockwise* from north);
     the files say it "maybe inaccurate";
  2. ``lat0 lon0`` (deg), ``h0`` (m), ``t0`` (s), sampling interval (**ms**), ``g`` (m/s²);
  3. scale factors ``gf_x gf_y gf_z`` (arcsec per count) and ``af_x af_y af_z`` (µg·s per
     count, where PSINS's µg is 1e-6 of its ``g0 = 9.7803267714 m/s²``, the equatorial normal
     gravity, which is the ``g`` of header row 2);
* then one row per sample of integer counts ``gyro_x gyro_y gyro_z accel_x accel_y accel_z``:
  angle and velocity increments over the sample interval, axes **x right, y forward, z up**
  (RFU).

Established from ``shared/data/psins/lasergyro.imu`` (a static ring-laser-gyro record at
34.25° N) and pinned by ``tests/test_io_psins.py``: with these scales and axes the mean specific
force over the 31 min is 9.795484 m/s², 4.4e-6 below the WGS84 normal gravity there
(9.795526 m/s²), 1.0° from straight up the z axis (roll 0.36°, pitch 0.93°, not the header's
0/0); with the standard 9.80665 m/s² for µg it would be 0.26 % high, so the counts are µg·s of
PSINS's g0. The mean rate is 0.988 × the earth rate, its vertical part 0.987 × -Ω sin(lat), and
its horizontal part points to a heading of 88.0° east of north against the header's 90.6° (PSINS
yaw -90.6° counter-clockwise): the RFU axes, the yaw sign and the units are right.

:func:`read_psins_imu` returns increments in schuler's conventions (body forward-right-down,
rad, m/s; ``c_bs`` = RFU -> FRD) and the header's initial state in NED (yaw clockwise from
north). No navigation math here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from schuler._validate import FloatArray

__all__ = ["PsinsLog", "read_psins_imu", "C_FRD_RFU"]

#: ``v_b = C_FRD_RFU @ v_s`` for a PSINS x-right, y-forward, z-up sensor triad.
C_FRD_RFU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
_ARCSEC = math.pi / (180.0 * 3600.0)


@dataclass
class PsinsLog:
    """A PSINS log in schuler's conventions: ``t`` (n+1,) s, ``theta_b``/``dv_b`` (n, 3) rad,
    m/s in body FRD over ``(t_{k-1}, t_k]``; the header's initial state ``lat``, ``lon`` (rad),
    ``alt`` (m), ``v_n`` (3,) NED m/s, ``roll``, ``pitch``, ``yaw`` (rad, Z-Y-X of ``c_nb``, yaw
    clockwise from north); ``g_psins`` the header's g (m/s²); ``scales`` the raw count scales
    (arcsec, µg·s)."""

    t: FloatArray
    theta_b: FloatArray
    dv_b: FloatArray
    lat: float
    lon: float
    alt: float
    v_n: FloatArray
    roll: float
    pitch: float
    yaw: float
    g_psins: float
    scales: tuple[float, ...]

    def __len__(self) -> int:
        return int(self.theta_b.shape[0])


def _numbers(path: Path, line_no: int, text: str, n: int, what: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split()]
    except ValueError:
        raise ValueError(f"{path}: line {line_no} ({what}) must hold {n} numbers, got {text.strip()!r}") from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"{path}: line {line_no} ({what}) must hold {n} finite numbers, got {text.strip()!r}")
    return vals


def read_psins_imu(path: str | Path) -> PsinsLog:
    """Reads a PSINS ``.imu`` log (see the module docstring); ``ValueError`` naming the line for
    a malformed file."""
    p = Path(path)
    header: list[tuple[int, str]] = []
    first_data = 0
    with p.open("r", encoding="utf-8", errors="strict") as fh:
        for i, line in enumerate(fh, start=1):
            if line.startswith("%") or not line.strip():
                continue
            header.append((i, line))
            if len(header) == 3:
                first_data = i
                break
    if len(header) < 3:
        raise ValueError(f"{p}: a PSINS log needs three header rows after the % comments, found {len(header)}")
    att = _numbers(p, header[0][0], header[0][1], 6, "pitch0 roll0 yaw0 VE0 VN0 VU0")
    pos = _numbers(p, header[1][0], header[1][1], 6, "lat0 lon0 h0 t0 interval_ms g")
    sc = _numbers(p, header[2][0], header[2][1], 6, "gyro arcsec and accel ug*s scales")
    interval = pos[4] * 1e-3
    if not interval > 0:
        raise ValueError(f"{p}: line {header[1][0]}: the sampling interval must be > 0 ms, got {pos[4]}")
    try:
        counts = np.loadtxt(p, skiprows=first_data, dtype=np.float64, ndmin=2, comments="%")
    except ValueError as exc:
        raise ValueError(f"{p}: the data rows after line {first_data} must hold 6 numbers each: {exc}") from None
    if counts.shape[1] != 6 or counts.shape[0] < 1:
        raise ValueError(f"{p}: the data rows must hold 6 counts (gyro x y z, accel x y z), got shape {counts.shape}")
    g0 = pos[5]
    theta_s = counts[:, :3] * (np.array(sc[:3]) * _ARCSEC)
    dv_s = counts[:, 3:] * (np.array(sc[3:]) * 1e-6 * g0)
    n = counts.shape[0]
    pitch0, roll0, yaw0_ccw = (math.radians(x) for x in att[:3])
    return PsinsLog(
        t=pos[3] + np.arange(n + 1) * interval,
        theta_b=theta_s @ C_FRD_RFU.T,
        dv_b=dv_s @ C_FRD_RFU.T,
        lat=math.radians(pos[0]),
        lon=math.radians(pos[1]),
        alt=pos[2],
        v_n=np.array([att[4], att[3], -att[5]]),  # ENU -> NED
        roll=roll0,
        pitch=pitch0,
        yaw=math.remainder(-yaw0_ccw, 2.0 * math.pi),  # counter-clockwise -> clockwise from north
        g_psins=g0,
        scales=tuple(sc),
    )


def write_psins_as_log(src: str | Path, out: str | Path) -> Path:
    """Converts a PSINS log to a schuler IMU log (CSV/Parquet by suffix), with the header's
    initial state in the metadata (``psins.lat_deg`` ...), so ``schuler navigate`` reads it."""
    from schuler.io.imu_log import write_imu_log

    lg = read_psins_imu(src)
    meta: dict[str, Any] = {"psins.source": Path(src).name, "psins.lat_deg": repr(math.degrees(lg.lat)),
                            "psins.lon_deg": repr(math.degrees(lg.lon)), "psins.alt": repr(lg.alt),
                            "psins.roll_deg": repr(math.degrees(lg.roll)), "psins.pitch_deg": repr(math.degrees(lg.pitch)),
                            "psins.yaw_deg": repr(math.degrees(lg.yaw)), "psins.note": "initial attitude from the PSINS header (maybe inaccurate)"}  # fmt: skip
    return write_imu_log(out, t=lg.t, theta_b=lg.theta_b, dv_b=lg.dv_b, metadata={k: str(v) for k, v in meta.items()})
