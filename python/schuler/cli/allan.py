"""``schuler allan``: Allan deviation and noise identification of an IMU log."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import click

from schuler.cli import main
from schuler.cli._common import CliError, FiniteFloat, check_output_path, fail, parse_pairs

if TYPE_CHECKING:
    from schuler.allan import NoiseParameters

#: Relative spread of the intervals accepted as uniform sampling without --allow-gaps.
UNIFORM_RTOL = 1e-6


@main.command()
@click.argument("imu_file", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Log-log ADEV plot (PNG) with the fitted asymptotes; with several axes, one file per axis (NAME-x.png ...).")
@click.option("--kind", type=click.Choice(["gyro", "accel"]), default="gyro", show_default=True, help="Sensor cluster to analyse.")
@click.option("--axis", type=click.Choice(["x", "y", "z", "all"]), default="all", show_default=True, help="Body axis.")
@click.option("--source", type=click.Choice(["increments", "rates"]), default=None,
              help="Input columns to use when the log has both [default: increments].")
@click.option("--allow-gaps", is_flag=True,
              help="Accept gaps (intervals > 1.5 x the nominal one) and a varying interval: each increment becomes the average "
                   "rate over its own interval, and the ADEV treats the samples as uniformly spaced at the median interval "
                   "(an approximation, stated in the output).")  # fmt: skip
@click.option("--columns", "columns_spec", metavar="MAP", help="Your own column names, as for `schuler navigate` (t=time_s,gx=GyroX,...).")
@click.option("--units", "units_spec", metavar="UNITS", help="Units of the log's columns, as for `schuler navigate` (gyro=deg/s,accel=g,t=ms).")
@click.option("--axes", "axes_spec", metavar="AXES", help="The file's sensor axes (FLU, RFU, ... or a 3x3 c_bs), as for `schuler navigate`.")
@click.option("--tau-min", type=FiniteFloat(min=0.0, unit="s"), default=None,
              help="Fit the noise model on averaging times >= this (s) only; the ADEV is computed and plotted at all.")
@click.option("--tau-max", type=FiniteFloat(min=0.0, unit="s"), default=None,
              help="Fit the noise model on averaging times <= this (s) only.")
def allan(imu_file: Path, plot_path: Path | None, kind: str, axis: str, source: str | None, allow_gaps: bool,
          columns_spec: str | None, units_spec: str | None, axes_spec: str | None,
          tau_min: float | None, tau_max: float | None) -> None:  # fmt: skip
    """Allan deviation and noise identification of an IMU log (CSV or Parquet, see
    docs/file_formats.md): increments become average rates (dtheta/dt rad/s, dv/dt m/s^2),
    ADEV per axis, identified quantization, random walk, bias instability, rate random walk and
    rate ramp printed in the units users quote, each with its 68 % interval, and the goodness
    of fit (docs/allan.md)."""
    import numpy as np
    from rich.console import Console
    from rich.table import Table

    from schuler.demo import allan_axis
    from schuler.io import ImuLogError, read_imu_log
    from schuler.report import plots

    if plot_path is not None:
        check_output_path(plot_path, param="--plot")  # before the analysis, not after it
    if tau_min is not None and tau_max is not None and tau_max <= tau_min:
        raise CliError(f"must exceed --tau-min ({tau_min:g} s), got {tau_max:g} s", param="--tau-max")
    try:
        log = read_imu_log(imu_file, source=source, allow_gaps=allow_gaps, columns=parse_pairs(columns_spec, param="--columns"),  # type: ignore[arg-type]
                           units=parse_pairs(units_spec, param="--units"), axes=axes_spec)
    except (ImuLogError, ValueError) as exc:
        raise fail(exc) from None
    if len(log) < 10:
        raise fail(ValueError(f"{imu_file}: {len(log)} intervals; the Allan deviation needs at least 10"))
    dt = float(np.median(log.dt))
    tol = max(UNIFORM_RTOL * dt, 2.0 * log.time_resolution)  # Unix-time doubles resolve only 2.4e-7 s
    uneven = np.abs(log.dt - dt) > tol
    note = None
    if np.any(uneven):
        if not allow_gaps:
            raise fail(f"{imu_file}: the sample interval varies (median {dt:g} s, range {log.dt.min():g}..{log.dt.max():g} s, "
                       f"{int(np.count_nonzero(uneven))} intervals off by more than {tol:.2g} s); the Allan deviation needs "
                       "uniform sampling; pass --allow-gaps to analyse the samples as if uniformly spaced")  # fmt: skip
        long = log.dt > 1.5 * dt
        note = (f"--allow-gaps: {int(np.count_nonzero(uneven))} of {len(log)} intervals differ from the median {dt:g} s "
                f"({int(np.count_nonzero(long))} gaps > 1.5 x, the largest {log.dt.max():g} s; "
                f"{100.0 * float(np.sum(log.dt[uneven])) / float(np.sum(log.dt)):.3g} % of the time); each increment is the average "
                f"rate over its own interval and the ADEV assumes uniform sampling at {dt:g} s, so tau and the long-tau "
                "points are approximate")  # fmt: skip
    if log.source == "increments":
        inc = log.theta_b if kind == "gyro" else log.dv_b
        assert inc is not None
        # the average rate over each interval (its own length, so a gap does not scale it)
        rate = (inc.sum(axis=1) if inc.ndim == 3 else inc) / log.dt[:, None]
    else:
        r = log.w_ib_b if kind == "gyro" else log.f_ib_b
        assert r is not None
        rate = r
    axes = ["x", "y", "z"] if axis == "all" else [axis]
    units = "rad/s" if kind == "gyro" else "m/s^2"
    try:
        results = {a: allan_axis(np.ascontiguousarray(rate[:, "xyz".index(a)]), dt, kind=kind, tau_min=tau_min, tau_max=tau_max)
                   for a in axes}  # fmt: skip
    except ValueError as exc:
        raise fail(exc, param="--tau-min/--tau-max" if "fit range" in str(exc) else None) from None
    span = "" if tau_min is None and tau_max is None else f", fit on tau {tau_min or 0:g}..{tau_max or float('inf'):g} s"
    table = Table(title=f"schuler allan {imu_file.name}: {kind}, {len(rate)} samples at {1 / dt:g} Hz "
                        f"({len(rate) * dt / 3600:.3g} h), input {units}{span}; [68 % interval]")  # fmt: skip
    table.add_column("parameter")
    for a in axes:
        table.add_column(a, justify="right")
    table.add_column("unit")
    first = results[axes[0]]["params"].quoted_intervals()
    for i, (name, _, _, _, unit) in enumerate(first):
        cells = []
        for a in axes:
            _, v, lo, hi, _ = results[a]["params"].quoted_intervals()[i]
            cells.append(f"{v:.4g} [{lo:.3g}, {hi:.3g}]" if np.isfinite(lo) and np.isfinite(hi) else f"{v:.4g}")
        table.add_row(name, *cells, unit)
    table.add_row("reduced chi-square", *(_chi2_cell(results[a]["params"]) for a in axes), "")
    table.add_row("model error (ADEV rms)", *(_model_error_cell(results[a]["params"]) for a in axes), "%")
    table.add_row("method", *(results[a]["params"].method for a in axes), "")
    Console().print(table)
    for a in axes:
        click.echo(f"{a}: {results[a]['params'].fit_summary()}")
    if note:
        click.echo(f"note: {note}")
    if plot_path is not None:
        for a in axes:
            res = results[a]
            p = plot_path if len(axes) == 1 else plot_path.with_name(f"{plot_path.stem}-{a}{plot_path.suffix or '.png'}")
            p.write_bytes(plots.allan(res["taus"], res["adev"], lo=res["lo"], hi=res["hi"], params=res["params"], units=units,
                                      title=f"{imu_file.name}: {kind} {a}"))  # fmt: skip
            click.echo(f"wrote {p}")


def _chi2_cell(p: NoiseParameters) -> str:
    return f"{p.reduced_chi2:.3g}" if math.isfinite(p.reduced_chi2) else ""


def _model_error_cell(p: NoiseParameters) -> str:
    # model_error is the rms misfit of ln(sigma^2); half of it is the relative ADEV misfit
    return f"{50.0 * p.model_error:.2g}" if math.isfinite(p.model_error) else ""
