"""Write the output of :func:`schuler.imu.simulate_scenario_rows` as an IMU log (for
``schuler imu simulate``), streamed chunk by chunk so memory stays bounded whatever the
length. Glue only: the simulator computes, this file lays out columns.

Layout (``docs/file_formats.md``): rows k = 0..n at ``t_k = k dt`` (s); row 0 is the epoch
row (zero increments), row k holds the increments over ``(t_{k-1}, t_k]``. With a triad
(3 gyros, 3 accelerometers) the measured increments are ``dtheta_x/y/z`` (rad) and
``dv_x/y/z`` (m/s), so the file is directly navigable; a cluster of N sensors writes
``gyro0..gyro{N-1}`` (rad) and ``accel0..`` (m/s) along the input axes instead (combine them
with :func:`schuler.imu.compensate`). The ideal increments are kept as ``ideal_dtheta_*`` and
``ideal_dv_*``, and the per-sensor fault/saturation flags as ``flags_gyro{i}`` /
``flags_accel{i}`` (uint8, bits ``schuler.imu.FLAG_*``). With a ``trajectory`` source the log
also carries ``alt_aiding`` (m, the reference height at the row time, with the
``[altimeter] sigma`` noise if any; read by ``schuler navigate``'s altimeter loop) and the
truth columns ``lat, lon, alt, v_n, v_e, v_d, q0..q3, roll, pitch, yaw``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from schuler.io._tables import TableWriter, file_format
from schuler.io.imu_log import COLUMN_UNITS

__all__ = ["write_simulated_log", "simulated_columns"]


def simulated_columns(chunk: dict[str, Any], *, triad: bool, has_truth: bool) -> dict[str, np.ndarray[Any, Any]]:
    """The log columns (in file order) of one chunk of :func:`schuler.imu.simulate_scenario_rows`."""
    gyro, accel, flags = np.asarray(chunk["gyro"]), np.asarray(chunk["accel"]), np.asarray(chunk["flags"])
    cols: dict[str, np.ndarray[Any, Any]] = {"t": np.asarray(chunk["t"], dtype=np.float64)}
    if triad:
        for name, arr in (("dtheta", gyro), ("dv", accel)):
            for i, a in enumerate("xyz"):
                cols[f"{name}_{a}"] = arr[:, i]
    if has_truth:
        cols["alt_aiding"] = np.asarray(chunk["alt_aiding"])
    if not triad:
        for name, arr in (("gyro", gyro), ("accel", accel)):
            for i in range(arr.shape[1]):
                cols[f"{name}{i}"] = arr[:, i]
    for name, key in (("ideal_dtheta", "theta_b"), ("ideal_dv", "dv_b")):
        ideal = np.asarray(chunk[key])
        for i, a in enumerate("xyz"):
            cols[f"{name}_{a}"] = ideal[:, i]
    ng = gyro.shape[1]
    for j in range(flags.shape[1]):
        cols[f"flags_gyro{j}" if j < ng else f"flags_accel{j - ng}"] = flags[:, j].astype(np.uint8)
    if has_truth:
        # truth columns (rad, m, m/s) at the row times, so the log navigates with --init-from-truth
        for name in ("lat", "lon", "alt"):
            cols[name] = np.asarray(chunk[name])
        v_n = np.asarray(chunk["v_n"])
        for i, a in enumerate(("v_n", "v_e", "v_d")):
            cols[a] = v_n[:, i]
        q = np.asarray(chunk["q_nb"])
        for i in range(4):
            cols[f"q{i}"] = q[:, i]
        e = np.asarray(chunk["euler"])
        for i, name in enumerate(("roll", "pitch", "yaw")):
            cols[name] = e[:, i]
    return cols


def _units(columns: list[str]) -> dict[str, str]:
    units: dict[str, str] = {}
    for c in columns:
        if c in COLUMN_UNITS:
            units[c] = COLUMN_UNITS[c]
        elif c.startswith(("gyro", "ideal_dtheta")):
            units[c] = "rad"
        elif c.startswith(("accel", "ideal_dv")):
            units[c] = "m/s"
        elif c.startswith("flags_"):
            units[c] = "bits"
    return units


def write_simulated_log(
    scenario_path: str | Path,
    out_path: str | Path,
    *,
    chunk_rows: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Runs :func:`schuler.imu.simulate_scenario_rows` on ``scenario_path`` and streams the IMU
    log to ``out_path`` (``.csv``/``.parquet``) in chunks of ``chunk_rows`` rows;
    ``progress(rows_done, rows_total)`` is called after each chunk."""
    from schuler.imu import simulate_scenario_rows

    out = Path(out_path)
    file_format(out, "out")
    run = simulate_scenario_rows(scenario_path, chunk_rows=chunk_rows)
    sim = run.simulation
    if run.rows_total < 2:
        raise ValueError(f"{scenario_path}: the scenario produced no samples")
    triad = run.n_gyro == 3 and run.n_accel == 3
    meta = {"schuler.dt": repr(float(sim.scenario.dt_s)), "schuler.seed": str(sim.scenario.seed), "schuler.scenario": Path(scenario_path).name}
    if sim.altimeter is not None:
        meta["schuler.altimeter_sigma"] = repr(float(sim.altimeter.sigma))
    writer: TableWriter | None = None
    done = 0
    try:
        for chunk in run:
            cols = simulated_columns(chunk, triad=triad, has_truth=run.has_truth)
            if writer is None:
                names = list(cols)
                dtypes = {c: v.dtype for c, v in cols.items() if v.dtype != np.float64}
                writer = TableWriter(out, names, units=_units(names), metadata=meta, dtypes=dtypes, arg="out")
            writer.write(cols)
            done += len(cols["t"])
            if progress is not None:
                progress(done, run.rows_total)
    finally:
        if writer is not None:
            writer.close()
    return out
