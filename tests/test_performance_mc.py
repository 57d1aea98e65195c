"""Monte Carlo standards check (seed §3.8, Table 3.2): free-inertial 2 h runs, vertical channel
held by a perfect altimeter, CEP(t) across runs and the CEP rate, per Table 3.2 preset.

Oracles: the Table 3.2 decades; linearity (the three presets differ only by a factor 10**1.5 in
every bias, so the same seeds give errors 10**1.5 x apart); the Schuler-loop closed form of the
stationary error from a horizontal gyro bias with the drawn biases; the algorithm error with
ideal sensors at the chosen sample rates.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from schuler import earth, imu
from schuler import performance as perf

TRAJ = perf.default_trajectories()
T_FULL = 7200.0


@pytest.fixture(scope="module")
def stationary() -> dict[str, perf.MonteCarloResult]:
    # Full form on the stationary trajectory: 20 runs of 2 h at 10 Hz (about 1 s per grade).
    return {g: perf.monte_carlo(TRAJ["stationary"], model=p, runs=20, duration=T_FULL, scheduler="threads") for g, p in perf.TABLE_3_2_PRESETS.items()}


def test_stationary_cep_rates_land_in_their_decades(stationary: dict[str, perf.MonteCarloResult]) -> None:
    rates = {g: r.fit.rate_nmi_h for g, r in stationary.items()}
    assert {g: r.grade for g, r in stationary.items()} == {"high": "high", "medium": "medium", "low": "low"}, rates
    assert rates["high"] <= 0.1  # Table 3.2: <= 1e-1 nmi/h
    assert 10**-0.5 <= rates["medium"] < 10**0.5  # ~1 nmi/h
    assert rates["low"] >= 10.0  # Table 3.2: >= 10 nmi/h


def test_presets_scale_by_their_bias_ratio(stationary: dict[str, perf.MonteCarloResult]) -> None:
    # Biases scale by exactly 10**1.5 per grade with the same draws; the error model is linear to
    # O(error angle) ~ 3e-3 relative at the low grade.
    h, m, lo = (stationary[g].fit.rate_m_s for g in ("high", "medium", "low"))
    assert m / h == pytest.approx(10**1.5, rel=1e-3)
    assert lo / m == pytest.approx(10**1.5, rel=5e-3)


def test_stationary_error_follows_the_schuler_closed_form(stationary: dict[str, perf.MonteCarloResult]) -> None:
    # A constant horizontal gyro bias eps (nav = body axes here: level, heading north) tilts the
    # Schuler loop: position error R |eps_h| (T - sin(w_s T)/w_s). Neglected: earth-rate
    # coupling of the vertical-gyro bias, relative size Omega cos(L) T / 2 = 0.19 at 2 h for
    # equal bias components, so the median ratio over runs lies within 1 +/- 0.2.
    r = stationary["medium"]
    lat = math.radians(45.0)
    r_m, r_t = earth.radii(lat)
    radius = math.sqrt(float(r_m) * float(r_t))
    w_s = math.sqrt(float(earth.gravity_n(lat, 0.0)[2]) / radius)
    T = r.t[-1]
    pred = np.array([
        radius * math.hypot(*imu.ImuSimulator("table3.2-medium", 0.1, seed=s).gyro_bias()[:2]) * (T - math.sin(w_s * T) / w_s)
        for s in r.seeds
    ])  # fmt: skip
    ratio = float(np.median(r.radii[:, -1] / pred))
    assert abs(ratio - 1.0) <= 0.2, ratio
    # and CEP(t) itself is the median of the radii at every time
    np.testing.assert_array_equal(r.cep, np.median(r.radii, axis=0))


def test_chosen_sample_rates_make_the_algorithm_error_negligible(stationary: dict[str, perf.MonteCarloResult]) -> None:
    # Ideal sensors at the Monte Carlo rates: the 2 h error is < 1 % of the best grade's CEP.
    for name in ("stationary", "figure-8"):
        ideal = perf.monte_carlo(TRAJ[name], model="ideal", runs=1, duration=T_FULL, scheduler="serial")
        if name == "stationary":
            high = stationary["high"].cep[-1]
        else:
            high = perf.monte_carlo(TRAJ[name], model="table3.2-high", runs=6, duration=T_FULL, scheduler="threads").cep[-1]
        assert ideal.radii.max() < 0.01 * high, (name, ideal.radii.max(), high)


def test_figure8_heading_changes_average_the_body_fixed_biases(stationary: dict[str, perf.MonteCarloResult]) -> None:
    # Reduced form: 6 runs of 30 min. Turn-on biases are fixed in body axes; turning through
    # 270 deg each way resolves the horizontal ones into rotating nav-frame drifts that largely
    # cancel (the carouseling effect), so the figure-8 CEP rate is well below the stationary one.
    res = {g: perf.monte_carlo(TRAJ["figure-8"], model=p, runs=6, duration=1800.0, scheduler="threads") for g, p in perf.TABLE_3_2_PRESETS.items()}
    for g, r in res.items():
        assert r.fit.rate_m_s < 0.5 * stationary[g].fit.rate_m_s, (g, r.fit.rate_nmi_h, stationary[g].fit.rate_nmi_h)
    # medium vs low: both far above the algorithm error (~0.1 m at 20 Hz, which does not scale
    # with the biases and shifts the high/medium ratio by ~0.3 %)
    assert res["low"].fit.rate_m_s / res["medium"].fit.rate_m_s == pytest.approx(10**1.5, rel=5e-3)


def test_process_pool_gives_the_same_runs_as_serial() -> None:
    kw = dict(model="table3.2-medium", seeds=[3, 4], duration=600.0)
    a = perf.monte_carlo(TRAJ["stationary"], scheduler="processes", workers=2, **kw)  # type: ignore[arg-type]
    b = perf.monte_carlo(TRAJ["stationary"], scheduler="serial", **kw)  # type: ignore[arg-type]
    np.testing.assert_array_equal(a.radii, b.radii)
    assert a.t[-1] == 600.0 and a.radii.shape == (2, 61)


def test_dask_client_gives_the_same_runs_as_serial() -> None:
    # the scale-out path: a dask.distributed Client (here one in-process worker; a cluster's
    # Client is the same object to monte_carlo) must reproduce the serial runs bit for bit
    import distributed  # in the test extra: a missing install fails here, not skips
    kw = dict(model="table3.2-medium", seeds=[5, 6], duration=300.0)
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        a = perf.monte_carlo(TRAJ["stationary"], scheduler=client, **kw)  # type: ignore[arg-type]
    b = perf.monte_carlo(TRAJ["stationary"], scheduler="serial", **kw)  # type: ignore[arg-type]
    np.testing.assert_array_equal(a.radii, b.radii)
    assert a.seeds == [5, 6] and a.radii.shape == (2, 31)


def test_monte_carlo_refuses_bad_arguments() -> None:
    with pytest.raises(ValueError, match="output_interval"):
        perf.monte_carlo(TRAJ["stationary"], model="ideal", runs=1, duration=60.0, output_interval=0.05, scheduler="serial")
    with pytest.raises(ValueError, match="duration"):
        perf.monte_carlo(TRAJ["stationary"], model="ideal", runs=1, duration=65.0, scheduler="serial")
    with pytest.raises(ValueError, match="scheduler"):
        perf.monte_carlo(TRAJ["stationary"], model="ideal", runs=1, duration=60.0, scheduler="gpu")
