"""``schuler bench``: throughput of the core kernels."""

from __future__ import annotations

from pathlib import Path

import click

from schuler.cli import main
from schuler.cli._common import CliError, FiniteFloat, check_output_path, fail, print_written


@main.command()
@click.option("--size", type=int, default=1_000_000, show_default=True, help="Items per batched call.")
@click.option("--repeat", type=int, default=5, show_default=True, help="Timing repetitions (best is kept).")
def bench(size: int, repeat: int) -> None:
    """Print throughput (items per second) of the core kernels (same as python -m schuler.bench)."""
    from schuler.bench import run_bench

    run_bench(size=size, repeat=repeat)
