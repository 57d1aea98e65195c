"""schuler vs pyins 1.0.1 (issue 3 §5): the same figure-8 record through both strapdown
integrators, timed in the same run, with the accuracy of both against the generator's truth.

Both run the NED mechanization with the two-sample (previous-interval) coning and sculling
corrections: schuler ``strapdown.integrate(coning="two_sample", subsamples=1)``; pyins
``strapdown.compute_increments_from_imu(sensor_type="increment")`` (coning
``Δθ_{k−1}×Δθ_k/12``, sculling ``(Δθ_{k−1}×Δv_k + Δv_{k−1}×Δθ_k)/12``, rotation ½Δθ×Δv) and its
numba kernel ``Integrator``. Vertical channel: schuler takes the true height as a perfect
altimeter; pyins has no altimeter loop, so it runs ``with_altitude=False`` (height held, v_D = 0:
exact for this level track).

Conventions (read from pyins' source): latitude/longitude in degrees, NED, ``mat_nb`` with
``v_n = mat_nb · v_b`` (same as schuler's ``c_nb``), Euler ``[roll, pitch, heading]`` in degrees
via SciPy ``from_euler('xyz')`` (extrinsic x-y-z = intrinsic Z-Y-X, i.e. schuler's convention),
increments in the body axes as given. Increment-type IMU data need one "before" row: a zero row,
so both algorithms start with no previous-interval correction. pyins' gravity is Somigliana with
the free-air factor ``1 − 2h/a`` and no north component; schuler's is the exact normal field
(the truth's): the accuracy difference at 1 km height comes mostly from that.

Run: ``pip install -e .[peer]`` then ``python benchmarks/bench_vs_pyins.py [duration_s]``.
"""

from __future__ import annotations

import sys
import time
from typing import Any, Callable

import numpy as np

import schuler.strapdown as sd
import schuler.trajectory as tr
from schuler.attitude import dcm_from_quat, quat_from_dcm, quat_multiply, rotvec_from_quat
from schuler.earth import lla_to_ecef


def best(fn: Callable[[], Any], repeat: int = 3) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def accuracy(lat: np.ndarray, lon: np.ndarray, q_nb: np.ndarray, data: tr.ImuData) -> tuple[float, float, float]:
    """Final and maximum horizontal error (m) and maximum attitude error (rad) vs truth."""
    alt = data.alt
    d = lla_to_ecef(lat, lon, alt) - lla_to_ecef(data.lat, data.lon, alt)
    up = np.stack([np.cos(data.lat) * np.cos(data.lon), np.cos(data.lat) * np.sin(data.lon), np.sin(data.lat)], axis=1)
    horiz = np.linalg.norm(d - (d * up).sum(axis=1)[:, None] * up, axis=1)
    qt = data.q_nb.copy()
    qt[:, 1:] *= -1.0
    att = np.linalg.norm(rotvec_from_quat(quat_multiply(qt, q_nb)), axis=1)
    return float(horiz[-1]), float(horiz.max()), float(att.max())


def main() -> None:
    import pandas as pd
    import pyins.strapdown as ps
    from pyins import transform
    from pyins._numba_integrate import integrate as pyins_kernel
    from pyins.util import ACCEL_COLS, GYRO_COLS, TRAJECTORY_COLS

    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 3600.0
    rate = 100.0
    deg = np.pi / 180.0
    traj = tr.figure8(lat=45.0 * deg, lon=7.0 * deg, alt=1000.0, speed=100.0, heading=30.0 * deg, turn_rate=3.0 * deg, transition=10.0, laps=40)
    t0 = time.perf_counter()
    data = tr.generate(traj, rate_hz=rate, duration=duration)
    print(f"figure-8, 100 m/s, 3°/s turns, 45° N, 1 km, {rate:.0f} Hz, {duration:.0f} s: {len(data.theta_b)} samples (generated in {time.perf_counter() - t0:.1f} s)")
    n = len(data.theta_b)
    init: dict[str, Any] = dict(lat=data.lat[0], lon=data.lon[0], alt=data.alt[0], v_n=data.v_n[0], q_nb=data.q_nb[0])

    # --- schuler
    rows = []
    s1, res = best(lambda: sd.integrate(data.dt, data.theta_b, data.dv_b, **init, altimeter=data.alt[1:]))
    s100, _ = best(lambda: sd.integrate(data.dt, data.theta_b, data.dv_b, **init, altimeter=data.alt[1:], output_every=100))
    acc_s = accuracy(res.lat, res.lon, res.q_nb, data)

    # --- pyins: same increments, one leading zero row ("before" sample)
    times = data.t[0] + np.arange(-1, n + 1) * data.dt
    imu = pd.DataFrame(np.vstack([np.zeros((1, 6)), np.hstack([data.theta_b, data.dv_b])]), index=times[1:], columns=GYRO_COLS + ACCEL_COLS)
    c_nb0 = dcm_from_quat(data.q_nb[0])
    rph0 = transform.mat_to_rph(c_nb0)
    pva = pd.Series(np.hstack([[data.lat[0] / deg, data.lon[0] / deg, data.alt[0]], data.v_n[0], rph0]), index=TRAJECTORY_COLS)

    def pyins_public() -> Any:
        inc = ps.compute_increments_from_imu(imu, "increment")
        return ps.Integrator(pva, with_altitude=False).integrate(inc)

    inc = ps.compute_increments_from_imu(imu, "increment")
    theta_c = np.ascontiguousarray(inc[["theta_x", "theta_y", "theta_z"]].to_numpy())
    dv_c = np.ascontiguousarray(inc[["dv_x", "dv_y", "dv_z"]].to_numpy())
    dts = np.ascontiguousarray(inc["dt"].to_numpy())

    def kernel() -> tuple[np.ndarray, np.ndarray]:
        lla = np.empty((n + 1, 3))
        vel = np.empty((n + 1, 3))
        mat = np.empty((n + 1, 3, 3))
        lla[0] = [data.lat[0] / deg, data.lon[0] / deg, data.alt[0]]
        vel[0] = data.v_n[0]
        vel[0, 2] = 0.0
        mat[0] = c_nb0
        pyins_kernel(dts, lla, vel, mat, theta_c, dv_c, 0, False)
        return lla, mat

    # warm up numba (compilation) on a short record first
    pyins_kernel(dts[:10], np.zeros((11, 3)), np.zeros((11, 3)), np.tile(np.eye(3), (11, 1, 1)), theta_c[:10], dv_c[:10], 0, False)
    sk, (lla, mat) = best(kernel)
    sp, _ = best(pyins_public, repeat=1)
    acc_p = accuracy(lla[:, 0] * deg, lla[:, 1] * deg, quat_from_dcm(mat), data)

    rows.append(("schuler integrate, every sample kept", n / s1, acc_s))
    rows.append(("schuler integrate, output_every=100", n / s100, acc_s))
    rows.append(("pyins numba kernel (increments precomputed)", n / sk, acc_p))
    rows.append(("pyins compute_increments + Integrator", n / sp, acc_p))
    print(f"{'integrator':<46} {'M samples/s':>11} {'final horiz m':>14} {'max horiz m':>12} {'max att rad':>12}")
    for name, r, (fh, mh, ma) in rows:
        print(f"{name:<46} {r / 1e6:>11.2f} {fh:>14.3e} {mh:>12.3e} {ma:>12.3e}")
    print(f"ratio schuler (every sample) / pyins kernel: {sk / s1:.2f}x;  output_every=100 / pyins kernel: {sk / s100:.2f}x")


if __name__ == "__main__":
    main()
