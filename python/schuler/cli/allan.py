"""``schuler allan``: Allan deviation and noise identification of an IMU log."""

from __future__ import annotations

from pathlib import Path

import click

from schuler.cli import main
from schuler.cli._common import CliError, FiniteFloat, check_output_path, fail, print_written


@main.command()
@click.argument("imu_file", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Log-log ADEV plot (PNG) with the fitted asymptotes; with several axes, one file per axis (NAME-x.png ...).")
@click.option("--kind", type=click.Choice(["gyro", "accel"]), default="gyro", show_default=True, help="Sensor cluster to analyse.")
@click.option("--axis", type=click.Choice(["x", "y", "z", "all"]), default="all", show_default=True, help="Body axis.")
@click.option("--source", type=click.Choice(["increments", "rates"]), default=None,
              help="Input columns to use when the log has both [default: increments].")
def allan(imu_file: Path, plot_path: Path | None, kind: str, axis: str, source: str | None) -> None:
    """Allan deviation and noise identification of an IMU log (CSV or Parquet, see
    docs/file_formats.md): increments become average rates (dtheta/dt rad/s, dv/dt m/s^2),
    ADEV per axis, identified quantization, random walk, bias instability, rate random walk and
    rate ramp printed in the units users quote."""
    import numpy as np
    from rich.console import Console
    from rich.table import Table

    from schuler.demo import allan_axis
    from schuler.io import ImuLogError, read_imu_log
    from schuler.report import plots

    try:
        log = read_imu_log(imu_file, source=source)  # type: ignore[arg-type]
    except (ImuLogError, ValueError) as exc:
        raise fail(exc) from None
    if len(log) < 10:
        raise fail(ValueError(f"{imu_file}: {len(log)} intervals; the Allan deviation needs at least 10"))
    dt = float(np.median(log.dt))
    if float(np.max(np.abs(log.dt - dt))) > 1e-6 * dt:
        raise fail(ValueError(f"{imu_file}: the sample interval varies (median {dt} s, range {log.dt.min()}..{log.dt.max()} s); "
                               "the Allan deviation needs uniform sampling"))  # fmt: skip
    if log.source == "increments":
        inc = log.theta_b if kind == "gyro" else log.dv_b
        assert inc is not None
        rate = (inc.sum(axis=1) if inc.ndim == 3 else inc) / dt
    else:
        r = log.w_ib_b if kind == "gyro" else log.f_ib_b
        assert r is not None
        rate = r
    axes = ["x", "y", "z"] if axis == "all" else [axis]
    units = "rad/s" if kind == "gyro" else "m/s^2"
    results = {a: allan_axis(np.ascontiguousarray(rate[:, "xyz".index(a)]), dt, kind=kind) for a in axes}
    table = Table(title=f"schuler allan {imu_file.name}: {kind}, {len(rate)} samples at {1 / dt:g} Hz ({len(rate) * dt / 3600:.3g} h), input {units}")
    table.add_column("parameter")
    for a in axes:
        table.add_column(a, justify="right")
    table.add_column("unit")
    first = results[axes[0]]["params"].quoted()
    for i, (name, _, unit) in enumerate(first):
        table.add_row(name, *(f"{results[a]['params'].quoted()[i][1]:.4g}" for a in axes), unit)
    table.add_row("method", *(results[a]["params"].method for a in axes), "")
    Console().print(table)
    if plot_path is not None:
        for a in axes:
            res = results[a]
            p = plot_path if len(axes) == 1 else plot_path.with_name(f"{plot_path.stem}-{a}{plot_path.suffix or '.png'}")
            p.write_bytes(plots.allan(res["taus"], res["adev"], lo=res["lo"], hi=res["hi"], params=res["params"], units=units,
                                      title=f"{imu_file.name}: {kind} {a}"))  # fmt: skip
            click.echo(f"wrote {p}")
