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
    r = CliRunner(env={"COLUMNS": "400"}).invoke(main, args, terminal_width=400)  # rich tables unwrapped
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


def _biased_rest_log(path: Path, *, n: int, dt: float, bias_d: float) -> Path:
    lat, alt = math.radians(45.0), 100.0
    w_b, f_b = earth_rate_n(lat), -gravity_n(lat, alt) + np.array([0.0, 0.0, bias_d])  # level, yaw 0: b = n
    t = np.arange(n + 1) * dt
    return write_imu_log(path, t=t, theta_b=np.tile(w_b * dt, (n, 1)), dv_b=np.tile(f_b * dt, (n, 1)))


def test_free_vertical_channel_ran_without_a_word(tmp_path: Path) -> None:
    # A 1e-4 m/s^2 down accelerometer bias at rest over 600 s at 10 Hz.
    n, dt, bias = 6000, 0.1, 1e-4
    log = _biased_rest_log(tmp_path / "b.csv", n=n, dt=dt, bias_d=bias)
    free, hold = tmp_path / "free.csv", tmp_path / "hold.csv"
    r = CliRunner().invoke(main, ["navigate", str(log), *INIT, "--out", str(free)], terminal_width=200)
    assert r.exit_code == 0, r.output
    assert "warning: the vertical channel was free" in r.output
    # Closed form of the free channel: dh'' = k^2 dh - bias with k^2 = -d|g|/dh of the model
    # (central difference of schuler.earth.gravity_n), so dh = -(bias/k^2)(cosh(k t) - 1).
    lat = math.radians(45.0)
    k2 = -(float(gravity_n(lat, 110.0)[2]) - float(gravity_n(lat, 90.0)[2])) / 20.0
    t_end = n * dt
    expect = -(bias / k2) * (math.cosh(math.sqrt(k2) * t_end) - 1.0)
    dh_free = read_solution(free)["alt"][-1] - 100.0
    assert dh_free == pytest.approx(expect, rel=0.01)  # -20.6 m
    r = CliRunner().invoke(main, ["navigate", str(log), *INIT, "--out", str(hold), "--altitude", "hold"], terminal_width=200)
    assert r.exit_code == 0 and "warning" not in r.output, r.output
    dh_hold = read_solution(hold)["alt"][-1] - 100.0
    assert abs(dh_hold) < abs(expect) / 20.0
    # An altimeter file reading the initial height is the same loop as holding it, bit for bit.
    alt_file = tmp_path / "alt.csv"
    alt_file.write_text("t,alt\n-1.0,100.0\n1000.0,100.0\n")
    via_file = tmp_path / "file.csv"
    code, text = _run(["navigate", str(log), *INIT, "--out", str(via_file), "--altimeter", str(alt_file)])
    assert code == 0, text
    np.testing.assert_array_equal(read_solution(via_file)["alt"], read_solution(hold)["alt"])
    short = tmp_path / "short.csv"
    short.write_text("t,alt\n0.0,100.0\n10.0,100.0\n")
    _one_line_error(*_run(["navigate", str(log), *INIT, "--out", str(via_file), "--altimeter", str(short)]), "must cover the whole log")
    _one_line_error(*_run(["navigate", str(log), *INIT, "--out", str(via_file), "--altitude", "column"]), "no alt_aiding column")


def test_flagged_samples_were_navigated_without_a_word(tmp_path: Path) -> None:
    lat, alt, dt, n = math.radians(45.0), 100.0, 0.01, 1000
    w_b, f_b = earth_rate_n(lat), -gravity_n(lat, alt)
    theta, dv = np.tile(w_b * dt, (n, 1)), np.tile(f_b * dt, (n, 1))
    theta[299:309], dv[299:309] = 0.0, 0.0  # a 0.1 s dropout: data rows 301..310 (row 1 is the epoch)
    theta[599, 2] = 8.0 * dt  # one yaw-gyro interval at a range of 8 rad/s (clipped), data row 601: no tilt
    flags = np.zeros(n + 1, dtype=np.uint8)
    flags[300:310] = 1  # FLAG_DROPPED on the rows of the dropout
    log = write_imu_log(tmp_path / "f.csv", t=np.arange(n + 1) * dt, theta_b=theta, dv_b=dv, extra={"flags_gyro0": flags})
    out = tmp_path / "o.csv"
    code, text = _run(["navigate", str(log), *INIT, "--out", str(out), "--range", "gyro=8rad/s,accel=16g"])
    assert code == 0, text
    assert "11 intervals (dropped 10, gyro at its range 1), first at data row 301" in text, text
    # Not bridged, the dropout loses 0.1 s of the reaction to gravity: v_d = g * 0.1 s.
    g = float(np.linalg.norm(gravity_n(lat, alt)))
    assert read_solution(out)["v_d"][-1] == pytest.approx(g * 0.1, rel=2e-2)
    code, text = _run(["navigate", str(log), *INIT, "--out", str(out), "--range", "gyro=8rad/s", "--bridge-flagged"])
    assert code == 0 and "bridged 11" in text, text
    sol = read_solution(out)
    assert np.max(np.abs([sol["v_n"][-1], sol["v_e"][-1], sol["v_d"][-1]])) < 1e-9  # held intervals are exact at rest
    _one_line_error(*_run(["navigate", str(log), *INIT, "--out", str(out), "--range", "gyro=8g"]), "--range", "angular rate")


