"""IMU logs: CSV or Parquet files of gyro/accelerometer increments or sampled rates.

The format (columns, units, time base, the epoch row, gap rule) is specified in
``docs/file_formats.md``. In short:

* ``t`` (s, strictly increasing, any epoch); body axes forward-right-down;
* increments ``dtheta_x, dtheta_y, dtheta_z`` (rad) and ``dv_x, dv_y, dv_z`` (m/s) over the
  interval ``(t_{k-1}, t_k]`` ending at the row's ``t``; the first data row is the *epoch row*:
  it gives the start time and its increment fields are empty or 0 (the trajectory generator's
  spelling ``theta_x ...`` is accepted too); optional sub-sample columns ``dtheta0_x ...``;
* or rates ``w_x, w_y, w_z`` (rad/s) and ``f_x, f_y, f_z`` (m/s²) sampled at ``t`` (every row);
* optional ``alt_aiding`` (m, height above the ellipsoid at ``t``) for the altimeter-damped
  vertical channel, and optional truth columns ``lat, lon, alt, v_n, v_e, v_d, roll, pitch,
  yaw, q0..q3`` (rad, m, m/s).

Reading streams the file in chunks (Parquet row batches, Arrow's CSV block reader), so memory
stays bounded whatever the length. Every defect is refused with :class:`ImuLogError` naming the
column and the data row (1-based, the header not counted; for CSV also the file line): missing
columns, empty or unparseable values, NaN/inf, non-increasing time, gaps. Nothing is dropped.
"""

from __future__ import annotations

import csv
import itertools
import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pyarrow as pa  # type: ignore[import-untyped]
import pyarrow.csv as pacsv  # type: ignore[import-untyped]
import pyarrow.parquet as pq  # type: ignore[import-untyped]

from schuler._validate import FloatArray, as_array
from schuler.errors import SchulerError
from schuler.io._tables import (
    Format,
    TableWriter,
    file_format,
    parquet_units,
    read_csv_preamble,
)
from schuler.io.units import parse_unit

__all__ = [
    "AXES",
    "GAP_FACTOR",
    "TRUTH_COLUMNS",
    "COLUMN_UNITS",
    "ImuLogError",
    "ImuChunk",
    "ImuLog",
    "ImuLogReader",
    "open_imu_log",
    "read_imu_log",
    "write_imu_log",
]

AXES = ("x", "y", "z")
#: ISO 8601 date-time text (``2024-05-01T12:00:00.125Z``, a space for the T allowed).
_ISO_RE = re.compile(r"^\d{4}-\d{2}-\d{2}[T ]\d{2}:\d{2}")
_TZ_RE = re.compile(r"(Z|[+-]\d{2}:?\d{2})$")
#: A time step longer than GAP_FACTOR x the nominal interval is a gap.
GAP_FACTOR = 1.5
#: Default rows per chunk when streaming.
CHUNK_ROWS = 65_536
#: Optional truth columns (SI, rad), as written by ``schuler trajectory``.
TRUTH_COLUMNS = ("lat", "lon", "alt", "v_n", "v_e", "v_d", "roll", "pitch", "yaw", "q0", "q1", "q2", "q3")
_TRUTH_UNITS = {"lat": "rad", "lon": "rad", "alt": "m", "v_n": "m/s", "v_e": "m/s", "v_d": "m/s",
                "roll": "rad", "pitch": "rad", "yaw": "rad", "q0": "1", "q1": "1", "q2": "1", "q3": "1"}
_PREFIX_UNITS = {"dtheta": "rad", "theta": "rad", "dv": "m/s", "w": "rad/s", "f": "m/s^2"}
#: Units of the columns the reader knows (checked against any declared unit).
COLUMN_UNITS: dict[str, str] = {"t": "s", "alt_aiding": "m", **_TRUTH_UNITS}
for _p, _u in _PREFIX_UNITS.items():
    for _a in AXES:
        COLUMN_UNITS[f"{_p}_{_a}"] = _u

Source = Literal["increments", "rates"]

_DIM_TEXT = {"angle": "an angle", "rate": "an angular rate", "velocity": "a velocity", "accel": "a specific force",
             "time": "a time", "length": "a length", "none": "a plain number"}
#: Short column names of a column map; the kind (rate or increment) follows the unit.
_SHORT = {f"{g[0]}{a}": (g, a) for g in ("gyro", "accel") for a in AXES}
#: Keys of a units declaration that stand for several columns.
_UNIT_GROUPS = ("t", "time", "gyro", "accel")
#: Body axis (forward-right-down) of each axis letter of an ``axes`` spelling.
_AXIS_LETTERS = {"F": (0, 1.0), "B": (0, -1.0), "R": (1, 1.0), "L": (1, -1.0), "D": (2, 1.0), "U": (2, -1.0)}


def _axes_matrix(axes: str | Any | None, path: Path) -> FloatArray | None:
    """``c_bs`` (``v_b = c_bs @ v_s``, s the file's sensor axes, b forward-right-down) from
    three letters naming the body direction of the file's x, y, z (``"FLU"``, ``"RFU"``) or a
    3x3 rotation matrix; ``None`` for the identity (``"FRD"``). Mirrors are refused."""
    if axes is None:
        return None
    if isinstance(axes, str) and axes.strip().isalpha():
        word = axes.strip().upper()
        if len(word) != 3 or any(ch not in _AXIS_LETTERS for ch in word):
            raise ImuLogError(path, f"axes {axes!r}: give three letters from F/B (forward/back), R/L (right/left), D/U (down/up) naming "
                              "the body direction of the file's x, y and z axes, e.g. FRD (the format's own), FLU, RFU, or a 3x3 matrix")  # fmt: skip
        c = np.zeros((3, 3))
        for j, ch in enumerate(word):
            i, sign = _AXIS_LETTERS[ch]
            c[i, j] = sign
    else:
        try:
            if isinstance(axes, str):
                c = np.array([[float(x) for x in row.replace(",", " ").split()] for row in axes.split(";")], dtype=np.float64)
            else:
                c = np.asarray(axes, dtype=np.float64)
        except ValueError:
            raise ImuLogError(path, f"axes {axes!r}: a matrix is written row by row, 'a,b,c; d,e,f; g,h,i'") from None
        if c.shape != (3, 3) or not np.all(np.isfinite(c)):
            raise ImuLogError(path, f"axes: the matrix c_bs must be 3x3 and finite, got shape {c.shape}")
    if np.max(np.abs(c.T @ c - np.eye(3))) > 1e-6:
        raise ImuLogError(path, f"axes {axes!r}: c_bs is not a rotation (its columns must be orthonormal)")
    if np.linalg.det(c) < 0:
        raise ImuLogError(path, f"axes {axes!r} is a mirror image (left-handed): no rotation turns it into forward-right-down; "
                          "check the letters (e.g. FLU and RFU are right-handed, FRU is not) or negate one axis by its unit")  # fmt: skip
    return None if np.array_equal(c, np.eye(3)) else c


