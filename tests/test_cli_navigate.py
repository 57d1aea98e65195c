"""`schuler navigate`, `schuler trajectory`, `schuler imu simulate` end to end.

Oracles: a body at rest on the earth, whose exact increments are Δθ_b = c_bn w_ie_n dt and
Δv_b = −c_bn g_n dt (schuler.earth rate and normal gravity), stays where it started; the
chunked, decimated CLI solution equals one batch `schuler.strapdown.integrate` call bit for
bit (the glue adds no arithmetic); the trajectory generator's truth bounds a manoeuvre; bad
files end with exit code != 0 and the reader's message naming the row."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from schuler.attitude import dcm_from_euler, quat_from_euler
from schuler.cli import main
from schuler.earth import earth_rate_n, gravity_n, lla_to_ned
from schuler.io import read_imu_log, read_solution, write_imu_log

LAT, LON, ALT = math.radians(45.0), math.radians(7.0), 100.0
ROLL, PITCH, YAW = math.radians(2.0), math.radians(-3.0), math.radians(30.0)
DT = 0.01
N = 6000  # 60 s at 100 Hz

INIT = ["--init-lat-deg", "45", "--init-lon-deg", "7", "--init-alt", "100",
        "--init-roll-deg", "2", "--init-pitch-deg", "-3", "--init-yaw-deg", "30"]  # fmt: skip


def _stationary() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    c_bn = dcm_from_euler(roll=ROLL, pitch=PITCH, yaw=YAW).T
    w_b = c_bn @ earth_rate_n(LAT)
    f_b = -(c_bn @ gravity_n(LAT, ALT))
    t = np.arange(N + 1) * DT
    return t, w_b, f_b, c_bn


@pytest.fixture(scope="module")
def stationary_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    t, w_b, f_b, _ = _stationary()
    p = tmp_path_factory.mktemp("logs") / "stationary.csv"
    return write_imu_log(p, t=t, theta_b=np.tile(w_b * DT, (N, 1)), dv_b=np.tile(f_b * DT, (N, 1)))


def _run(args: list[str]) -> tuple[int, str]:
    r = CliRunner().invoke(main, args, terminal_width=200)
    return r.exit_code, r.output


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_navigate_stationary_stays_put(tmp_path: Path, stationary_log: Path, fmt: str) -> None:
    out = tmp_path / f"sol.{fmt}"
    code, text = _run(["navigate", str(stationary_log), *INIT, "--out", str(out), "--chunk-rows", "1000"])
    assert code == 0, text
    sol = read_solution(out)
    assert len(sol["t"]) == N + 1 and sol["t"][-1] == N * DT
    d = lla_to_ned(np.radians(sol["lat_deg"][-1]), np.radians(sol["lon_deg"][-1]), sol["alt"][-1], lat0=LAT, lon0=LON, alt0=ALT)
    assert math.hypot(d[0], d[1]) < 1e-6  # m after 60 s
    assert abs(d[2]) < 1e-6
    assert np.max(np.abs([sol["v_n"], sol["v_e"], sol["v_d"]])) < 1e-8  # m/s
    for name, ref in (("roll_deg", ROLL), ("pitch_deg", PITCH), ("yaw_deg", YAW)):
        assert abs(math.radians(sol[name][-1]) - ref) < 1e-10  # rad
    assert "intervals (samples)" in text and "6000" in text and "60.000000" in text


def test_navigate_rates_log_stays_put(tmp_path: Path) -> None:
    t, w_b, f_b, _ = _stationary()
    log = write_imu_log(tmp_path / "rates.parquet", t=t[:1001], w_ib_b=np.tile(w_b, (1001, 1)), f_ib_b=np.tile(f_b, (1001, 1)))
    out = tmp_path / "sol.csv"
    code, text = _run(["navigate", str(log), *INIT, "--out", str(out)])
    assert code == 0, text
    sol = read_solution(out)
    d = lla_to_ned(np.radians(sol["lat_deg"][-1]), np.radians(sol["lon_deg"][-1]), sol["alt"][-1], lat0=LAT, lon0=LON, alt0=ALT)
    assert np.max(np.abs(d)) < 1e-7 and "rates" in text


def test_chunked_decimated_cli_equals_one_batch_integrate(tmp_path: Path, stationary_log: Path) -> None:
    """The CLI's chunking, decimation alignment, time stamps and degree conversion add nothing:
    a 250-row chunking with --output-every 7 equals one `integrate(..., output_every=7)`."""
    from schuler.strapdown import integrate

    t, w_b, f_b, _ = _stationary()
    # A slightly moving record so the state actually changes from row to row.
    rng = np.random.default_rng(11)
    theta = np.tile(w_b * DT, (N, 1)) + 1e-7 * rng.standard_normal((N, 3))
    dv = np.tile(f_b * DT, (N, 1)) + 1e-4 * rng.standard_normal((N, 3))
    t = 5000.0 + t
    log = write_imu_log(tmp_path / "moving.parquet", t=t, theta_b=theta, dv_b=dv, alt_aiding=np.full(N, ALT))
    out = tmp_path / "sol.parquet"
    code, text = _run(["navigate", str(log), *INIT, "--out", str(out), "--chunk-rows", "250", "--output-every", "7",
                       "--frame", "wander", "--altimeter-tau", "50"])  # fmt: skip
    assert code == 0, text
    ref = integrate(np.diff(t), theta, dv, lat=LAT, lon=LON, alt=ALT, v_n=np.zeros(3),
                    q_nb=quat_from_euler(roll=ROLL, pitch=PITCH, yaw=YAW), frame="wander",
                    altimeter=np.full(N, ALT), altimeter_tau=50.0, output_every=7)  # fmt: skip
    sol = read_solution(out)
    assert len(sol["t"]) == len(ref.t) == 1 + N // 7
    np.testing.assert_array_equal(sol["t"], t[::7])  # the log's own time stamps
    np.testing.assert_array_equal(sol["lat_deg"], np.degrees(ref.lat))
    np.testing.assert_array_equal(sol["lon_deg"], np.degrees(ref.lon))
    np.testing.assert_array_equal(sol["alt"], ref.alt)
    np.testing.assert_array_equal(np.column_stack([sol["v_n"], sol["v_e"], sol["v_d"]]), ref.v_n)
    np.testing.assert_array_equal(np.column_stack([sol[f"q{i}"] for i in range(4)]), ref.q_nb)
    np.testing.assert_array_equal(sol["yaw_deg"], np.degrees(ref.yaw))
    assert "altimeter-aided" in text


def test_trajectory_then_navigate_from_truth_reports_small_errors(tmp_path: Path) -> None:
    scen = tmp_path / "turn.toml"
    scen.write_text(
        'name = "turn"\n[start]\nlat_deg = 30.0\nlon_deg = -100.0\nalt = 1000.0\nspeed = 100.0\nheading_deg = 45.0\n'
        "[[segment]]\nduration = 60.0\ntransition = 5.0\nturn_rate_dps = 3.0\n"
        "[output]\nrate_hz = 100.0\nduration = 60.0\n"
    )
    log = tmp_path / "turn.parquet"
    code, text = _run(["trajectory", str(scen), "--out", str(log)])
    assert code == 0, text
    assert "6001 rows" in text
    out = tmp_path / "sol.csv"
    code, text = _run(["navigate", str(log), "--init-from-truth", "--out", str(out)])
    assert code == 0, text
    assert "truth: final horizontal error, m" in text
    truth = read_imu_log(log).truth
    sol = read_solution(out)
    d = lla_to_ned(np.radians(sol["lat_deg"]), np.radians(sol["lon_deg"]), sol["alt"], lat0=truth["lat"], lon0=truth["lon"], alt0=truth["alt"])
    # m over a 60 s turn with ideal increments and a free vertical channel (measured 0.31 mm
    # horizontal and 0.66 mm vertical at the end with the two-sample NED navigator).
    assert np.max(np.hypot(d[:, 0], d[:, 1])) < 1e-3
    assert np.max(np.abs(d[:, 2])) < 2e-3


def test_bad_files_exit_nonzero_naming_the_row(tmp_path: Path, stationary_log: Path) -> None:
    lines = stationary_log.read_text().splitlines()
    header_lines = next(i for i, line in enumerate(lines) if line.startswith("t,")) + 1
    nan = lines.copy()
    fields = nan[header_lines + 99].split(",")  # data row 100
    fields[4] = "nan"
    nan[header_lines + 99] = ",".join(fields)
    p = tmp_path / "nan.csv"
    p.write_text("\n".join(nan) + "\n")
    code, text = _run(["navigate", str(p), *INIT, "--out", str(tmp_path / "o.csv")])
    assert code != 0
    assert "column 'dv_x' at data row 100" in text and "must be finite" in text

    rep = lines[: header_lines + 10]
    rep[header_lines + 5] = rep[header_lines + 4]  # data row 6 repeats row 5
    p = tmp_path / "rep.csv"
    p.write_text("\n".join(rep) + "\n")
    code, text = _run(["navigate", str(p), *INIT, "--out", str(tmp_path / "o.csv")])
    assert code != 0 and "data row 6" in text and "(repeated)" in text

    miss = tmp_path / "miss.csv"
    miss.write_text("t,dtheta_x,dtheta_y,dtheta_z\n0,0,0,0\n1,0,0,0\n")
    code, text = _run(["navigate", str(miss), *INIT, "--out", str(tmp_path / "o.csv")])
    assert code != 0 and "missing columns" in text and "dv_x" in text


def test_navigate_init_options(tmp_path: Path, stationary_log: Path) -> None:
    code, text = _run(["navigate", str(stationary_log), "--init-lat-deg", "45", "--out", str(tmp_path / "o.csv")])
    assert code == 2 and "--init-lon-deg, --init-alt" in text
    code, text = _run(["navigate", str(stationary_log), "--init-lat-deg", "95", "--init-lon-deg", "0", "--init-alt", "0", "--out", str(tmp_path / "o.csv")])
    assert code == 2 and "--init-lat-deg" in text
    bad = tmp_path / "bad.toml"
    bad.write_text("lat_deg = 45.0\nlongitude = 7.0\n")
    code, text = _run(["navigate", str(stationary_log), "--init", str(bad), "--out", str(tmp_path / "o.csv")])
    assert code == 2 and "unknown key 'longitude'" in text
    good = tmp_path / "init.toml"
    good.write_text("[init]\nlat_deg = 45.0\nlon_deg = 7.0\nalt = 100.0\nroll_deg = 2.0\npitch_deg = -3.0\nyaw_deg = 30.0\n")
    out = tmp_path / "o.csv"
    code, text = _run(["navigate", str(stationary_log), "--init", str(good), "--out", str(out), "--output-every", "600"])
    assert code == 0, text
    sol = read_solution(out)
    assert len(sol["t"]) == 11 and abs(sol["lat_deg"][-1] - 45.0) < 1e-11
    code, text = _run(["navigate", str(stationary_log), "--init-from-truth", "--out", str(out)])
    assert code != 0 and "needs the truth columns" in text


def test_imu_simulate_writes_a_navigable_log(tmp_path: Path) -> None:
    from schuler.imu import simulate_scenario

    scen = tmp_path / "sim.toml"
    scen.write_text(
        '[imu]\npreset = "tactical-fog"\n[scenario]\ndt_s = 0.01\nduration_s = 5\nseed = 3\n'
        "w_ib_b = [0.0, 0.0, 7.292115e-5]\nf_ib_b = [0.0, 0.0, -9.80665]\n"
    )
    out = tmp_path / "imu.parquet"
    code, text = _run(["imu", "simulate", str(scen), "--out", str(out)])
    assert code == 0, text
    ref = simulate_scenario(scen)
    log = read_imu_log(out)
    np.testing.assert_array_equal(log.theta_b, ref["gyro"])
    np.testing.assert_array_equal(log.dv_b, ref["accel"])
    np.testing.assert_array_equal(log.t[:-1], ref["t"])
    code, text = _run(["navigate", str(out), "--init-lat-deg", "0", "--init-lon-deg", "0", "--init-alt", "0", "--out", str(tmp_path / "s.csv")])
    assert code == 0, text


def test_imu_simulate_from_a_trajectory_scenario_navigates_against_its_truth(tmp_path: Path) -> None:
    # [scenario] trajectory = ...: the generator's exact increments feed the sensor model and
    # the log carries the truth. With the error-free preset the measured increments equal the
    # ideal ones, and navigating from the truth stays on it (the closed-loop test of the
    # generator and navigator, now through two CLI commands and two files).
    traj = tmp_path / "rest.toml"
    traj.write_text('name = "rest"\n[start]\nlat_deg = 45.0\nlon_deg = 7.0\nalt = 100.0\n[output]\nrate_hz = 100.0\nduration = 20.0\n')
    scen = tmp_path / "sim.toml"
    scen.write_text('[imu]\npreset = "ideal"\n[scenario]\ndt_s = 0.01\nseed = 1\ntrajectory = "rest.toml"\n')
    out = tmp_path / "imu.parquet"
    code, text = _run(["imu", "simulate", str(scen), "--out", str(out)])
    assert code == 0, text
    log = read_imu_log(out)
    assert log.theta_b.shape == (2000, 3)
    # at rest: w_ib_b = c_bn w_ie_n (level, heading north: c_bn = I), so dtheta = w_ie_n dt exactly
    np.testing.assert_allclose(log.theta_b, np.tile(earth_rate_n(math.radians(45.0)) * 0.01, (2000, 1)), rtol=1e-12, atol=0)
    sol = tmp_path / "s.parquet"
    code, text = _run(["navigate", str(out), "--init-from-truth", "--out", str(sol)])
    assert code == 0, text
    s = read_solution(sol)
    assert abs(math.radians(float(s["lat_deg"][-1])) - math.radians(45.0)) * 6.4e6 < 1e-6  # metres
    # dt_s must match the trajectory's rate, and the sources exclude each other
    scen.write_text('[imu]\npreset = "ideal"\n[scenario]\ndt_s = 0.02\ntrajectory = "rest.toml"\n')
    code, text = _run(["imu", "simulate", str(scen), "--out", str(out)])
    assert code != 0 and "dt_s" in text
    scen.write_text('[imu]\npreset = "ideal"\n[scenario]\ndt_s = 0.01\nduration_s = 5\ntrajectory = "rest.toml"\n')
    code, text = _run(["imu", "simulate", str(scen), "--out", str(out)])
    assert code != 0 and "duration_s" in text


@pytest.mark.parametrize("args", [["navigate"], ["trajectory"], ["imu"], ["imu", "simulate"]])
def test_new_commands_have_help_with_units(args: list[str]) -> None:
    code, text = _run([*args, "--help"])
    assert code == 0 and "Usage:" in text
    if args == ["navigate"]:
        for unit in ("degrees", "m/s", ", m.", "rad/s"):
            assert unit in text


def test_defect_late_in_the_file_leaves_no_partial_solution(tmp_path: Path, stationary_log: Path) -> None:
    lines = stationary_log.read_text().splitlines()
    header_lines = next(i for i, line in enumerate(lines) if line.startswith("t,")) + 1
    k = header_lines + 4999  # data row 5000, in the fifth 1000-row chunk
    lines[k] = lines[k].split(",", 1)[0] + ",inf," + lines[k].split(",", 2)[2]
    p = tmp_path / "late.csv"
    p.write_text("\n".join(lines) + "\n")
    out = tmp_path / "o.parquet"
    code, text = _run(["navigate", str(p), *INIT, "--out", str(out), "--chunk-rows", "1000"])
    assert code != 0 and "column 'dtheta_x' at data row 5000" in text
    assert not out.exists()
    code, text = _run(["navigate", str(stationary_log), *INIT, "--out", str(stationary_log)])
    assert code != 0 and "must differ from the IMU log" in text
    assert stationary_log.stat().st_size > 0


def test_navigator_option_errors_are_reported(tmp_path: Path, stationary_log: Path) -> None:
    code, text = _run(["navigate", str(stationary_log), *INIT, "--coning", "three_sample", "--out", str(tmp_path / "o.csv")])
    assert code != 0 and "sub-samples" in text


def test_alt_aiding_column_damps_the_vertical_channel(tmp_path: Path) -> None:
    """A 0.5 m/s down-velocity error with the altimeter reading the true (constant) height.
    The third-order loop (triple pole at -1/tau, tau = 10 s) gives δh(0) = 0, δh'(0) = -0.5 m/s,
    δh''(0) = k1 · 0.5 = 1.5/tau m/s², hence δh(t) = (-0.5 t + 0.25 t²/tau) e^(-t/tau):
    0.14873 m at 60 s. The free channel drifts by about -0.5 m/s x 60 s."""
    t, w_b, f_b, _ = _stationary()
    kw = dict(t=t, theta_b=np.tile(w_b * DT, (N, 1)), dv_b=np.tile(f_b * DT, (N, 1)))
    aided = write_imu_log(tmp_path / "aided.parquet", alt_aiding=np.full(N, ALT), **kw)  # type: ignore[arg-type]
    out_a, out_f = tmp_path / "a.csv", tmp_path / "f.csv"
    for out, extra in ((out_a, []), (out_f, ["--no-alt-aiding"])):
        code, text = _run(["navigate", str(aided), *INIT, "--init-v-d", "0.5", "--altimeter-tau", "10", "--out", str(out), *extra])
        assert code == 0, text
    tau, t_end = 10.0, N * DT
    closed_form = (-0.5 * t_end + 0.25 * t_end**2 / tau) * math.exp(-t_end / tau)
    assert abs(read_solution(out_a)["alt"][-1] - ALT - closed_form) < 1e-3  # m (100 Hz discretization, measured 4.7e-4)
    assert read_solution(out_f)["alt"][-1] - ALT < -25.0  # about -0.5 m/s x 60 s, and growing


def test_end_time_hint(tmp_path: Path, stationary_log: Path) -> None:
    from schuler.io import open_imu_log

    assert open_imu_log(stationary_log).end_time_hint() == N * DT
    t, w_b, f_b, _ = _stationary()
    p = write_imu_log(tmp_path / "h.parquet", t=t[:11], theta_b=np.zeros((10, 3)), dv_b=np.zeros((10, 3)))
    assert open_imu_log(p, chunk_rows=4).end_time_hint() == t[10]
