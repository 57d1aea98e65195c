"""Figures of a covariance analysis (:func:`schuler.covariance.analyze`): 1-sigma position,
velocity and attitude error against time, and the CEP. PNG bytes; plotting only (the only
arithmetic is unit scaling for the axes)."""

from __future__ import annotations

from typing import Any

import numpy as np

from schuler.report.plots import _figure, png_bytes


def sigma(result: Any, *, title: str) -> bytes:
    """Four panels over t (min): σ of north/east/down position (m), of NED velocity (m/s), of
    north tilt / east tilt / heading (deg), and the CEP (m) of the horizontal covariance."""
    t_min = np.asarray(result.t) / 60.0
    fig = _figure(8.0, 8.0)
    axes = fig.subplots(4, 1, sharex=True)
    for ax, data, unit, names in (
        (axes[0], result.sigma_pos_ned, "m", ("north", "east", "down")),
        (axes[1], result.sigma_vel_ned, "m/s", ("north", "east", "down")),
        (axes[2], np.degrees(result.sigma_att), "deg", ("north tilt", "east tilt", "heading")),
    ):
        for k, name in enumerate(names):
            ax.plot(t_min, data[:, k], label=name)
        ax.set_ylabel(f"1σ, {unit}")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize="small")
    axes[3].plot(t_min, result.cep, color="k", label="CEP (exact, horizontal covariance)")
    axes[3].set_ylabel("CEP, m")
    axes[3].set_xlabel("time, min")
    axes[3].grid(True, alpha=0.3)
    axes[3].legend(loc="upper left", fontsize="small")
    axes[0].set_title(title)
    return png_bytes(fig)
