"""Spectral checks of the simulated noise: 1/f (flicker) slope and level over its declared
band with Welch, its Allan floor 0.664 B (computed here with an independent overlapping
Allan variance), and the white-noise level."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

import schuler.imu as imu

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def flicker() -> tuple[np.ndarray, float, float]:
    dt, n, b_dph = 0.01, 2**19, 10.0
    cfg = imu.ImuConfig(gyro={"bias_instability_dph": b_dph, "flicker_f_lo_hz": 1e-3, "flicker_f_hi_hz": 5.0})
    out = imu.simulate_rates(np.zeros((n, 3)), np.zeros((n, 3)), dt, model=cfg, seed=3)
    return out.gyro[:, 0], dt, b_dph * DEG / 3600


def test_flicker_psd_slope_and_level(flicker: tuple[np.ndarray, float, float]) -> None:
    x, dt, b = flicker
    f, p = welch(x, fs=1 / dt, nperseg=8192)
    band = (f >= 0.05) & (f <= 2.0)
    db = 10 * np.log10(p[band])
    slope = np.polyfit(np.log10(f[band]), db, 1)[0]
    # ~160 bins of a 127-segment Welch (per-bin sd ~0.4 dB): slope sd ~0.1 dB/decade; 5 sd.
    assert abs(slope + 10.0) < 0.5, slope
    # Level against the one-sided IEEE 952 PSD B^2/(pi f): stated ripple 0.2 dB + estimation.
    level = np.mean(db - 10 * np.log10(b**2 / (np.pi * f[band])))
    assert abs(level) < 0.3, level


def test_flicker_allan_floor_is_0664_b(flicker: tuple[np.ndarray, float, float]) -> None:
    x, dt, b = flicker
    theta = np.concatenate([[0.0], np.cumsum(x * dt)])
    for tau in (1.0, 4.0):
        m = int(round(tau / dt))
        d = theta[2 * m :] - 2 * theta[m:-m] + theta[: -2 * m]
        adev = math.sqrt(np.mean(d**2) / (2 * tau**2))
        # ~5000/tau clusters; relative sd of the flicker adev estimate a few %: 8 % bound.
        assert adev / (math.sqrt(2 * math.log(2) / math.pi) * b) == pytest.approx(1.0, abs=0.08)


def test_white_noise_one_sided_psd_is_2n2() -> None:
    dt, n, arw = 0.01, 2**17, 0.5
    out = imu.simulate_rates(np.zeros((n, 3)), np.zeros((n, 3)), dt, model=imu.ImuConfig(gyro={"arw_deg_rt_h": arw}), seed=9)
    f, p = welch(out.gyro[:, 1], fs=1 / dt, nperseg=1024)
    nn = arw * DEG / 60
    # Mean over ~510 bins of a 255-segment Welch: relative sd ~0.4 %; 3 % bound.
    assert np.mean(p[1:-1]) / (2 * nn**2) == pytest.approx(1.0, abs=0.03)
