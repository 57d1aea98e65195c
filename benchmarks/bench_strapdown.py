"""Throughput of schuler.strapdown.integrate (NED, two-sample coning and sculling, batch API).

Prints a table: samples per second for output_every = 1 and 100, and for the streaming
Navigator.run in chunks. Run: ``python benchmarks/bench_strapdown.py [n]``. The side-by-side
pyins comparison of issue 3 is ``benchmarks/bench_vs_pyins.py``; instruction counts per step
(noise-free) in ``docs/strapdown.md``.
"""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np

import schuler.strapdown as sd
from schuler.earth import gravity


def inputs(n: int, dt: float, lat: float, alt: float) -> tuple[np.ndarray, np.ndarray]:
    """At-rest increments (earth rate, normal gravity; level, north) plus zero-mean wobbles."""
    t = np.arange(n) * dt
    w = 7.292115e-5 * np.array([np.cos(lat), 0.0, -np.sin(lat)])
    g = gravity.gravity_n(lat, alt)
    th = (w + np.stack([1e-3 * np.sin(0.3 * t), 2e-3 * np.cos(0.7 * t), 1e-3 * np.cos(0.2 * t)], axis=1)) * dt
    dv = (-g + np.stack([0.3 * np.sin(0.1 * t), 0.2 * np.cos(0.05 * t), np.zeros(n)], axis=1)) * dt
    return th, dv


def best(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2_000_000
    dt = 0.01
    th, dv = inputs(n, dt, 0.7, 100.0)
    init: dict[str, Any] = dict(lat=0.7, lon=0.2, alt=100.0, v_n=[100.0, 20.0, 0.0], q_nb=[1.0, 0.0, 0.0, 0.0])
    alt = np.full(n, 100.0)  # perfect altimeter: the free vertical channel would diverge
    rows = []
    for every in (1, 100):
        s = best(lambda: sd.integrate(dt, th, dv, **init, output_every=every, altimeter=alt))
        rows.append((f"schuler integrate, output_every={every}", n / s))

    def chunked() -> None:
        nav = sd.Navigator(**init, altimeter_tau=100.0)
        for a in range(0, n, 250_000):
            nav.run(dt, th[a : a + 250_000], dv[a : a + 250_000], output_every=100, altimeter=alt[a : a + 250_000])

    rows.append(("schuler Navigator.run, 250k chunks, output_every=100", n / best(chunked)))
    print(f"{'configuration':<56} {'M samples/s':>12}")
    for name, rate in rows:
        print(f"{name:<56} {rate / 1e6:>12.2f}")


if __name__ == "__main__":
    main()
