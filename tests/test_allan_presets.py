"""Round trip of the Allan noise identification on every IMU preset: simulate a stationary IMU
with the package's simulator, compute the ADEV and its EDF, identify the five IEEE 952 terms,
and compare each term the preset defines with its value from the preset.

Expected values come from the preset through the simulator's documented models (docs/imu.md),
not from the fit: N = ARW/VRW; B = bias instability (1/f band [flicker_f_lo_hz, flicker_f_hi_hz]);
K = bias random walk; Q = LSB/sqrt(12) for an accumulating quantizer (white phase error); an
independent (per-sample) quantizer of rate LSB q adds white rate noise, N² += q²·dt/12.
Both quantizer models hold only when the quantizer input is busy: the rounding error is
uniform and independent from sample to sample when the noise moved between samples is at
least half an LSB (the first Fourier coefficient of the rounding error of a Gaussian of
standard deviation s LSB is exp(-2 pi² s²) <= 1e-2 for s >= 0.48). Sensors below that
(navigation-rlg: 0.012 LSB gyro, 0.13 LSB accel) are the subject of their own test.

The fit uses tau <= 0.1/flicker_f_lo_hz = 100 s, where the ADEV of the band-limited 1/f noise
is within 4 % of its flat 0.664·B (the integral is checked below). Tolerances: each term's
variance weight c_j must lie within Z = 4 standard deviations of a single-point estimate at
the tau that pins it best, sd_j = min_tau sigma²_true(tau)·sqrt(2/edf(tau)) / tau^p_j (the
chi-squared scatter of one AVAR point; the fit over all points does better), so a term the
record cannot resolve gets a wide, honest bound instead of a tuned tolerance.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
import pytest

import schuler.allan as al
from schuler import imu
from schuler import trajectory as tr

RATE_HZ = 100.0
DURATION_S = 3600.0
TAU_MAX_S = 100.0
Z = 4.0
DEG = math.pi / 180.0
G0 = 9.80665
FACTORS = np.array([3.0, 1.0, 2.0 * math.log(2.0) / math.pi, 1.0 / 3.0, 0.5])
EXPONENTS = np.array([-2, -1, 0, 1, 2])
TERMS = ("quantization", "random_walk", "bias_instability", "rate_random_walk", "rate_ramp")


@pytest.fixture(scope="module")
def stationary() -> tr.ImuData:  # type: ignore[name-defined]
    return tr.generate(tr.stationary(lat=math.radians(45.0)), rate_hz=RATE_HZ, duration=DURATION_S)


def expected_terms(cfg: imu.ImuConfig, kind: str, axis: int, dt: float) -> tuple[np.ndarray, float | None]:
    """IEEE 952 coefficients [Q, N, B, K, R] (SI) of sensor ``axis`` of the preset, and the
    noise moved between samples in LSBs (None without quantizer)."""
    c: Any
    if kind == "gyro":
        c = cfg.gyro
        n = c.per_sensor("arw_deg_rt_h")[axis] * DEG / 60.0
        b = c.per_sensor("bias_instability_dph")[axis] * DEG / 3600.0
        k = c.per_sensor("bias_rw_dph_rt_h")[axis] * DEG / 3600.0 / 60.0
        lsb_inc, lsb_rate = c.lsb_urad * 1e-6, c.lsb_dps * DEG
    else:
        c = cfg.accel
        n = c.per_sensor("vrw_m_s_rt_h")[axis] / 60.0
        b = c.per_sensor("bias_instability_ug")[axis] * 1e-6 * G0
        k = c.per_sensor("bias_rw_ug_rt_h")[axis] * 1e-6 * G0 / 60.0
        lsb_inc, lsb_rate = c.lsb_mm_s * 1e-3, c.lsb_ug * 1e-6 * G0
    q, busy = 0.0, None
    if c.quant_mode == "accumulating":
        q = lsb_inc / math.sqrt(12.0)
        busy = n * math.sqrt(dt) / lsb_inc  # increment noise per sample, LSB
    elif c.quant_mode == "independent":
        busy = n / math.sqrt(dt) / lsb_rate  # rate noise per sample, LSB
        n = math.sqrt(n**2 + lsb_rate**2 * dt / 12.0)
    return np.array([q, n, b, k, 0.0]), busy


def _weights(coef: np.ndarray) -> np.ndarray:
    return coef**2 * FACTORS


def _avar(c: np.ndarray, taus: np.ndarray) -> np.ndarray:
    return np.sum(c[None, :] * taus[:, None] ** EXPONENTS[None, :], axis=1)


def _cases() -> list[tuple[str, str, int]]:
    return [(p, kind, ax) for p in imu.presets for kind in ("gyro", "accel") for ax in range(3)]


def test_band_limited_flicker_is_flat_where_the_round_trip_fits_it() -> None:
    """sigma²(tau) = 2 ∫ S(f) sin⁴(pi f tau)/(pi f tau)² df of the one-sided 1/f PSD B²/(pi f)
    on [1e-3, 1] Hz is within 4 % of 0.664·B in ADEV for 1 s <= tau <= 100 s (and not at
    1000 s, where the round trip would be biased)."""
    from scipy.integrate import quad

    def adev(tau: float) -> float:
        f = lambda lf: math.exp(lf) ** 0 / math.pi * math.sin(math.pi * math.exp(lf) * tau) ** 4 / (math.pi * math.exp(lf) * tau) ** 2  # noqa: E731
        return math.sqrt(2.0 * quad(f, math.log(1e-3), math.log(1.0), limit=500)[0])

    flat = math.sqrt(2.0 * math.log(2.0) / math.pi)
    for tau in (1.0, 3.0, 10.0, 30.0, 100.0):
        assert abs(adev(tau) / flat - 1.0) < 0.04, tau
    assert adev(1000.0) / flat < 0.5


@pytest.mark.parametrize("preset", list(imu.presets))
def test_round_trip_recovers_every_preset_term(preset: str, stationary) -> None:  # noqa: ANN001
    d = stationary
    cfg = imu.presets[preset]
    out = imu.simulate(d.theta_b, d.dv_b, d.dt, model=preset, seed=11)
    report = []
    for kind, inc in (("gyro", out.gyro), ("accel", out.accel)):
        rate = inc / d.dt
        taus, dev = al.adev(rate, d.dt)
        keep = taus <= TAU_MAX_S
        taus, dev = taus[keep], dev[keep]
        for ax in range(3):
            truth, busy = expected_terms(cfg, kind, ax, d.dt)
            c_true = _weights(truth)
            if not np.any(c_true > 0):
                # no random term: the curve is float64 rounding of the constant input, below
                # 1e-10 of it, and whatever is identified stays there
                scale = float(np.mean(np.abs(rate[:, ax]))) + 1e-300
                assert np.max(dev[:, ax]) < 1e-10 * max(scale, 1.0), (kind, ax, dev[:3, ax])
                continue
            if busy is not None and busy < 0.5:
                continue  # quantizer not busy: test_undithered_quantizer_...
            lo, hi, edf = al.confidence_interval(taus, dev[:, ax], dt=d.dt, n_phase=len(d) + 1)
            p = al.identify(taus, dev[:, ax], kind=kind, edf=edf)  # type: ignore[arg-type]
            c_fit = _weights(np.array([getattr(p, t) for t in TERMS]))
            avar_true = _avar(c_true, taus)
            for j, name in enumerate(TERMS):
                sd = float(np.min(avar_true * np.sqrt(2.0 / edf) / taus ** EXPONENTS[j]))
                ok = abs(c_fit[j] - c_true[j]) <= Z * sd
                report.append((kind, ax, name, math.sqrt(c_true[j] / FACTORS[j]), math.sqrt(c_fit[j] / FACTORS[j]),
                               math.sqrt((c_true[j] + Z * sd) / FACTORS[j]), ok))  # fmt: skip
    if os.environ.get("SCHULER_ALLAN_REPORT"):
        for k, a, n, t, f, b, ok in report:
            print(f"{preset} {k} {a} {n}: preset {t:.4g}, identified {f:.4g}, bound {b:.4g} {ok}")
    bad = [r for r in report if not r[-1]]
    assert not bad, "\n".join(f"{k} {a} {n}: preset {t:.4g}, identified {f:.4g}, bound {b:.4g}" for k, a, n, t, f, b, _ in bad)


@pytest.fixture(scope="module")
def rlg_2h() -> tuple[float, np.ndarray, np.ndarray]:
    """navigation-rlg at rest, 2 h at 100 Hz (the demo's Allan record): rates (n, 3) of gyro, accel."""
    d = tr.generate(tr.stationary(lat=math.radians(45.0)), rate_hz=RATE_HZ, duration=7200.0)
    out = imu.simulate(d.theta_b, d.dv_b, d.dt, model="navigation-rlg", seed=1)
    return d.dt, out.gyro / d.dt, out.accel / d.dt


def _fit(rate: np.ndarray, dt: float, kind: str, tau_min: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, al.NoiseParameters]:
    taus, dev = al.adev(rate, dt)
    lo, hi, edf = al.confidence_interval(taus, dev, dt=dt, n_phase=rate.size + 1)
    k = taus >= tau_min
    terms = ("quantization", "random_walk") if tau_min > 0 else TERMS
    return taus[k], dev[k], edf[k], al.identify(taus[k], dev[k], kind=kind, edf=edf[k], terms=terms)  # type: ignore[arg-type]


def test_undithered_quantizer_is_reported_and_arw_found_beyond_its_diffusion_time(rlg_2h) -> None:  # noqa: ANN001
    """The bug: on the navigation-rlg y (east) gyro the identified ARW was 0.0076 deg/sqrt(h)
    against the preset's 0.002 and the model sat 3-4x above the data. Cause, in part: its 5 µrad
    accumulating quantizer sees 0.012 LSB of noise per sample and no earth rate, so the rounding
    error wanders slowly instead of being white; its ADEV falls as tau^(-3/4) up to the time
    the angle takes to diffuse over one LSB, (LSB/(N sqrt(dt)))²·dt = 74 s, a slope no IEEE 952
    term has. The fit must (a) not sit above the data, (b) say that the model does not fit,
    and (c) on tau >= 4x that diffusion time, where the quantization error is white, find N
    within the EDF bound."""
    dt, gyro, _ = rlg_2h
    cfg = imu.presets["navigation-rlg"]
    truth, busy = expected_terms(cfg, "gyro", 1, dt)
    assert busy is not None and busy < 0.05
    taus, dev, edf, p = _fit(np.ascontiguousarray(gyro[:, 1]), dt, "gyro")
    ratio = p.asymptotes[:, 5] / dev
    assert np.max(ratio) < 2.0, np.max(ratio)  # was 4.65 at 500 s
    assert np.mean(ratio > 1.0) < 0.75
    assert p.reduced_chi2 > 100.0 and p.model_error > 0.0, (p.reduced_chi2, p.model_error)
    assert "misses the curve" in p.table()
    t_diff = (cfg.gyro.lsb_urad * 1e-6 / (truth[1] * math.sqrt(dt))) ** 2 * dt
    assert 60.0 < t_diff < 90.0
    taus, dev, edf, p = _fit(np.ascontiguousarray(gyro[:, 1]), dt, "gyro", tau_min=4.0 * t_diff)
    c_true = _weights(truth)
    sd = float(np.min(_avar(c_true, taus) * np.sqrt(2.0 / edf) * taus))  # N's weight: tau^-1
    assert abs(_weights(np.array([0.0, p.random_walk, 0, 0, 0]))[1] - c_true[1]) <= Z * sd, (p.random_walk, sd)


def test_demo_accel_fit_does_not_invent_a_rate_random_walk(rlg_2h) -> None:  # noqa: ANN001
    """The bug: the demo's navigation-rlg accelerometer fit reported a 38 ug/sqrt(h) rate random
    walk the preset does not have (its 1/f noise flattens below 1e-3 Hz, so the ADEV falls
    beyond ~300 s). Now no axis claims one: K's interval holds 0, and the preset's VRW and
    bias instability lie in their intervals widened to 3 sigma."""
    dt, _, accel = rlg_2h
    cfg = imu.presets["navigation-rlg"]
    for ax in range(3):
        _, _, _, p = _fit(np.ascontiguousarray(accel[:, ax]), dt, "accel")
        assert p.intervals[3, 0] == 0.0, (ax, p.rate_random_walk, p.intervals[3])
        p3 = _fit_at(accel[:, ax], dt, "accel", confidence=0.9973)
        rows = {name: (lo, hi) for name, _, lo, hi, _ in p3.quoted_intervals()}
        lo, hi = rows["bias instability B"]
        assert lo <= cfg.accel.per_sensor("bias_instability_ug")[ax] <= hi, (ax, lo, hi)
        lo, hi = rows["velocity random walk N"]
        assert lo <= cfg.accel.per_sensor("vrw_m_s_rt_h")[ax] <= hi, (ax, lo, hi)


def _fit_at(rate: np.ndarray, dt: float, kind: str, *, confidence: float) -> al.NoiseParameters:
    taus, dev = al.adev(np.ascontiguousarray(rate), dt)
    lo, hi, edf = al.confidence_interval(taus, dev, dt=dt, n_phase=rate.size + 1)
    return al.identify(taus, dev, kind=kind, edf=edf, confidence=confidence)  # type: ignore[arg-type]


def test_demo_gyro_bias_instability_is_bounded_not_invented(rlg_2h) -> None:  # noqa: ANN001
    """The bug: the demo's navigation-rlg x gyro bias instability came out 3.4x the preset's
    0.0015 deg/h (11.6x in --quick). Its flat 0.664·B = 4.8e-9 rad/s lies below the ARW's
    N/sqrt(tau) at every tau of a 2 h record (they cross at (N/0.664B)² = 4 h, and the 1/f band
    ends at 1e-3 Hz before that), so B cannot be measured from it: the identified value must
    come with an interval that holds the preset value, on every axis whose quantizer sees the
    earth rate (x north, z down)."""
    dt, gyro, _ = rlg_2h
    for ax in (0, 2):
        p = _fit_at(gyro[:, ax], dt, "gyro", confidence=0.9973)
        rows = {name: (v, lo, hi) for name, v, lo, hi, _ in p.quoted_intervals()}
        v, lo, hi = rows["bias instability B"]
        assert lo <= 0.0015 <= hi, (ax, v, lo, hi)
        v, lo, hi = rows["angle random walk N"]
        assert lo <= 0.002 <= hi, (ax, v, lo, hi)
