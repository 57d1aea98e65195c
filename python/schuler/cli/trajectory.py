"""``schuler trajectory``: reference trajectories and ideal IMU output from a scenario."""

from __future__ import annotations

from pathlib import Path

import click

from schuler.cli import main
from schuler.cli._common import CliError, FiniteFloat, check_output_path, fail, print_written


@main.command()
@click.argument("scenario", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Output .csv or .parquet: truth (t s, lat/lon rad, alt m, v_n/v_e/v_d m/s, q0..q3, roll/pitch/yaw rad) and ideal IMU (theta_* rad, dv_* m/s, w_* rad/s, f_* m/s^2).")
@click.option("--chunk-rows", type=click.IntRange(min=1), default=131_072, show_default=True,
              help="Rows generated and written per chunk (memory is bounded by the chunk, not the record).")
def trajectory(scenario: Path, out_path: Path, chunk_rows: int) -> None:
    """Generate the reference trajectory of SCENARIO (a TOML file, see docs/trajectory.md) and
    stream truth and ideal IMU output to --out (readable by `schuler navigate`)."""
    from schuler.cli._progress import row_progress
    from schuler.trajectory import write_scenario

    check_output_path(out_path, suffixes=(".csv", ".parquet", ".pq"))
    try:
        with row_progress("trajectory") as progress:
            written = write_scenario(scenario, out_path, chunk_rows=chunk_rows, progress=progress)
    except (ValueError, OSError) as exc:
        raise fail(exc) from None
    print_written(written)
