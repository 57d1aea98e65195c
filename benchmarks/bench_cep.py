"""Full performance-standards check (seed §3.8, Table 3.2): 20 runs x 2 h of free-inertial
navigation per Table 3.2 preset on the stationary and figure-8 trajectories, CEP(t) and CEP
rate; then the full `schuler demo` defaults with its wall time.

    python benchmarks/bench_cep.py [--runs 20] [--scheduler processes|threads|serial] [--no-demo]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from schuler import performance as perf


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--duration", type=float, default=7200.0)
    ap.add_argument("--scheduler", default="processes", choices=["processes", "threads", "serial"])
    ap.add_argument("--no-demo", action="store_true")
    args = ap.parse_args()
    console = Console()
    trajs = perf.default_trajectories()
    total = args.runs * len(trajs) * len(perf.TABLE_3_2_PRESETS)
    t0 = time.perf_counter()
    with Progress(TextColumn("Monte Carlo"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), console=console) as prog:
        task = prog.add_task("mc", total=total)
        res = perf.standards_check(runs=args.runs, duration=args.duration, scheduler=args.scheduler, progress=lambda k: prog.advance(task, k))
    wall = time.perf_counter() - t0
    table = Table(title=f"CEP rates, {args.runs} runs x {args.duration / 3600:g} h ({args.scheduler}, {wall:.1f} s wall)")
    for c in ("trajectory", "rate Hz", "preset", "CEP(end) m", "CEP rate nmi/h (origin)", "with offset", "grade", "Table 3.2 decade"):
        table.add_column(c, justify="right")
    for r in res:
        table.add_row(r.trajectory, f"{r.rate_hz:g}", r.model, f"{r.cep[-1]:.4g}", f"{r.fit.rate_nmi_h:.4g}", f"{r.fit_offset.rate_nmi_h:.4g}",
                      r.grade, r.model.removeprefix("table3.2-"))  # fmt: skip
    console.print(table)
    if not args.no_demo:
        from schuler.demo import run_demo

        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            path = run_demo(out=Path(d) / "schuler-demo.html", console=Console(quiet=True))
            assert path is not None
            console.print(f"schuler demo (full defaults): {time.perf_counter() - t0:.1f} s wall, report {path.stat().st_size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
