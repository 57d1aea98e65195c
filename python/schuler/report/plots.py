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


def allan(taus: Any, dev: Any, *, lo: Any, hi: Any, params: Any, units: str, title: str) -> bytes:
    """Allan deviation with confidence bars, fitted asymptotes and the parameter table
    (:func:`schuler.allan.plot`)."""
    from schuler import allan as al

    fig = al.plot(taus, dev, lo=lo, hi=hi, params=params, units=units, title=title)
    return png_bytes(fig)


