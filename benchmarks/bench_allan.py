"""Overlapping Allan deviation: schuler vs allantools on the same data (not a timed test).

    python benchmarks/bench_allan.py [--n-peer 1e6] [--n-big 1e8] [--per-decade 13]

Both libraries compute the overlapping ADEV of the same white + random-walk rate record at
the same averaging factors: schuler's default log grid (``tau_grid``, 13 per decade: 96 values for
1e8 samples; from m = 65536 on multiples of 1024, which the core runs on a row layout). allantools
(``pip install allantools==2024.6``, the ``bench`` extra) runs on ``--n-peer`` samples only
(on 1e8 it needs several GB and minutes); schuler runs on that size for the ratio and then
alone on ``--n-big``. Prints samples, tau count, seconds, samples/s, ratio and the largest
relative difference between the two ADEV curves. Single-threaded (the core uses one thread).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import schuler.allan as al


def record(n: int, dt: float, seed: int = 1) -> np.ndarray:
    """White rate (N = 1e-4 rad/sqrt(s)) + rate random walk (K = 1e-7 rad/s/sqrt(s)) + a
    0.01 rad/s bias, rad/s."""
    rng = np.random.default_rng(seed)
    y = rng.standard_normal(n) * (1e-4 / np.sqrt(dt))
    y += np.cumsum(rng.standard_normal(n)) * (1e-7 * np.sqrt(dt))
    y += 0.01
    return y


def factors(n: int, dt: float, per_decade: int) -> np.ndarray:
    """schuler's default log grid (``schuler.allan.tau_grid``) as averaging factors m; both
    libraries get these taus. From m = 65536 on they are multiples of 1024."""
    return np.rint(al.tau_grid(n, dt, per_decade=per_decade) / dt).astype(np.int64)


def time_it(fn, repeat: int = 1) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-peer", type=float, default=1e6, help="samples for the side-by-side run")
    ap.add_argument("--n-big", type=float, default=1e8, help="samples for schuler alone")
    ap.add_argument("--per-decade", type=int, default=13, help="log-spaced tau values per decade")
    args = ap.parse_args()
    dt = 0.01
    rows = []

    n = int(args.n_peer)
    y = record(n, dt)
    m = factors(n, dt, args.per_decade)
    taus = m * dt
    t_s, (_, dev_s) = time_it(lambda: al.adev(y, dt, taus), repeat=3)
    try:
        import allantools  # type: ignore[import-untyped]

        t_a, res = time_it(lambda: allantools.oadev(y, rate=1.0 / dt, data_type="freq", taus=taus))
        taus_a, dev_a = np.asarray(res[0]), np.asarray(res[1])
        common = np.isin(np.rint(taus / dt), np.rint(taus_a / dt))  # allantools drops m = n/2
        assert np.allclose(taus_a, taus[common]), "allantools used other taus"
        diff = float(np.max(np.abs(dev_s[common] / dev_a - 1.0)))
        rows.append(("allantools 2024.6 oadev", n, m.size, t_a, None, None))
        rows.append(("schuler.allan.adev", n, m.size, t_s, t_a / t_s, diff))
    except ImportError:
        rows.append(("schuler.allan.adev (allantools not installed)", n, m.size, t_s, None, None))

    nb = int(args.n_big)
    if nb > 0:
        y = record(nb, dt)
        mb = factors(nb, dt, args.per_decade)
        t_b, _ = time_it(lambda: al.adev(y, dt, mb * dt))
        rows.append(("schuler.allan.adev", nb, mb.size, t_b, None, None))

    print(f"{'library':<28} {'samples':>11} {'taus':>5} {'seconds':>9} {'samples/s':>11} {'ratio':>7} {'max rel diff':>12}")
    for name, n_, k, t, ratio, diff in rows:
        r = f"{ratio:7.1f}" if ratio is not None else f"{'':>7}"
        d = f"{diff:12.2e}" if diff is not None else f"{'':>12}"
        print(f"{name:<28} {n_:>11.3g} {k:>5d} {t:>9.3f} {n_ / t:>11.3g} {r} {d}")


if __name__ == "__main__":
    main()
