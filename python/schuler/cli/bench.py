"""``schuler bench``: throughput of the core kernels."""

from __future__ import annotations

import click

from schuler.cli import main


@main.command()
@click.option("--size", type=click.IntRange(min=1), default=1_000_000, show_default=True, help="Items per batched call (>= 1).")
@click.option("--repeat", type=click.IntRange(min=1), default=5, show_default=True, help="Timing repetitions, best kept (>= 1).")
def bench(size: int, repeat: int) -> None:
    """Print throughput (items per second) of the core kernels (same as python -m schuler.bench)."""
    from schuler.bench import run_bench

    run_bench(size=size, repeat=repeat)
