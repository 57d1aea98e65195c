"""Issue 8: `schuler imu simulate` streams (bounded memory, bit-identical to one call for the
same seed), writes the reference height `alt_aiding`, refuses durations that are not whole
samples, and reports config errors in one line naming the file and the key.

Oracles: one `simulate(...)` call over the in-memory ideal increments of `trajectory.generate`
(an independent path through the core: one process call, no chunking); numpy's PCG64 drawn in
one call for the altimeter noise; the closed forms k * dt_s for the nearest valid durations.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import schuler.trajectory as tj
from schuler import imu
from schuler.imu.scenario import ALT_STREAM
from schuler.io._tables import read_table
from schuler.io.imu_log import read_imu_log

TRAJ = """name = "f8"
[start]
lat_deg = 45.0
alt = 300.0
speed = 60.0
[figure8]
turn_rate_dps = 6.0
transition = 3.0
[output]
rate_hz = 100.0
duration = {duration}
"""

# Every stateful part of the sensor model: turn-on draws, Gauss-Markov, bias and scale random
# walks, 1/f, white noise, harmonics (time), accumulating quantization (remainders), a fault
# window (time) and the lever-arm angular acceleration (previous rate).
SIM = """[imu]
preset = "tactical-fog"
[imu.gyro]
gm_sigma_dph = 0.5
gm_tau_s = 20.0
bias_rw_dph_rt_h = 0.1
scale_rw_ppm_rt_h = 5.0
quant_mode = "accumulating"
lsb_urad = 0.3
harmonics = [{{ sensor = 1, amplitude = 2.0, freq_hz = 0.7 }}]
[imu.accel]
lever_arm_m = [[0.1, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.3]]
quant_mode = "accumulating"
lsb_mm_s = 0.05
[[imu.faults]]
cluster = "gyro"
sensor = 2
kind = "bias_step"
t_start_s = 3.0
t_end_s = 5.0
step = 10.0
[scenario]
dt_s = 0.01
seed = {seed}
trajectory = "traj.toml"
temperature_c = 31.0
{altimeter}
"""


def _files(tmp_path: Path, *, duration: float = 12.0, seed: int = 7, sigma: float | None = 1.5) -> Path:
    (tmp_path / "traj.toml").write_text(TRAJ.format(duration=duration))
    alt = "" if sigma is None else f"[altimeter]\nsigma = {sigma}\n"
    p = tmp_path / "sim.toml"
    p.write_text(SIM.format(seed=seed, altimeter=alt))
    return p


def _reference(p: Path, sigma: float, seed: int) -> dict[str, Any]:
    """The record computed in memory by one call of each part."""
    s = imu.load_simulation(p)
    d = s.scenario.trajectory_scenario(s.base).generate()
    n = len(d)
    out = imu.simulate(d.theta_b, d.dv_b, 0.01, model=s.imu, seed=seed, temperature=np.full(n, 31.0))
    noise = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, ALT_STREAM]))).standard_normal(n + 1)
    return {"data": d, "out": out, "alt_aiding": d.alt + sigma * noise}


def _concat(chunks: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return {c: np.concatenate([ch[c] for ch in chunks]) for c in chunks[0]}


@pytest.mark.parametrize("chunk_rows", [1, 5, 64, 100_000])
def test_imu_simulate_whole_record_in_memory_streamed_rows_bit_identical(tmp_path: Path, chunk_rows: int) -> None:
    p = _files(tmp_path)
    ref = _reference(p, 1.5, 7)
    run = imu.simulate_scenario_rows(p, chunk_rows=chunk_rows)
    assert run.rows_total == 1201 and run.has_truth
    got = _concat(list(run))
    zero = np.zeros((1, 3))
    np.testing.assert_array_equal(got["gyro"], np.vstack([zero, ref["out"].gyro]))
    np.testing.assert_array_equal(got["accel"], np.vstack([zero, ref["out"].accel]))
    np.testing.assert_array_equal(got["flags"][1:], ref["out"].flags)
    assert got["flags"][301:500, 2].tolist() == [imu.FLAG_BIAS_STEP] * 199  # the fault window, rows 301..500
    np.testing.assert_array_equal(got["theta_b"][1:], ref["data"].theta_b)
    np.testing.assert_array_equal(got["alt"], ref["data"].alt)
    np.testing.assert_array_equal(got["q_nb"], ref["data"].q_nb)
    np.testing.assert_array_equal(got["alt_aiding"], ref["alt_aiding"])
    np.testing.assert_array_equal(got["t"], np.arange(1201) * 0.01)


def test_imu_simulate_in_memory_api_equals_streamed_constant_and_npz(tmp_path: Path) -> None:
    # the other two sources: constant rates and an .npz of increments (with a temperature)
    const = tmp_path / "c.toml"
    const.write_text('[imu]\npreset = "consumer-mems"\n[scenario]\ndt_s = 0.01\nduration_s = 3.0\nseed = 4\n'
                     "w_ib_b = [0.01, 0.0, 7.292115e-5]\nf_ib_b = [0.1, 0.0, -9.80665]\n")
    rng = np.random.default_rng(0)
    np.savez(tmp_path / "in.npz", theta_b=rng.normal(0, 1e-3, (250, 3)), dv_b=rng.normal(0, 1e-2, (250, 3)), temperature=rng.normal(30, 1, 250))
    npz = tmp_path / "n.toml"
    npz.write_text('[imu]\npreset = "consumer-mems"\n[scenario]\ndt_s = 0.01\nseed = 5\ninput_npz = "in.npz"\n')
    for p in (const, npz):
        ref = imu.simulate_scenario(p)
        for chunk_rows in (1, 7, 1000):
            got = _concat(list(imu.simulate_scenario_rows(p, chunk_rows=chunk_rows)))
            np.testing.assert_array_equal(got["gyro"][1:], ref["gyro"])
            np.testing.assert_array_equal(got["accel"][1:], ref["accel"])
            np.testing.assert_array_equal(got["dv_b"][1:], ref["dv_b"])
            assert not got["gyro"][0].any() and "alt_aiding" not in got


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_write_simulated_log_same_file_for_any_chunk_size_with_alt_aiding(tmp_path: Path, suffix: str) -> None:
    p = _files(tmp_path, duration=6.0)
    ref = _reference(p, 1.5, 7)
    for chunk_rows in (3, 250, 100_000):
        out = imu_log_path = tmp_path / f"o{chunk_rows}{suffix}"
        from schuler.io.simulated import write_simulated_log

        write_simulated_log(p, out, chunk_rows=chunk_rows)
        log = read_imu_log(imu_log_path)
        np.testing.assert_array_equal(log.theta_b, ref["out"].gyro)
        np.testing.assert_array_equal(log.dv_b, ref["out"].accel)
        cols, units = read_table(out)
        np.testing.assert_array_equal(cols["alt_aiding"], ref["alt_aiding"])
        np.testing.assert_array_equal(cols["alt"], ref["data"].alt)
        assert units["alt_aiding"] == "m" and units["flags_gyro2"] == "bits"
        if suffix == ".parquet":  # CSV carries no dtypes
            assert cols["flags_gyro2"].dtype == np.uint8


def test_alt_aiding_is_the_truth_height_plus_seeded_white_noise(tmp_path: Path) -> None:
    p = _files(tmp_path, duration=60.0, sigma=None)  # no [altimeter]: the exact truth height
    exact = _concat(list(imu.simulate_scenario_rows(p)))
    np.testing.assert_array_equal(exact["alt_aiding"], exact["alt"])
    p = _files(tmp_path, duration=60.0, sigma=2.0)
    a = _concat(list(imu.simulate_scenario_rows(p)))
    e = a["alt_aiding"] - a["alt"]
    # 6001 draws: sample sd within 5 % (about 5.5 sigma of the sd estimator), mean within 4 sd/sqrt(n)
    assert abs(np.std(e) / 2.0 - 1.0) < 0.05 and abs(np.mean(e)) < 4 * 2.0 / np.sqrt(e.size)
    np.testing.assert_array_equal(_concat(list(imu.simulate_scenario_rows(p)))["alt_aiding"], a["alt_aiding"])
    p = _files(tmp_path, duration=60.0, sigma=2.0, seed=8)
    assert not np.array_equal(_concat(list(imu.simulate_scenario_rows(p)))["alt_aiding"], a["alt_aiding"])
    # the noise does not disturb the IMU streams
    np.testing.assert_array_equal(_concat(list(imu.simulate_scenario_rows(_files(tmp_path, duration=60.0, sigma=0.0, seed=7))))["gyro"], a["gyro"])


def test_altimeter_without_truth_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "c.toml"
    p.write_text('[scenario]\ndt_s = 0.01\nduration_s = 1.0\nw_ib_b = [0, 0, 0]\nf_ib_b = [0, 0, -9.8]\n[altimeter]\nsigma = 1.0\n')
    with pytest.raises(ValueError, match=r"\[altimeter\]: needs the truth height of a `trajectory`"):
        imu.load_simulation(p)


def test_imu_duration_not_whole_samples_is_refused_not_rounded(tmp_path: Path) -> None:
    # Regression: `int(round(duration_s / dt_s))` silently changed 1.004 s at 100 Hz to 1.0 s.
    p = tmp_path / "c.toml"
    p.write_text('[scenario]\ndt_s = 0.01\nduration_s = 1.004\nw_ib_b = [0, 0, 0]\nf_ib_b = [0, 0, -9.8]\n')
    for call in (imu.simulate_scenario, imu.load_simulation, lambda q: list(imu.simulate_scenario_rows(q))):
        with pytest.raises(ValueError) as e:
            call(p)
        msg = str(e.value)
        assert msg.startswith(f"{p}: [scenario] duration_s: 1.004 s is not a whole number"), msg
        assert "1 s (100 samples) or 1.01 s (101 samples)" in msg, msg
    (tmp_path / "traj.toml").write_text(TRAJ.format(duration=2.005))
    q = tmp_path / "s.toml"
    q.write_text('[scenario]\ndt_s = 0.01\ntrajectory = "traj.toml"\n')
    with pytest.raises(ValueError, match=r"traj\.toml: \[output\] duration: 2\.005 s .* use 2 s \(200 samples\) or 2\.01 s \(201 samples\)"):
        imu.load_simulation(q)


@pytest.mark.parametrize(
    ("imu_table", "scenario", "expected"),
    [
        ("[imu.gyro]\narw_deg_rt_h = -1\n", "", "[imu.gyro] arw_deg_rt_h: must be >= 0, got -1"),
        ("[imu.gyro]\narw_dph = 0.1\n", "", "[imu.gyro] arw_dph: unknown key"),
        ("[imu.gyro]\nbias_dph = [1.0, 2.0]\n", "", "[imu.gyro] bias_dph: must have 3 values"),
        ('[imu.gyro]\nquant_mode = "ThreeSample"\n', "", "[imu.gyro] quant_mode: must be one of 'none', 'accumulating' or 'independent'"),
        ("[imu.accel]\nvrw_m_s_rt_h = [0.1, -0.2, 0.1]\n", "", "[imu.accel] vrw_m_s_rt_h: must be >= 0, got -0.2 for sensor 1"),
        ("[imu]\nturn_on = 1.5\n", "", "[imu] turn_on: must be an integer, got 1.5"),
        ("", "seed = -3\n", "[scenario] seed: must be >= 0, got -3"),
        ("", 'dt_s = "fast"\n', '[scenario] dt_s: must be a number, got "fast"'),
        ("", "colour = 1\n", "[scenario] colour: unknown key"),
    ],
)
def test_imu_config_errors_are_one_line_naming_file_and_key(tmp_path: Path, imu_table: str, scenario: str, expected: str) -> None:
    p = tmp_path / "sim.toml"
    sc = "dt_s = 0.01\nduration_s = 1.0\nw_ib_b = [0, 0, 0]\nf_ib_b = [0, 0, -9.8]\n"
    if scenario.startswith("dt_s"):
        sc = sc.replace("dt_s = 0.01\n", "")
    p.write_text(imu_table + "[scenario]\n" + sc + scenario)
    with pytest.raises(ValueError) as e:
        imu.load_simulation(p)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{p}: "), msg
    assert expected in msg, msg
    for internal in ("validation error", "pydantic", "Input should", "QuantKind", "GyroConfig", "type="):
        assert internal not in msg, msg


def test_imu_missing_scenario_and_unknown_table(tmp_path: Path) -> None:
    p = tmp_path / "sim.toml"
    p.write_text('[imu]\npreset = "ideal"\n')
    with pytest.raises(ValueError, match=r"sim\.toml: \[scenario\]: is required"):
        imu.load_simulation(p)
    p.write_text('[imu]\npreset = "ideal"\n[scenario]\ndt_s = 0.01\n')
    with pytest.raises(ValueError, match=r"sim\.toml: \[scenario\]: give `input_npz`"):
        imu.load_simulation(p)
    p.write_text("[scenario]\ndt_s = 0.01\n[gnss]\nx = 1\n")
    with pytest.raises(ValueError, match=r"sim\.toml: \[gnss\]: unknown table"):
        imu.load_simulation(p)


_RSS_SCRIPT = """
import resource, sys, json
from schuler.io.simulated import write_simulated_log
write_simulated_log(sys.argv[1], sys.argv[2], chunk_rows=int(sys.argv[3]))
print(json.dumps(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024))
"""


def test_imu_simulate_memory_does_not_grow_with_the_record(tmp_path: Path) -> None:
    # 25 k rows vs 300 k rows at 1 kHz (33 columns: 79 MB as one record). Streamed in 4096-row
    # chunks the peak RSS must not grow by more than a fifth of the larger record.
    peaks = []
    for duration in (25.0, 300.0):
        d = tmp_path / f"d{int(duration)}"
        d.mkdir()
        (d / "traj.toml").write_text(TRAJ.format(duration=duration).replace("rate_hz = 100.0", "rate_hz = 1000.0"))
        (d / "sim.toml").write_text(f'[imu]\npreset = "tactical-fog"\n[scenario]\ndt_s = 0.001\nseed = 1\ntrajectory = "traj.toml"\n[altimeter]\nsigma = 1.0\n')
        r = subprocess.run([sys.executable, "-c", _RSS_SCRIPT, str(d / "sim.toml"), str(d / "o.parquet"), "4096"], capture_output=True, text=True, check=True)
        peaks.append(int(json.loads(r.stdout)))
    record = 300_001 * 33 * 8
    assert peaks[1] - peaks[0] < record / 5, (peaks, record)


def test_cli_imu_simulate_streams_and_fails_in_one_line(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from schuler.cli import main

    p = _files(tmp_path, duration=3.0)
    out = tmp_path / "o.parquet"
    r = CliRunner().invoke(main, ["imu", "simulate", str(p), "--out", str(out), "--chunk-rows", "11"])
    assert r.exit_code == 0, r.output
    ref = _reference(p, 1.5, 7)
    log = read_imu_log(out)
    np.testing.assert_array_equal(log.theta_b, ref["out"].gyro)
    assert "alt_aiding" in r.output
    p.write_text(p.read_text().replace("seed = 7", "seed = -1"))
    r = CliRunner().invoke(main, ["imu", "simulate", str(p), "--out", str(out)])
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert r.exit_code == 2 and len(lines) == 1 and "[scenario] seed: must be >= 0, got -1" in lines[0], r.output
