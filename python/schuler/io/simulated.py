"""Write the output of :func:`schuler.imu.simulate_scenario` as an IMU log (for
``schuler imu simulate``). Glue only: the simulator computes, this file lays out columns.

Layout (``docs/file_formats.md``): rows k = 0..n at ``t_k = k dt`` (s); row 0 is the epoch
row (zero increments), row k holds the increments over ``(t_{k-1}, t_k]``. With a triad
(3 gyros, 3 accelerometers) the measured increments are ``dtheta_x/y/z`` (rad) and
``dv_x/y/z`` (m/s), so the file is directly navigable; a cluster of N sensors writes
``gyro0..gyro{N-1}`` (rad) and ``accel0..`` (m/s) along the input axes instead (combine them
with :func:`schuler.imu.compensate`). The ideal increments are kept as ``ideal_dtheta_*`` and
``ideal_dv_*``, and the per-sensor fault/saturation flags as ``flags_gyro{i}`` /
``flags_accel{i}`` (uint8, bits ``schuler.imu.FLAG_*``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from schuler.io.imu_log import write_imu_log

__all__ = ["write_simulated_log"]


def _pad(a: Any) -> np.ndarray[Any, Any]:
    arr = np.asarray(a)
    return np.concatenate([np.zeros((1,) + arr.shape[1:], dtype=arr.dtype), arr])


def write_simulated_log(scenario_path: str | Path, out_path: str | Path) -> Path:
    """Runs :func:`schuler.imu.simulate_scenario` on ``scenario_path`` and writes the IMU log."""
    from schuler.imu import simulate_scenario
    from schuler.imu.scenario import load_scenario

    _imu, sc = load_scenario(Path(scenario_path))
    out = simulate_scenario(scenario_path)
    gyro, accel, flags = np.asarray(out["gyro"]), np.asarray(out["accel"]), np.asarray(out["flags"])
    n = gyro.shape[0]
    if n == 0:
        raise ValueError(f"{scenario_path}: the scenario produced no samples")
    # Row times: the simulator's sample start times k dt (k = 0..n-1) and the end of the last one.
    t = np.arange(n + 1, dtype=np.float64) * float(sc.dt_s)
    if not np.array_equal(t[:n], np.asarray(out["t"], dtype=np.float64)):
        raise ValueError("simulate_scenario returned sample times other than k * dt_s")
    extra: dict[str, Any] = {}
    units: dict[str, str] = {}
    triad = gyro.shape[1] == 3 and accel.shape[1] == 3
    if not triad:
        for name, arr, unit in (("gyro", gyro, "rad"), ("accel", accel, "m/s")):
            for i in range(arr.shape[1]):
                extra[f"{name}{i}"] = _pad(arr[:, i])
                units[f"{name}{i}"] = unit
    for name, key, unit in (("ideal_dtheta", "theta_b", "rad"), ("ideal_dv", "dv_b", "m/s")):
        ideal = np.asarray(out[key])
        for i, a in enumerate("xyz"):
            extra[f"{name}_{a}"] = _pad(ideal[:, i])
            units[f"{name}_{a}"] = unit
    ng = gyro.shape[1]
    for j in range(flags.shape[1]):
        name = f"flags_gyro{j}" if j < ng else f"flags_accel{j - ng}"
        extra[name] = _pad(flags[:, j].astype(np.uint8))
        units[name] = "bits"
    truth = sc.truth(Path(scenario_path).parent)
    if truth is not None:
        # truth columns (rad, m, m/s) at the row times, so the log navigates with --init-from-truth
        for name in ("lat", "lon", "alt"):
            extra[name] = np.asarray(truth[name])
            units[name] = "m" if name == "alt" else "rad"
        for i, a in enumerate(("v_n", "v_e", "v_d")):
            extra[a] = np.asarray(truth["v_n"])[:, i]
            units[a] = "m/s"
        for i in range(4):
            extra[f"q{i}"] = np.asarray(truth["q_nb"])[:, i]
            units[f"q{i}"] = "1"
        from schuler.attitude import euler_from_quat

        for name, angle in zip(("roll", "pitch", "yaw"), euler_from_quat(truth["q_nb"])):
            extra[name] = np.asarray(angle)
            units[name] = "rad"
    meta = {"schuler.dt": repr(float(sc.dt_s)), "schuler.seed": str(sc.seed), "schuler.scenario": Path(scenario_path).name}
    if triad:
        return write_imu_log(out_path, t=t, theta_b=gyro, dv_b=accel, extra=extra, extra_units=units, metadata=meta)
    # A cluster log carries no navigable triad: write t and the per-sensor columns only.
    from schuler.io._tables import TableWriter

    cols = {"t": t, **extra}
    dtypes = {c: v.dtype for c, v in cols.items() if v.dtype != np.float64}
    with TableWriter(out_path, list(cols), units={"t": "s", **units}, metadata=meta, dtypes=dtypes, arg="out") as w:
        w.write(cols)
    return Path(out_path)
