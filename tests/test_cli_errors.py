"""Issue 8 §2: nothing lost or destroyed, and every CLI error is one line naming the argument
with exit code 2. Each test is named after the defect it pins."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

import schuler
from schuler.attitude import dcm_from_euler
from schuler.cli import main
from schuler.earth import ALT_MAX, ALT_MIN, earth_rate_n, gravity_n
from schuler.io import read_solution, write_imu_log
from schuler.io._tables import TableWriter

INIT = ["--init-lat-deg", "45", "--init-lon-deg", "7", "--init-alt", "100"]


def _run(args: list[str]) -> tuple[int, str]:
    r = CliRunner().invoke(main, args, terminal_width=200)
    return r.exit_code, r.output


def _one_line_error(code: int, text: str, *must: str) -> None:
    assert code == 2, text
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("Error: "), text
    assert "Traceback" not in text
    for m in must:
        assert m in lines[0], text


def _rest_log(path: Path, n: int = 500, dt: float = 0.01) -> Path:
    lat, alt = math.radians(45.0), 100.0
    c_bn = dcm_from_euler(roll=0.0, pitch=0.0, yaw=0.0).T
    w_b, f_b = c_bn @ earth_rate_n(lat), -(c_bn @ gravity_n(lat, alt))
    t = np.arange(n + 1) * dt
    return write_imu_log(path, t=t, theta_b=np.tile(w_b * dt, (n, 1)), dv_b=np.tile(f_b * dt, (n, 1)))


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["earth", "--lat-deg", "0", "--lon-deg", "inf"], "--lon-deg"),
        (["earth", "--lat-deg", "0", "--lon-deg", "0", "--alt", "nan"], "--alt"),
        (["earth", "--lat-deg", "nan", "--lon-deg", "0"], "--lat-deg"),
        (["earth", "--lat-deg", "0", "--lon-deg", "400"], "--lon-deg"),
        (["bench", "--size", "-5"], "--size"),
        (["bench", "--size", "0"], "--size"),
        (["bench", "--repeat", "0"], "--repeat"),
    ],
)
def test_cli_traceback_on_bad_number_is_one_line_error(args: list[str], flag: str) -> None:
    _one_line_error(*_run(args), flag)


def test_earth_alt_minus_7000_km_gave_negative_gravity() -> None:
    # -7000 km printed g_D = -858 m/s^2; heights outside the stated range are refused.
    _one_line_error(*_run(["earth", "--lat-deg", "0", "--lon-deg", "0", "--alt", "-7000000"]), "--alt", f"{ALT_MIN:g}")
    code, text = _run(["earth", "--lat-deg", "0", "--lon-deg", "0", "--alt", str(ALT_MAX)])
    assert code == 0, text
    # The same range for the navigator's initial state.
    _one_line_error(*_run(["navigate", "x.csv", "--init-lat-deg", "0", "--init-lon-deg", "0", "--init-alt", "-7000000", "--out", "o.csv"]),
                    "--init-alt")  # fmt: skip


def test_earth_longitude_conventions_agree() -> None:
    # 350 deg east and -10 deg are the same meridian: the same ECEF y to the printed digit.
    a = _run(["earth", "--lat-deg", "10", "--lon-deg", "350"])[1]
    b = _run(["earth", "--lat-deg", "10", "--lon-deg", "-10"])[1]
    row = lambda t: next(ln for ln in t.splitlines() if "ECEF y" in ln)  # noqa: E731
    assert row(a) == row(b)


def test_navigate_out_in_missing_directory_traceback(tmp_path: Path) -> None:
    log = _rest_log(tmp_path / "rest.csv")
    _one_line_error(*_run(["navigate", str(log), *INIT, "--out", "/nonexistent/x.csv"]), "--out", "/nonexistent")


def test_demo_out_in_missing_directory_found_only_after_the_run() -> None:
    # The check comes first: with the path refused, no part of the demo runs (no table printed).
    code, text = _run(["demo", "--quick", "--out", "/nonexistent/d.html"])
    _one_line_error(code, text, "--out", "/nonexistent")


def test_navigate_blames_only_flags_the_user_gave(tmp_path: Path) -> None:
    init = tmp_path / "init.toml"
    init.write_text("lat_deg = 95.0\nlon_deg = 7.0\nalt = 0.0\n")
    code, text = _run(["navigate", str(_rest_log(tmp_path / "r.csv")), "--init", str(init), "--out", str(tmp_path / "o.csv")])
    _one_line_error(code, text, "init.toml", "lat_deg")
    assert "--init-lat-deg" not in text


def test_failed_navigation_destroyed_the_existing_output(tmp_path: Path) -> None:
    log = _rest_log(tmp_path / "rest.csv", n=8000)  # the defect after the 60 s the physics check reads
    out = tmp_path / "sol.csv"
    previous = b"a previous solution the user wants to keep\n"
    out.write_bytes(previous)
    lines = log.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("t,")) + 7500
    lines[k] = lines[k].split(",", 1)[0] + ",nan," + lines[k].split(",", 2)[2]
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    code, text = _run(["navigate", str(bad), *INIT, "--out", str(out), "--chunk-rows", "500"])
    assert code == 2 and "data row 7500" in text, text
    assert out.read_bytes() == previous  # untouched
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary left
    # On request the rows computed before the defect are kept, and the message says where.
    code, text = _run(["navigate", str(bad), *INIT, "--out", str(out), "--chunk-rows", "500", "--keep-partial"])
    partial = tmp_path / "sol.partial.csv"
    assert code == 2 and str(partial) in " ".join(text.split()), text
    sol = read_solution(partial)
    # the epoch row and the whole chunks before the defect (chunk edges follow CSV blocks)
    assert 500 <= len(sol["t"]) < 7500
    assert np.array_equal(sol["t"], np.arange(len(sol["t"])) * 0.01)
    assert out.read_bytes() == previous


def test_interrupted_writer_keeps_the_previous_file(tmp_path: Path) -> None:
    out = tmp_path / "t.parquet"
    out.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt):
        with TableWriter(out, ["t"], units={"t": "s"}) as w:
            w.write({"t": np.arange(10.0)})
            raise KeyboardInterrupt
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.parquet"]


@pytest.mark.parametrize("suffix", ["csv", "parquet"])
def test_output_files_record_version_date_and_command(tmp_path: Path, suffix: str) -> None:
    log = _rest_log(tmp_path / "rest.csv")
    out = tmp_path / f"sol.{suffix}"
    code, text = _run(["navigate", str(log), *INIT, "--init-yaw-deg", "30", "--out", str(out)])
    assert code == 0, text
    if suffix == "parquet":
        meta = {k.decode(): v.decode() for k, v in pq.read_schema(out).metadata.items()}
    else:
        meta = dict(ln[2:].split(": ", 1) for ln in out.read_text().splitlines() if ln.startswith("# schuler."))
    assert meta["schuler.version"] == schuler.__version__
    assert meta["schuler.created"].endswith("+00:00") and meta["schuler.created"][:2] == "20"
    assert "schuler.command" in meta
    init = json.loads(meta["schuler.navigate.init"])
    assert init["lat_deg"] == 45.0 and init["yaw_deg"] == pytest.approx(30.0, abs=1e-12)
    assert json.loads(meta["schuler.navigate.options"])["frame"] == "ned"
