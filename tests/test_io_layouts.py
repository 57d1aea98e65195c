"""Issue 8 §1 and §3: ordinary files accepted (your own column names, units, axes, time
formats, BOM, trailing blank line) and wrong units or axes caught by physics before
navigating. Each test is named after the defect it pins.

Oracles: a body at rest, whose exact rates are w_b = c_bn w_ie_n and f_b = -c_bn g_n (earth
rate and normal gravity of schuler.earth); unit factors from their definitions (g0 =
9.80665 m/s^2 by CGPM 1901, 1 deg = pi/180 rad); the free-fall velocity a wrongly scaled
specific force produces, v_d = (g - |f_read|) t."""

from __future__ import annotations

import csv
import datetime as dt_mod
import math
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from schuler.attitude import dcm_from_euler
from schuler.cli import main
from schuler.earth import earth_rate_n, gravity_n
from schuler.io import ImuLogError, open_imu_log, read_imu_log, read_solution, write_imu_log
from schuler.io.physics_check import check_log_physics

LAT, ALT = math.radians(45.0), 100.0
G0 = 9.80665
DT = 0.01
N = 1000  # 10 s at 100 Hz
INIT = ["--init-lat-deg", "45", "--init-lon-deg", "7", "--init-alt", "100"]


def _rest(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    c_bn = dcm_from_euler(roll=roll, pitch=pitch, yaw=yaw).T
    return np.arange(N + 1) * DT, c_bn @ earth_rate_n(LAT), -(c_bn @ gravity_n(LAT, ALT))


def _rate_csv(path: Path, t: np.ndarray, w: np.ndarray, f: np.ndarray, names: tuple[str, ...] = ("t", "w_x", "w_y", "w_z", "f_x", "f_y", "f_z"),
              t_text: list[str] | None = None, prefix: str = "", suffix: str = "") -> Path:
    rows = np.column_stack([t, np.tile(w, (len(t), 1)), np.tile(f, (len(t), 1))])
    with path.open("w", newline="", encoding="utf-8") as fh:
        fh.write(prefix + ",".join(names) + "\n")
        wr = csv.writer(fh)
        for i, r in enumerate(rows):
            wr.writerow([t_text[i] if t_text else repr(float(r[0]))] + [repr(float(x)) for x in r[1:]])
        fh.write(suffix)
    return path


def _run(args: list[str]) -> tuple[int, str]:
    r = CliRunner(env={"COLUMNS": "400"}).invoke(main, args, terminal_width=400)  # rich tables unwrapped
    return r.exit_code, " ".join(r.output.split())


# --- silent wrong results caught by physics ----------------------------------------------

def test_g_unit_log_at_rest_reached_88_mps_without_a_word(tmp_path: Path) -> None:
    t, w, f = _rest()
    log = _rate_csv(tmp_path / "g.csv", t, w, f / G0)  # specific force written in g, no units line
    out = tmp_path / "sol.csv"
    code, text = _run(["navigate", str(log), *INIT, "--out", str(out)])
    assert code == 2 and "looks like g" in text and "--units accel=g" in text, text
    assert not out.exists()
    # What it did before: the missing (g - 1 m/s^2) accelerates the body down, v_d = (g - |f|) t.
    code, text = _run(["navigate", str(log), *INIT, "--out", str(out), "--no-physics-check"])
    assert code == 0, text
    g = float(np.linalg.norm(gravity_n(LAT, ALT)))
    assert read_solution(out)["v_d"][-1] == pytest.approx((g - g / G0) * N * DT, rel=1e-3)  # 88 m/s
    # Declared, it is converted and stays put.
    code, text = _run(["navigate", str(log), *INIT, "--out", str(out), "--units", "accel=g"])
    assert code == 0, text
    assert abs(read_solution(out)["v_d"][-1]) < 1e-6


def test_deg_per_s_gyro_log_was_navigated_as_rad_per_s(tmp_path: Path) -> None:
    t, w, f = _rest(yaw=math.radians(30.0))
    log = _rate_csv(tmp_path / "d.csv", t, np.degrees(w), f)
    code, text = _run(["navigate", str(log), *INIT, "--init-yaw-deg", "30", "--out", str(tmp_path / "o.csv")])
    assert code == 2 and "deg/s" in text and "--units gyro=deg/s" in text, text
    si = read_imu_log(_rate_csv(tmp_path / "si.csv", t, w, f))
    conv = read_imu_log(log, units={"gyro": "deg/s"})
    np.testing.assert_allclose(conv.w_ib_b, si.w_ib_b, rtol=2e-16 * 4, atol=0)


def test_z_up_log_was_navigated_as_z_down(tmp_path: Path) -> None:
    t, w, f = _rest()
    flu = np.diag([1.0, -1.0, -1.0])  # FRD -> FLU components
    log = _rate_csv(tmp_path / "flu.csv", t, flu @ w, flu @ f)
    code, text = _run(["navigate", str(log), *INIT, "--out", str(tmp_path / "o.csv")])
    assert code == 2 and "z axis points up" in text and "--axes FLU" in text, text
    back = read_imu_log(log, axes="FLU")
    np.testing.assert_array_equal(back.f_ib_b, np.tile(f, (N + 1, 1)))
    np.testing.assert_array_equal(back.w_ib_b, np.tile(w, (N + 1, 1)))
    code, text = _run(["navigate", str(log), *INIT, "--out", str(tmp_path / "o.csv"), "--axes", "FLU"])
    assert code == 0, text


def test_swapped_axes_were_navigated_silently(tmp_path: Path) -> None:
    t, w, f = _rest()
    swap = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # x and z exchanged (a mirror)
    log = _rate_csv(tmp_path / "sw.csv", t, swap @ w, swap @ f)
    code, text = _run(["navigate", str(log), *INIT, "--out", str(tmp_path / "o.csv")])
    assert code == 2 and "swapped" in text and "x axis" in text, text


def test_tilted_start_without_attitude_names_the_leveled_angles(tmp_path: Path) -> None:
    roll, pitch = math.radians(8.0), math.radians(-6.0)
    t, w, f = _rest(roll=roll, pitch=pitch)
    log = _rate_csv(tmp_path / "tilt.csv", t, w, f)
    code, text = _run(["navigate", str(log), *INIT, "--out", str(tmp_path / "o.csv")])
    assert code == 2 and "tilted" in text, text
    # Leveling from exact gravity gives the true roll and pitch (to the printed 0.01 deg).
    assert "--init-roll-deg 8.00 --init-pitch-deg -6.00" in text, text
    code, text = _run(["navigate", str(log), *INIT, "--init-roll-deg", "8", "--init-pitch-deg", "-6", "--out", str(tmp_path / "o.csv")])
    assert code == 0, text


def test_moving_start_is_checked_only_coarsely(tmp_path: Path) -> None:
    t, w, f = _rest()
    rep = check_log_physics(open_imu_log(_rate_csv(tmp_path / "m.csv", t, w, f / G0)), lat=LAT, alt=ALT, v_n=(10.0, 0.0, 0.0))
    assert not rep.checked and any("starts moving" in n for n in rep.notes)
    assert rep.problems and "looks like g" in rep.problems[0]  # the coarse magnitude check still sees it


# --- ordinary files ----------------------------------------------------------------------

def test_own_column_names_units_and_time_in_ms_were_refused(tmp_path: Path) -> None:
    t, w, f = _rest(yaw=0.3)
    names = ("time_ms", "GyroX", "GyroY", "GyroZ", "AccX", "AccY", "AccZ")
    log = _rate_csv(tmp_path / "own.csv", t * 1000.0, np.degrees(w), f / (G0 * 1e-3), names=names)
    cols = {"t": "time_ms", "gx": "GyroX", "gy": "GyroY", "gz": "GyroZ", "ax": "AccX", "ay": "AccY", "az": "AccZ"}
    lg = read_imu_log(log, columns=cols, units={"t": "ms", "gyro": "deg/s", "accel": "mg"})
    assert lg.source == "rates"
    np.testing.assert_allclose(lg.t, t, rtol=1e-15, atol=0)
    np.testing.assert_allclose(lg.w_ib_b, np.tile(w, (N + 1, 1)), rtol=1e-15)
    np.testing.assert_allclose(lg.f_ib_b, np.tile(f, (N + 1, 1)), rtol=1e-15)
    spec = ",".join(f"{k}={v}" for k, v in cols.items())
    code, text = _run(["navigate", str(log), *INIT, "--init-yaw-deg", str(math.degrees(0.3)), "--columns", spec,
                       "--units", "t=ms,gyro=deg/s,accel=mg", "--out", str(tmp_path / "o.parquet")])  # fmt: skip
    assert code == 0, text
    with pytest.raises(ImuLogError, match="the file has no column 'Gyro_X'"):
        open_imu_log(log, columns={**cols, "gx": "Gyro_X"})


def test_raw_counts_with_a_scale_are_converted(tmp_path: Path) -> None:
    t, w, f = _rest()
    counts_th, counts_dv = np.round(w * DT / 1e-9), np.round(f * DT / 1e-6)  # 1 nrad and 1 um/s per count
    p = write_imu_log(tmp_path / "c.csv", t=t, theta_b=np.tile(counts_th, (N, 1)), dv_b=np.tile(counts_dv, (N, 1)))
    p.write_text("".join(ln for ln in p.read_text().splitlines(True) if not ln.startswith("# units:")))  # a counts file declares nothing
    lg = read_imu_log(p, units={"gyro": "1e-9*rad", "accel": "1e-6*m/s"})
    np.testing.assert_allclose(lg.theta_b[0], counts_th * 1e-9, rtol=1e-15)
    np.testing.assert_allclose(lg.dv_b[0], counts_dv * 1e-6, rtol=1e-15)
    with pytest.raises(ImuLogError, match="raw counts need their scale"):
        open_imu_log(p, units={"gyro": "counts"})


def test_unix_epoch_time_intervals_are_resolved(tmp_path: Path) -> None:
    t, w, f = _rest()
    t0 = 1.7e9
    p = _rate_csv(tmp_path / "unix.csv", t0 + t, w, f)
    lg = read_imu_log(p)
    res = float(np.spacing(t0 + t[-1]))  # 2.4e-7 s: the double's resolution at 1.7e9 s
    reader = open_imu_log(p)
    list(reader)
    assert reader.time_resolution == res and lg.time_resolution == res
    assert np.max(np.abs(lg.dt - DT)) <= res  # the intervals are as good as the doubles allow
    # Integer nanoseconds are exact.
    ns = (np.int64(1_700_000_000) * 10**9 + np.arange(N + 1, dtype=np.int64) * 10_000_000)
    p2 = _rate_csv(tmp_path / "ns.csv", t, w, f, t_text=[str(int(x)) for x in ns])
    lg2 = read_imu_log(p2, units={"t": "ns"})
    assert np.all(lg2.dt == DT)


def test_iso_timestamps_are_read_as_utc_seconds(tmp_path: Path) -> None:
    t, w, f = _rest()
    start = dt_mod.datetime(2026, 12, 22, 6, 0, 0, tzinfo=dt_mod.timezone.utc)
    text = [(start + dt_mod.timedelta(milliseconds=10 * k)).isoformat(timespec="milliseconds").replace("+00:00", "Z") for k in range(N + 1)]
    lg = read_imu_log(_rate_csv(tmp_path / "iso.csv", t, w, f, t_text=text))
    assert lg.t[0] == start.timestamp() and np.all(lg.dt == DT)
    naive = [s.replace("T", " ").rstrip("Z") for s in text]  # no zone: taken as UTC
    assert read_imu_log(_rate_csv(tmp_path / "naive.csv", t, w, f, t_text=naive)).t[0] == start.timestamp()


def test_utf8_bom_and_trailing_blank_line_were_refused(tmp_path: Path) -> None:
    t, w, f = _rest()
    ref = read_imu_log(_rate_csv(tmp_path / "plain.csv", t, w, f))
    lg = read_imu_log(_rate_csv(tmp_path / "bom.csv", t, w, f, prefix="\ufeff", suffix="\n\n"))
    np.testing.assert_array_equal(lg.t, ref.t)
    np.testing.assert_array_equal(lg.f_ib_b, ref.f_ib_b)
    assert lg.columns == ref.columns


def test_parquet_column_unit_silently_overrode_file_units(tmp_path: Path) -> None:
    t, w, f = _rest()
    p = write_imu_log(tmp_path / "u.parquet", t=t, theta_b=np.tile(w * DT, (N, 1)), dv_b=np.tile(f * DT, (N, 1)))
    table = pq.read_table(p)
    fields = [fl.with_metadata({"unit": "rad"}) if fl.name == "dtheta_x" else fl for fl in table.schema]
    schema = pa.schema(fields, metadata={"units": '{"dtheta_x": "deg"}'})
    pq.write_table(table.cast(schema), p)
    with pytest.raises(ImuLogError, match="conflicting units for column 'dtheta_x'.*'deg'.*'rad'"):
        open_imu_log(p)


def test_declared_units_conflicting_with_the_file_are_refused(tmp_path: Path) -> None:
    t, w, f = _rest()
    p = _rate_csv(tmp_path / "u.csv", t, w, f, prefix="# units: w_x=rad/s, w_y=rad/s, w_z=rad/s\n")
    with pytest.raises(ImuLogError, match="conflicting units for column 'w_x'.*'rad/s'.*'deg/s'"):
        open_imu_log(p, units={"gyro": "deg/s"})
    assert open_imu_log(p, units={"gyro": "rad/s"}).units["w_x"] == "rad/s"  # the same unit agrees


def test_axes_spellings_and_matrices(tmp_path: Path) -> None:
    t, w, f = _rest()
    p = _rate_csv(tmp_path / "a.csv", t, w, f)
    with pytest.raises(ImuLogError, match="mirror image"):
        open_imu_log(p, axes="FRU")
    with pytest.raises(ImuLogError, match="not a rotation"):
        open_imu_log(p, axes="1,0,0;0,1,0;0,0,2")
    # RFU (x right, y forward, z up, as PSINS logs) as letters and as the matrix c_bs.
    c_bs = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    a = read_imu_log(p, axes="RFU").f_ib_b
    b = read_imu_log(p, axes="0,1,0; 1,0,0; 0,0,-1").f_ib_b
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a[0], c_bs @ f)


