"""``schuler demo``: the main job on built-in defaults.

For now a self-check report of the earth and attitude models: radii, normal gravity and geoid at
reference latitudes, geodetic/ECEF and attitude round trips on random samples with the accuracy
each must reach, and a few of the seed chapter's numbers. Later capabilities extend it.
"""

from __future__ import annotations

import numpy as np
from rich.console import Console
from rich.table import Table

from schuler import attitude, earth

DEG_PER_H = np.degrees(1.0) * 3600.0  # (deg/h) per (rad/s)


def _status(ok: bool) -> str:
    return "[green]ok[/green]" if ok else "[red]FAIL[/red]"


def _earth_table() -> Table:
    table = Table(title="WGS84 earth model at h = 0 (radii m, gravity m/s^2, geoid m at lon 0)")
    for col in ("lat deg", "R_M", "R_T", "g_D", "g_D at 10 km", "g_N at 10 km", "geoid N"):
        table.add_column(col, justify="right")
    lat_deg = np.array([0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0])
    lat = np.radians(lat_deg)
    r_m, r_t = earth.radii(lat)
    g0 = earth.gravity_n(lat, np.zeros_like(lat))
    g10 = earth.gravity_n(lat, np.full_like(lat, 10_000.0))
    geoid = earth.geoid_height(lat, np.zeros_like(lat))
    for k in range(lat.size):
        table.add_row(
            f"{lat_deg[k]:.0f}", f"{r_m[k]:.3f}", f"{r_t[k]:.3f}", f"{g0[k, 2]:.9f}",
            f"{g10[k, 2]:.9f}", f"{g10[k, 0]:+.3e}", f"{geoid[k]:+.3f}",
        )
    return table


def _round_trip_table(rng: np.random.Generator, n: int) -> Table:
    table = Table(title=f"Round trips on {n:,} random samples")
    for col in ("conversion", "max error", "required", ""):
        table.add_column(col)
    lat = rng.uniform(-np.pi / 2, np.pi / 2, n)
    lat[:2] = [np.pi / 2, -np.pi / 2]  # the poles, always
    lon = rng.uniform(-np.pi, np.pi, n)
    alt = rng.uniform(-5_000.0, 36_000_000.0, n)
    lat2, lon2, alt2 = earth.ecef_to_lla(earth.lla_to_ecef(lat, lon, alt))
    dlat = float(np.max(np.abs(lat2 - lat)))
    dlon = float(np.max(np.abs(np.angle(np.exp(1j * (lon2 - lon))) * np.cos(lat))))
    dalt = float(np.max(np.abs(alt2 - alt)))
    table.add_row("lla -> ecef -> lla: latitude", f"{dlat:.2e} rad", "1e-11 rad", _status(dlat <= 1e-11))
    table.add_row("lla -> ecef -> lla: longitude x cos(lat)", f"{dlon:.2e} rad", "1e-11 rad", _status(dlon <= 1e-11))
    table.add_row("lla -> ecef -> lla: height", f"{dalt:.2e} m", "1e-6 m", _status(dalt <= 1e-6))

    roll = rng.uniform(-np.pi, np.pi, n)
    pitch = rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, n)
    yaw = rng.uniform(-np.pi, np.pi, n)
    c = attitude.dcm_from_euler(roll=roll, pitch=pitch, yaw=yaw)
    c2 = attitude.dcm_from_rotvec(attitude.rotvec_from_quat(attitude.quat_from_dcm(c)))
    e_dcm = float(np.max(np.abs(c2 - c)))
    r2, p2, y2 = attitude.euler_from_dcm(c)
    e_eul = float(max(np.max(np.abs(np.angle(np.exp(1j * (a - b))))) for a, b in ((r2, roll), (p2, pitch), (y2, yaw))))
    ortho = float(np.max(np.abs(np.einsum("...ji,...jk->...ik", c, c) - np.eye(3))))
    table.add_row("dcm -> quat -> rotvec -> dcm", f"{e_dcm:.2e}", "1e-12", _status(e_dcm <= 1e-12))
    table.add_row("euler -> dcm -> euler", f"{e_eul:.2e} rad", "1e-12 rad", _status(e_eul <= 1e-12))
    table.add_row("c_nb^T c_nb - I", f"{ortho:.2e}", "1e-12", _status(ortho <= 1e-12))
    return table


def _seed_numbers_table() -> Table:
    table = Table(title="Numbers of the seed chapter, from the model")
    for col in ("quantity", "model", "seed"):
        table.add_column(col)
    omega = earth.WGS84_OMEGA_IE
    table.add_row("earth rate (Problem 3.7)", f"{omega * DEG_PER_H:.5f} deg/h = {omega * DEG_PER_H:.5f} arcsec/s", "about 15 deg/h")
    lat45 = np.radians(45.0)
    r_m, r_t = earth.radii(lat45)
    g = float(earth.gravity_n(lat45, 0.0)[2])
    r = float(np.sqrt(r_m * r_t))
    period_min = 2 * np.pi * np.sqrt(r / g) / 60.0
    table.add_row("Schuler period 2 pi sqrt(R/g) at 45 deg", f"{period_min:.2f} min", "84.4 min (§3.9.1)")
    return table


def run_demo(*, seed: int = 1, n: int = 200_000, console: Console | None = None) -> None:
    """Runs the self-check and prints its report. Exits normally; failures are marked FAIL."""
    console = console or Console()
    console.rule(f"[bold]schuler demo[/bold] — self-check of the earth and attitude models")
    rng = np.random.default_rng(seed)
    console.print(_earth_table())
    console.print(_round_trip_table(rng, n))
    console.print(_seed_numbers_table())