class ImuLogError(SchulerError, ValueError):
    """A defective IMU log. ``row`` is the 1-based data row (header not counted) or ``None``;
    ``column`` the offending column or ``None``."""

    def __init__(self, path: Path, message: str, *, row: int | None = None, column: str | None = None) -> None:
        super().__init__(f"{path}: {message}")
        self.path = path
        self.row = row
        self.column = column


def _unit_of(column: str) -> str | None:
    if column in COLUMN_UNITS:
        return COLUMN_UNITS[column]
    head, _, axis = column.rpartition("_")
    prefix = head.rstrip("0123456789")
    if axis in AXES and prefix in ("dtheta", "theta", "dv") and head[len(prefix) :].isdigit():
        return _PREFIX_UNITS[prefix]
    return None


def _num(x: Any) -> str:
    """Shortest round-trip text of a number (``repr(float)``, not NumPy's ``np.float64(...)``)."""
    return repr(float(x))


def _triplet(prefix: str, sub: int | None = None) -> list[str]:
    s = "" if sub is None else str(sub)
    return [f"{prefix}{s}_{a}" for a in AXES]


@dataclass
class ImuChunk:
    """A run of consecutive intervals of a log (``m`` intervals).

    Attributes
    ----------
    first_row : int
        Data row (1-based) whose ``t`` ends the first interval of the chunk (>= 2).
    t : ndarray, shape (m,)
        End time of each interval, s (the log's time base).
    dt : ndarray, shape (m,)
        Interval lengths ``t_k - t_{k-1}``, s.
    theta_b, dv_b : ndarray, shape (m, 3) or (m, k, 3) with sub-samples, or None
        Gyro (rad) and accelerometer (m/s) increments over each interval (increment logs).
    w_ib_b, f_ib_b : ndarray, shape (m + 1, 3), or None
        Sampled rates (rad/s, m/s²) at the m + 1 interval boundaries (rate logs): row 0 is the
        sample at the start of the first interval (the last sample of the previous chunk).
    alt_aiding : ndarray, shape (m,), or None
        Altimeter height at each interval end, m.
    truth : dict of ndarray, shape (m,)
        Truth columns at each interval end (SI, rad).
    """

    first_row: int
    t: FloatArray
    dt: FloatArray
    theta_b: FloatArray | None = None
    dv_b: FloatArray | None = None
    w_ib_b: FloatArray | None = None
    f_ib_b: FloatArray | None = None
    alt_aiding: FloatArray | None = None
    truth: dict[str, FloatArray] = field(default_factory=dict)
    flags: dict[str, Any] = field(default_factory=dict)
    """Status bits (uint8, ``schuler.imu.FLAG_*``) of each ``flags_*`` column at each interval end."""

    def __len__(self) -> int:
        return int(self.t.shape[0])


@dataclass
class ImuLog:
    """A whole log in memory (:func:`read_imu_log`): n + 1 rows, n intervals.

    ``t`` (n+1,) s; ``dt`` (n,) s; ``theta_b``/``dv_b`` (n, 3) or (n, k, 3) rad, m/s over each
    interval, or ``w_ib_b``/``f_ib_b`` (n+1, 3) rad/s, m/s² at every row; ``alt_aiding`` (n,)
    m at the interval ends; ``truth`` columns (n+1,) at every row; ``source`` says which input
    set was read; ``units`` the declared units; ``columns`` the file's columns."""

    t: FloatArray
    dt: FloatArray
    source: Source
    theta_b: FloatArray | None
    dv_b: FloatArray | None
    w_ib_b: FloatArray | None
    f_ib_b: FloatArray | None
    alt_aiding: FloatArray | None
    truth: dict[str, FloatArray]
    units: dict[str, str]
    columns: tuple[str, ...]
    time_resolution: float = 0.0
    """Resolution of the time values, s (float time: the spacing of the doubles at the largest
    |t|, 2.4e-7 s for Unix time; integer time: one count). Intervals are known to it only."""
    flags: dict[str, FloatArray] = field(default_factory=dict)
    """``flags_*`` status columns (uint8) at the interval ends."""

    def __len__(self) -> int:
        return int(self.dt.shape[0])


