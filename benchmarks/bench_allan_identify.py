"""Long version of the Allan identification round trip (tests/test_allan_presets.py) and the
measurements behind the fit's error model (docs/allan.md):

1. correlation of ln AVAR between averaging times for white rate noise (the basis of
   ``CORRELATION_OCTAVES`` in crates/schuler/src/allan/identify.rs), over ``--seeds`` records;
2. per preset, sensor and term: the identified value over ``--seeds`` seeds relative to the
   preset's, its scatter, the mean half-width of the 68 % interval, and the coverage (how often
   the interval holds the preset value; 68 % if the intervals are right).

    python benchmarks/bench_allan_identify.py --seeds 16 --hours 4
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import schuler.allan as al  # noqa: E402
from schuler import imu  # noqa: E402
from schuler import trajectory as tr  # noqa: E402
from test_allan_presets import TAU_MAX_S, TERMS, expected_terms  # noqa: E402


def correlation(seeds: int, n: int = 100_000, dt: float = 0.01) -> None:
    logs = []
    for seed in range(seeds):
        taus, dev = al.adev(np.random.default_rng(seed).normal(size=n), dt)
        logs.append(np.log(dev**2))
    c = np.corrcoef(np.array(logs).T)
    i = int(np.searchsorted(taus, 1.0))
    print(f"correlation of ln AVAR, white rate noise, {seeds} records of {n} samples, from tau = {taus[i]:g} s:")
    for k in (1, 2, 3, 5, 10):
        model = math.exp(-abs(math.log2(taus[i + k] / taus[i])) / 1.4)
        print(f"  tau ratio {taus[i + k] / taus[i]:5.2f}: measured {c[i, i + k]:5.2f}, exp(-|log2 ratio|/1.4) = {model:5.2f}")


def round_trip(seeds: int, hours: float) -> None:
    d = tr.generate(tr.stationary(lat=math.radians(45.0)), rate_hz=100.0, duration=hours * 3600.0)
    print(f"\nround trip, {hours:g} h at 100 Hz, tau <= {TAU_MAX_S:g} s, {seeds} seeds (ratio = identified / preset)")
    print(f"{'preset':<22}{'sensor':<8}{'term':<18}{'preset':>11}{'mean ratio':>11}{'scatter':>9}{'68% half':>9}{'coverage':>9}")
    for preset in imu.presets:
        cfg = imu.presets[preset]
        rows: dict[tuple[str, str], list[tuple[float, float, float]]] = {}
        for seed in range(seeds):
            out = imu.simulate(d.theta_b, d.dv_b, d.dt, model=preset, seed=seed)
            for kind, inc in (("gyro", out.gyro), ("accel", out.accel)):
                truth, busy = expected_terms(cfg, kind, 0, d.dt)
                if not np.any(truth > 0) or (busy is not None and busy < 0.5):
                    continue
                taus, dev = al.adev(np.ascontiguousarray(inc[:, 0] / d.dt), d.dt)
                k = taus <= TAU_MAX_S
                lo, hi, edf = al.confidence_interval(taus[k], dev[k], dt=d.dt, n_phase=len(d) + 1)
                p = al.identify(taus[k], dev[k], kind=kind, edf=edf)  # type: ignore[arg-type]
                for j, name in enumerate(TERMS):
                    if truth[j] > 0:
                        rows.setdefault((kind, name), []).append((getattr(p, name) / truth[j], *(p.intervals[j] / truth[j])))
        for (kind, name), v in rows.items():
            a = np.array(v)
            truth, _ = expected_terms(cfg, kind, 0, d.dt)
            cover = float(np.mean((a[:, 1] <= 1.0) & (1.0 <= a[:, 2])))
            print(f"{preset:<22}{kind:<8}{name:<18}{truth[TERMS.index(name)]:11.4g}{a[:, 0].mean():11.4f}{a[:, 0].std():9.4f}"
                  f"{0.5 * (a[:, 2] - a[:, 1]).mean():9.4f}{cover:9.2f}")  # fmt: skip



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--hours", type=float, default=4.0)
    args = ap.parse_args()
    t0 = time.perf_counter()
    correlation(max(args.seeds * 10, 50))
    round_trip(args.seeds, args.hours)
    print(f"\n{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
