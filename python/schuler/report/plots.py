"""Figures of the demo report (matplotlib, Agg canvas, no display): each returns PNG bytes.

The figures plot what the library computed (Monte Carlo results, Allan deviations, truth
tracks); the only arithmetic here is unit scaling for the axes.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

import numpy as np

from schuler.performance import MonteCarloResult

_GRADE_COLOURS = {"table3.2-high": "C2", "table3.2-medium": "C1", "table3.2-low": "C3"}


def _figure(w: float, h: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def png_bytes(fig: Any, dpi: int = 100) -> bytes:
    """The figure as PNG bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def ground_track(north_m: Any, east_m: Any, *, title: str) -> bytes:
    """Ground track (east right, north up, km) of a truth trajectory given as NED offsets (m)
    from its start; start marked."""
    fig = _figure(6.0, 5.5)
    ax = fig.add_subplot(1, 1, 1)
    n, e = np.asarray(north_m) / 1e3, np.asarray(east_m) / 1e3
    ax.plot(e, n, lw=1.0, color="C0")
    ax.plot(e[:1], n[:1], "o", color="k", label="start / crossing")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title, fontsize=10)
    return png_bytes(fig)


def error_growth(results: Sequence[MonteCarloResult], *, title: str) -> bytes:
    """Horizontal error vs time, one colour per IMU model: every run (thin), CEP(t) across runs
    (thick) and the fitted CEP-rate line (dashed), log scale in metres."""
    fig = _figure(8.0, 5.0)
    ax = fig.add_subplot(1, 1, 1)
    for k, r in enumerate(results):
        col = _GRADE_COLOURS.get(r.model, f"C{k}")
        th = r.t / 3600.0
        for row in r.radii:
            ax.plot(th[1:], row[1:], color=col, lw=0.4, alpha=0.25)
        ax.plot(th[1:], r.cep[1:], color=col, lw=2.0, label=f"{r.model}: CEP(t), {len(r.seeds)} runs")
        ax.plot(th[1:], r.fit.rate_m_s * r.t[1:], "--", color=col, lw=1.2,
                label=f"  fit {r.fit.rate_nmi_h:.3g} nmi/h ({r.grade})")  # fmt: skip
    ax.set_yscale("log")
    ax.set_xlabel("time since alignment [h]")
    ax.set_ylabel("horizontal position error [m]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right", ncol=1)
    ax.set_title(title, fontsize=10)
    return png_bytes(fig)


def cep_rate_bars(results: Sequence[MonteCarloResult]) -> bytes:
    """CEP rate (nmi/h, log) per model and trajectory against the Table 3.2 decades."""
    fig = _figure(8.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    trajs = list(dict.fromkeys(r.trajectory for r in results))
    models = list(dict.fromkeys(r.model for r in results))
    width = 0.8 / max(len(trajs), 1)
    for j, tname in enumerate(trajs):
        vals = [next((r.fit.rate_nmi_h for r in results if r.trajectory == tname and r.model == m), np.nan) for m in models]
        ax.bar(np.arange(len(models)) + (j - (len(trajs) - 1) / 2) * width, vals, width, label=tname)
    for y, name in ((0.1, "high ≤ 0.1"), (1.0, "medium ≈ 1"), (10.0, "low ≥ 10")):
        ax.axhline(y, color="0.4", lw=0.8, ls=":")
        ax.text(len(models) - 0.5, y, f" {name} nmi/h", va="center", fontsize=8, color="0.3")
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(models)), models)
    ax.set_ylabel("CEP rate [nmi/h]")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.set_xlim(-0.6, len(models) + 0.6)
    return png_bytes(fig)


def errors(result: Any, *, title: str) -> bytes:
    """Errors of a solution against a reference (a :class:`schuler.evaluation.CompareResult`),
    solution minus reference, against time from its ``t0``: position (north, east, down,
    horizontal, m), velocity (NED, m/s) and attitude (roll, pitch, heading, deg) when present,
    and the horizontal errors east vs north (m) with the CEP circle; the statistics windows
    other than "all" are shaded alternately."""
    t = np.asarray(result.t) - result.t0
    hours = t[-1] > 7200.0 if t.size else False
    x = t / 3600.0 if hours else t
    xlabel = f"time since t0 = {result.t0:.10g} s [{'h' if hours else 's'}]"
    panels = [("position error [m]", [("north", result.pos_err_ned[:, 0]), ("east", result.pos_err_ned[:, 1]),
                                       ("down", result.pos_err_ned[:, 2]), ("horizontal", result.horizontal)])]  # fmt: skip
    if result.vel_err_ned is not None:
        panels.append(("velocity error [m/s]", [(f"v_{a}", result.vel_err_ned[:, i]) for i, a in enumerate("ned")]))
    if result.att_err is not None:
        panels.append(("attitude error [deg]", [(a, np.degrees(result.att_err[:, i])) for i, a in enumerate(("roll", "pitch", "heading"))]))
    fig = _figure(10.0, 2.6 * len(panels) + 0.8)
    grid = fig.add_gridspec(len(panels), 2, width_ratios=(3.0, 1.3))
    first = None
    for k, (label, curves) in enumerate(panels):
        ax = fig.add_subplot(grid[k, 0], sharex=first)
        first = first or ax
        for j, w in enumerate(result.stats[1:]):
            a, b = (w.start / 3600.0, w.end / 3600.0) if hours else (w.start, w.end)
            ax.axvspan(a, b, color="0.85" if j % 2 else "0.93", lw=0, zorder=0)
        for i, (name, y) in enumerate(curves):
            ax.plot(x, y, lw=1.4 if name == "horizontal" else 0.9, color="k" if name == "horizontal" else f"C{i}", label=name)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", ncol=len(curves))
        if k == len(panels) - 1:
            ax.set_xlabel(xlabel)
    ax = fig.add_subplot(grid[:, 1])
    ax.plot(result.pos_err_ned[:, 1], result.pos_err_ned[:, 0], ".", ms=2, color="C0")
    cep = result.stats[0].cep_m
    if np.isfinite(cep):
        u = np.linspace(0.0, 2.0 * np.pi, 181)
        ax.plot(cep * np.sin(u), cep * np.cos(u), color="C3", lw=1.2, label=f"CEP {cep:.3g} m")
        ax.legend(fontsize=8, loc="upper right")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east error [m]")
    ax.set_ylabel("north error [m]")
    ax.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=10)
    return png_bytes(fig)


def allan(taus: Any, dev: Any, *, lo: Any, hi: Any, params: Any, units: str, title: str, metadata: dict[str, str] | None = None) -> bytes:
    """Allan deviation with confidence bars, fitted asymptotes, the parameter table with
    intervals and goodness of fit (:func:`schuler.allan.plot`); PNG with ``metadata`` (default
    :func:`schuler.report.html.provenance`: version, UTC date, command line) in its text chunks
    and small in the corner."""
    from schuler import allan as al
    from schuler._provenance import provenance

    meta = provenance() if metadata is None else metadata
    meta = {"Software": f"schuler {meta.get('schuler.version', '')}".strip(), **meta}
    fig = al.plot(taus, dev, lo=lo, hi=hi, params=params, units=units, title=title, metadata=meta)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata=meta)
    return buf.getvalue()