def test_allan_refused_unix_time_and_own_layouts(tmp_path: Path) -> None:
    # White gyro noise in deg/s on Unix time under the file's own names: the 1e-6 interval
    # tolerance was finer than the doubles' 2.4e-7 s at t = 1.7e9 s, so it was refused.
    rng = np.random.default_rng(5)
    n, dt, sigma = 20_000, 0.01, 1e-3  # rad/s per sample
    t = 1.7e9 + np.arange(n + 1) * dt
    w = rng.normal(0.0, sigma, (n + 1, 3))
    f = np.tile([0.0, 0.0, -9.8], (n + 1, 1))
    p = tmp_path / "own.csv"
    with p.open("w") as fh:
        fh.write("unix_s,GX,GY,GZ,AX,AY,AZ\n")
        for k in range(n + 1):
            fh.write(",".join([repr(float(t[k]))] + [repr(float(x)) for x in np.degrees(w[k])] + [repr(float(x)) for x in f[k]]) + "\n")
    cols = "t=unix_s,gx=GX,gy=GY,gz=GZ,ax=AX,ay=AY,az=AZ"
    out = tmp_path / "a.png"
    r = CliRunner(env={"COLUMNS": "300"}).invoke(main, ["allan", str(p), "--columns", cols, "--units", "gyro=deg/s", "--axis", "x",
                                                        "--plot", str(out)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # ARW of white rate noise: N = sigma sqrt(dt) rad/sqrt(s) -> deg/sqrt(h) (x 180/pi x 60).
    arw = sigma * math.sqrt(dt) * math.degrees(1.0) * 60.0
    row = next(ln for ln in r.output.splitlines() if "random walk" in ln.lower() and "rate" not in ln.lower())
    value = float(row.split("│")[2].strip().split()[0])
    assert value == pytest.approx(arw, rel=0.05)


# --- regressions found by review: false positives and declarations without effect ----------

@pytest.mark.parametrize(("name", "duration"), [("scoresby", "60.0"), ("coning", None), ("sculling", None)])
def test_bundled_scenarios_were_refused_by_the_physics_check(tmp_path: Path, name: str, duration: str | None) -> None:
    # High-rate and high-g test motions (6.3 rad/s, 10.8 rad/s, 70 m/s^2) are not unit errors.
    from schuler.trajectory import SCENARIO_DIR

    text = (SCENARIO_DIR / f"{name}.toml").read_text()
    if duration is not None:
        text = text.replace("duration = 3600.0", f"duration = {duration}")
    scen = tmp_path / f"{name}.toml"
    scen.write_text(text)
    truth = tmp_path / f"{name}.parquet"
    code, out = _run(["trajectory", str(scen), "--out", str(truth)])
    assert code == 0, out
    sub = ["--subsamples", "4"] if "four_sample" in out else []
    code, out = _run(["navigate", str(truth), "--init-from-truth", "--out", str(tmp_path / "s.parquet"), "--output-every", "100", *sub])
    assert code == 0, out


def test_short_unit_keys_were_ignored_without_a_column_map(tmp_path: Path) -> None:
    t, w, f = _rest()
    log = _rate_csv(tmp_path / "g.csv", t, w, f / G0)
    out = tmp_path / "o.csv"
    code, text = _run(["navigate", str(log), *INIT, "--units", "ax=g,ay=g,az=g", "--altitude", "hold", "--out", str(out)])
    assert code == 0, text
    assert abs(read_solution(out)["v_d"][-1]) < 1e-6
    # a unit for a column the log does not read is refused, not dropped
    code, text = _run(["navigate", str(log), *INIT, "--units", "dtheta_x=deg", "--out", str(out)])
    assert code == 2 and "does not read" in text and "dtheta_x" in text, text


def test_pull_away_after_one_second_was_called_tilted(tmp_path: Path) -> None:
    t, w, f = _rest()
    for rest_s, checked in ((1.0, False), (3.0, True)):
        ff = np.tile(f, (len(t), 1))
        ff[t > rest_s, 0] += 2.0  # 2 m/s^2 forward after the rest
        p = tmp_path / f"pull{rest_s}.csv"
        write_imu_log(p, t=t, w_ib_b=np.tile(w, (len(t), 1)), f_ib_b=ff)
        rep = check_log_physics(open_imu_log(p), lat=LAT, alt=ALT, c_nb=np.eye(3))
        assert rep.ok, rep.problems
        assert rep.checked is checked
        if checked:
            assert rep.t_static is not None and rep.t_static[1] <= rest_s


def test_time_in_ms_was_read_as_seconds(tmp_path: Path) -> None:
    t, w, f = _rest()
    rate = _rate_csv(tmp_path / "ms.csv", t * 1000.0, w, f)
    inc = write_imu_log(tmp_path / "inc_ms.csv", t=t * 1000.0, theta_b=np.tile(w * DT, (N, 1)), dv_b=np.tile(f * DT, (N, 1)))
    inc.write_text("".join(ln for ln in inc.read_text().splitlines(True) if not ln.startswith("# units:")))
    for p in (rate, inc):
        code, text = _run(["navigate", str(p), *INIT, "--out", str(tmp_path / "o.csv")])
        assert code == 2 and "t looks like it is in ms" in text and "--units t=ms" in text, text
        assert "accel" not in text  # the time unit is blamed, not the accelerometers
    code, text = _run(["navigate", str(rate), *INIT, "--units", "t=ms", "--out", str(tmp_path / "o.csv")])
    assert code == 0, text


def test_uncalibrated_mems_gyro_offset_was_called_deg_per_s(tmp_path: Path) -> None:
    t, w, f = _rest()
    offset = np.radians([4.0, -2.0, 1.0])  # rad/s: a consumer MEMS zero-rate offset
    code, text = _run(["navigate", str(_rate_csv(tmp_path / "b.csv", t, w + offset, f)), *INIT, "--altitude", "hold",
                       "--out", str(tmp_path / "o.csv")])  # fmt: skip
    assert code == 0, text


def test_saturated_rate_sample_was_missed(tmp_path: Path) -> None:
    t, w, f = _rest()
    ww = np.tile(w, (len(t), 1))
    ww[500, 2] = math.radians(450.0)  # one sample pinned at the range: both intervals it bounds are bad
    p = tmp_path / "sat.csv"
    write_imu_log(p, t=t, w_ib_b=ww, f_ib_b=np.tile(f, (len(t), 1)))
    code, text = _run(["navigate", str(p), *INIT, "--range", "gyro=450deg/s", "--altitude", "hold", "--out", str(tmp_path / "o.csv")])
    assert code == 0 and "2 intervals (gyro at its range 2), first at data row 501" in text, text
    code, text = _run(["navigate", str(p), *INIT, "--range", "accel=16", "--out", str(tmp_path / "o.csv")])
    assert code == 2 and "'16' is not a number with a unit" in text, text


def test_integer_time_guessed_from_row_one_refused_decimals(tmp_path: Path) -> None:
    t, w, f = _rest()
    text = [str(int(round(x * 1000))) for x in t]
    text[3] += ".0"  # "30.0": a number, and the same whole ms
    lg = read_imu_log(_rate_csv(tmp_path / "m.csv", t, w, f, t_text=text), units={"t": "ms"})
    assert np.all(lg.dt == DT)


@pytest.mark.parametrize("chunk_rows", [2, 3, 4, 7])
def test_trailing_blank_lines_across_a_chunk_boundary_were_refused(tmp_path: Path, chunk_rows: int) -> None:
    t, w, f = _rest()
    lg = read_imu_log(_rate_csv(tmp_path / "tb.csv", t, w, f, suffix="\n\n\n"), chunk_rows=chunk_rows)
    assert len(lg.t) == N + 1 and lg.t[-1] == t[-1]
