"""``python -m schuler.bench``: throughput of the core kernels, items per second.

Each kernel runs on one batched call of ``size`` items (the Python overhead is paid once per
call); the best of ``repeat`` runs is kept. Where SciPy offers the same operation it is timed on
the same data in the same run and the ratio is printed, since absolute times on a shared 2-core
machine mean little.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table
from scipy.spatial.transform import Rotation

from schuler import attitude, earth


def _best_time(fn: Callable[[], Any], repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run_bench(*, size: int = 1_000_000, repeat: int = 5, console: Console | None = None) -> None:
    """Times every kernel on ``size`` items and prints a table of items/s and peer ratios."""
    console = console or Console()
    rng = np.random.default_rng(0)
    n = size
    roll, yaw = rng.uniform(-np.pi, np.pi, (2, n))
    pitch = rng.uniform(-1.5, 1.5, n)
    c = attitude.dcm_from_euler(roll=roll, pitch=pitch, yaw=yaw)
    q = attitude.quat_from_dcm(c)
    rv = attitude.rotvec_from_quat(q)
    omega = rng.normal(size=(n, 3))
    lat = rng.uniform(-np.pi / 2, np.pi / 2, n)
    lon = rng.uniform(-np.pi, np.pi, n)
    alt = rng.uniform(-1000.0, 100_000.0, n)
    r_e = earth.lla_to_ecef(lat, lon, alt)
    rot = Rotation.from_matrix(c)

    cases: list[tuple[str, Callable[[], Any], Callable[[], Any] | None]] = [
        ("dcm_from_euler", lambda: attitude.dcm_from_euler(roll=roll, pitch=pitch, yaw=yaw),
         lambda: Rotation.from_euler("ZYX", np.stack([yaw, pitch, roll], -1)).as_matrix()),
        ("quat_from_dcm", lambda: attitude.quat_from_dcm(c), lambda: Rotation.from_matrix(c).as_quat()),
        ("dcm_from_quat", lambda: attitude.dcm_from_quat(q), lambda: Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()),
        ("rotvec_from_quat", lambda: attitude.rotvec_from_quat(q), lambda: Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_rotvec()),
        ("quat_from_rotvec", lambda: attitude.quat_from_rotvec(rv), lambda: Rotation.from_rotvec(rv).as_quat()),
        ("quat_multiply", lambda: attitude.quat_multiply(q, q), lambda: (rot * rot).as_quat()),
        ("bortz_rate", lambda: attitude.bortz_rate(rv, omega), None),
        ("lla_to_ecef", lambda: earth.lla_to_ecef(lat, lon, alt), None),
        ("ecef_to_lla", lambda: earth.ecef_to_lla(r_e), None),
        ("gravity_n", lambda: earth.gravity_n(lat, alt), None),
        ("gravitation_e", lambda: earth.gravitation_e(r_e), None),
        ("geoid_height", lambda: earth.geoid_height(lat, lon), None),
    ]
    table = Table(title=f"schuler kernels: {n:,} items per call, best of {repeat}")
    for col in ("kernel", "schuler items/s", "SciPy items/s", "ratio"):
        table.add_column(col, justify="right")
    for name, ours, peer in cases:
        t = _best_time(ours, repeat)
        if peer is None:
            table.add_row(name, f"{n / t:,.0f}", "", "")
        else:
            tp = _best_time(peer, repeat)
            table.add_row(name, f"{n / t:,.0f}", f"{n / tp:,.0f}", f"{tp / t:.1f}x")
    console.print(table)


if __name__ == "__main__":
    run_bench()