class ImuLogReader:
    """Streaming reader of an IMU log (CSV or Parquet by suffix); iterate for :class:`ImuChunk`.

    Parameters
    ----------
    path : str or Path
        ``.csv`` or ``.parquet`` / ``.pq`` file.
    source : {"increments", "rates"} or None
        Which input set to read when the file holds both; ``None`` prefers increments.
    subsamples : int
        Sub-samples per interval (k >= 2 reads the columns ``dtheta{j}_x ...``/``dv{j}_x ...``,
        j = 0..k-1, increment logs only).
    allow_gaps : bool
        Accept intervals longer than ``GAP_FACTOR`` x the nominal interval (the median of the
        intervals of the first chunk) instead of refusing them.
    chunk_rows : int
        Rows per chunk (Parquet batches; CSV blocks are sized to about this many rows).

    The constructor reads only the header / schema: missing columns, conflicting column sets
    and wrong declared units are refused at once; row defects when the chunk is read.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        source: Source | None = None,
        subsamples: int = 1,
        allow_gaps: bool = False,
        chunk_rows: int = CHUNK_ROWS,
        columns: Mapping[str, str] | None = None,
        units: Mapping[str, str] | None = None,
        axes: str | Any | None = None,
    ) -> None:
        self.path = Path(path)
        self.format: Format = file_format(self.path)
        if source not in (None, "increments", "rates"):
            raise ValueError(f"`source` must be 'increments', 'rates' or None, got {source!r}")
        if not (isinstance(subsamples, int) and subsamples >= 1):
            raise ValueError(f"`subsamples` must be an integer >= 1, got {subsamples!r}")
        if not (isinstance(chunk_rows, int) and chunk_rows >= 2):
            raise ValueError(f"`chunk_rows` must be an integer >= 2, got {chunk_rows!r}")
        self.allow_gaps = bool(allow_gaps)
        self.chunk_rows = chunk_rows
        self.subsamples = subsamples
        if not self.path.is_file():
            raise ImuLogError(self.path, "no such file")
        self._lines_before_data = 0
        self.num_rows: int | None = None
        self.comments: tuple[str, ...] = ()
        if self.format == "csv":
            try:
                pre = read_csv_preamble(self.path)
            except (ValueError, UnicodeDecodeError) as exc:
                raise ImuLogError(self.path, f"cannot read the CSV header: {exc}") from None
            if pre is None:
                raise ImuLogError(self.path, "the file is empty (no header row and no data rows)")
            file_columns: tuple[str, ...] = pre.columns
            file_units = dict(pre.units)
            self.comments = pre.comments
            self._lines_before_data = pre.lines_before_data
            self._first_values = pre.first_row
        else:
            try:
                pf = pq.ParquetFile(self.path)
            except (pa.ArrowException, OSError) as exc:
                raise ImuLogError(self.path, f"not a readable Parquet file: {exc}") from None
            self._schema = pf.schema_arrow
            file_columns = tuple(self._schema.names)
            try:
                file_units = parquet_units(self._schema)
            except ValueError as exc:
                raise ImuLogError(self.path, str(exc)) from None
            self.num_rows = pf.metadata.num_rows
            self._first_values = {}
        dup = sorted({c for c in file_columns if file_columns.count(c) > 1})
        if dup:
            raise ImuLogError(self.path, f"duplicate column names {dup}", column=dup[0])
        self.file_columns = file_columns
        self._map_columns(columns, units, file_units)
        self._choose_columns(source)
        self._resolve_units()
        self.c_bs = _axes_matrix(axes, self.path)
        if self.format == "parquet":
            for f in self._schema:
                c = self._canon.get(f.name)
                if c in self._needed and not (pa.types.is_floating(f.type) or pa.types.is_integer(f.type) or pa.types.is_null(f.type)
                                              or (c == "t" and pa.types.is_timestamp(f.type))):
                    raise ImuLogError(self.path, f"column {f.name!r} has type {f.type}; numbers (float64) expected", column=f.name)
        self._nominal_dt: float | None = None
        self.time_resolution = 0.0
        self._t_int: tuple[Any, float] | None = None  # (raw time values of the batch, factor to s)
        self._t_prev_int: Any = None  # raw time value of the previous batch's last row

    # -- header checks -------------------------------------------------------------------
    def _map_columns(self, columns: Mapping[str, str] | None, units: Mapping[str, str] | None, file_units: dict[str, str]) -> None:
        """Builds the canonical view of the header: ``columns`` maps canonical names (or the
        short ``gx gy gz ax ay az``) to file columns; a file column shadowed by a mapped one of
        the same canonical name is ignored. Units: the file's declarations (by file column) and
        the caller's (by canonical name, short name, or ``gyro``/``accel``/``t``) must agree."""
        user_units = {str(k).strip(): str(v) for k, v in (units or {}).items()}
        for k in user_units:
            if k not in _UNIT_GROUPS and k not in _SHORT and _unit_of(k) is None:
                raise ImuLogError(self.path, f"units: unknown column {k!r}; give units for t, gyro, accel, gx..az or a log column "
                                  "name such as w_x, dtheta_x, f_x, dv_x, lat")  # fmt: skip
        mapping = {str(k).strip(): str(v).strip() for k, v in (columns or {}).items()}
        for canon, fcol in mapping.items():
            if fcol not in self.file_columns:
                raise ImuLogError(self.path, f"column map {canon}={fcol}: the file has no column {fcol!r}; it has {list(self.file_columns)}", column=fcol)
            if canon not in _SHORT and _unit_of(canon) is None:
                raise ImuLogError(self.path, f"column map {canon}={fcol}: {canon!r} is not a log column; map t, gx gy gz, ax ay az, "
                                  "or a format name (dtheta_x, dv_x, w_x, f_x, alt_aiding, truth columns)")
        targets = list(mapping.values())
        dup = sorted({c for c in targets if targets.count(c) > 1})
        if dup:
            raise ImuLogError(self.path, f"column map: file column {dup[0]!r} is mapped twice", column=dup[0])
        # Short names: the kind (rate or increment) follows the declared unit.
        resolved: dict[str, str] = {}
        for canon, fcol in mapping.items():
            if canon in _SHORT:
                group, axis = _SHORT[canon]
                text = user_units.get(canon) or user_units.get(group) or file_units.get(fcol)
                dim = parse_unit(text, what=f"unit of {canon}").dimension if text else ("rate" if group == "gyro" else "accel")
                prefix = {("gyro", "rate"): "w", ("gyro", "angle"): "dtheta", ("accel", "accel"): "f", ("accel", "velocity"): "dv"}.get((group, dim))
                if prefix is None:
                    raise ImuLogError(self.path, f"column {fcol!r} mapped as {canon} is declared in {text!r}, a {dim}; a {group} column takes "
                                      + ("an angle rate (rad/s, deg/s, deg/h) or an angle increment (rad, deg)" if group == "gyro"
                                         else "a specific force (m/s^2, g, mg) or a velocity increment (m/s)"), column=fcol)  # fmt: skip
                resolved[f"{prefix}_{axis}"] = fcol
                if canon in user_units:
                    user_units[f"{prefix}_{axis}"] = user_units.pop(canon)
            else:
                resolved[canon] = fcol
        self.column_map = dict(resolved)
        self._canon = {fcol: canon for canon, fcol in resolved.items()}
        shadowed = [c for c in self.file_columns if c in resolved and c not in self._canon]
        view = []
        for c in self.file_columns:
            if c in self._canon:
                view.append(self._canon[c])
            elif c not in shadowed:
                self._canon[c] = c
                view.append(c)
        self.columns: tuple[str, ...] = tuple(view)
        self._file_of = {canon: fcol for fcol, canon in self._canon.items()}
        self._file_units = {self._canon[f]: u for f, u in file_units.items() if f in self._canon}
        self._user_units = user_units

    def _resolve_units(self) -> None:
        """The unit of every column read: the caller's and the file's declarations must agree;
        each must have the column's dimension; undeclared columns are in the format's unit."""
        self.units: dict[str, str] = {}
        self._factor: dict[str, float] = {}
        self.time_unit = parse_unit("s")
        used: set[str] = set()
        for c in self._needed:
            group = "t" if c == "t" else ("gyro" if c in self._gyro_cols else "accel" if c in self._accel_cols else None)
            # the most specific declaration wins: the column, its short name (gx..az), its group
            keys = [c] + ([f"{group[0]}{c[-1]}", group] if group in ("gyro", "accel") else []) + (["t", "time"] if c == "t" else [])
            key = next((k for k in keys if k in self._user_units), None)
            user = self._user_units[key] if key is not None else None
            if key is not None:
                used.add(key)
            filed = self._file_units.get(c)
            where = f"column {self._file_of.get(c, c)!r}" + (f" (as {c})" if self._file_of.get(c, c) != c else "")
            try:
                u_user = parse_unit(user, what=f"the unit given for {where}") if user is not None else None
                u_file = parse_unit(filed, what=f"the unit the file declares for {where}") if filed is not None else None
            except ValueError as exc:
                raise ImuLogError(self.path, str(exc), column=c) from None
            if u_user is not None and u_file is not None and (u_user.dimension, u_user.factor, u_user.iso) != (u_file.dimension, u_file.factor, u_file.iso):
                raise ImuLogError(self.path, f"conflicting units for {where}: the file declares {filed!r}, the units given say {user!r}; "
                                  "declare one (remove the file's declaration or give the same unit)", column=c)  # fmt: skip
            unit = u_user or u_file
            expected = _unit_of(c)
            if unit is None or expected is None:
                continue
            want = parse_unit(expected)
            if unit.dimension != want.dimension:
                hint = ""
                if c in self._gyro_cols or c in self._accel_cols:
                    hint = "; rates go in w_*/f_* columns, increments in dtheta_*/dv_* (or map the column as gx..az, whose kind follows the unit)"
                raise ImuLogError(self.path, f"{where} is declared in {unit.text!r}, {_DIM_TEXT[unit.dimension]}, but it holds "
                                  f"{_DIM_TEXT[want.dimension]} (unit {expected!r}){hint}", column=c)  # fmt: skip
            self.units[c] = unit.text
            if c == "t":
                self.time_unit = unit
            elif unit.factor != 1.0:
                self._factor[c] = unit.factor
        unused = sorted(set(self._user_units) - used)
        if unused:
            # A unit for a column that is not read would be silently without effect.
            raise ImuLogError(self.path, f"units were given for {unused}, which this log does not read: it reads {self._needed} "
                              f"({self.source}); check the names (gyro, accel, gx..az, or the columns read)")  # fmt: skip

    def _choose_columns(self, source: Source | None) -> None:
        cols = set(self.columns)
        have = {p: all(c in cols for c in _triplet(p)) for p in ("dtheta", "theta", "dv", "w", "f")}
        inc_gyro = [p for p in ("dtheta", "theta") if have[p]]
        if len(inc_gyro) == 2:
            raise ImuLogError(self.path, "both dtheta_x/y/z and theta_x/y/z are present; keep one spelling of the gyro increments")
        has_inc = bool(inc_gyro) and have["dv"]
        has_rate = have["w"] and have["f"]
        accepted = ("accepted column sets: increments {t, dtheta_x, dtheta_y, dtheta_z, dv_x, dv_y, dv_z} "
                    "(or theta_x/y/z for dtheta_x/y/z), or rates {t, w_x, w_y, w_z, f_x, f_y, f_z}")
        if "t" not in cols:
            raise ImuLogError(self.path, f"missing column 't' (time, s); {accepted}; the file has {list(self.columns)}", column="t")
        want: Source
        if source == "increments" or (source is None and has_inc):
            want = "increments"
        elif source == "rates" or (source is None and has_rate):
            want = "rates"
        else:
            # Name what is missing from the closest set.
            gyro = inc_gyro[0] if inc_gyro else "dtheta"
            inc_missing = [c for c in _triplet(gyro) + _triplet("dv") if c not in cols]
            rate_missing = [c for c in _triplet("w") + _triplet("f") if c not in cols]
            raise ImuLogError(
                self.path,
                f"missing columns: {inc_missing} for increments, or {rate_missing} for rates; {accepted}; the file has {list(self.columns)}",
                column=(inc_missing if len(inc_missing) <= len(rate_missing) else rate_missing)[0],
            )
        if want == "increments" and not has_inc:
            gyro = inc_gyro[0] if inc_gyro else "dtheta"
            missing = [c for c in _triplet(gyro) + _triplet("dv") if c not in cols]
            raise ImuLogError(self.path, f"missing columns {missing} for source='increments'; {accepted}", column=missing[0])
        if want == "rates" and not has_rate:
            missing = [c for c in _triplet("w") + _triplet("f") if c not in cols]
            raise ImuLogError(self.path, f"missing columns {missing} for source='rates'; {accepted}", column=missing[0])
        self.source: Source = want
        k = self.subsamples
        if want == "increments":
            self.gyro_prefix = inc_gyro[0]
            if k == 1:
                self._gyro_cols = _triplet(self.gyro_prefix)
                self._accel_cols = _triplet("dv")
            else:
                self._gyro_cols = [c for j in range(k) for c in _triplet(self.gyro_prefix, j)]
                self._accel_cols = [c for j in range(k) for c in _triplet("dv", j)]
                missing = [c for c in self._gyro_cols + self._accel_cols if c not in cols]
                if missing:
                    raise ImuLogError(self.path, f"subsamples={k} needs the sub-sample columns {missing}", column=missing[0])
        else:
            if k != 1:
                raise ImuLogError(self.path, f"subsamples={k} needs increment sub-sample columns; a rate log has one sample per row")
            self.gyro_prefix = "w"
            self._gyro_cols = _triplet("w")
            self._accel_cols = _triplet("f")
        self.has_alt_aiding = "alt_aiding" in cols
        self.truth_columns: tuple[str, ...] = tuple(c for c in TRUTH_COLUMNS if c in cols)
        # Per-sensor status bits (schuler.imu.FLAG_*), as `schuler imu simulate` writes them.
        self.flag_columns: tuple[str, ...] = tuple(c for c in self.columns if c.startswith("flags_"))
        self._needed = ["t", *self._gyro_cols, *self._accel_cols, *self.flag_columns]
        if self.has_alt_aiding:
            self._needed.append("alt_aiding")
        self._needed.extend(self.truth_columns)
        self.ignored_columns: tuple[str, ...] = tuple(c for c in self.file_columns if self._canon.get(c) not in self._needed)

    # -- row reading ---------------------------------------------------------------------
    def _where(self, row: int) -> str:
        """``data row N`` (1-based), with the file line for CSV."""
        if self.format == "csv":
            return f"data row {row} (line {row + self._lines_before_data})"
        return f"data row {row}"

    def _raw_batches(self) -> Iterator[tuple[int, dict[str, pa.Array]]]:
        """(0-based index of the first row, {column: Arrow array}) per batch."""
        start = 0
        if self.format == "parquet":
            pf = pq.ParquetFile(self.path)
            try:
                for b in pf.iter_batches(batch_size=self.chunk_rows, columns=[self._file_of[c] for c in self._needed]):
                    yield start, {c: b.column(self._file_of[c]) for c in self._needed}
                    start += b.num_rows
            except pa.ArrowException as exc:
                raise ImuLogError(self.path, f"cannot read the Parquet data after {self._where(start)}: {exc}", row=start + 1) from None
            return
        needed_files = [self._file_of[c] for c in self._needed]
        types = {c: (pa.float64() if c in needed_files else pa.string()) for c in self.file_columns}
        types[self._file_of["t"]] = self._csv_time_type()
        ro = pacsv.ReadOptions(
            skip_rows=self._lines_before_data,
            column_names=list(self.file_columns),
            block_size=max(1 << 16, self.chunk_rows * 16 * len(self.file_columns)),
            use_threads=True,
        )
        co = pacsv.ConvertOptions(column_types=types, null_values=[""], strings_can_be_null=False,
                                  include_columns=needed_files, timestamp_parsers=[pacsv.ISO8601])
        # A blank line inside the data is refused (a row of empty values: a damaged file);
        # blank lines at the very end (as editors leave them) are dropped below.
        po = pacsv.ParseOptions(ignore_empty_lines=False)
        trailing = self._trailing_blank_lines()
        # Pieces are held back until more than `trailing` rows follow them, so the rows of the
        # trailing blank lines (all null) can be cut at the end even across piece boundaries.
        held: list[tuple[int, pa.RecordBatch]] = []
        held_rows = 0
        names = {c: self._file_of[c] for c in self._needed}
        try:
            reader = pacsv.open_csv(self.path, read_options=ro, convert_options=co, parse_options=po)
            for b in reader:
                # CSV blocks are sized in bytes: cut them to at most chunk_rows rows.
                for off in range(0, b.num_rows, self.chunk_rows):
                    piece = b.slice(off, self.chunk_rows)
                    held.append((start, piece))
                    held_rows += piece.num_rows
                    start += piece.num_rows
                    while held and held_rows - held[0][1].num_rows >= trailing:
                        first, out = held.pop(0)
                        held_rows -= out.num_rows
                        yield first, {c: out.column(f) for c, f in names.items()}
        except pa.ArrowInvalid as exc:
            self._diagnose_csv(start, str(exc))
        if held:
            first = held[0][0]
            tail = pa.Table.from_batches([p for _, p in held]).combine_chunks()
            n = tail.num_rows
            drop = 0
            while drop < min(trailing, n) and all(not tail.column(f)[n - 1 - drop].is_valid for f in names.values()):
                drop += 1
            tail = tail.slice(0, n - drop)
            yield first, {c: tail.column(f).combine_chunks() for c, f in names.items()}

    def _trailing_blank_lines(self) -> int:
        """Number of blank lines at the end of a CSV file (after the last newline-ended row)."""
        with self.path.open("rb") as fh:
            fh.seek(0, 2)
            size = fh.tell()
            fh.seek(max(0, size - 4096))
            tail = fh.read()
        lines = tail.split(b"\n")
        if lines and lines[-1].strip(b"\r") == b"":
            lines = lines[:-1]  # the newline ending the last line
        k = 0
        # only empty lines: Arrow reads them as rows of nulls (a line of spaces is a malformed row)
        while k < len(lines) and lines[len(lines) - 1 - k].strip(b"\r") == b"":
            k += 1
        return k

    def _diagnose_csv(self, rows_done: int, arrow_message: str) -> None:
        """Finds the first malformed row at or after data row ``rows_done + 1`` (slow path,
        only on failure) and raises an error naming it."""
        index = {c: i for i, c in enumerate(self.file_columns)}
        with self.path.open("r", encoding="utf-8-sig", newline="") as fh:
            lines = itertools.islice(fh, self._lines_before_data + rows_done, None)
            for k, line in enumerate(lines):
                row = rows_done + 1 + k
                fields = next(csv.reader([line]), [])
                if len(fields) != len(self.file_columns):
                    raise ImuLogError(self.path, f"{self._where(row)} has {len(fields)} fields, the header has {len(self.file_columns)}: {line.rstrip()!r}", row=row)
                for c in self._needed:
                    v = fields[index[self._file_of[c]]]
                    if v == "":
                        continue
                    try:
                        pa.array([v]).cast(self._csv_time_type() if c == "t" else pa.float64())
                    except pa.ArrowInvalid:
                        what = ("an ISO 8601 time" if self.time_unit.iso else "an integer count of ns") if c == "t" and self._csv_time_type() != pa.float64() else "a number"
                        raise ImuLogError(self.path, f"column {self._file_of[c]!r} at {self._where(row)}: cannot parse {v!r} as {what}", row=row, column=c) from None
        raise ImuLogError(self.path, f"cannot parse the CSV data after {self._where(rows_done)}: {arrow_message}", row=rows_done + 1)

    def _numeric(self, start: int, raw: dict[str, pa.Array], epoch_nullable: Sequence[str]) -> dict[str, FloatArray]:
        """float64 NumPy columns; refuses nulls (empty fields) except in ``epoch_nullable`` on
        data row 1, and NaN/inf, naming the first offending row and column."""
        out: dict[str, FloatArray] = {}
        first_bad: tuple[int, str, str] | None = None
        self._t_int = None
        for c in self._needed:
            a = raw[c]
            if isinstance(a, pa.ChunkedArray):
                a = a.combine_chunks()
            if c == "t" and (pa.types.is_timestamp(a.type) or pa.types.is_integer(a.type)):
                # Integer time (ns/us/ms counts, timestamps): intervals exact in int64.
                factor = 1e-9 if pa.types.is_timestamp(a.type) else self.time_unit.factor
                ints = a.cast(pa.timestamp("ns", tz=a.type.tz)).cast(pa.int64()) if pa.types.is_timestamp(a.type) else a.cast(pa.int64())
                self._t_int = (ints.fill_null(0).to_numpy(zero_copy_only=False), factor)
                a = pa.array(self._t_int[0].astype(np.float64) * factor, mask=~ints.is_valid().to_numpy(zero_copy_only=False))
            if pa.types.is_null(a.type):
                a = pa.nulls(len(a), pa.float64())
            elif not pa.types.is_float64(a.type):
                a = a.cast(pa.float64())
            valid = a.is_valid().to_numpy(zero_copy_only=False)
            vals = a.fill_null(0.0).to_numpy(zero_copy_only=False).astype(np.float64, copy=False) if a.null_count else a.to_numpy(zero_copy_only=False)
            bad_null = ~valid
            if start == 0 and c in epoch_nullable and len(bad_null):
                bad_null = bad_null.copy()
                bad_null[0] = False
                if not valid[0]:
                    vals = vals.copy()
                    vals[0] = math.nan if c == "alt_aiding" else 0.0
            if bad_null.any():
                i = int(np.argmax(bad_null))
                if first_bad is None or start + i + 1 < first_bad[0]:
                    first_bad = (start + i + 1, c, "is empty (null); every value is required")
            check = vals if not (start == 0 and c == "alt_aiding") else vals[1:]
            fin = np.isfinite(check)
            if not fin.all():
                i = int(np.argmin(fin)) + (0 if check is vals else 1)
                if first_bad is None or start + i + 1 < first_bad[0]:
                    first_bad = (start + i + 1, c, f"is {_num(vals[i])}; values must be finite")
            if c == "t" and self._t_int is None:
                # Float time: its resolution limits every interval (Unix seconds: 2.4e-7 s).
                self.time_resolution = max(self.time_resolution, float(np.spacing(np.max(np.abs(vals)))) * self.time_unit.factor if len(vals) else 0.0)
                if self.time_unit.factor != 1.0:
                    # intervals from the unscaled values (exact for whole ms or us below 2^53)
                    self._t_int = (vals, self.time_unit.factor)
                    vals = vals * self.time_unit.factor
            elif c == "t" and self._t_int is not None:
                self.time_resolution = max(self.time_resolution, self._t_int[1])
            elif c in self._factor:
                vals = vals * self._factor[c]
            out[c] = vals
        if first_bad is not None:
            row, c, what = first_bad
            raise ImuLogError(self.path, f"column {self._file_of.get(c, c)!r} at {self._where(row)} {what}", row=row, column=c)
        return out

    def _csv_time_type(self) -> pa.DataType:
        """Arrow type of the CSV time column: timestamps for ISO 8601 text (declared ``iso`` or
        recognised in data row 1), int64 for integer counts of ms/us/ns, else float64."""
        first = self._first_values.get(self._file_of["t"], "").strip()
        looks_iso = bool(_ISO_RE.match(first))
        if self.time_unit.iso or looks_iso:
            if not self.time_unit.iso:
                self.time_unit = parse_unit("iso")
                self.units["t"] = "iso"
            return pa.timestamp("ns", tz="UTC") if _TZ_RE.search(first) else pa.timestamp("ns")
        if self.time_unit.factor < 1e-6 and re.fullmatch(r"[-+]?\d+", first):
            return pa.int64()  # ns: Unix ns (1.7e18) exceed a double's 2^53 integers; ms and us do not
        return pa.float64()

    def _check_epoch_row(self, cols: dict[str, FloatArray]) -> None:
        if self.source != "increments":
            return
        for c in self._gyro_cols + self._accel_cols:
            if cols[c][0] != 0.0:
                raise ImuLogError(
                    self.path,
                    f"column {c!r} at {self._where(1)} is {_num(cols[c][0])}, but data row 1 is the epoch row: the increments of a row cover "
                    "the interval ending at its t, so the first row only gives the start time and its increment fields must be "
                    "empty or 0 (prepend a row with the start time and zero increments)",
                    row=1,
                    column=c,
                )

    def _check_time(self, start: int, t_prev: float | None, t: FloatArray) -> FloatArray:
        """dt of every row of the batch (against the previous row); refuses non-increasing time
        and gaps. Returns dt aligned with ``t`` (NaN for data row 1). Integer time gives
        intervals exact to the count."""
        full = t if t_prev is None else np.concatenate(([t_prev], t))
        dt = np.diff(full)
        if self._t_int is not None:
            raw, factor = self._t_int  # int64 counts or unscaled float time
            rfull = raw if self._t_prev_int is None else np.concatenate((np.asarray([self._t_prev_int], dtype=raw.dtype), raw))
            if len(rfull) == len(full):
                dt = np.diff(rfull).astype(np.float64) * factor
            self._t_prev_int = raw[-1] if len(raw) else self._t_prev_int
        offset = 2 if t_prev is None else 1  # data row (1-based) of dt[0] minus start
        bad = ~(dt > 0.0)
        if bad.any():
            i = int(np.argmax(bad))
            row = start + i + offset
            a, b = full[i], full[i + 1]
            kind = "repeated" if a == b else "goes backwards"
            raise ImuLogError(
                self.path,
                f"time must increase strictly: t = {_num(b)} s at {self._where(row)} follows t = {_num(a)} s at {self._where(row - 1)} ({kind})",
                row=row,
                column="t",
            )
        if self._nominal_dt is None and dt.size:
            self._nominal_dt = float(np.median(dt))
        if not self.allow_gaps and self._nominal_dt is not None and dt.size:
            limit = GAP_FACTOR * self._nominal_dt
            gap = dt > limit
            if gap.any():
                i = int(np.argmax(gap))
                row = start + i + offset
                raise ImuLogError(
                    self.path,
                    f"gap at {self._where(row)}: t jumps from {_num(full[i])} s ({self._where(row - 1)}) to {_num(full[i + 1])} s, "
                    f"dt = {_num(dt[i])} s is more than {GAP_FACTOR} x the nominal interval {self._nominal_dt!r} s "
                    "(median of the first chunk); pass allow_gaps=True (--allow-gaps) to accept it",
                    row=row,
                    column="t",
                )
        return dt if t_prev is not None else np.concatenate(([math.nan], dt))

    def __iter__(self) -> Iterator[ImuChunk]:
        self._nominal_dt = None
        self._t_prev_int = None
        k = self.subsamples
        epoch_nullable = [*self._gyro_cols, *self._accel_cols] if self.source == "increments" else []
        if self.has_alt_aiding:
            epoch_nullable.append("alt_aiding")
        t_prev: float | None = None
        carry_w: FloatArray | None = None
        carry_f: FloatArray | None = None
        seen = 0
        for start, raw in self._raw_batches():
            n = len(raw["t"])
            if n == 0:
                continue
            cols = self._numeric(start, raw, epoch_nullable)
            if start == 0:
                self._check_epoch_row(cols)
            dt = self._check_time(start, t_prev, cols["t"])
            seen = start + n
            sl = slice(1, None) if start == 0 else slice(None)
            t_end = cols["t"][sl]
            t_prev = float(cols["t"][-1])
            g = np.column_stack([cols[c] for c in self._gyro_cols])
            a = np.column_stack([cols[c] for c in self._accel_cols])
            if self.c_bs is not None:  # v_b = c_bs v_s for every triad (and sub-sample)
                g = (g.reshape(-1, 3) @ self.c_bs.T).reshape(g.shape)
                a = (a.reshape(-1, 3) @ self.c_bs.T).reshape(a.shape)
            chunk = ImuChunk(first_row=start + (2 if start == 0 else 1), t=t_end, dt=dt[sl])
            if self.source == "increments":
                g, a = g[sl], a[sl]
                shape = (len(t_end), 3) if k == 1 else (len(t_end), k, 3)
                chunk.theta_b, chunk.dv_b = g.reshape(shape), a.reshape(shape)
            else:
                if carry_w is not None and carry_f is not None:
                    g, a = np.vstack([carry_w, g]), np.vstack([carry_f, a])
                carry_w, carry_f = g[-1:], a[-1:]
                chunk.w_ib_b, chunk.f_ib_b = g, a
            if self.has_alt_aiding:
                chunk.alt_aiding = cols["alt_aiding"][sl]
            chunk.truth = {c: cols[c][sl] for c in self.truth_columns}
            chunk.flags = {c: cols[c][sl].astype(np.uint8) for c in self.flag_columns}
            if start == 0:
                self.epoch = {"t": float(cols["t"][0]), **{c: float(cols[c][0]) for c in self.truth_columns}}
            if len(chunk):
                yield chunk
        if seen == 0:
            raise ImuLogError(self.path, "the file has a header but no data rows")
        if seen == 1:
            raise ImuLogError(self.path, "the file has a single data row (the epoch row); at least 2 rows (one interval) are needed", row=1)

    def end_time_hint(self) -> float | None:
        """``t`` of the last data row, cheaply, for progress display: from the last line of a
        CSV file or the last row group of a Parquet file; ``None`` if it cannot be read. Not
        checked: the rows are checked when read."""
        try:
            if self.format == "parquet":
                pf = pq.ParquetFile(self.path)
                if pf.num_row_groups == 0:
                    return None
                col = pf.read_row_group(pf.num_row_groups - 1, columns=["t"]).column("t")
                return float(col[len(col) - 1].as_py()) if len(col) else None
            index = self.columns.index("t")
            with self.path.open("rb") as fh:
                fh.seek(0, 2)
                size = fh.tell()
                fh.seek(max(0, size - 65536))
                tail = fh.read().decode("utf-8", errors="replace").splitlines()
            for line in reversed(tail):
                if line.strip():
                    return float(next(csv.reader([line]))[index])
        except (ValueError, IndexError, TypeError, OSError, pa.ArrowException):
            return None
        return None

    def read_epoch(self) -> dict[str, float]:
        """``t`` and the truth columns of data row 1 (reads the first two rows only, so a
        defect further down is met when the rows are read, not here)."""
        size = self.chunk_rows
        self.chunk_rows = 2
        try:
            for _ in self:
                break
        finally:
            self.chunk_rows = size
        if not hasattr(self, "epoch"):
            raise ImuLogError(self.path, "the file has a header but no data rows")
        return dict(self.epoch)


