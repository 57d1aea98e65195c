"""``schuler imu ...``: inertial sensor models and IMU simulation."""

from __future__ import annotations

from pathlib import Path

import click

from schuler.cli import main
from schuler.cli._common import CliError, FiniteFloat, check_output_path, fail, print_written


@main.group(cls=type(main))
def imu() -> None:
    """Inertial sensor models and IMU simulation."""


@imu.command("simulate")
@click.argument("scenario", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="IMU log .parquet or .csv: t (s), measured dtheta_* (rad) and dv_* (m/s), ideal_dtheta_*/ideal_dv_*, flag columns; "
                   "with a trajectory source also alt_aiding (m) and the truth.")
@click.option("--chunk-rows", type=click.IntRange(min=1), default=131_072, show_default=True,
              help="Rows simulated and written per chunk (memory is bounded by the chunk, not the record).")
def imu_simulate(scenario: Path, out_path: Path, chunk_rows: int) -> None:
    """Simulate the IMU of SCENARIO (a TOML file with [imu], [scenario] and optionally
    [altimeter], see docs/imu.md) and stream its output as an IMU log (docs/file_formats.md)
    to --out."""
    from schuler.cli._progress import row_progress
    from schuler.io.simulated import write_simulated_log

    check_output_path(out_path, suffixes=(".csv", ".parquet", ".pq"))
    try:
        with row_progress("imu simulate") as progress:
            written = write_simulated_log(scenario, out_path, chunk_rows=chunk_rows, progress=progress)
    except (ValueError, OSError) as exc:
        raise fail(exc) from None
    print_written(written)
