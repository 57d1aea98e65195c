"""``schuler earth``: the WGS84 earth model at a point."""

from __future__ import annotations

import click

from schuler.cli import main
from schuler.cli._common import FiniteFloat
from schuler.earth.validity import ALT_MAX, ALT_MIN, LON_MAX_DEG, LON_MIN_DEG, wrap_lon_deg


@main.command()
@click.option("--lat-deg", type=FiniteFloat(-90.0, 90.0, "deg"), required=True, help="Geodetic latitude, degrees north (-90..90).")
@click.option("--lon-deg", type=FiniteFloat(LON_MIN_DEG, LON_MAX_DEG, "deg"), required=True,
              help=f"Longitude, degrees east ({LON_MIN_DEG:g}..{LON_MAX_DEG:g}; both conventions).")
@click.option("--alt", "alt_m", type=FiniteFloat(ALT_MIN, ALT_MAX, "m"), default=0.0, show_default=True,
              help=f"Height above the WGS84 ellipsoid, m (the model's valid range {ALT_MIN:g}..{ALT_MAX:g} m).")
def earth(lat_deg: float, lon_deg: float, alt_m: float) -> None:
    """Print the WGS84 earth model at a point: radii of curvature, normal gravity (NED),
    EGM96 geoid height, ECEF position, earth rate."""
    from schuler.report.earth_point import print_earth_point

    print_earth_point(lat_deg=lat_deg, lon_deg=wrap_lon_deg(lon_deg), alt_m=alt_m)
