"""`schuler allan IMU_FILE --plot`: ADEV per axis and identified parameters of a simulated log
with known white noise (ARW N in deg/sqrt(h)), the plot written, bad files refused."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from schuler import imu
from schuler import trajectory as tr
from schuler.cli import main
from schuler.io import write_imu_log

ARW = 0.05  # deg/sqrt(h)
VRW = 0.02  # m/s/sqrt(h)


def _log(path: Path, rate_hz: float = 100.0, duration: float = 2000.0) -> Path:
    d = tr.generate(tr.stationary(lat=math.radians(45.0)), rate_hz=rate_hz, duration=duration)
    cfg = imu.ImuConfig.from_preset("ideal", gyro={"arw_deg_rt_h": ARW}, accel={"vrw_m_s_rt_h": VRW})
    out = imu.simulate(d.theta_b, d.dv_b, d.dt, model=cfg, seed=5)
    return write_imu_log(path, t=d.t, theta_b=out.gyro, dv_b=out.accel)


def _row(output: str, name: str) -> list[float]:
    line = next(ln for ln in output.splitlines() if name in ln)
    return [float(v) for v in re.findall(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", line.split(name, 1)[1])]


def test_allan_identifies_white_noise_and_writes_the_plots(tmp_path: Path) -> None:
    log = _log(tmp_path / "imu.parquet")
    png = tmp_path / "allan.png"
    res = CliRunner().invoke(main, ["allan", str(log), "--plot", str(png)], terminal_width=200)
    assert res.exit_code == 0, res.output
    # 2e5 samples: the ADEV at tau = 1 s has ~0.3 % scatter; the fit over all taus is well within 10 %
    n = _row(res.output, "angle random walk N")
    assert len(n) == 3 and all(abs(v / ARW - 1) < 0.1 for v in n), n
    assert "deg/sqrt(h)" in res.output
    for a in "xyz":
        p = tmp_path / f"allan-{a}.png"
        assert p.read_bytes().startswith(b"\x89PNG")
    res = CliRunner().invoke(main, ["allan", str(log), "--kind", "accel", "--axis", "z", "--plot", str(png)], terminal_width=200)
    assert res.exit_code == 0, res.output
    v = _row(res.output, "velocity random walk N")
    assert len(v) == 1 and abs(v[0] / VRW - 1) < 0.1, v
    assert png.read_bytes().startswith(b"\x89PNG")


def test_allan_refuses_a_non_uniform_log(tmp_path: Path) -> None:
    t = np.concatenate([np.arange(0, 50) * 0.01, 0.49 + np.arange(1, 50) * 0.02])
    z = np.zeros((t.size - 1, 3))
    log = write_imu_log(tmp_path / "bad.csv", t=t, theta_b=z, dv_b=z)
    res = CliRunner().invoke(main, ["allan", str(log)], terminal_width=200)
    assert res.exit_code != 0
    assert "Error" in res.output