def test_defect_in_the_first_minute_with_no_physics_check_kept_nothing(tmp_path: Path) -> None:
    log = _rest_log(tmp_path / "rest.csv", n=2000)
    lines = log.read_text().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("t,")) + 900
    lines[k] = lines[k].split(",", 1)[0] + ",nan," + lines[k].split(",", 2)[2]
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    out = tmp_path / "o.csv"
    code, text = _run(["navigate", str(bad), *INIT, "--out", str(out), "--keep-partial", "--no-physics-check", "--chunk-rows", "100"])
    assert code == 2 and "data row 900" in text and "no solution written" in text, text
    assert 100 <= len(read_solution(tmp_path / "o.partial.csv")["t"]) < 900
    # enforced, the defect is met by the check: still one line saying nothing was written
    code, text = _run(["navigate", str(bad), *INIT, "--out", str(out)])
    _one_line_error(code, text, "data row 900", "no solution written")


def test_sigterm_left_the_temporary_file_behind(tmp_path: Path) -> None:
    import os
    import signal

    from schuler.cli import _terminate_like_interrupt

    old = signal.getsignal(signal.SIGTERM)
    try:
        _terminate_like_interrupt()  # what every `schuler` command installs
        out = tmp_path / "o.parquet"
        out.write_bytes(b"previous")
        with pytest.raises(KeyboardInterrupt, match="signal 15"):
            with TableWriter(out, ["t"], units={"t": "s"}) as w:
                w.write({"t": np.arange(5.0)})
                os.kill(os.getpid(), signal.SIGTERM)
        assert out.read_bytes() == b"previous" and sorted(p.name for p in tmp_path.iterdir()) == ["o.parquet"]
    finally:
        signal.signal(signal.SIGTERM, old)


def test_atomic_rename_replaced_the_symlink_and_its_permissions(tmp_path: Path) -> None:
    import os
    import stat

    real = tmp_path / "real.csv"
    real.write_text("old\n")
    os.chmod(real, 0o640)
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    code, text = _run(["navigate", str(_rest_log(tmp_path / "r.csv")), *INIT, "--altitude", "hold", "--out", str(link)])
    assert code == 0, text
    assert link.is_symlink() and "lat_deg" in real.read_text()
    assert stat.S_IMODE(real.stat().st_mode) == 0o640


@pytest.mark.parametrize(
    ("extra", "must", "must_not"),
    [
        (["--coning", "three_sample"], ["--subsamples 3"], ["`subsamples`"]),
        (["--init-alt", "-7000000"], ["'--init-alt'", "must lie"], [": ="]),
    ],
)
def test_messages_named_library_arguments(tmp_path: Path, extra: list[str], must: list[str], must_not: list[str]) -> None:
    log = _rest_log(tmp_path / "r.csv")
    args = ["navigate", str(log), "--init-lat-deg", "45", "--init-lon-deg", "7", *(["--init-alt", "100"] if "--init-alt" not in extra else []), *extra,
            "--out", str(tmp_path / "o.csv")]  # fmt: skip
    code, text = _run(args)
    _one_line_error(code, text, *must)
    for m in must_not:
        assert m not in text, text


def test_init_file_without_alt_blamed_the_flag(tmp_path: Path) -> None:
    init = tmp_path / "init5.toml"
    init.write_text("lat_deg = 45.0\nlon_deg = 7.0\n")
    code, text = _run(["navigate", str(_rest_log(tmp_path / "r.csv")), "--init", str(init), "--out", str(tmp_path / "o.csv")])
    _one_line_error(code, text, "init5.toml has no key 'alt'")
    init.write_text("lat_deg = 45.0\nlon_deg = 7.0\nalt = -7000000.0\n")
    code, text = _run(["navigate", str(_rest_log(tmp_path / "r.csv")), "--init", str(init), "--out", str(tmp_path / "o.csv")])
    _one_line_error(code, text, "key 'alt'", "is outside")
    assert ": =" not in text


def test_explicit_free_channel_warning_blamed_a_missing_altimeter(tmp_path: Path) -> None:
    t = np.arange(501) * 0.01
    lat, alt = math.radians(45.0), 100.0
    log = write_imu_log(tmp_path / "a.csv", t=t, theta_b=np.tile(earth_rate_n(lat) * 0.01, (500, 1)),
                        dv_b=np.tile(-gravity_n(lat, alt) * 0.01, (500, 1)), alt_aiding=np.full(501, alt))  # fmt: skip
    r = CliRunner().invoke(main, ["navigate", str(log), *INIT, "--altitude", "free", "--out", str(tmp_path / "o.csv")])
    assert r.exit_code == 0 and "free (as asked)" in r.output and "give --altitude hold" not in r.output, r.output
