"""``schuler compare``: errors of a navigation solution against a reference file, their
statistics (RMS, max, final, CEP, CEP rate, drift per hour) over the common span and over time
windows, a plot, and the statistics as CSV/JSON. The numbers come from
:mod:`schuler.evaluation`; this module parses, prints and writes."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import click

from schuler.cli import main
from schuler.cli._common import CliError, FiniteFloat, check_output_path, fail

_ANGLES = ("roll", "pitch", "heading")


def _parse_window(text: str) -> tuple[float, float]:
    try:
        a_txt, b_txt = text.split(":")
        a, b = float(a_txt), float(b_txt)
    except ValueError:
        raise CliError(f"must read START:END in seconds (e.g. 0:600), got {text!r}", param="--window") from None
    if not (math.isfinite(a) and math.isfinite(b) and b > a):
        raise CliError(f"must have finite START < END (s), got {text!r}", param="--window")
    return a, b


def _edge(quantity: str, value: float) -> float:
    """SI/rad → the units printed (deg for angles)."""
    return math.degrees(value) if quantity in _ANGLES else value


def _unit(quantity: str) -> str:
    from schuler.evaluation import SERIES_UNITS

    return "deg" if quantity in _ANGLES else SERIES_UNITS[quantity]


def _fmt(x: float, spec: str = ".4g") -> str:
    return "-" if x is None or not math.isfinite(x) else format(x, spec)


@main.command()
@click.argument("solution", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.argument("reference", type=click.Path(exists=True, dir_okay=False, path_type=Path))
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the error plot (PNG): position, velocity, attitude errors vs time and the horizontal scatter with the CEP.")
@click.option("--window", "windows", multiple=True, metavar="START:END",
              help="Statistics window, s from the first reference epoch used (t0); repeat for several.")
@click.option("--every", "every_s", type=FiniteFloat(min=1e-9, unit="s"), help="Statistics per consecutive window of this length, s.")
@click.option("--max-gap", "max_gap_s", type=FiniteFloat(min=1e-9, unit="s"),
              help="Longest solution interval to interpolate across, s [default: 5 x the median solution interval].")
@click.option("--exact-epochs", is_flag=True,
              help="Use only reference epochs equal to a solution epoch (no interpolation; e.g. a decimated solution against its own truth log).")
@click.option("--out", "out_path", type=click.Path(dir_okay=False, path_type=Path),
              help="Write the statistics (SI units, rad) to a .csv or .json file.")
@click.option("--json", "as_json", is_flag=True, help="Print the statistics as JSON (SI units, rad) instead of tables.")
def compare(solution: Path, reference: Path, plot_path: Path | None, windows: tuple[str, ...], every_s: float | None,
            max_gap_s: float | None, exact_epochs: bool, out_path: Path | None, as_json: bool) -> None:
    """Errors of the navigation solution SOLUTION against REFERENCE: a truth log (schuler
    trajectory / schuler imu simulate), a GNSS/RTK track (t, lat_deg, lon_deg, alt, optionally
    v_n, v_e, v_d) or another solution (schuler navigate). SOLUTION is interpolated to
    REFERENCE's epochs over the common time span; errors are solution minus reference, position
    and velocity in the reference's local NED, attitude as roll/pitch/heading differences (see
    docs/compare.md)."""
    from schuler.evaluation import compare_files

    parsed = [_parse_window(w) for w in windows]
    if parsed and every_s is not None:
        raise CliError("give --window or --every, not both", param="--every")
    if plot_path is not None:
        check_output_path(plot_path, param="--plot", suffixes=(".png",))
    if out_path is not None:
        check_output_path(out_path, param="--out", suffixes=(".csv", ".json"))
    try:
        result = compare_files(solution, reference, windows=parsed or None, every=every_s, max_gap=max_gap_s, exact_epochs=exact_epochs)
    except (ValueError, OSError) as exc:
        raise fail(exc) from None
    if out_path is not None:
        result.write_stats(out_path)
    if as_json:
        click.echo(json.dumps(result.summary(), indent=2))
    else:
        _print(result, solution, reference)
    if plot_path is not None:
        from schuler.report import plots

        plot_path.write_bytes(plots.errors(result, title=f"{solution.name} - {reference.name} (solution minus reference)"))
    for p in (out_path, plot_path):
        if p is not None:
            click.echo(f"wrote {p}", err=as_json)


def _print(result: Any, solution: Path, reference: Path) -> None:
    from rich.console import Console
    from rich.table import Table

    console = Console()
    for label, tr in (("solution", result.solution), ("reference", result.reference)):
        have = ", ".join(x for x, ok in (("velocity", tr.v_n is not None), ("attitude", tr.q_nb is not None)) if ok) or "position only"
        console.print(f"{label}: {tr.name} ({tr.kind}; {len(tr)} rows, t = {tr.t[0]:.15g} .. {tr.t[-1]:.15g} s; {have})")
        for c in tr.comments:
            console.print(f"  # {c}", markup=False, highlight=False)
        for k, v in tr.metadata.items():
            console.print(f"  {k}: {v}", markup=False, highlight=False)
    console.print(
        f"reference epochs used: {result.n_used} of {result.n_reference} ({result.n_outside} outside the solution's span, "
        f"{result.n_in_gaps} in solution gaps > {result.max_gap:.4g} s"
        + (f", {result.n_off_epochs} not on a solution epoch" if result.n_off_epochs else "")
        + f"); t0 = {result.t0:.15g} s"
    )
    w = result.stats[0]
    table = Table(title=f"{solution.name} minus {reference.name}: {w.n_epochs} epochs over {w.t_last:.6g} s, "
                        "position/velocity in the reference's NED")  # fmt: skip
    for col in ("error", "unit", "RMS", "max |e|", "final", "mean"):
        table.add_column(col, justify="left" if col in ("error", "unit") else "right")
    names = {"north": "north", "east": "east", "down": "down", "horizontal": "horizontal", "vertical": "vertical, up",
             "v_n": "velocity N", "v_e": "velocity E", "v_d": "velocity D"}  # fmt: skip
    for q, s in w.series.items():
        table.add_row(names.get(q, q), _unit(q), *(_fmt(_edge(q, x)) for x in (s.rms, s.max_abs, s.final, s.mean)))
    table.add_section()
    rows = [
        ("CEP, median", "m", w.cep_m),
        ("CEP, normal", "m", w.cep_normal_m),
        ("CEP, .5887(s1+s2)", "m", w.cep_gaussian_m),
        ("CEP rate", "m/h", w.cep_rate_m_s * 3600.0),
        ("CEP rate", "nmi/h", w.cep_rate_nmi_h),
        ("drift, radius", "m/h", w.drift_m_h),
        ("drift, N/E vector", "m/h", w.drift_ne_m_h),
    ]
    for name, unit, v in rows:
        table.add_row(name, unit, _fmt(v), "", "", "")
    console.print(table)
    console.print("CEP: median of the horizontal errors; normal: exact for a zero-mean normal with their 2x2 second moments; "
                  "CEP rate: LSQ slope through 0 at t0; drift: LSQ slope with offset of the horizontal error (radius) "
                  "and of the north and east errors (vector). docs/compare.md", highlight=False)
    if len(result.stats) > 1:
        has_v, has_a = "v_n" in w.series, "heading" in w.series
        wt = Table(title="per window, s from t0: horizontal (h) and vertical (v) position error m, CEP m, drift m/h"
                   + (", velocity RMS |dv| m/s" if has_v else "") + (", heading RMS deg" if has_a else ""))
        cols = ["window", "n", "h RMS", "h max", "h final", "v RMS", "CEP", "drift"]
        if has_v:
            cols.append("|dv| RMS")
        if has_a:
            cols.append("hdg RMS")
        for c in cols:
            wt.add_column(c, justify="left" if c == "window" else "right")
        for s in result.stats[1:]:
            h, v = s.series["horizontal"], s.series["vertical"]
            row = [s.label, str(s.n_epochs), _fmt(h.rms), _fmt(h.max_abs), _fmt(h.final), _fmt(v.rms), _fmt(s.cep_m), _fmt(s.drift_m_h)]
            if has_v:
                vr = math.sqrt(sum(s.series[k].rms ** 2 for k in ("v_n", "v_e", "v_d")))
                row.append(_fmt(vr))
            if has_a:
                row.append(_fmt(math.degrees(s.series["heading"].rms)))
            wt.add_row(*row)
        Console(width=max(console.width, 124)).print(wt)  # 10 numeric columns: wider than 80
