"""Scoresby-style rocking test (seed §3.9.1, issue 3 §4): navigation error after a rocking run
against sample rate and coning / sculling algorithm.

Rocking at rest at 45° N: roll ±80° at 1 Hz, pitch ±15° at 0.8 Hz (``schuler.trajectory.rocking``),
exact ideal increments from the generator, NED mechanization with a perfect altimeter. For each
rate the record is generated once with 4 and once with 3 sub-samples; coarser sub-sampling is
the sum of consecutive sub-increments (exact). Prints final and maximum horizontal error (m) and
maximum attitude error (rad) per configuration.

Run: ``python benchmarks/bench_rocking.py [duration_s] [rate_hz ...]`` (default 3600 s and
100 200 400 1000 Hz; the 1 h, 1 kHz records take a minute each to generate).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import schuler.strapdown as sd
import schuler.trajectory as tr
from schuler.attitude import quat_multiply, rotvec_from_quat
from schuler.earth import lla_to_ecef

# (label, coning, sub-samples used, generated with)
CONFIGS = [
    ("none, 1 sub-sample", "none", 1, 4),
    ("two_sample, 1 (+previous)", "two_sample", 1, 4),
    ("two_sample, 2", "two_sample", 2, 4),
    ("three_sample, 3", "three_sample", 3, 3),
    ("four_sample, 4", "four_sample", 4, 4),
    ("exact (Bortz RK4), 4", "exact", 4, 4),
]


def regroup(sub: np.ndarray, k_from: int, k_to: int) -> np.ndarray:
    """(n, k_from, 3) sub-increments → (n·k_to, 3) by summing k_from/k_to consecutive ones."""
    n = sub.shape[0]
    return sub.reshape(n, k_to, k_from // k_to, 3).sum(axis=2).reshape(n * k_to, 3)


def errors(res: sd.StrapdownResult, data: tr.ImuData, every: int) -> tuple[float, float, float]:
    truth = np.stack([data.lat[::every], data.lon[::every], data.alt[::every]], axis=1)
    est = np.stack([res.lat, res.lon, data.alt[::every]], axis=1)
    d = lla_to_ecef(est[:, 0], est[:, 1], est[:, 2]) - lla_to_ecef(truth[:, 0], truth[:, 1], truth[:, 2])
    lat = truth[:, 0]
    up = np.stack([np.cos(lat) * np.cos(truth[:, 1]), np.cos(lat) * np.sin(truth[:, 1]), np.sin(lat)], axis=1)
    horiz = np.linalg.norm(d - (d * up).sum(axis=1)[:, None] * up, axis=1)
    qt = data.q_nb[::every].copy()
    qt[:, 1:] *= -1.0
    att = np.linalg.norm(rotvec_from_quat(quat_multiply(qt, res.q_nb)), axis=1)
    return float(horiz[-1]), float(horiz.max()), float(att.max())


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 3600.0
    rates = [float(x) for x in sys.argv[2:]] or [100.0, 200.0, 400.0, 1000.0]
    traj = tr.rocking(lat=np.radians(45.0))
    print(f"rocking roll ±80° @ 1 Hz, pitch ±15° @ 0.8 Hz, 45° N, NED, perfect altimeter, {duration:.0f} s")
    print(f"{'rate Hz':>8} {'algorithm':<28} {'final horiz m':>14} {'max horiz m':>12} {'max att rad':>12} {'gen s':>6} {'nav s':>6}")
    for rate in rates:
        gens: dict[int, tuple[tr.ImuData, float]] = {}
        for k in (4, 3):
            t0 = time.perf_counter()
            gens[k] = (tr.generate(traj, rate_hz=rate, duration=duration, subsamples=k), time.perf_counter() - t0)
        for label, coning, k, kg in CONFIGS:
            if coning == "exact" and rate * duration > 1e6:
                continue  # ~100 µs per step: 1 h above 200 Hz takes minutes
            data, tgen = gens[kg]
            th = regroup(data.theta_sub, kg, k)
            dv = regroup(data.dv_sub, kg, k)
            every = max(1, int(rate // 10))
            t0 = time.perf_counter()
            res = sd.integrate(
                data.dt, th, dv, lat=data.lat[0], lon=data.lon[0], alt=data.alt[0], v_n=data.v_n[0], q_nb=data.q_nb[0],
                coning=coning, subsamples=k, altimeter=data.alt[1:], output_every=every,
            )  # fmt: skip
            tnav = time.perf_counter() - t0
            fh, mh, ma = errors(res, data, every)
            print(f"{rate:>8.0f} {label:<28} {fh:>14.3e} {mh:>12.3e} {ma:>12.3e} {tgen:>6.1f} {tnav:>6.1f}", flush=True)
        del gens


if __name__ == "__main__":
    main()