def open_imu_log(path: str | Path, **kwargs: Any) -> ImuLogReader:
    """A streaming :class:`ImuLogReader` (see its parameters)."""
    return ImuLogReader(path, **kwargs)


def read_imu_log(path: str | Path, **kwargs: Any) -> ImuLog:
    """Reads and checks a whole IMU log into memory (small logs, tests); keyword arguments as
    :class:`ImuLogReader`. Raises :class:`ImuLogError` for a defective file."""
    r = ImuLogReader(path, **kwargs)
    chunks = list(r)
    cat = lambda xs: np.concatenate(xs) if xs else np.empty(0)  # noqa: E731
    t = np.concatenate(([r.epoch["t"]], cat([c.t for c in chunks])))
    truth = {c: np.concatenate(([r.epoch[c]], cat([ch.truth[c] for ch in chunks]))) for c in r.truth_columns}
    theta = dv = w = f = None
    if r.source == "increments":
        theta = np.concatenate([c.theta_b for c in chunks if c.theta_b is not None])
        dv = np.concatenate([c.dv_b for c in chunks if c.dv_b is not None])
    else:
        w = np.concatenate([chunks[0].w_ib_b[:1]] + [c.w_ib_b[1:] for c in chunks])  # type: ignore[index]
        f = np.concatenate([chunks[0].f_ib_b[:1]] + [c.f_ib_b[1:] for c in chunks])  # type: ignore[index]
    alt = cat([c.alt_aiding for c in chunks]) if r.has_alt_aiding else None  # type: ignore[misc]
    flags = {c: np.concatenate([ch.flags[c] for ch in chunks]) for c in r.flag_columns}
    return ImuLog(t=t, dt=cat([c.dt for c in chunks]), source=r.source, theta_b=theta, dv_b=dv, w_ib_b=w, f_ib_b=f,
                  alt_aiding=alt, truth=truth, units=dict(r.units), columns=r.columns, time_resolution=r.time_resolution, flags=flags)


