"""Issue 8: `schuler trajectory` streams its record (bounded memory), refuses durations that are
not whole samples, and reports scenario errors in one line naming the file and the key.

Oracles: the in-memory generator (`generate(...).columns()`, one core call) for the streamed
rows; the closed forms k / rate_hz for the nearest valid durations; the record size for memory.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import schuler.trajectory as tj
from schuler.io._tables import read_table

F8 = """name = "f8"
[start]
lat_deg = 45.0
lon_deg = 7.0
alt = 300.0
speed = 60.0
[figure8]
turn_rate_dps = 6.0
transition = 3.0
[output]
rate_hz = 10.0
duration = {duration}
subsamples = {k}
"""


def _concat(chunks: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return {c: np.concatenate([ch[c] for ch in chunks]) for c in chunks[0]}


@pytest.mark.parametrize("chunk_rows", [1, 7, 64, 10_000])
def test_trajectory_whole_record_in_memory_streamed_rows_bit_identical(chunk_rows: int) -> None:
    # 60 s at 10 Hz crosses the segment joins of the figure-8 (first leg ~ 9.5 s), so the
    # integrated position must continue across chunks and breakpoints alike.
    tr = tj.figure8(lat=math.radians(45.0), alt=300.0, speed=60.0, turn_rate=math.radians(6.0), transition=3.0)
    ref = tj.generate(tr, rate_hz=10.0, duration=60.0, subsamples=2).columns()
    chunks = list(tj.generate_rows(tr, rate_hz=10.0, duration=60.0, subsamples=2, chunk_rows=chunk_rows))
    assert all(len(c["t"]) <= chunk_rows for c in chunks)
    got = _concat(chunks)
    assert list(got) == list(ref)
    for c in ref:
        np.testing.assert_array_equal(got[c], ref[c], err_msg=c)


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_write_scenario_streams_the_same_file_for_any_chunk_size(tmp_path: Path, suffix: str) -> None:
    p = tmp_path / "f8.toml"
    p.write_text(F8.format(duration=40.0, k=3))
    ref = tj.load_scenario(p).generate().columns()
    for chunk_rows in (5, 400, 100_000):
        out = tj.write_scenario(p, tmp_path / f"o{chunk_rows}{suffix}", chunk_rows=chunk_rows)
        cols, units = read_table(out)
        assert list(cols) == list(ref)
        for c in ref:
            np.testing.assert_array_equal(cols[c], ref[c], err_msg=f"{c} chunk {chunk_rows}")
        assert units["t"] == "s" and units["lat"] == "rad" and units["theta2_x"] == "rad" and units["w_z"] == "rad/s"


def test_write_scenario_reports_progress_up_to_the_row_count(tmp_path: Path) -> None:
    p = tmp_path / "f8.toml"
    p.write_text(F8.format(duration=10.0, k=1))
    seen: list[tuple[int, int]] = []
    tj.write_scenario(p, tmp_path / "o.parquet", chunk_rows=30, progress=lambda d, t: seen.append((d, t)))
    assert seen == [(30, 101), (60, 101), (90, 101), (101, 101)]


_RSS_SCRIPT = """
import resource, sys, json
from pathlib import Path
import schuler.trajectory as tj
p, out, chunk = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3])
tj.write_scenario(p, out, chunk_rows=chunk)
print(json.dumps(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024))
"""


def _peak_rss(tmp_path: Path, duration: float, chunk_rows: int) -> int:
    p = tmp_path / f"m{duration}.toml"
    p.write_text(F8.format(duration=duration, k=1).replace("rate_hz = 10.0", "rate_hz = 1000.0"))
    r = subprocess.run([sys.executable, "-c", _RSS_SCRIPT, str(p), str(tmp_path / f"m{duration}.parquet"), str(chunk_rows)],
                       capture_output=True, text=True, check=True)
    return int(json.loads(r.stdout))


def test_trajectory_memory_does_not_grow_with_the_record(tmp_path: Path) -> None:
    # 30 k rows vs 400 k rows (26 float64 columns: 83 MB as one record, the in-memory
    # path held several copies of it). Streamed in 4096-row chunks the peak RSS of the whole
    # process must not grow by more than a fifth of the larger record.
    small = _peak_rss(tmp_path, 30.0, 4096)
    large = _peak_rss(tmp_path, 400.0, 4096)
    record = 400_001 * 26 * 8
    assert large - small < record / 5, (small, large, record)


def test_duration_not_whole_samples_is_refused_naming_the_nearest_valid_durations(tmp_path: Path) -> None:
    # Regression: a duration of 1.55 samples was shortened (the old message gave no way out).
    tr = tj.stationary(lat=0.5)
    with pytest.raises(ValueError, match=r"0\.0155 s is not a whole number.*use 0\.01 s \(1 samples\) or 0\.02 s \(2 samples\)"):
        tj.generate(tr, rate_hz=100.0, duration=0.0155)
    with pytest.raises(ValueError, match="not a whole number"):
        list(tj.generate_rows(tr, rate_hz=100.0, duration=0.0155))
    p = tmp_path / "d.toml"
    p.write_text(F8.format(duration=12.34, k=1))  # 123.4 samples at 10 Hz
    with pytest.raises(ValueError) as e:
        tj.load_scenario(p)
    msg = str(e.value)
    assert msg.startswith(f"{p}: [output] duration: 12.34 s")
    assert "12.3 s (123 samples) or 12.4 s (124 samples)" in msg
    # a duration within rounding of a whole number (0.3 s at 10 Hz = 3.0000000000000004) is fine
    assert len(tj.generate(tr, rate_hz=10.0, duration=0.3)) == 3


BASE = "[start]\nlat_deg = 45.0\nalt = 100.0\n[output]\nrate_hz = 100.0\nduration = 1.0\n"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (BASE.replace("alt = 100.0", "alt = 100.0\nheight = 3.0"), "[start] height: unknown key"),
        (BASE.replace("lat_deg = 45.0", 'lat_deg = "north"'), '[start] lat_deg: must be a number, got "north"'),
        (BASE.replace("lat_deg = 45.0\n", ""), "[start] lat_deg: is required"),
        (BASE.replace("rate_hz = 100.0", "rate_hz = -5"), "[output] rate_hz: must be > 0.0, got -5"),
        (BASE + "[[segment]]\nduration = 2.0\n[[segment]]\nduration = 1.0\ntransition = -1.0\n", "[[segment]] #2 transition: must be >= 0.0, got -1.0"),
        (BASE + '[[oscillation]]\nkind = "wobble"\namplitude_deg = 1.0\nfreq_hz = 1.0\n', "[[oscillation]] #1 kind: must be one of"),
        (BASE.replace("[output]", "[outputs]"), "[outputs]: unknown key"),
    ],
)
def test_scenario_errors_are_one_line_naming_file_and_key(tmp_path: Path, text: str, expected: str) -> None:
    p = tmp_path / "s.toml"
    p.write_text(text)
    with pytest.raises(ValueError) as e:
        tj.load_scenario(p)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"{p}: "), msg
    assert expected in msg, msg
    for internal in ("validation error", "pydantic", "Model", "Input should", "type="):
        assert internal not in msg, msg


def test_start_height_range_is_the_earth_modules(tmp_path: Path) -> None:
    import schuler.earth

    lo = float(getattr(schuler.earth, "ALT_MIN", -20_000.0))
    hi = float(getattr(schuler.earth, "ALT_MAX", 1_000_000.0))
    p = tmp_path / "h.toml"
    for alt, ok in ((lo, True), (hi, True), (lo - 1.0, False), (hi + 1.0, False), (50_000.0, True)):
        p.write_text(BASE.replace("alt = 100.0", f"alt = {alt!r}"))
        if ok:
            assert tj.load_scenario(p).trajectory.start.alt == alt
        else:
            with pytest.raises(ValueError, match=r"\[start\] alt: must be"):
                tj.load_scenario(p)


def test_cli_trajectory_streams_and_fails_in_one_line(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from schuler.cli import main

    p = tmp_path / "f8.toml"
    p.write_text(F8.format(duration=20.0, k=1))
    out = tmp_path / "o.parquet"
    r = CliRunner().invoke(main, ["trajectory", str(p), "--out", str(out), "--chunk-rows", "17"])
    assert r.exit_code == 0, r.output
    cols, _ = read_table(out)
    ref = tj.load_scenario(p).generate().columns()
    np.testing.assert_array_equal(cols["lat"], ref["lat"])
    np.testing.assert_array_equal(cols["dv_y"], ref["dv_y"])
    p.write_text(F8.format(duration=20.05, k=1))
    r = CliRunner().invoke(main, ["trajectory", str(p), "--out", str(out)])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "[output] duration: 20.05 s" in lines[0] and "20 s (200 samples) or 20.1 s (201 samples)" in lines[0]
