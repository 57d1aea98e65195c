"""Real data: the PSINS ring-laser-gyro log (shared/data/psins/lasergyro.imu, static, 34.25 N).

What the data must show at rest, from the earth model alone: the specific force is local normal
gravity straight up, the rate is the earth rate, and the horizontal part of the earth rate points
north, so it gives the heading (gyrocompassing). These pin the reader's units (arcsec and PSINS
ug*s counts), its RFU -> FRD axes and the sign of the PSINS yaw. Skipped where ../shared is absent."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from schuler.cli import main
from schuler.earth import gravity_n
from schuler.io import write_imu_log
from schuler.io.psins import C_FRD_RFU, read_psins_imu, write_psins_as_log

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "psins" / "lasergyro.imu"
pytestmark = pytest.mark.skipif(not DATA.is_file(), reason=f"real-data test: {DATA} is not here (../shared absent)")
OMEGA_IE = 7.292115e-5  # rad/s, WGS84


@pytest.fixture(scope="module")
def log():  # type: ignore[no-untyped-def]
    return read_psins_imu(DATA)


def test_psins_units_axes_and_yaw_sign_agree_with_physics_at_rest(log) -> None:  # type: ignore[no-untyped-def]
    assert len(log) == 184_718 and log.t[1] - log.t[0] == pytest.approx(0.01)
    span = log.t[-1] - log.t[0]
    f = log.dv_b.sum(axis=0) / span
    w = log.theta_b.sum(axis=0) / span
    g = float(np.linalg.norm(gravity_n(log.lat, log.alt)))
    # gravity: magnitude to 0.05 % (measured 4.4e-6; with the standard g0 for ug it would be
    # 0.26 % high), direction up = -z in FRD to 2 deg (measured 1.0 deg)
    assert np.linalg.norm(f) == pytest.approx(g, rel=5e-4)
    assert math.degrees(math.acos(-f[2] / np.linalg.norm(f))) < 2.0
    # earth rate: magnitude to 3 % (RLG bias), vertical part -Omega sin(lat) (down) to 5 %
    assert np.linalg.norm(w) == pytest.approx(OMEGA_IE, rel=0.03)
    assert w[2] == pytest.approx(-OMEGA_IE * math.sin(log.lat), rel=0.05)
    # gyrocompass heading: w_b = (W cos(lat) cos(psi), -W cos(lat) sin(psi), ...) when level
    heading = math.degrees(math.atan2(-w[1], w[0]))
    assert heading == pytest.approx(math.degrees(log.yaw), abs=5.0)  # header 90.6 deg east (PSINS -90.6 ccw)
    assert math.degrees(log.yaw) == pytest.approx(90.6)


def test_psins_log_navigates_and_passes_the_physics_check(tmp_path: Path, log) -> None:  # type: ignore[no-untyped-def]
    conv = write_psins_as_log(DATA, tmp_path / "rlg.parquet")
    init = ["--init-lat-deg", repr(math.degrees(log.lat)), "--init-lon-deg", repr(math.degrees(log.lon)), "--init-alt", repr(log.alt),
            "--init-yaw-deg", repr(math.degrees(log.yaw))]  # fmt: skip
    r = CliRunner(env={"COLUMNS": "300"}).invoke(main, ["navigate", str(conv), *init, "--altitude", "hold", "--out", str(tmp_path / "s.csv")])
    assert r.exit_code == 0, r.output
    assert "agrees" in r.output


def test_psins_counts_without_axes_are_caught_as_z_up(tmp_path: Path, log) -> None:  # type: ignore[no-untyped-def]
    # The same increments left in the file's RFU axes, as a user forgetting --axes would have them.
    raw = tmp_path / "rfu.csv"
    n = 6000
    write_imu_log(raw, t=log.t[: n + 1], theta_b=log.theta_b[:n] @ C_FRD_RFU, dv_b=log.dv_b[:n] @ C_FRD_RFU)
    init = ["--init-lat-deg", "34.25", "--init-lon-deg", "108.9", "--init-alt", "380"]
    r = CliRunner(env={"COLUMNS": "300"}).invoke(main, ["navigate", str(raw), *init, "--out", str(tmp_path / "s.csv")])
    assert r.exit_code == 2 and "z axis points up" in r.output, r.output
    r = CliRunner(env={"COLUMNS": "300"}).invoke(main, ["navigate", str(raw), *init, "--axes", "RFU", "--init-yaw-deg", "90.6",
                                                        "--out", str(tmp_path / "s.csv")])  # fmt: skip
    assert r.exit_code == 0, r.output


def test_convert_command_writes_a_navigable_log(tmp_path: Path) -> None:
    out = tmp_path / "rlg.csv"
    r = CliRunner().invoke(main, ["convert", str(DATA), "--out", str(out)])
    assert r.exit_code == 0 and "yaw 90.6 deg" in r.output, r.output
    assert "psins.yaw_deg: 90.6" in out.read_text()[:2000]