def write_imu_log(
    path: str | Path,
    *,
    t: Any,
    theta_b: Any = None,
    dv_b: Any = None,
    w_ib_b: Any = None,
    f_ib_b: Any = None,
    alt_aiding: Any = None,
    extra: Mapping[str, Any] | None = None,
    extra_units: Mapping[str, str] | None = None,
    comments: Sequence[str] = (),
    metadata: Mapping[str, str] | None = None,
) -> Path:
    """Writes an IMU log (CSV or Parquet by suffix) in the format of ``docs/file_formats.md``.

    Parameters
    ----------
    t : array_like, shape (N,)
        Row times, s, strictly increasing.
    theta_b, dv_b : array_like, shape (N - 1, 3)
        Gyro (rad) and accelerometer (m/s) increments over ``(t_{k-1}, t_k]``, k = 1..N-1;
        written as ``dtheta_*``/``dv_*`` with the epoch row 0 holding zeros. Or:
    w_ib_b, f_ib_b : array_like, shape (N, 3)
        Rates (rad/s) and specific forces (m/s²) sampled at ``t``, written as ``w_*``/``f_*``.
    alt_aiding : array_like, shape (N,) or (N - 1,), optional
        Altimeter height, m; with N - 1 values (the interval ends) row 0 is left empty.
    extra : mapping of name -> array_like (N,), optional
        Further columns (e.g. truth ``lat``, ``lon`` in rad), written after the others, in
        their own dtype (float64, or e.g. uint8 flags).
    extra_units : mapping of name -> unit, optional
        Units of extra columns the format does not know (known ones get theirs).
    comments, metadata
        CSV ``#`` comment lines / Parquet schema metadata (``metadata`` goes to both).
    """
    tt = as_array("t", t)
    if tt.ndim != 1 or tt.size < 2:
        raise ValueError(f"`t` must have shape (N,) with N >= 2, got {tt.shape}")
    if not np.all(np.diff(tt) > 0):
        i = int(np.argmax(~(np.diff(tt) > 0)))
        raise ValueError(f"`t` must increase strictly, got t[{i + 1}] = {_num(tt[i + 1])} after t[{i}] = {_num(tt[i])}")
    n = tt.size
    cols: dict[str, Any] = {"t": tt}
    inc = theta_b is not None or dv_b is not None
    rate = w_ib_b is not None or f_ib_b is not None
    if inc == rate:
        raise ValueError("give either `theta_b` and `dv_b` (increments) or `w_ib_b` and `f_ib_b` (rates)")
    if inc:
        if theta_b is None or dv_b is None:
            raise ValueError("increments need both `theta_b` (rad) and `dv_b` (m/s)")
        for name, prefix, v in (("theta_b", "dtheta", theta_b), ("dv_b", "dv", dv_b)):
            arr = as_array(name, v, (3,))
            if arr.shape != (n - 1, 3):
                raise ValueError(f"`{name}` must have shape (N - 1, 3) = ({n - 1}, 3) for N = {n} times, got {arr.shape}")
            full = np.vstack([np.zeros((1, 3)), arr])
            for i, c in enumerate(_triplet(prefix)):
                cols[c] = full[:, i]
    else:
        if w_ib_b is None or f_ib_b is None:
            raise ValueError("rates need both `w_ib_b` (rad/s) and `f_ib_b` (m/s²)")
        for name, prefix, v in (("w_ib_b", "w", w_ib_b), ("f_ib_b", "f", f_ib_b)):
            arr = as_array(name, v, (3,))
            if arr.shape != (n, 3):
                raise ValueError(f"`{name}` must have shape (N, 3) = ({n}, 3), got {arr.shape}")
            for i, c in enumerate(_triplet(prefix)):
                cols[c] = arr[:, i]
    if alt_aiding is not None:
        alt = as_array("alt_aiding", alt_aiding)
        if alt.shape == (n,):
            cols["alt_aiding"] = alt
        elif alt.shape == (n - 1,):
            cols["alt_aiding"] = pa.array(np.concatenate(([0.0], alt)), mask=np.arange(n) == 0, type=pa.float64())
        else:
            raise ValueError(f"`alt_aiding` must have shape (N,) or (N - 1,) = ({n},) or ({n - 1},), got {alt.shape}")
    for name, v in (extra or {}).items():
        if name in cols:
            raise ValueError(f"extra column {name!r} clashes with a log column")
        arr = np.asarray(v)
        if arr.shape != (n,):
            raise ValueError(f"extra column {name!r} must have shape ({n},), got {arr.shape}")
        cols[name] = arr
    units = {c: u for c in cols if (u := _unit_of(c)) is not None}
    for c, u in (extra_units or {}).items():
        units.setdefault(c, u)
    dtypes = {c: np.asarray(v).dtype for c, v in cols.items() if not isinstance(v, pa.Array) and np.asarray(v).dtype != np.float64}
    with TableWriter(path, list(cols), units=units, comments=comments, metadata=metadata, dtypes=dtypes) as w:
        w.write(cols)
    return Path(path)
