"""Generates tests/data/geographiclib_cartconvert.csv: WGS84 geodetic <-> ECEF reference values
from GeographicLib's `CartConvert` (Debian package geographiclib-tools; C. F. F. Karney,
GeographicLib 2.1.2, class Geocentric). Run once and commit the CSV; the tests never need the tool.

    apt-get update && apt-get install -y geographiclib-tools
    python scripts/oracles/geographiclib_cartconvert.py

Rows: `forward` gives lat_deg, lon_deg, alt_m as input and x_m, y_m, z_m from CartConvert;
`reverse` gives x_m, y_m, z_m as input and lat_deg, lon_deg, alt_m from `CartConvert -r`.
Inputs are written as shortest round-trip decimals (no exponent) so that the tests parse exactly what the tool read.
Inside the evolute (near the centre) GeographicLib returns the nearest surface point.
"""

from __future__ import annotations

import itertools
import subprocess
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parents[2] / "tests" / "data" / "geographiclib_cartconvert.csv"


def fmt(v: float) -> str:
    """Shortest round-trip decimal without an exponent (CartConvert reads `e` as East)."""
    return np.format_float_positional(v, unique=True, trim="-")


def run(args: list[str], rows: list[tuple[float, float, float]]) -> list[list[str]]:
    text = "".join(f"{fmt(a)} {fmt(b)} {fmt(c)}\n" for a, b, c in rows)
    res = subprocess.run(["CartConvert", *args, "-p", "9"], input=text, capture_output=True, text=True, check=True)
    return [line.split() for line in res.stdout.splitlines()]


def main() -> None:
    rng = np.random.default_rng(20240605)
    lats = [-90.0, -89.9999, -60.0, -45.0, 0.0, 1e-9, 30.0, 45.1, 89.99999999, 90.0]
    lons = [-180.0, -179.9999, -90.0, 0.0, 45.0, 179.999999, 180.0]
    alts = [-5000.0, 0.0, 1000.0, 1e5, 3.6e7]
    fwd = list(itertools.product(lats, lons, alts))
    for _ in range(150):
        fwd.append((rng.uniform(-90, 90), rng.uniform(-180, 180), rng.uniform(-5000, 3.6e7)))
    rev: list[tuple[float, float, float]] = [
        (0.0, 0.0, 0.0), (1000.0, 0.0, 0.0), (100.0, 200.0, 300.0), (0.0, 0.0, 1.0),
        (1e4, 1e4, -5e3), (42000.0, 0.0, 1e-3), (-6378137.0, 0.0, 0.0), (0.0, 0.0, -6356752.314245179),
        (660000.0, -4700000.0, 4247000.0), (4510023.216930041, 4510023.216930041, 0.0),
    ]
    for _ in range(150):
        d = rng.normal(size=3)
        rev.append(tuple(float(v) for v in d / np.linalg.norm(d) * 10 ** rng.uniform(0, np.log10(4.3e7))))
    lines = ["direction,lat_deg,lon_deg,alt_m,x_m,y_m,z_m"]
    for (la, lo, h), out in zip(fwd, run([], fwd)):
        lines.append(f"forward,{fmt(la)},{fmt(lo)},{fmt(h)},{out[0]},{out[1]},{out[2]}")
    for (x, y, z), out in zip(rev, run(["-r"], rev)):
        lines.append(f"reverse,{out[0]},{out[1]},{out[2]},{fmt(x)},{fmt(y)},{fmt(z)}")
    OUT.write_text("\n".join(lines) + "\n")
    print(f"wrote {len(lines) - 1} rows to {OUT}")


if __name__ == "__main__":
    main()
