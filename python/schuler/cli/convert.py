"""``schuler convert``: other projects' IMU log formats into schuler IMU logs."""

from __future__ import annotations

from pathlib import Path

import click

from schuler.cli import main
from schuler.cli._common import check_output_path, print_written


@main.command()
@click.argument("src", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--from", "fmt", type=click.Choice(["psins"]), default="psins", show_default=True,
              help="Source format: psins = PSINS .imu text (counts in arcsec and ug*s, axes right-forward-up).")
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="schuler IMU log, .csv or .parquet (increments dtheta_* rad, dv_* m/s, body forward-right-down).")
def convert(src: Path, fmt: str, out_path: Path) -> None:
    """Convert the IMU log SRC into a schuler IMU log (docs/file_formats.md); the source's
    header (initial position and attitude) goes into the metadata."""
    import math

    from schuler.io.psins import read_psins_imu, write_psins_as_log

    check_output_path(out_path, suffixes=(".csv", ".parquet", ".pq"))
    written = write_psins_as_log(src, out_path)
    lg = read_psins_imu(src)
    click.echo(f"header: lat {math.degrees(lg.lat):.8f} deg, lon {math.degrees(lg.lon):.8f} deg, alt {lg.alt:g} m, "
               f"roll {math.degrees(lg.roll):g} deg, pitch {math.degrees(lg.pitch):g} deg, yaw {math.degrees(lg.yaw):g} deg (NED, clockwise)")  # fmt: skip
    print_written(written)
