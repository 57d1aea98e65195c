"""Throughput of the IMU simulator (samples/s) for realistic models, printed as a table.

Run: ``python benchmarks/bench_imu.py``. The reference row is the error-free model (the cost of
the loop and the array traffic); the others add noise processes (1/f is 11-13 Gauss-Markov
states per sensor), quantization and cross terms.
"""

from __future__ import annotations

import time

import numpy as np

import schuler.imu as imu


def rate(model: imu.ImuConfig | str, n: int, dt: float, chunk: int) -> float:
    th = np.tile([1e-5, -2e-5, 3e-5], (chunk, 1))
    dv = np.tile([0.0, 0.0, -9.80665 * dt], (chunk, 1))
    sim = imu.ImuSimulator(model, dt, seed=1)
    t0 = time.perf_counter()
    for _ in range(n // chunk):
        sim.process(th, dv)
    return (n // chunk) * chunk / (time.perf_counter() - t0)


def main() -> None:
    dt, n, chunk = 1e-3, 1_000_000, 100_000
    rich = imu.ImuConfig.from_preset(
        "tactical-fog",
        gyro={"gm_sigma_dph": 0.1, "gm_tau_s": 100.0, "bias_rw_dph_rt_h": 0.01, "scale_rw_ppm_rt_h": 1.0},
        accel={"lever_arm_m": [[0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.02]]},
    )
    rows = [("ideal (loop + I/O)", "ideal"), ("consumer-mems", "consumer-mems"), ("navigation-rlg", "navigation-rlg"),
            ("tactical-fog + GM + RW + SF drift + lever arms", rich)]
    base = None
    print(f"{'model':48s} {'samples/s':>12s} {'ratio to ideal':>15s}")
    for label, model in rows:
        r = rate(model, n, dt, chunk)
        base = base or r
        print(f"{label:48s} {r:12.3e} {r / base:15.2f}")
    print(f"(24 h at 1 kHz = {86_400_000:.2e} samples; chunks of {chunk} keep memory bounded)")


if __name__ == "__main__":
    main()
