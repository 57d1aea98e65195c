"""The ``schuler`` command line. Commands parse arguments, call the library and print; no
navigation math lives here. Degrees appear only here, always suffixed (``--lat-deg``)."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import click

from schuler import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="schuler")
def main() -> None:
    """schuler: a software inertial navigation system.

    Frames, signs and units are documented in docs/conventions.md.
    """


@main.command()
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), default=Path("schuler-demo.html"),
              show_default=True, help="HTML report to write (self-contained, plots embedded).")
@click.option("--quick", is_flag=True, help="Small Monte Carlo and short runs (seconds; for tests). The Table 3.2 check needs the full 2 h runs.")
@click.option("--no-report", is_flag=True, help="Only the self-check and figure-8 tables: no Monte Carlo, Allan step or report.")
def demo(out_path: Path, quick: bool, no_report: bool) -> None:
    """Run the built-in demonstration on default settings: self-check tables of the earth and
    attitude models, a figure-8 with ideal sensors, the Table 3.2 free-inertial Monte Carlo
    (CEP rates, seed §3.8), the Allan deviation of a simulated IMU, and an HTML report."""
    from schuler.demo import DemoConfig, run_demo

    run_demo(out=None if no_report else out_path, config=DemoConfig.quick() if quick else DemoConfig.full())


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
        raise _fail(exc) from None
    if len(log) < 10:
        raise _fail(ValueError(f"{imu_file}: {len(log)} intervals; the Allan deviation needs at least 10"))
    dt = float(np.median(log.dt))
    if float(np.max(np.abs(log.dt - dt))) > 1e-6 * dt:
        raise _fail(ValueError(f"{imu_file}: the sample interval varies (median {dt} s, range {log.dt.min()}..{log.dt.max()} s); "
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


def _fail(exc: Exception) -> click.ClickException:
    """A clean CLI error (exit code 1, ``Error: <message>``) from a library exception."""
    return click.ClickException(str(exc))


_CONING = ("none", "one_previous", "two_sample", "three_sample", "four_sample", "exact")


@main.command()
@click.argument("imu_file", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Solution file, .csv or .parquet (columns t, lat_deg, lon_deg, alt, v_n, v_e, v_d, roll_deg, pitch_deg, yaw_deg, q0..q3).")
@click.option("--init", "init_file", type=click.Path(exists=True, dir_okay=False, path_type=Path),
              help="TOML with the initial state: lat_deg, lon_deg (deg), alt (m), v_n, v_e, v_d (m/s), roll_deg, pitch_deg, yaw_deg (deg). Flags override it.")
@click.option("--init-from-truth", is_flag=True, help="Take the initial state from the log's truth columns (lat, lon, alt, v_n, v_e, v_d, roll, pitch, yaw) on data row 1.")
@click.option("--init-lat-deg", type=float, help="Initial geodetic latitude, degrees north (-90..90).")
@click.option("--init-lon-deg", type=float, help="Initial longitude, degrees east.")
@click.option("--init-alt", "init_alt_m", type=float, help="Initial height above the WGS84 ellipsoid, m.")
@click.option("--init-v-n", "init_v_n_mps", type=float, help="Initial north velocity, m/s [default: 0].")
@click.option("--init-v-e", "init_v_e_mps", type=float, help="Initial east velocity, m/s [default: 0].")
@click.option("--init-v-d", "init_v_d_mps", type=float, help="Initial down velocity, m/s [default: 0].")
@click.option("--init-roll-deg", type=float, help="Initial roll (Z-Y-X Euler), degrees [default: 0].")
@click.option("--init-pitch-deg", type=float, help="Initial pitch (Z-Y-X Euler), degrees [default: 0].")
@click.option("--init-yaw-deg", type=float, help="Initial yaw / heading (Z-Y-X Euler), degrees from north [default: 0].")
@click.option("--frame", type=click.Choice(["ned", "wander", "ecef", "eci"]), default="ned", show_default=True, help="Mechanization frame.")
@click.option("--coning", type=click.Choice(_CONING), default="two_sample", show_default=True,
              help="Coning/sculling algorithm (three/four_sample need --subsamples 3/4).")
@click.option("--subsamples", type=click.IntRange(1, 8), default=1, show_default=True,
              help="Sub-samples per interval (reads columns dtheta0_x.. / dv0_x..; increment logs only).")
@click.option("--source", type=click.Choice(["increments", "rates"]), default=None,
              help="Input columns to use when the log has both [default: increments].")
@click.option("--altimeter-tau", "altimeter_tau_s", type=float, default=100.0, show_default=True,
              help="Time constant of the altimeter loop damping the vertical channel (used with an alt_aiding column), s.")
@click.option("--no-alt-aiding", is_flag=True, help="Ignore an alt_aiding column (free, unstable vertical channel).")
@click.option("--allow-gaps", is_flag=True, help="Accept time steps longer than 1.5 x the nominal interval.")
@click.option("--output-every", type=click.IntRange(min=1), default=1, show_default=True, help="Write every N-th interval (decimation).")
@click.option("--no-quaternion", is_flag=True, help="Leave out the q0..q3 columns.")
@click.option("--chunk-rows", type=click.IntRange(min=2), default=65_536, show_default=True, help="Rows read and integrated per chunk.")
def navigate(imu_file: Path, out_path: Path, init_file: Path | None, init_from_truth: bool, init_lat_deg: float | None,
             init_lon_deg: float | None, init_alt_m: float | None, init_v_n_mps: float | None, init_v_e_mps: float | None,
             init_v_d_mps: float | None, init_roll_deg: float | None, init_pitch_deg: float | None, init_yaw_deg: float | None,
             frame: str, coning: str, subsamples: int, source: str | None, altimeter_tau_s: float, no_alt_aiding: bool,
             allow_gaps: bool, output_every: int, no_quaternion: bool, chunk_rows: int) -> None:
    """Integrate the IMU log IMU_FILE (CSV or Parquet: t in s, increments dtheta_* rad / dv_* m/s
    or rates w_* rad/s / f_* m/s^2, body axes forward-right-down; see docs/file_formats.md) from
    an initial state and write the navigation solution to --out."""
    import math

    from rich.console import Console

    from schuler.io import ImuLogError
    from schuler.io.navigate_log import InitialState, load_initial_state, navigate_log

    given = {"lat_deg": init_lat_deg, "lon_deg": init_lon_deg, "alt": init_alt_m, "v_n": init_v_n_mps, "v_e": init_v_e_mps,
             "v_d": init_v_d_mps, "roll_deg": init_roll_deg, "pitch_deg": init_pitch_deg, "yaw_deg": init_yaw_deg}
    init = None
    try:
        values = load_initial_state(init_file) if init_file is not None else {}
    except (ValueError, OSError) as exc:
        raise click.BadParameter(str(exc), param_hint="--init") from None
    values.update({k: v for k, v in given.items() if v is not None})
    if init_from_truth:
        if values:
            raise click.UsageError("--init-from-truth excludes --init and the --init-* flags")
    else:
        missing = [f"--init-{k.replace('_', '-')}" for k in ("lat_deg", "lon_deg", "alt") if k not in values]
        if missing:
            raise click.UsageError(f"the initial position is incomplete: give {', '.join(missing)} (or --init FILE, or --init-from-truth)")
        if not -90.0 <= values["lat_deg"] <= 90.0:
            raise click.BadParameter(f"must lie in [-90, 90] degrees, got {values['lat_deg']}", param_hint="--init-lat-deg")
        try:
            init = InitialState(
                lat=math.radians(values["lat_deg"]), lon=math.radians(values["lon_deg"]), alt=values["alt"],
                v_n=(values.get("v_n", 0.0), values.get("v_e", 0.0), values.get("v_d", 0.0)),
                roll=math.radians(values.get("roll_deg", 0.0)), pitch=math.radians(values.get("pitch_deg", 0.0)),
                yaw=math.radians(values.get("yaw_deg", 0.0)),
            )  # fmt: skip
        except ValueError as exc:
            raise _fail(exc) from None
    console = Console(stderr=True)
    try:
        with progress_bar(imu_file, console) as update:
            summary = navigate_log(
                imu_file, out_path, init=init, init_from_truth=init_from_truth, frame=frame, coning=coning,
                subsamples=subsamples, source=source, use_alt_aiding=not no_alt_aiding, altimeter_tau=altimeter_tau_s,  # type: ignore[arg-type]
                allow_gaps=allow_gaps, output_every=output_every, quaternion=not no_quaternion, chunk_rows=chunk_rows,
                progress=update,
            )  # fmt: skip
    except (ImuLogError, ValueError) as exc:
        raise _fail(exc) from None
    _print_navigation_summary(summary, imu_file, out_path)


@contextlib.contextmanager
def progress_bar(imu_file: Path, console: Any) -> Iterator[Callable[[float, int], None]]:
    """A rich progress bar over the log's time span (end time from the file's last row; an
    indeterminate bar if it cannot be read). Yields ``update(t, intervals_done)``."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from schuler.io import ImuLogError, ImuLogReader

    try:
        reader = ImuLogReader(imu_file)
        t0 = reader.read_epoch()["t"]
        t1 = reader.end_time_hint()
    except (ImuLogError, ValueError):
        t0, t1 = 0.0, None  # the run itself reports the defect
    total = (t1 - t0) if t1 is not None and t1 > t0 else None
    columns = (TextColumn("navigating"), BarColumn(), TextColumn("{task.fields[done]} intervals"), TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=console, transient=True) as prog:
        task = prog.add_task("navigate", total=total, done=0)

        def update(t: float, done: int) -> None:
            prog.update(task, completed=t - t0, done=done)

        yield update


