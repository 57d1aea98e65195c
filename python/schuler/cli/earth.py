"""``schuler earth``: the WGS84 earth model at a point."""

from __future__ import annotations

from pathlib import Path

import click

from schuler.cli import main
from schuler.cli._common import CliError, FiniteFloat, check_output_path, fail, print_written


@main.command()
@click.option("--lat-deg", type=float, required=True, help="Geodetic latitude, degrees north (-90..90).")
@click.option("--lon-deg", type=float, required=True, help="Longitude, degrees east.")
@click.option("--alt", "alt_m", type=float, default=0.0, show_default=True, help="Height above the WGS84 ellipsoid, m.")
def earth(lat_deg: float, lon_deg: float, alt_m: float) -> None:
    """Print the WGS84 earth model at a point: radii of curvature, normal gravity (NED),
    EGM96 geoid height, ECEF position, earth rate."""
    from schuler.report.earth_point import print_earth_point

    if not -90.0 <= lat_deg <= 90.0:
        raise click.BadParameter(f"must lie in [-90, 90] degrees, got {lat_deg}", param_hint="--lat-deg")
    print_earth_point(lat_deg=lat_deg, lon_deg=lon_deg, alt_m=alt_m)
