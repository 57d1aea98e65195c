"""The ``schuler earth`` report: the WGS84 model evaluated at one point."""

from __future__ import annotations

import numpy as np
from rich.console import Console
from rich.table import Table

from schuler import earth


def print_earth_point(*, lat_deg: float, lon_deg: float, alt_m: float, console: Console | None = None) -> None:
    """Prints radii, gravity, geoid height, ECEF position and earth rate at (lat_deg, lon_deg, alt_m)."""
    console = console or Console()
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    r_m, r_t = earth.radii(lat)
    g_n = earth.gravity_n(lat, alt_m)
    n_geoid = earth.geoid_height(lat, lon)
    r_e = earth.lla_to_ecef(lat, lon, alt_m)
    w_ie_n = earth.earth_rate_n(lat)
    deg_h = np.degrees(1.0) * 3600.0

    table = Table(title=f"WGS84 at lat {lat_deg:.6f} deg, lon {lon_deg:.6f} deg, h {alt_m:.3f} m")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("unit")
    table.add_row("meridional radius R_M", f"{float(r_m):.4f}", "m")
    table.add_row("transverse radius R_T", f"{float(r_t):.4f}", "m")
    table.add_row("normal gravity north g_N", f"{g_n[0]:+.10f}", "m/s^2")
    table.add_row("normal gravity down g_D", f"{g_n[2]:+.10f}", "m/s^2")
    table.add_row("EGM96 geoid height N", f"{float(n_geoid):+.3f}", "m")
    table.add_row("orthometric height h - N", f"{alt_m - float(n_geoid):+.3f}", "m")
    for axis, value in zip("xyz", r_e):
        table.add_row(f"ECEF {axis}", f"{value:+.4f}", "m")
    table.add_row("earth rate north", f"{w_ie_n[0] * deg_h:+.6f}", "deg/h")
    table.add_row("earth rate down", f"{w_ie_n[2] * deg_h:+.6f}", "deg/h")
    console.print(table)
