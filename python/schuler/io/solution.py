"""Navigation solution files (CSV or Parquet by suffix), written chunk by chunk.

Columns (``docs/file_formats.md``): ``t`` (s, the IMU log's time base), ``lat_deg``, ``lon_deg``
(geodetic, degrees), ``alt`` (m above the WGS84 ellipsoid), ``v_n, v_e, v_d`` (NED velocity
relative to the earth, m/s), ``roll_deg, pitch_deg, yaw_deg`` (intrinsic Z-Y-X Euler angles of
``c_nb``, degrees) and, unless disabled, ``q0, q1, q2, q3`` (``q_nb``, scalar first,
``v_n = q_nb ⊗ v_b ⊗ q_nb*``). Degrees appear only here, at the file edge, always suffixed.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from schuler._validate import FloatArray, as_array
from schuler.attitude import euler_from_quat
from schuler.io._tables import TableWriter, read_table

__all__ = ["SOLUTION_COLUMNS", "QUATERNION_COLUMNS", "SOLUTION_UNITS", "SolutionWriter", "write_solution", "read_solution"]

SOLUTION_COLUMNS = ("t", "lat_deg", "lon_deg", "alt", "v_n", "v_e", "v_d", "roll_deg", "pitch_deg", "yaw_deg")
QUATERNION_COLUMNS = ("q0", "q1", "q2", "q3")
SOLUTION_UNITS = {"t": "s", "lat_deg": "deg", "lon_deg": "deg", "alt": "m", "v_n": "m/s", "v_e": "m/s", "v_d": "m/s",
                  "roll_deg": "deg", "pitch_deg": "deg", "yaw_deg": "deg", "q0": "1", "q1": "1", "q2": "1", "q3": "1"}


class SolutionWriter:
    """Streams solution rows to ``path`` (``.csv`` or ``.parquet``).

    Written to a temporary file beside ``path`` and moved into place on success; on an error
    any previous ``path`` is kept (``keep_partial=True`` keeps the rows written so far as
    ``NAME.partial.SUFFIX``).

    Parameters
    ----------
    path : str or Path
    quaternion : bool
        Also write ``q0..q3`` (``q_nb``, scalar first).
    comments, metadata
        CSV ``#`` lines / Parquet schema metadata (``metadata`` goes to both), e.g. the
        initial state and the mechanization options.
    """

    def __init__(self, path: str | Path, *, quaternion: bool = True, comments: tuple[str, ...] = (),
                 metadata: Mapping[str, str] | None = None, keep_partial: bool = False) -> None:
        self.quaternion = bool(quaternion)
        cols = SOLUTION_COLUMNS + (QUATERNION_COLUMNS if self.quaternion else ())
        self._w = TableWriter(path, cols, units=SOLUTION_UNITS, comments=comments, metadata=metadata, arg="out",
                              keep_partial=keep_partial)
        self.path = self._w.path

    @property
    def rows(self) -> int:
        """Rows written so far."""
        return self._w.rows

    def write(self, *, t: Any, lat: Any, lon: Any, alt: Any, v_n: Any, q_nb: Any,
              roll: Any = None, pitch: Any = None, yaw: Any = None) -> None:
        """Appends m rows: ``t`` (m,) s, ``lat``/``lon`` (m,) rad, ``alt`` (m,) m, ``v_n``
        (m, 3) m/s NED, ``q_nb`` (m, 4) scalar first; ``roll, pitch, yaw`` (m,) rad, computed
        from ``q_nb`` by :func:`schuler.attitude.euler_from_quat` when not given."""
        tt = as_array("t", t).reshape(-1)
        m = tt.shape[0]
        q = as_array("q_nb", q_nb, (4,)).reshape(-1, 4)
        v = as_array("v_n", v_n, (3,)).reshape(-1, 3)
        lat_a, lon_a, alt_a = (as_array(n, x).reshape(-1) for n, x in (("lat", lat), ("lon", lon), ("alt", alt)))
        for name, arr in (("lat", lat_a), ("lon", lon_a), ("alt", alt_a), ("v_n", v), ("q_nb", q)):
            if arr.shape[0] != m:
                raise ValueError(f"`{name}` must have {m} rows (the length of `t`), got {arr.shape[0]}")
        if roll is None or pitch is None or yaw is None:
            if m:
                r, p, y = (np.asarray(a, dtype=np.float64).reshape(-1) for a in euler_from_quat(q))
            else:
                r = p = y = np.empty(0)
        else:
            r, p, y = (as_array(n, x).reshape(-1) for n, x in (("roll", roll), ("pitch", pitch), ("yaw", yaw)))
        cols: dict[str, FloatArray] = {
            "t": tt, "lat_deg": np.degrees(lat_a), "lon_deg": np.degrees(lon_a), "alt": alt_a,
            "v_n": v[:, 0], "v_e": v[:, 1], "v_d": v[:, 2],
            "roll_deg": np.degrees(r), "pitch_deg": np.degrees(p), "yaw_deg": np.degrees(y),
        }  # fmt: skip
        if self.quaternion:
            cols.update({c: q[:, i] for i, c in enumerate(QUATERNION_COLUMNS)})
        self._w.write(cols)

    @property
    def partial_path(self) -> Path | None:
        """Where the rows written before a failure were kept (``keep_partial=True``), else None."""
        return self._w.partial_path

    def close(self) -> None:
        """Finishes the file and moves it into place (see :class:`schuler.io._tables.TableWriter`)."""
        self._w.close()

    def abort(self) -> Path | None:
        """Abandons the file, keeping any previous one (or the partial rows, on request)."""
        return self._w.abort()

    def __enter__(self) -> SolutionWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        self._w.__exit__(exc_type, exc, tb)


def write_solution(path: str | Path, *, t: Any, lat: Any, lon: Any, alt: Any, v_n: Any, q_nb: Any,
                   roll: Any = None, pitch: Any = None, yaw: Any = None, quaternion: bool = True,
                   comments: tuple[str, ...] = (), metadata: Mapping[str, str] | None = None) -> Path:
    """Writes a whole solution (see :meth:`SolutionWriter.write` for the arrays and units)."""
    with SolutionWriter(path, quaternion=quaternion, comments=comments, metadata=metadata) as w:
        w.write(t=t, lat=lat, lon=lon, alt=alt, v_n=v_n, q_nb=q_nb, roll=roll, pitch=pitch, yaw=yaw)
    return Path(path)


def read_solution(path: str | Path) -> dict[str, FloatArray]:
    """Reads a solution file into a dict of its columns (file units: degrees where suffixed)."""
    cols, _units = read_table(path)
    missing = [c for c in SOLUTION_COLUMNS if c not in cols]
    if missing:
        raise ValueError(f"{path}: not a solution file, missing columns {missing}")
    return cols
