"""Seed Fig. 3.18 recomputed: integral of the exact body rate over one coning cycle
(cone angle 0.1°, 1 kHz), from the trajectory generator's quadrature of the analytic rates
(still earth), against the printed Eqs. 3.27-3.28. Writes docs/fig_3_18.png.

Run: ``python docs/fig_3_18.py``.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import schuler.trajectory as tr

theta, f = np.radians(0.1), 1000.0
w = 2 * np.pi * f
data = tr.generate(tr.coning(lat=0.5, half_angle=theta, freq_hz=f), rate_hz=200_000.0, duration=1e-3, earth_rate=0.0)
t = data.t
cum = np.vstack([np.zeros(3), np.cumsum(data.theta_b, axis=0)])
# seed Eq. 3.27/3.28 as printed (θ cos θ and θ sin θ in place of sin θ and 1 − cos θ)
seed = np.stack([-theta * np.cos(theta) * (1 - np.cos(w * t)), theta * np.cos(theta) * np.sin(w * t), -theta * np.sin(theta) * w * t], axis=1)
fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
ax[0].plot(t * 1e3, cum[:, 0], label="x exact")
ax[0].plot(t * 1e3, cum[:, 1], label="y exact")
ax[0].plot(t * 1e3, seed[:, 0], "--", label="x Eq. 3.27")
ax[0].plot(t * 1e3, seed[:, 1], ":", label="y Eq. 3.27")
ax[0].set(xlabel="t (ms)", ylabel="∫ω dt (rad)", title="transverse components")
ax[0].legend(fontsize=7)
ax[1].plot(t * 1e3, cum[:, 2] * 1e6, label="exact: −2π(1−cos θ) per cycle")
ax[1].plot(t * 1e3, seed[:, 2] * 1e6, "--", label="printed Eq. 3.28: −2πθ sin θ")
ax[1].set(xlabel="t (ms)", ylabel="∫ω_z dt (µrad)", title="axial (drift) component")
ax[1].legend(fontsize=7)
fig.tight_layout()
out = Path(__file__).with_name("fig_3_18.png")
fig.savefig(out, dpi=80)
print(f"end of cycle: exact {cum[-1, 2]:.4e} rad, printed {seed[-1, 2]:.4e} rad -> {out}")
