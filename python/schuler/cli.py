"""The ``schuler`` command line. Commands parse arguments, call the library and print; no
navigation math lives here. Degrees appear only here, always suffixed (``--lat-deg``)."""

from __future__ import annotations

import click

from schuler import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="schuler")
def main() -> None:
    """schuler: a software inertial navigation system.

    Frames, signs and units are documented in docs/conventions.md.
    """


@main.command()
def demo() -> None:
    """Run the built-in demonstration on default settings (a self-check report of the earth
    and attitude models: radii, gravity, geoid, frame and attitude round trips)."""
    from schuler.demo import run_demo

    run_demo()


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


@main.command()
@click.option("--size", type=int, default=1_000_000, show_default=True, help="Items per batched call.")
@click.option("--repeat", type=int, default=5, show_default=True, help="Timing repetitions (best is kept).")
def bench(size: int, repeat: int) -> None:
    """Print throughput (items per second) of the core kernels (same as python -m schuler.bench)."""
    from schuler.bench import run_bench

    run_bench(size=size, repeat=repeat)


if __name__ == "__main__":
    main()