def _print_navigation_summary(summary: Any, imu_file: Path, out_path: Path) -> None:
    """The end-of-run table: duration, samples, final state, and truth errors if any."""
    import math

    from rich.console import Console
    from rich.table import Table

    f = summary.final
    table = Table(title=f"schuler navigate {imu_file.name} -> {out_path.name}")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    rate = summary.intervals / summary.duration if summary.duration > 0 else float("nan")
    rows: list[tuple[str, str]] = [
        ("input", f"{summary.source}" + (", altimeter-aided vertical" if summary.alt_aiding else ", free vertical channel")),
        ("duration, s", f"{summary.duration:.6f}"),
        ("intervals (samples)", f"{summary.intervals}"),
        ("mean sample rate, Hz", f"{rate:.6g}"),
        ("solution rows written", f"{summary.rows_written}"),
        ("final t, s", f"{f['t']:.6f}"),
        ("final lat_deg, lon_deg", f"{math.degrees(f['lat']):+.9f}, {math.degrees(f['lon']):+.9f}"),
        ("final alt, m", f"{f['alt']:.4f}"),
        ("final v_n, v_e, v_d, m/s", ", ".join(f"{x:+.6f}" for x in f["v_n"])),
        ("final roll_deg, pitch_deg, yaw_deg", ", ".join(f"{math.degrees(f[k]):+.6f}" for k in ("roll", "pitch", "yaw"))),
    ]
    if summary.final_horizontal_error is not None:
        rows.append(("truth: final horizontal error, m", f"{summary.final_horizontal_error:.6g}"))
        rows.append(("truth: final vertical error (up), m", f"{summary.final_vertical_error:+.6g}"))
        rows.append(("truth: max horizontal error, m", f"{summary.max_horizontal_error:.6g}"))
    if summary.final_velocity_error is not None:
        rows.append(("truth: final velocity error, m/s", f"{summary.final_velocity_error:.6g}"))
    if summary.final_attitude_error is not None:
        rows.append(("truth: final attitude error, rad", f"{summary.final_attitude_error:.6g}"))
    if summary.ignored_columns:
        rows.append(("columns not used", ", ".join(summary.ignored_columns)))
    rows.append(("wall time, s", f"{summary.wall_s:.3f} ({summary.intervals / max(summary.wall_s, 1e-12):.3g} samples/s)"))
    for k, v in rows:
        table.add_row(k, v)
    Console().print(table)


