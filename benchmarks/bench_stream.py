"""Peak memory and throughput of the streaming writers of `schuler trajectory` and
`schuler imu simulate` on a long record (default: 24 h at 1 kHz = 86.4 M samples).

Each command runs in its own fresh Python process (so the peak RSS is that command's alone,
imports included) and prints a table: rows, seconds, rows/s, peak RSS and the size the whole
record would take in memory as float64 columns (what the pre-streaming code held, several
times over). A baseline run of a few rows gives the RSS of the imports.

    python benchmarks/bench_stream.py                      # 24 h at 1 kHz, Parquet
    python benchmarks/bench_stream.py --samples 2000000    # a shorter record
    python benchmarks/bench_stream.py --format csv --chunk-rows 65536 --keep

Output files go to a temporary directory (``--out-dir`` to choose) and are deleted after
each run unless ``--keep``; 24 h at 1 kHz writes about 15 GB (trajectory) and 12 GB (IMU) of
Parquet, one at a time.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TRAJ = """name = "bench"
[start]
lat_deg = 45.0
lon_deg = 7.0
alt = 300.0
speed = 100.0
[figure8]
turn_rate_dps = 3.0
transition = 5.0
laps = 1000
[output]
rate_hz = {rate}
duration = {duration}
"""

SIM = """[imu]
preset = "tactical-fog"
[scenario]
dt_s = {dt}
seed = 1
trajectory = "traj.toml"
[altimeter]
sigma = 1.0
"""

CHILD = r"""
import json, resource, sys, time
from pathlib import Path
cmd, scen, out, chunk = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3]), int(sys.argv[4])
t0 = time.perf_counter()
if cmd == "trajectory":
    from schuler.trajectory import write_scenario
    write_scenario(scen, out, chunk_rows=chunk)
else:
    from schuler.io.simulated import write_simulated_log
    write_simulated_log(scen, out, chunk_rows=chunk)
dt = time.perf_counter() - t0
from schuler.io._tables import read_table_info
rows, cols = read_table_info(out)
print(json.dumps({"seconds": dt, "rows": rows, "columns": len(cols), "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
                  "bytes": out.stat().st_size}))
"""


def run(cmd: str, scen: Path, out: Path, chunk: int, keep: bool) -> dict[str, float]:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", CHILD, cmd, str(scen), str(out), str(chunk)], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{cmd} failed:\n{r.stderr}")
    res = json.loads(r.stdout)
    res["wall"] = time.perf_counter() - t0
    if not keep:
        out.unlink(missing_ok=True)
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=86_400_000, help="IMU samples (rows - 1); default 24 h at 1 kHz")
    ap.add_argument("--rate-hz", type=float, default=1000.0)
    ap.add_argument("--chunk-rows", type=int, default=131_072)
    ap.add_argument("--format", choices=("parquet", "csv"), default="parquet")
    ap.add_argument("--out-dir", type=Path, default=None)
    ap.add_argument("--keep", action="store_true", help="keep the output files")
    ap.add_argument("--only", choices=("trajectory", "imu"), default=None)
    a = ap.parse_args()
    base = a.out_dir or Path(tempfile.mkdtemp(prefix="bench_stream_"))
    base.mkdir(parents=True, exist_ok=True)
    duration = a.samples / a.rate_hz
    rows = []
    for label, samples in (("baseline", 10), ("record", a.samples)):
        d = base / label
        d.mkdir(exist_ok=True)
        (d / "traj.toml").write_text(TRAJ.format(rate=a.rate_hz, duration=samples / a.rate_hz))
        (d / "sim.toml").write_text(SIM.format(dt=1.0 / a.rate_hz))
        for cmd, scen in (("trajectory", d / "traj.toml"), ("imu", d / "sim.toml")):
            if a.only and cmd != a.only:
                continue
            res = run(cmd, scen, d / f"{cmd}.{a.format}", a.chunk_rows, a.keep)
            rows.append((label, cmd, res))
            print(f"  {label:8s} {cmd:10s} done in {res['wall']:.1f} s", file=sys.stderr, flush=True)
    base_rss = {cmd: res["rss"] for label, cmd, res in rows if label == "baseline"}
    print(f"\nstreaming writers, {a.samples:,} samples at {a.rate_hz:g} Hz ({duration / 3600:.3g} h), "
          f"chunk {a.chunk_rows:,} rows, {a.format}\n")
    print(f"{'command':22s} {'rows':>12s} {'s':>8s} {'rows/s':>10s} {'peak RSS MB':>12s} {'over imports':>13s} {'whole record MB':>16s} {'file MB':>9s}")
    for label, cmd, res in rows:
        if label != "record":
            continue
        name = "schuler trajectory" if cmd == "trajectory" else "schuler imu simulate"
        whole = res["rows"] * res["columns"] * 8 / 1e6
        print(f"{name:22s} {res['rows']:>12,d} {res['seconds']:>8.1f} {res['rows'] / res['seconds']:>10,.0f} "
              f"{res['rss'] / 1e6:>12.1f} {(res['rss'] - base_rss.get(cmd, 0)) / 1e6:>13.1f} {whole:>16,.0f} {res['bytes'] / 1e6:>9,.0f}")


if __name__ == "__main__":
    main()
