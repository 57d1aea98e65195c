"""Errors of a navigation solution against a reference, and the statistics a navigation engineer
reports (``docs/compare.md``).

Signs, frames and units (one definition, used by every number here):

- Errors are **solution minus reference**, at the reference's epochs.
- Position error ``pos_err_ned`` (m, 3) m: the solution's position resolved in the reference's
  local NED frame at each epoch, ``lla_to_ned(sol; origin = ref)`` (exact, via ECEF): north,
  east, down. Horizontal error ``hypot(north, east)`` m ≥ 0; vertical error positive **up**,
  ``-down`` m.
- Velocity error ``vel_err_ned`` (m, 3) m/s: ``c_ne(ref) c_en(sol) v_n(sol) − v_n(ref)``, the
  solution's NED velocity carried into the reference's NED frame, minus the reference's.
- Attitude error ``att_err`` (m, 3) rad: the differences of the Z-Y-X Euler angles
  ``[roll_sol − roll_ref, pitch_sol − pitch_ref, yaw_sol − yaw_ref]``, roll and heading wrapped
  to (−π, π]; each attitude is the body relative to its own local level, as the files give it.
  ``att_err_rotvec_n`` (m, 3) rad is the error as one rotation in the reference's NED frame,
  the solution's attitude carried there through ECEF: ``c_ne(ref) c_eb(sol) = exp([φ×])
  c_nb(ref)`` (north tilt, east tilt, heading; well defined next to the poles, where a small
  position difference turns the local NED frame a lot). It differs from the Euler differences
  by the angle between the two NED frames, about the position error / R.
- The solution is interpolated to the reference's epochs over their common span: latitude and
  longitude along the ECEF chord between the two samples' zero-height points (right across
  ±180° longitude and over the poles), height linearly on its own; velocity
  linearly per NED component; attitude by slerp of ``q_nb``. Reference epochs outside the
  solution's span, or inside a solution interval longer than ``max_gap``, are left out and
  counted.

Nothing here is re-derived: geodesy from :mod:`schuler.earth`, rotations from
:mod:`schuler.attitude`, CEP and CEP rate from :mod:`schuler.performance`.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from schuler._validate import FloatArray, as_array, check_latitude

__all__ = [
    "ABSOLUTE_TIME_THRESHOLD",
    "SERIES",
    "SERIES_UNITS",
    "CompareResult",
    "SeriesStats",
    "Track",
    "WindowStats",
    "bins",
    "cep_normal",
    "compare",
    "compare_files",
    "read_track",
    "track",
]

#: Times at or above this (s) are taken as an absolute epoch (Unix or GPS seconds, ≈ 1e9 s
#: today); below it as time since a start or seconds of the week (≤ 604 800 s). Two files on
#: different sides are refused as having different time bases. 1e8 s is 3.2 years.
ABSOLUTE_TIME_THRESHOLD = 1e8

#: The error series with statistics, in table order, and their units (SI, rad).
SERIES = ("north", "east", "down", "horizontal", "vertical", "v_n", "v_e", "v_d", "roll", "pitch", "heading")
SERIES_UNITS = {"north": "m", "east": "m", "down": "m", "horizontal": "m", "vertical": "m",
                "v_n": "m/s", "v_e": "m/s", "v_d": "m/s", "roll": "rad", "pitch": "rad", "heading": "rad"}  # fmt: skip

_SECONDS_PER_HOUR = 3600.0


# --------------------------------------------------------------------------------------------
# Tracks: what is compared


@dataclass(frozen=True)
class Track:
    """A time series of navigation states to compare (SI, rad).

    ``t`` (n,) s strictly increasing; ``lat``, ``lon`` (n,) rad; ``alt`` (n,) m above WGS84;
    ``v_n`` (n, 3) m/s NED or None; ``q_nb`` (n, 4) scalar first (``v_n = q_nb ⊗ v_b ⊗
    q_nb*``) or None; ``name`` (a file name, used in messages); ``kind`` ("solution", "truth",
    "track" or "arrays"); ``comments`` and ``metadata`` as recorded in the file (CSV ``#``
    lines, Parquet schema metadata)."""

    t: FloatArray
    lat: FloatArray
    lon: FloatArray
    alt: FloatArray
    v_n: FloatArray | None = None
    q_nb: FloatArray | None = None
    name: str = "track"
    kind: str = "arrays"
    comments: tuple[str, ...] = ()
    metadata: dict[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.t.shape[0])


def track(value: Any, *, name: str = "track") -> Track:
    """A checked :class:`Track` from a Track, a mapping or an object with attributes ``t, lat,
    lon, alt`` and optionally ``v_n`` (n, 3) and ``q_nb`` (n, 4) (for example the
    :class:`schuler.trajectory.ImuData` of :func:`schuler.trajectory.generate`).

    Refuses (``ValueError`` naming ``name`` and the array) wrong shapes, NaN/inf, latitudes
    outside ±π/2 and time that does not increase strictly."""
    if isinstance(value, Track):
        name = value.name
        get: Any = lambda k: getattr(value, k)  # noqa: E731
        extra: dict[str, Any] = {"kind": value.kind, "comments": value.comments, "metadata": value.metadata}
    elif isinstance(value, Mapping):
        get = value.get
        extra = {}
    else:
        get = lambda k: getattr(value, k, None)  # noqa: E731
        extra = {}
    missing = [k for k in ("t", "lat", "lon", "alt") if get(k) is None]
    if missing:
        raise ValueError(f"{name}: missing {missing}; a track needs t (s), lat, lon (rad) and alt (m)")
    try:
        t = as_array("t", get("t")).reshape(-1)
        n = t.shape[0]
        lat, lon, alt = (as_array(k, get(k)).reshape(-1) for k in ("lat", "lon", "alt"))
        check_latitude("lat", lat)
        v = get("v_n")
        v_n = None if v is None else as_array("v_n", v, (3,)).reshape(-1, 3)
        q = get("q_nb")
        q_nb = None if q is None else as_array("q_nb", q, (4,)).reshape(-1, 4)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: {exc}") from None
    for k, a in (("lat", lat), ("lon", lon), ("alt", alt), ("v_n", v_n), ("q_nb", q_nb)):
        if a is not None and a.shape[0] != n:
            raise ValueError(f"{name}: `{k}` has {a.shape[0]} rows, `t` has {n}")
    if n < 1:
        raise ValueError(f"{name}: no epochs")
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0])
        how = "repeated" if t[i + 1] == t[i] else "goes backwards"
        raise ValueError(f"{name}: time must increase strictly: t = {t[i + 1]!r} s at row {i + 2} follows t = {t[i]!r} s at row {i + 1} ({how})")
    if q_nb is not None:
        norm = np.linalg.norm(q_nb, axis=1)
        if np.any(np.abs(norm - 1.0) > 1e-6):
            i = int(np.argmax(np.abs(norm - 1.0)))
            raise ValueError(f"{name}: `q_nb` must be unit quaternions (|q| = 1 within 1e-6), got |q| = {norm[i]:.9g} at row {i + 1}")
        q_nb = q_nb / norm[:, None]
    return Track(t=t, lat=lat, lon=lon, alt=alt, v_n=v_n, q_nb=q_nb, name=name, **extra)


# --------------------------------------------------------------------------------------------
# Statistics


@dataclass(frozen=True)
class SeriesStats:
    """Statistics of one error series over a window (the series' unit, SI/rad): root mean
    square, largest magnitude, the value at the window's last epoch (signed), mean."""

    rms: float
    max_abs: float
    final: float
    mean: float


@dataclass(frozen=True)
class WindowStats:
    """Statistics over one time window.

    ``label`` ("all" or "a:b" in s from ``CompareResult.t0``); ``start``, ``end`` the window
    (s from ``t0``); ``n_epochs`` reference epochs inside; ``t_first``, ``t_last`` the first
    and last of them (s from ``t0``); ``series`` quantity → :class:`SeriesStats` (see
    :data:`SERIES_UNITS`; velocity and attitude only when both tracks carry them);
    ``cep_m`` the sample median of the horizontal errors (:func:`schuler.performance.cep`);
    ``cep_gaussian_m`` 0.5887 (σ₁ + σ₂) and ``cep_normal_m`` the exact CEP of a zero-mean
    normal distribution with the same 2×2 second-moment matrix (about the origin, σ₁ ≥ σ₂ from
    :func:`schuler.performance.cep_gaussian`); ``cep_rate_m_s`` / ``cep_rate_nmi_h`` the
    least-squares slope of the horizontal error through zero at the window's first epoch
    (:func:`schuler.performance.cep_rate`, fit "origin"; seed §3.8 for a run that starts on the
    truth there); ``drift_m_h`` the least-squares slope with an offset of the horizontal error,
    m/h; ``drift_ne_m_h`` the length of the least-squares slopes (with offsets) of the north and
    east errors, m/h. Rates need two epochs (NaN otherwise)."""

    label: str
    start: float
    end: float
    n_epochs: int
    t_first: float
    t_last: float
    series: dict[str, SeriesStats]
    cep_m: float
    cep_gaussian_m: float
    cep_normal_m: float
    sigma_major_m: float
    sigma_minor_m: float
    cep_rate_m_s: float
    cep_rate_nmi_h: float
    drift_m_h: float
    drift_ne_m_h: float

    def scalars(self) -> dict[str, tuple[float, str]]:
        """The window's single-number statistics: name → (value, unit)."""
        return {
            "cep": (self.cep_m, "m"),
            "cep_gaussian": (self.cep_gaussian_m, "m"),
            "cep_normal": (self.cep_normal_m, "m"),
            "sigma_major": (self.sigma_major_m, "m"),
            "sigma_minor": (self.sigma_minor_m, "m"),
            "cep_rate": (self.cep_rate_m_s * _SECONDS_PER_HOUR, "m/h"),
            "cep_rate_nmi_h": (self.cep_rate_nmi_h, "nmi/h"),
            "drift": (self.drift_m_h, "m/h"),
            "drift_ne": (self.drift_ne_m_h, "m/h"),
        }


@dataclass(frozen=True)
class CompareResult:
    """Errors of ``solution`` against ``reference`` at the reference epochs used (SI, rad;
    solution minus reference; see the module docstring for frames and signs).

    ``t`` (m,) s, the reference's time base; ``t0`` = ``t[0]``, the origin of the windows;
    ``pos_err_ned`` (m, 3) m; ``horizontal`` (m,) m; ``vertical`` (m,) m, up; ``vel_err_ned``
    (m, 3) m/s or None; ``att_err`` (m, 3) rad [roll, pitch, heading] or None;
    ``att_err_rotvec_n`` (m, 3) rad or None; ``stats`` one :class:`WindowStats` for the whole
    common span ("all") then one per window; ``n_reference`` epochs in the reference,
    ``n_used`` used, ``n_outside`` outside the solution's span, ``n_in_gaps`` inside solution
    intervals longer than ``max_gap`` s, ``n_off_epochs`` left out by ``exact_epochs`` (not on
    a solution epoch); ``solution`` and ``reference`` the tracks compared."""

    t: FloatArray
    t0: float
    pos_err_ned: FloatArray
    horizontal: FloatArray
    vertical: FloatArray
    vel_err_ned: FloatArray | None
    att_err: FloatArray | None
    att_err_rotvec_n: FloatArray | None
    stats: tuple[WindowStats, ...]
    n_reference: int
    n_used: int
    n_outside: int
    n_in_gaps: int
    n_off_epochs: int
    max_gap: float
    solution: Track
    reference: Track

    def series(self) -> dict[str, FloatArray]:
        """The error series by name (:data:`SERIES`), those available."""
        out = {"north": self.pos_err_ned[:, 0], "east": self.pos_err_ned[:, 1], "down": self.pos_err_ned[:, 2],
               "horizontal": self.horizontal, "vertical": self.vertical}  # fmt: skip
        if self.vel_err_ned is not None:
            out.update(v_n=self.vel_err_ned[:, 0], v_e=self.vel_err_ned[:, 1], v_d=self.vel_err_ned[:, 2])
        if self.att_err is not None:
            out.update(roll=self.att_err[:, 0], pitch=self.att_err[:, 1], heading=self.att_err[:, 2])
        return out

    def records(self) -> list[dict[str, Any]]:
        """The statistics as flat rows (for CSV/JSON): ``window, start_s, end_s, n_epochs,
        quantity, unit`` and either ``rms, max_abs, final, mean`` (error series) or ``value``
        (single numbers). SI units and rad, as :data:`SERIES_UNITS`."""
        rows: list[dict[str, Any]] = []
        for w in self.stats:
            head = {"window": w.label, "start_s": w.start, "end_s": w.end, "n_epochs": w.n_epochs}
            for q, s in w.series.items():
                rows.append({**head, "quantity": q, "unit": SERIES_UNITS[q], "rms": s.rms, "max_abs": s.max_abs,
                             "final": s.final, "mean": s.mean, "value": None})  # fmt: skip
            for q, (v, u) in w.scalars().items():
                rows.append({**head, "quantity": q, "unit": u, "rms": None, "max_abs": None, "final": None, "mean": None, "value": v})
        return rows

    def write_stats(self, path: str | Path) -> Path:
        """Writes :meth:`records` to ``path``: ``.csv`` (one header row, empty fields where a
        row has no such statistic) or ``.json`` (an object with the epoch counts, the tracks'
        names and metadata, and ``stats``: the records)."""
        p = Path(path)
        suffix = p.suffix.lower()
        rows = self.records()
        if suffix == ".csv":
            cols = ["window", "start_s", "end_s", "n_epochs", "quantity", "unit", "rms", "max_abs", "final", "mean", "value"]
            with p.open("w", newline="", encoding="utf-8") as fh:
                w = csv.DictWriter(fh, fieldnames=cols)
                w.writeheader()
                for r in rows:
                    w.writerow({k: ("" if r[k] is None else (repr(r[k]) if isinstance(r[k], float) else r[k])) for k in cols})
        elif suffix == ".json":
            p.write_text(json.dumps(self.summary(), indent=2) + "\n", encoding="utf-8")
        else:
            raise ValueError(f"`path` must end in .csv or .json, got {p.name!r}")
        return p

    def summary(self) -> dict[str, Any]:
        """A JSON-able summary: tracks, epoch counts, time origin, and the statistic records
        (NaN, e.g. a rate over one epoch, as None, so that the JSON is standard)."""

        def info(tr: Track) -> dict[str, Any]:
            return {"name": tr.name, "kind": tr.kind, "rows": len(tr), "t_start": float(tr.t[0]), "t_end": float(tr.t[-1]),
                    "velocity": tr.v_n is not None, "attitude": tr.q_nb is not None, "comments": list(tr.comments),
                    "metadata": dict(tr.metadata)}  # fmt: skip

        return {
            "solution": info(self.solution), "reference": info(self.reference), "t0": self.t0,
            "reference_epochs": self.n_reference, "used": self.n_used, "outside_solution_span": self.n_outside,
            "in_solution_gaps": self.n_in_gaps, "off_solution_epochs": self.n_off_epochs, "max_gap_s": self.max_gap,
            "sign": "solution minus reference; position and velocity in the reference's local NED",
            "stats": [{k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in r.items()} for r in self.records()],
        }  # fmt: skip


def cep_normal(sigma_major: float, sigma_minor: float) -> float:
    """Exact CEP (m) of a zero-mean 2-D normal distribution with principal standard deviations
    ``sigma_major`` ≥ ``sigma_minor`` ≥ 0 (m): :func:`schuler.performance.cep_normal` (which
    also takes arrays), kept here for the callers of this module."""
    from schuler.performance import cep_normal as _cep_normal

    s1, s2 = float(sigma_major), float(sigma_minor)
    if not (math.isfinite(s1) and math.isfinite(s2)) or s2 < 0 or s1 < s2:
        raise ValueError(f"need sigma_major >= sigma_minor >= 0 (finite, m), got {s1!r}, {s2!r}")
    return float(_cep_normal(s1, s2))


def _series_stats(x: FloatArray) -> SeriesStats:
    if x.size == 0:
        nan = float("nan")
        return SeriesStats(nan, nan, nan, nan)
    return SeriesStats(rms=float(np.sqrt(np.mean(x * x))), max_abs=float(np.max(np.abs(x))), final=float(x[-1]), mean=float(np.mean(x)))


def _slope(t: FloatArray, y: FloatArray) -> float:
    """Least-squares slope of y against t with an offset (units of y per s)."""
    tc = t - t.mean()
    return float(np.dot(tc, y - y.mean()) / np.dot(tc, tc))


def _window_stats(label: str, start: float, end: float, t: FloatArray, series: Mapping[str, FloatArray], ne: FloatArray) -> WindowStats:
    from schuler import performance as pf

    nan = float("nan")
    n = int(t.shape[0])
    stats = {q: _series_stats(v) for q, v in series.items()}
    if n == 0:
        return WindowStats(label, start, end, 0, nan, nan, stats, nan, nan, nan, nan, nan, nan, nan, nan, nan)
    radii = np.ascontiguousarray(series["horizontal"])
    cep = pf.cep(radii)
    g = pf.cep_gaussian(np.ascontiguousarray(ne))
    exact = cep_normal(g.sigma_major, g.sigma_minor)
    rate_m_s = rate_nmi_h = drift = drift_ne = nan
    if n >= 2:
        fit = pf.cep_rate(t, radii, fit="origin")
        rate_m_s, rate_nmi_h = fit.rate_m_s, fit.rate_nmi_h
        drift = pf.cep_rate(t, radii, fit="offset").rate_m_s * _SECONDS_PER_HOUR
        drift_ne = math.hypot(_slope(t, ne[:, 0]), _slope(t, ne[:, 1])) * _SECONDS_PER_HOUR
    return WindowStats(label, start, end, n, float(t[0]), float(t[-1]), stats, cep, g.cep, exact, g.sigma_major, g.sigma_minor,
                       rate_m_s, rate_nmi_h, drift, drift_ne)  # fmt: skip


def bins(span: float, every: float) -> list[tuple[float, float]]:
    """Consecutive windows ``[k·every, (k+1)·every]`` (s) covering ``[0, span]``; the last one
    ends at the span's end (``--every``). An epoch on a boundary belongs to the later window."""
    if not (math.isfinite(every) and every > 0):
        raise ValueError(f"`every` must be a finite number of seconds > 0, got {every!r}")
    k = max(1, math.ceil(span / every - 1e-9)) if span > 0 else 1
    return [(i * every, (i + 1) * every) for i in range(k)]


# --------------------------------------------------------------------------------------------
# Interpolation and the comparison


def _time_base(t0: float) -> str:
    return "absolute" if abs(t0) >= ABSOLUTE_TIME_THRESHOLD else "relative"


_BASE_TEXT = {"absolute": "an absolute epoch such as Unix or GPS seconds", "relative": "time since a start or seconds of the week"}


def _check_time_bases(sol: Track, ref: Track) -> None:
    bs, br = _time_base(float(sol.t[0])), _time_base(float(ref.t[0]))
    if bs != br:
        raise ValueError(
            f"the time bases differ: {sol.name} starts at t = {sol.t[0]:.15g} s ({_BASE_TEXT[bs]}) but {ref.name} starts at "
            f"t = {ref.t[0]:.15g} s ({_BASE_TEXT[br]}); put both files on one time base (shift one by the other's start) first"
        )
    if sol.t[-1] < ref.t[0] or ref.t[-1] < sol.t[0]:
        raise ValueError(
            f"no common time span: {sol.name} covers t = {sol.t[0]:.15g} .. {sol.t[-1]:.15g} s and {ref.name} covers "
            f"t = {ref.t[0]:.15g} .. {ref.t[-1]:.15g} s; they do not overlap"
        )


def _slerp2(qa: FloatArray, qb: FloatArray, s: FloatArray) -> FloatArray:
    """Slerp from ``qa`` to ``qb`` (m, 4) at fractions ``s`` (m,): ``qa ⊗ exp(s log(qa* ⊗ qb))``
    (the body-frame increment; the logarithm takes the short way, θ ≤ π)."""
    from schuler.attitude import quat_conjugate, quat_from_rotvec, quat_multiply, quat_normalize, rotvec_from_quat

    rv = rotvec_from_quat(quat_multiply(quat_conjugate(qa), qb))
    return quat_normalize(quat_multiply(qa, quat_from_rotvec(rv * s[:, None])))


def _interpolate(sol: Track, t: FloatArray) -> dict[str, FloatArray | None]:
    """The solution at times ``t`` inside its span: ``lat, lon`` along the ECEF chord of the
    zero-height points, ``alt`` linear, ``v_e`` (velocity resolved in ECEF) linear in ECEF,
    ``q_nb`` at the interpolated position from the slerp of ``q_eb = q_en ⊗ q_nb``. Velocity and
    attitude are interpolated in the earth-fixed frame because the NED frame turns by the
    longitude step between samples, which is large next to a pole."""
    from schuler.attitude import quat_from_dcm, quat_multiply
    from schuler.earth import dcm_ecef_to_ned, ecef_to_lla, lla_to_ecef

    ts = sol.t
    if ts.shape[0] == 1:  # a single epoch: only t == ts[0] can be asked for
        i = np.zeros(t.shape[0], dtype=np.intp)
        j, s = i, np.zeros(t.shape[0])
    else:
        i = np.clip(np.searchsorted(ts, t, side="right") - 1, 0, ts.shape[0] - 2)
        j = i + 1
        s = (t - ts[i]) / (ts[j] - ts[i])
    # The chord between the two samples' zero-height points, so that the angle along the step
    # advances linearly in time as linear lat/lon interpolation would (a chord between points at
    # different heights would lean toward the higher one by Δh·L/(4R) for a step L); the chord's
    # sag stays out of the height, which is interpolated on its own.
    zero = np.zeros(i.shape[0])
    r_a = lla_to_ecef(sol.lat[i], sol.lon[i], zero)
    r_b = lla_to_ecef(sol.lat[j], sol.lon[j], zero)
    lat, lon, _sag = ecef_to_lla(r_a + s[:, None] * (r_b - r_a))
    lat, lon = np.asarray(lat).reshape(-1), np.asarray(lon).reshape(-1)
    alt = sol.alt[i] + s * (sol.alt[j] - sol.alt[i])
    out: dict[str, FloatArray | None] = {"lat": lat, "lon": lon, "alt": alt, "v_e": None, "q_nb": None, "q_eb": None}
    if sol.v_n is None and sol.q_nb is None:
        return out
    c_ne_a = dcm_ecef_to_ned(sol.lat[i], sol.lon[i]).reshape(-1, 3, 3)
    c_ne_b = dcm_ecef_to_ned(sol.lat[j], sol.lon[j]).reshape(-1, 3, 3)
    if sol.v_n is not None:  # v_e = c_en v_n = c_ne^T v_n
        v_a = np.einsum("kji,kj->ki", c_ne_a, sol.v_n[i])
        v_b = np.einsum("kji,kj->ki", c_ne_b, sol.v_n[j])
        out["v_e"] = v_a + s[:, None] * (v_b - v_a)
    if sol.q_nb is not None:  # q_eb = q_en ⊗ q_nb with q_en the quaternion of c_en = c_ne^T
        q_a = quat_multiply(quat_from_dcm(np.swapaxes(c_ne_a, 1, 2)), sol.q_nb[i])
        q_b = quat_multiply(quat_from_dcm(np.swapaxes(c_ne_b, 1, 2)), sol.q_nb[j])
        q_eb = _slerp2(q_a, q_b, s)
        q_ne = quat_from_dcm(dcm_ecef_to_ned(lat, lon).reshape(-1, 3, 3))
        out["q_nb"] = quat_multiply(q_ne, q_eb)
        out["q_eb"] = q_eb
    return out


def _wrap(a: FloatArray) -> FloatArray:
    """Angles wrapped to (−π, π]."""
    w = np.remainder(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


def compare(
    solution: Any,
    reference: Any,
    *,
    windows: Sequence[tuple[float, float]] | None = None,
    every: float | None = None,
    max_gap: float | None = None,
    exact_epochs: bool = False,
) -> CompareResult:
    """Errors of ``solution`` against ``reference`` (solution minus reference) and their
    statistics, over the common time span.

    Parameters
    ----------
    solution, reference : Track, mapping or object with ``t`` (n,) s, ``lat``, ``lon`` (n,)
        rad, ``alt`` (n,) m, optionally ``v_n`` (n, 3) m/s NED and ``q_nb`` (n, 4) scalar
        first (see :func:`track`). Both on one time base (s).
    windows : sequence of (start, end), s from the first reference epoch used (``t0``)
        Extra statistics windows, closed ``[start, end]``.
    every : float, s
        Extra windows of this length covering the common span (see :func:`bins`).
    max_gap : float, s
        Longest solution interval to interpolate across (default: 5 × the median solution
        interval); reference epochs inside longer intervals are left out and counted.
    exact_epochs : bool
        Use only the reference epochs equal to a solution epoch (no interpolation: for a
        solution decimated from a log whose truth is the reference, where interpolating a
        manoeuvre at the solution's rate would add about ``a Δt²/8`` of position error, with
        ``a`` the acceleration and ``Δt`` the solution interval). The others are counted in
        ``n_off_epochs``.

    Refuses (``ValueError`` naming the track): different time bases (one absolute, one
    relative, see :data:`ABSOLUTE_TIME_THRESHOLD`), no common time span, fewer than one
    reference epoch in it, a window with no epoch.
    """
    from schuler.attitude import euler_from_quat, quat_conjugate, quat_from_dcm, quat_multiply, rotvec_from_quat
    from schuler.earth import dcm_ecef_to_ned, lla_to_ned

    sol = track(solution, name="solution")
    ref = track(reference, name="reference")
    _check_time_bases(sol, ref)
    ts, tr = sol.t, ref.t
    if max_gap is None:
        max_gap = 5.0 * float(np.median(np.diff(ts))) if ts.shape[0] > 1 else 0.0
    elif not (math.isfinite(max_gap) and max_gap > 0):
        raise ValueError(f"`max_gap` must be a finite number of seconds > 0, got {max_gap!r}")
    inside = (tr >= ts[0]) & (tr <= ts[-1])
    n_outside = int(np.count_nonzero(~inside))
    use = inside.copy()
    if ts.shape[0] > 1:
        k = np.clip(np.searchsorted(ts, tr, side="right") - 1, 0, ts.shape[0] - 2)
        on_sample = np.isin(tr, ts)
        in_gap = inside & ~on_sample & ((ts[k + 1] - ts[k]) > max_gap)
        use &= ~in_gap
        n_in_gaps = int(np.count_nonzero(in_gap))
        off = use & ~on_sample if exact_epochs else np.zeros_like(use)
        use &= ~off
        n_off_epochs = int(np.count_nonzero(off))
    else:
        n_in_gaps = n_off_epochs = 0
    idx = np.flatnonzero(use)
    if idx.size == 0:
        raise ValueError(
            f"no reference epoch of {ref.name} lies inside the span of {sol.name} (t = {ts[0]:.15g} .. {ts[-1]:.15g} s)"
            + (f" outside its gaps longer than {max_gap:g} s" if n_in_gaps else "")
            + (" on one of its epochs (exact_epochs)" if n_off_epochs else "")
        )
    t = tr[idx]
    si = _interpolate(sol, t)
    lat_r, lon_r, alt_r = ref.lat[idx], ref.lon[idx], ref.alt[idx]
    pos = np.asarray(lla_to_ned(si["lat"], si["lon"], si["alt"], lat0=lat_r, lon0=lon_r, alt0=alt_r)).reshape(-1, 3)
    horizontal = np.hypot(pos[:, 0], pos[:, 1])
    vertical = -pos[:, 2]
    vel = None
    v_e = si["v_e"]
    if v_e is not None and ref.v_n is not None:  # c_ne(ref) v_e(sol) − v_n(ref)
        vel = np.einsum("kij,kj->ki", dcm_ecef_to_ned(lat_r, lon_r).reshape(-1, 3, 3), v_e) - ref.v_n[idx]
    att = rot = None
    q_s, q_eb_s = si["q_nb"], si["q_eb"]
    if q_s is not None and q_eb_s is not None and ref.q_nb is not None:
        q_r = ref.q_nb[idx]
        es = np.column_stack(euler_from_quat(q_s))
        er = np.column_stack(euler_from_quat(q_r))
        d = es - er
        att = np.column_stack([_wrap(d[:, 0]), d[:, 1], _wrap(d[:, 2])])
        # φ_n = c_ne(ref) log(q_eb_sol ⊗ q_eb_ref*): the solution's attitude carried into the
        # reference's NED frame, exp([φ_n×]) = c_ne(ref) c_eb(sol) c_bn(ref)
        c_ne_r = dcm_ecef_to_ned(lat_r, lon_r).reshape(-1, 3, 3)
        q_eb_r = quat_multiply(quat_from_dcm(np.swapaxes(c_ne_r, 1, 2)), q_r)
        phi_e = rotvec_from_quat(quat_multiply(q_eb_s, quat_conjugate(q_eb_r))).reshape(-1, 3)
        rot = np.einsum("kij,kj->ki", c_ne_r, phi_e)
    t0 = float(t[0])
    rel = t - t0
    result_series = {"north": pos[:, 0], "east": pos[:, 1], "down": pos[:, 2], "horizontal": horizontal, "vertical": vertical}
    if vel is not None:
        result_series.update(v_n=vel[:, 0], v_e=vel[:, 1], v_d=vel[:, 2])
    if att is not None:
        result_series.update(roll=att[:, 0], pitch=att[:, 1], heading=att[:, 2])
    span = float(rel[-1])

    def window(label: str, a: float, b: float, mask: np.ndarray[Any, Any]) -> WindowStats:
        return _window_stats(label, a, b, rel[mask], {q: v[mask] for q, v in result_series.items()}, pos[mask, :2])

    stats = [window("all", 0.0, span, np.ones(rel.shape, dtype=bool))]
    for a, b in windows or ():
        a, b = float(a), float(b)
        if not (math.isfinite(a) and math.isfinite(b) and b > a):
            raise ValueError(f"a window must be start:end with finite start < end (s), got {a!r}:{b!r}")
        m = (rel >= a) & (rel <= b)
        if not np.any(m):
            raise ValueError(f"the window {a:g}:{b:g} s holds no reference epoch; the common span is 0:{span:g} s from t0 = {t0:.15g} s")
        stats.append(window(f"{a:g}:{b:g}", a, b, m))
    if every is not None:
        edges = bins(span, float(every))
        for j, (a, b) in enumerate(edges):
            m = (rel >= a) & ((rel < b) if j < len(edges) - 1 else (rel <= b + 1e-9 * max(1.0, b)))
            stats.append(window(f"{a:g}:{b:g}", a, b, m))
    return CompareResult(
        t=t, t0=t0, pos_err_ned=pos, horizontal=horizontal, vertical=vertical, vel_err_ned=vel, att_err=att, att_err_rotvec_n=rot,
        stats=tuple(stats), n_reference=len(ref), n_used=int(idx.size), n_outside=n_outside, n_in_gaps=n_in_gaps, n_off_epochs=n_off_epochs,
        max_gap=float(max_gap), solution=sol, reference=ref,
    )  # fmt: skip


# --------------------------------------------------------------------------------------------
# Files


def _file_notes(path: Path) -> tuple[tuple[str, ...], dict[str, str]]:
    """(comment lines, metadata) recorded in a CSV preamble or Parquet schema: CSV ``# key:
    value`` lines become metadata too; the units line is left out (it is read as units)."""
    from schuler.io._tables import CSV_UNITS_PREFIX, PARQUET_UNITS_KEY, file_format, read_csv_preamble

    if file_format(path) == "parquet":
        import pyarrow.parquet as pq  # type: ignore[import-untyped]

        raw = pq.read_schema(path).metadata or {}
        found: dict[str, str] = {}
        for k, v in raw.items():
            key = k.decode("utf-8", "replace")
            if key == PARQUET_UNITS_KEY or key.startswith("ARROW:") or key == "pandas":
                continue
            found[key] = v.decode("utf-8", "replace")
        return (), found
    pre = read_csv_preamble(path)
    if pre is None:
        return (), {}
    units_tag = CSV_UNITS_PREFIX[1:].strip().lower()
    comments: list[str] = []
    meta: dict[str, str] = {}
    for c in pre.comments:
        if c.lower().startswith(units_tag):
            continue
        m = _META_LINE.match(c)
        if m:
            meta[m.group(1)] = m.group(2)
        else:
            comments.append(c)
    return tuple(comments), meta


#: A CSV comment ``# key: value`` with a key without spaces (as the table writer writes metadata).
_META_LINE = re.compile(r"^([A-Za-z_][\w.\-]*):\s?(.*)$")


def _unit_ok(units: Mapping[str, str], col: str, expected: str, path: Path) -> None:
    from schuler.io._tables import normalize_unit

    u = units.get(col)
    if u is not None and normalize_unit(u) != normalize_unit(expected):
        raise ValueError(f"{path}: column {col!r} is declared in {u!r}, but {expected!r} is expected")


#: Every column :func:`read_track` may use; the others are not loaded.
_TRACK_COLUMNS = ("t", "lat", "lon", "lat_deg", "lon_deg", "alt", "v_n", "v_e", "v_d", "q0", "q1", "q2", "q3",
                  "roll", "pitch", "yaw", "roll_deg", "pitch_deg", "yaw_deg")  # fmt: skip


def _read_columns(path: Path) -> tuple[dict[str, np.ndarray[Any, Any]], dict[str, str]]:
    """The :data:`_TRACK_COLUMNS` present in a CSV/Parquet table (nulls as NaN) and the declared
    units: a truth log's IMU columns are not loaded (a 1 h 100 Hz ``schuler trajectory`` file
    has 38 columns, 19 of them used)."""
    import pyarrow as pa  # type: ignore[import-untyped]
    import pyarrow.csv as pacsv  # type: ignore[import-untyped]
    import pyarrow.parquet as pq  # type: ignore[import-untyped]

    from schuler.io._tables import file_format, parquet_units, read_csv_preamble

    if file_format(path) == "parquet":
        schema = pq.read_schema(path)
        wanted = [c for c in schema.names if c in _TRACK_COLUMNS]
        table = pq.read_table(path, columns=wanted)
        units = parquet_units(schema)
    else:
        pre = read_csv_preamble(path)
        if pre is None:
            raise ValueError(f"{path} is empty")
        wanted = [c for c in pre.columns if c in _TRACK_COLUMNS]
        table = pacsv.read_csv(
            path,
            read_options=pacsv.ReadOptions(skip_rows=pre.lines_before_data, column_names=list(pre.columns)),
            convert_options=pacsv.ConvertOptions(include_columns=wanted, null_values=[""], strings_can_be_null=False),
        )
        units = pre.units
    out: dict[str, np.ndarray[Any, Any]] = {}
    for name in table.column_names:
        col = table.column(name)
        if pa.types.is_floating(col.type) or pa.types.is_integer(col.type):
            out[name] = col.cast(pa.float64()).fill_null(np.nan).to_numpy()
        else:
            out[name] = np.asarray(col.to_pylist(), dtype=object)
    return out, units


def read_track(path: str | Path) -> Track:
    """Reads a CSV/Parquet file into a :class:`Track`, whichever of these it is:

    - a solution (``schuler navigate``): ``t, lat_deg, lon_deg, alt, v_n, v_e, v_d,
      roll_deg, pitch_deg, yaw_deg`` and optionally ``q0..q3``;
    - a truth log (``schuler trajectory``, ``schuler imu simulate``): ``t, lat, lon`` (rad),
      ``alt``, ``v_n, v_e, v_d``, ``q0..q3`` and/or ``roll, pitch, yaw`` (rad);
    - a GNSS/RTK track: ``t, lat_deg, lon_deg, alt`` and optionally ``v_n, v_e, v_d``.

    Position is required; velocity if all three columns are there; attitude from ``q0..q3``,
    else from the Euler angles (rad, or ``*_deg``). ``lat``/``lon`` in rad are used when both
    spellings are present. Declared units are checked. Messages name the file."""
    p = Path(path)
    cols, units = _read_columns(p)
    comments, meta = _file_notes(p)

    def col(name: str, unit: str) -> FloatArray:
        _unit_ok(units, name, unit, p)
        a = cols[name]
        if a.dtype == object:
            raise ValueError(f"{p}: column {name!r} holds text; numbers expected")
        a = np.asarray(a, dtype=np.float64)
        if not np.all(np.isfinite(a)):
            i = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(f"{p}: column {name!r} at data row {i + 1} is {a[i]}; values must be finite")
        return a

    if "t" not in cols:
        raise ValueError(f"{p}: missing column 't' (time, s); track columns found: {list(cols)}")
    if all(c in cols for c in ("lat", "lon")):
        lat, lon = col("lat", "rad"), col("lon", "rad")
        kind = "truth"
    elif all(c in cols for c in ("lat_deg", "lon_deg")):
        lat, lon = np.radians(col("lat_deg", "deg")), np.radians(col("lon_deg", "deg"))
        kind = "solution" if "roll_deg" in cols or "q0" in cols else "track"
    else:
        raise ValueError(f"{p}: missing position columns: need lat, lon (rad) or lat_deg, lon_deg (deg), and alt (m); track columns found: {list(cols)}")
    if "alt" not in cols:
        raise ValueError(f"{p}: missing column 'alt' (height above the WGS84 ellipsoid, m); track columns found: {list(cols)}")
    alt = col("alt", "m")
    vel_cols = ("v_n", "v_e", "v_d")
    v_n = np.column_stack([col(c, "m/s") for c in vel_cols]) if all(c in cols for c in vel_cols) else None
    q_nb = None
    if all(f"q{i}" in cols for i in range(4)):
        q_nb = np.column_stack([col(f"q{i}", "1") for i in range(4)])
    else:
        from schuler.attitude import quat_from_euler

        if all(c in cols for c in ("roll", "pitch", "yaw")):
            q_nb = quat_from_euler(roll=col("roll", "rad"), pitch=col("pitch", "rad"), yaw=col("yaw", "rad"))
        elif all(c in cols for c in ("roll_deg", "pitch_deg", "yaw_deg")):
            q_nb = quat_from_euler(roll=np.radians(col("roll_deg", "deg")), pitch=np.radians(col("pitch_deg", "deg")),
                                   yaw=np.radians(col("yaw_deg", "deg")))  # fmt: skip
    base = Track(t=col("t", "s"), lat=lat, lon=lon, alt=alt, v_n=v_n, q_nb=q_nb, name=str(p), kind=kind, comments=comments, metadata=meta)
    return track(base)


def compare_files(
    solution_path: str | Path,
    reference_path: str | Path,
    *,
    windows: Sequence[tuple[float, float]] | None = None,
    every: float | None = None,
    max_gap: float | None = None,
    exact_epochs: bool = False,
) -> CompareResult:
    """:func:`compare` of two files read by :func:`read_track` (the solution interpolated to
    the reference's epochs); messages name the file."""
    sol = read_track(solution_path)
    ref = read_track(reference_path)
    return compare(sol, ref, windows=windows, every=every, max_gap=max_gap, exact_epochs=exact_epochs)
