"""The command line: every command has --help, `schuler earth` prints the model at a point and
refuses out-of-range input naming the flag."""

from pathlib import Path

import pytest
from click.testing import CliRunner

from schuler.cli import main


@pytest.mark.parametrize("args", [[], ["demo"], ["earth"], ["bench"]])
def test_every_command_has_help(args: list[str]) -> None:
    result = CliRunner().invoke(main, [*args, "--help"])
    assert result.exit_code == 0, result.output
    assert "Usage:" in result.output


def test_earth_prints_ecef_of_the_point() -> None:
    result = CliRunner().invoke(main, ["earth", "--lat-deg", "0", "--lon-deg", "0", "--alt", "0"], terminal_width=200)
    assert result.exit_code == 0, result.output
    # On the equator at lon 0 the ECEF x coordinate is the semi-major axis a = 6378137 m (TR8350.2).
    assert "+6378137.0000" in result.output


def test_earth_refuses_latitude_out_of_range() -> None:
    result = CliRunner().invoke(main, ["earth", "--lat-deg", "91", "--lon-deg", "0"])
    assert result.exit_code != 0
    assert "--lat-deg" in result.output


def test_demo_runs_and_reports_no_failure(tmp_path: Path) -> None:
    # --quick: the full defaults (2 h Monte Carlo) run in benchmarks/bench_cep.py
    result = CliRunner().invoke(main, ["demo", "--quick", "--out", str(tmp_path / "demo.html")], terminal_width=200)
    assert result.exit_code == 0, result.output
    assert "FAIL" not in result.output
    assert result.output.count("ok") >= 6
    # The Schuler period from the model, 2 pi sqrt(R/g) at 45 deg: the seed's 84.4 min (§3.9.1).
    assert "84.4" in result.output


def test_bench_prints_a_row_per_kernel() -> None:
    result = CliRunner().invoke(main, ["bench", "--size", "1000", "--repeat", "1"], terminal_width=200)
    assert result.exit_code == 0, result.output
    for kernel in ("dcm_from_euler", "ecef_to_lla", "gravity_n", "geoid_height"):
        assert kernel in result.output
