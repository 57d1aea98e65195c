"""Saturated and flagged samples of an IMU log: counted per kind, and on request bridged.

A sample is *flagged* when a ``flags_*`` column of the log (per-sensor status bits,
``schuler.imu.FLAG_*``: dropped 1, stuck 2, bias step 4, saturated 8) is non-zero at its row,
or *saturated* when any of its rates reaches the sensor range given by the caller
(``range_gyro`` rad/s, ``range_accel`` m/s^2; 99.9 % of the range counts, since a clipped
output sits at the range minus a quantum): for a rate log, a sample at either end of the
interval (both enter its trapezoid increment); for an increment log, the interval-mean rate.

Bridging replaces the gyro and accelerometer increments of a bad interval by those of the last
good interval before it (zero-order hold, the usual choice for short dropouts: it keeps the
coning/sculling history smooth and needs no look-ahead, so it streams). A bad first interval
has nothing to hold and is kept, with its count reported. Glue only: no navigation math.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from schuler._validate import FloatArray

__all__ = ["FlagReport", "FlaggedSamples"]

_BITS = {1: "dropped", 2: "stuck", 4: "bias step", 8: "saturated"}


@dataclass
class FlagReport:
    """Counts over the whole log: ``bad`` intervals (any reason), per reason in ``by_reason``,
    the first bad data row, and ``bridged`` (intervals replaced) / ``unbridged``."""

    bad: int = 0
    by_reason: dict[str, int] = field(default_factory=dict)
    first_row: int | None = None
    bridged: int = 0
    unbridged: int = 0

    def text(self) -> str:
        if not self.bad:
            return "none"
        reasons = ", ".join(f"{k} {v}" for k, v in sorted(self.by_reason.items()))
        tail = f"; bridged {self.bridged} (held the last good interval)" if self.bridged else "; not bridged (--bridge-flagged to hold the last good interval)"
        if self.unbridged and self.bridged:
            tail += f", {self.unbridged} at the start kept"
        return f"{self.bad} intervals ({reasons}), first at data row {self.first_row}{tail}"


class FlaggedSamples:
    """Streaming counter and bridge over successive reader chunks (keeps the last good interval)."""

    def __init__(self, *, range_gyro: float | None = None, range_accel: float | None = None, bridge: bool = False) -> None:
        for name, v in (("range_gyro", range_gyro), ("range_accel", range_accel)):
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ValueError(f"`{name}` must be a positive number (rad/s or m/s^2), got {v!r}")
        self.range_gyro, self.range_accel, self.bridge = range_gyro, range_accel, bool(bridge)
        self.report = FlagReport()
        self._last: tuple[FloatArray, FloatArray] | None = None

    def _bad(self, chunk: Any, theta: FloatArray, dv: FloatArray) -> np.ndarray[Any, np.dtype[np.bool_]]:
        m = len(chunk)
        bad = np.zeros(m, dtype=bool)
        for col in chunk.flags.values():
            bits = np.asarray(col, dtype=np.uint8)
            for bit, name in _BITS.items():
                hit = (bits & bit) != 0
                if hit.any():
                    self.report.by_reason[name] = self.report.by_reason.get(name, 0) + int(hit.sum())
            bad |= bits != 0
        if chunk.w_ib_b is not None:
            # sampled rates: an interval is bad when a sample at either of its ends is at the range
            samples = (chunk.w_ib_b, chunk.f_ib_b)
        else:
            samples = None
            per = theta.reshape(m, -1, 3).sum(axis=1), dv.reshape(m, -1, 3).sum(axis=1)
        for i, (lim, name) in enumerate(((self.range_gyro, "gyro at its range"), (self.range_accel, "accelerometer at its range"))):
            if lim is not None:
                if samples is not None:
                    at = np.max(np.abs(samples[i]), axis=1) >= 0.999 * lim
                    hit = at[:-1] | at[1:]
                else:
                    hit = np.max(np.abs(per[i]), axis=1) >= 0.999 * lim * chunk.dt
                if hit.any():
                    self.report.by_reason[name] = self.report.by_reason.get(name, 0) + int(hit.sum())
                bad |= hit
        return bad

    def apply(self, chunk: Any, theta: FloatArray, dv: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Counts the chunk's bad intervals and, if bridging, returns increments with each bad
        interval replaced by the last good one (in this chunk or an earlier one);
        ``theta``/``dv`` are the chunk's (m, 3) or (m*k, 3) increment rows."""
        m = len(chunk)
        if m == 0:
            return theta, dv
        bad = self._bad(chunk, theta, dv)
        k = theta.shape[0] // m
        th3, dv3 = theta.reshape(m, k, 3), dv.reshape(m, k, 3)
        good_idx = np.flatnonzero(~bad)
        if bad.any():
            self.report.bad += int(bad.sum())
            if self.report.first_row is None:
                self.report.first_row = int(chunk.first_row + np.argmax(bad))
            if self.bridge:
                # index of the last good interval at or before each row (-1: none in this chunk)
                last_good = np.maximum.accumulate(np.where(bad, -1, np.arange(m)))
                fill = np.flatnonzero(bad)
                th3, dv3 = th3.copy(), dv3.copy()
                inner = fill[last_good[fill] >= 0]
                th3[inner], dv3[inner] = th3[last_good[inner]], dv3[last_good[inner]]
                lead = fill[last_good[fill] < 0]  # before the chunk's first good interval
                if self._last is not None:
                    th3[lead], dv3[lead] = self._last
                    self.report.bridged += len(fill)
                else:
                    self.report.bridged += len(inner)
                    self.report.unbridged += len(lead)
        if len(good_idx):
            j = good_idx[-1]
            self._last = (th3[j].copy(), dv3[j].copy())
        return th3.reshape(theta.shape), dv3.reshape(dv.shape)
