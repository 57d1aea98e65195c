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
    res = CliRunner().invoke(main, ["allan", str(log), "--plot", str(png)], terminal_width=200, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    # 2e5 samples: the ADEV at tau = 1 s has ~0.3 % scatter; the fit over all taus is well within 10 %
    n = _row(res.output, "angle random walk N")[0::3]  # value [lo, hi] per axis
    assert len(n) == 3 and all(abs(v / ARW - 1) < 0.1 for v in n), n
    assert "reduced chi-square" in res.output and "68 % interval" in " ".join(res.output.split())
    assert "deg/sqrt(h)" in res.output
    for a in "xyz":
        p = tmp_path / f"allan-{a}.png"
        assert p.read_bytes().startswith(b"\x89PNG")
    res = CliRunner().invoke(main, ["allan", str(log), "--kind", "accel", "--axis", "z", "--plot", str(png)], terminal_width=200, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    v = _row(res.output, "velocity random walk N")
    assert len(v) == 3 and abs(v[0] / VRW - 1) < 0.1 and v[1] <= v[0] <= v[2], v
    assert png.read_bytes().startswith(b"\x89PNG")


def test_allan_refuses_a_non_uniform_log(tmp_path: Path) -> None:
    t = np.concatenate([np.arange(0, 50) * 0.01, 0.49 + np.arange(1, 50) * 0.02])
    z = np.zeros((t.size - 1, 3))
    log = write_imu_log(tmp_path / "bad.csv", t=t, theta_b=z, dv_b=z)
    res = CliRunner().invoke(main, ["allan", str(log)], terminal_width=200, env={"COLUMNS": "200"})
    assert res.exit_code == 2
    assert res.output.startswith("Error") and len(res.output.strip().splitlines()) == 1, res.output
    assert "--allow-gaps" in res.output


def _white_log(path: Path, t: np.ndarray, seed: int = 3) -> tuple[Path, np.ndarray]:
    """Gyro increments of white rate noise (ARW) over the intervals of ``t``: the average rate
    over an interval of length h has variance N²/h."""
    h = np.diff(t)
    n = ARW * math.pi / 180.0 / 60.0
    rate = np.random.default_rng(seed).normal(size=(h.size, 3)) * n / np.sqrt(h)[:, None]
    return write_imu_log(path, t=t, theta_b=rate * h[:, None], dv_b=np.zeros((h.size, 3))), rate


def test_allan_allow_gaps_flag_exists_where_the_messages_suggest_it(tmp_path: Path) -> None:
    """The bug: the reader's gap error told `schuler allan` users to pass --allow-gaps, which
    the command did not have. Now a gap is refused with a one-line error naming the flag, and
    with the flag the samples are analysed as uniformly spaced, saying so."""
    dt = 0.01
    t = np.arange(200_001) * dt
    t[100_001:] += 0.5  # one 0.51 s gap in the middle
    log, rate = _white_log(tmp_path / "gap.parquet", t)
    res = CliRunner().invoke(main, ["allan", str(log), "--axis", "x"], terminal_width=200, env={"COLUMNS": "200"})
    assert res.exit_code == 2, res.output
    assert res.output.startswith("Error") and len(res.output.strip().splitlines()) == 1, res.output
    assert "--allow-gaps" in res.output
    res = CliRunner().invoke(main, ["allan", str(log), "--axis", "x", "--allow-gaps"], terminal_width=200, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    flat = " ".join(res.output.split())
    assert "assumes uniform sampling" in flat and "1 gaps" in flat
    # the average rate over the gap keeps its own interval (not divided by the median dt):
    # the white-noise ARW is still found
    n = _row(res.output, "angle random walk N")[0]
    assert abs(n / ARW - 1) < 0.1, n


def test_allan_on_noise_free_log_says_no_noise(tmp_path: Path) -> None:
    """The bug: `schuler allan` on noise-free data crashed with "alpha out of range"."""
    t = np.arange(2001) * 0.01
    z = np.zeros((t.size - 1, 3))
    log = write_imu_log(tmp_path / "zero.csv", t=t, theta_b=z, dv_b=z)
    png = tmp_path / "zero.png"
    res = CliRunner().invoke(main, ["allan", str(log), "--plot", str(png)], terminal_width=200, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "no noise" in res.output
    assert _row(res.output, "angle random walk N") == [0.0, 0.0, 0.0] * 3  # value [lo, hi] per axis
    assert (tmp_path / "zero-x.png").read_bytes().startswith(b"\x89PNG")


def test_allan_fit_range_options(tmp_path: Path) -> None:
    log = _log(tmp_path / "imu.parquet", duration=600.0)
    res = CliRunner().invoke(main, ["allan", str(log), "--axis", "y", "--tau-min", "1", "--tau-max", "100"],
                             terminal_width=200, env={"COLUMNS": "200"})  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "fit on tau 1..100 s" in " ".join(res.output.split())
    assert abs(_row(res.output, "angle random walk N")[0] / ARW - 1) < 0.1
    for args, param in ((["--tau-min", "10", "--tau-max", "5"], "--tau-max"), (["--tau-min", "1e6"], "--tau-min"),
                        (["--tau-min", "nan"], "--tau-min")):  # fmt: skip
        res = CliRunner().invoke(main, ["allan", str(log), *args], terminal_width=200, env={"COLUMNS": "200"})
        assert res.exit_code == 2, res.output
        assert param in res.output and len(res.output.strip().splitlines()) == 1, res.output
