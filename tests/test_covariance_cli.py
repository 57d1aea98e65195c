"""`schuler covariance`: the CLI prints and writes what `schuler.covariance.analyze` computes
(the glue adds no arithmetic: its table file equals a direct call bit for bit), plots, and
refuses bad arguments in one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from click.testing import CliRunner

from schuler.cli import main
from schuler.covariance import analyze
from schuler.io._tables import read_table
from schuler.trajectory import SCENARIO_DIR, load_scenario


def test_covariance_cli_writes_what_analyze_computes(tmp_path: Path) -> None:
    out, png = tmp_path / "s.csv", tmp_path / "s.png"
    scen = SCENARIO_DIR / "stationary.toml"
    r = CliRunner(env={"COLUMNS": "200"}).invoke(main, ["covariance", str(scen), "--imu", "table3.2-medium", "--duration-h", "0.1",
                                                        "--out", str(out), "--plot", str(png)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "CEP" in r.output and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    sc = load_scenario(scen)
    ref = analyze(sc.trajectory, imu="table3.2-medium", rate_hz=sc.rate_hz, duration=360.0)
    cols, units = read_table(out)
    np.testing.assert_array_equal(cols["t"], ref.t)
    np.testing.assert_array_equal(cols["sigma_pos_n"], ref.sigma_pos_ned[:, 0])
    np.testing.assert_array_equal(cols["sigma_att_d"], ref.sigma_att[:, 2])
    np.testing.assert_array_equal(cols["cep"], ref.cep)
    assert units["sigma_vel_e"] == "m/s"


def test_covariance_cli_refuses_unknown_preset_before_work(tmp_path: Path) -> None:
    r = CliRunner().invoke(main, ["covariance", str(SCENARIO_DIR / "stationary.toml"), "--imu", "nope", "--plot", str(tmp_path / "x.png")])
    assert r.exit_code == 2 and "--imu" in r.output and "table3.2-medium" in r.output, r.output
    r = CliRunner().invoke(main, ["covariance", str(SCENARIO_DIR / "stationary.toml"), "--imu", "table3.2-medium", "--plot", "/nonexistent/x.png"])
    assert r.exit_code == 2 and "--plot" in r.output and "/nonexistent" in r.output, r.output