@main.command()
@click.argument("scenario", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="Output .csv or .parquet: truth (t s, lat/lon rad, alt m, v_n/v_e/v_d m/s, q0..q3, roll/pitch/yaw rad) and ideal IMU (theta_* rad, dv_* m/s, w_* rad/s, f_* m/s^2).")
def trajectory(scenario: Path, out_path: Path) -> None:
    """Generate the reference trajectory of SCENARIO (a TOML file, see docs/trajectory.md) and
    write truth and ideal IMU output to --out (readable by `schuler navigate`)."""
    from schuler.trajectory import write_scenario

    try:
        written = write_scenario(scenario, out_path)
    except (ValueError, OSError) as exc:
        raise _fail(exc) from None
    _print_written(written)


@main.group()
def imu() -> None:
    """Inertial sensor models and IMU simulation."""


@imu.command("simulate")
@click.argument("scenario", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path), required=True,
              help="IMU log .parquet or .csv: t (s), measured dtheta_* (rad) and dv_* (m/s), ideal_dtheta_*/ideal_dv_*, flag columns.")
def imu_simulate(scenario: Path, out_path: Path) -> None:
    """Simulate the IMU of SCENARIO (a TOML file with [imu] and [scenario], see docs/imu.md)
    and write its output as an IMU log (docs/file_formats.md) to --out."""
    from schuler.io.simulated import write_simulated_log

    try:
        written = write_simulated_log(scenario, out_path)
    except (ValueError, OSError) as exc:
        raise _fail(exc) from None
    _print_written(written)


def _print_written(path: Path) -> None:
    from schuler.io._tables import read_table_info

    rows, columns = read_table_info(path)
    click.echo(f"wrote {path}: {rows} rows, columns {', '.join(columns)}")


if __name__ == "__main__":
    main()
