"""schuler.strapdown: the stable Python API (shapes, errors), batch == streaming bit for bit,
chunked == one call, stationary accuracy against the closed-form ideal increments, rates ->
increments.

Oracle of the stationary case: at rest the exact increments are theta_b = c_bn w_ie_n dt and
dv_b = -c_bn g_n dt with the library's normal gravity, so the true state stays constant.
"""

from __future__ import annotations

import numpy as np
import pytest

import schuler.strapdown as sd
from schuler import attitude as att
from schuler.earth import gravity

LAT, LON, ALT = np.radians(45.0), np.radians(7.0), 120.0
OMEGA = 7.292115e-5


Q0 = att.quat_from_euler(roll=0.1, pitch=-0.2, yaw=2.0)


def _stationary(dt: float, n: int, lat: float = LAT, alt: float = ALT, q: np.ndarray = Q0) -> tuple[np.ndarray, np.ndarray]:
    c_nb = att.dcm_from_quat(q)
    w_n = np.array([OMEGA * np.cos(lat), 0.0, -OMEGA * np.sin(lat)])
    g_n = gravity.gravity_n(lat, alt)
    th = np.tile(c_nb.T @ w_n * dt, (n, 1))
    dv = np.tile(-(c_nb.T @ g_n) * dt, (n, 1))
    return th, dv


def _wobble(dt: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    th, dv = _stationary(dt, n)
    t = np.arange(n) * dt
    th = th + dt * np.stack([1e-3 * np.sin(0.3 * t), 2e-3 * np.cos(0.7 * t), 1e-3 * np.cos(0.2 * t)], axis=1)
    dv = dv + dt * np.stack([0.3 * np.sin(0.1 * t), 0.2 * np.cos(0.05 * t), 0.01 * np.sin(0.4 * t)], axis=1)
    return th, dv


INIT = dict(lat=LAT, lon=LON, alt=ALT, v_n=[30.0, -10.0, 0.1], q_nb=Q0)


@pytest.mark.parametrize("frame", sd.FRAMES)
def test_stationary_ten_minutes_100hz(frame: str) -> None:
    dt, n = 0.01, 60_000
    th, dv = _stationary(dt, n)
    r = sd.integrate(dt, th, dv, lat=LAT, lon=LON, alt=ALT, v_n=np.zeros(3), q_nb=Q0, frame=frame, output_every=1000)
    assert r.lat.shape == (61,) and r.v_n.shape == (61, 3) and r.q_nb.shape == (61, 4)
    rm = 6.4e6
    horiz = np.hypot((r.lat - LAT) * rm, (r.lon - LON) * rm * np.cos(LAT))
    assert horiz.max() < 1e-4
    # attitude error angle from q0* q
    dq = att.quat_multiply(att.quat_conjugate(Q0), r.q_nb)
    ang = np.linalg.norm(att.rotvec_from_quat(dq), axis=1)
    assert ang.max() < 1e-10
    assert r.t[-1] == pytest.approx(600.0, abs=1e-9)
    roll, _, yaw = att.euler_from_quat(Q0)
    assert r.roll[-1] == pytest.approx(float(roll), abs=1e-10) and r.yaw[-1] == pytest.approx(float(yaw), abs=1e-10)


@pytest.mark.parametrize("frame", sd.FRAMES)
def test_batch_equals_streaming_bit_for_bit(frame: str) -> None:
    dt, n = 0.01, 500
    th, dv = _wobble(dt, n)
    r = sd.integrate(dt, th, dv, **INIT, frame=frame, outputs="all")
    nav = sd.Navigator(**INIT, frame=frame)
    for k in range(n):
        nav.step(dt, th[k], dv[k])
    s = nav.state(outputs="all")
    assert s.lat[0] == r.lat[-1] and s.lon[0] == r.lon[-1] and s.alt[0] == r.alt[-1]
    assert np.array_equal(s.v_n[0], r.v_n[-1]) and np.array_equal(s.q_nb[0], r.q_nb[-1])
    assert r.c_nb is not None and s.c_nb is not None and np.array_equal(s.c_nb[0], r.c_nb[-1])
    assert nav.steps == n and nav.t == pytest.approx(n * dt)


def test_chunks_with_decimation_equal_one_call() -> None:
    dt, n, every = 0.01, 1000, 7
    th, dv = _wobble(dt, n)
    one = sd.integrate(dt, th, dv, **INIT, output_every=every)
    nav = sd.Navigator(**INIT)
    parts = [nav.run(dt, th[a:b], dv[a:b], output_every=every) for a, b in [(0, 3), (3, 400), (400, 1000)]]
    lat = np.concatenate([one.lat[:1]] + [p.lat for p in parts])
    q = np.concatenate([one.q_nb[:1]] + [p.q_nb for p in parts])
    assert np.array_equal(lat, one.lat) and np.array_equal(q, one.q_nb)
    assert len(one) == 1 + n // every


def test_extra_outputs_of_figs_3_21_3_22() -> None:
    dt, n = 0.01, 10
    th, dv = _stationary(dt, n)
    r = sd.integrate(dt, th, dv, lat=LAT, lon=LON, alt=ALT, v_n=np.zeros(3), q_nb=Q0, outputs=("f_b", "w_ib_n", "c_nb", "a_n", "w_ib_b"))
    assert r.f_b is not None and r.w_ib_n is not None and r.c_nb is not None and r.a_n is not None and r.w_ib_b is not None
    assert np.all(np.isnan(r.f_b[0]))
    np.testing.assert_allclose(r.f_b[1:], np.tile(dv[:1] / dt, (n, 1)), rtol=1e-13)
    # at rest: w_ib_n = earth rate in NED, acceleration 0, c_nb the initial DCM
    np.testing.assert_allclose(r.w_ib_n[1:], np.tile([OMEGA * np.cos(LAT), 0.0, -OMEGA * np.sin(LAT)], (n, 1)), atol=1e-18)
    np.testing.assert_allclose(r.a_n[1:], 0.0, atol=1e-11)
    np.testing.assert_allclose(r.c_nb[-1], att.dcm_from_quat(Q0), atol=1e-13)
    assert sd.integrate(dt, th, dv, **INIT).f_b is None


def test_subsamples_and_dt_array() -> None:
    dt, n = 0.02, 100
    th, dv = _stationary(dt / 2, 2 * n)
    r2 = sd.integrate(np.full(n, dt), th, dv, lat=LAT, lon=LON, alt=ALT, v_n=np.zeros(3), q_nb=Q0, subsamples=2)
    assert r2.lat.shape == (n + 1,)
    assert abs(r2.lat[-1] - LAT) < 1e-14
    r4 = sd.integrate(dt, np.tile(th[:1] / 2, (4 * n, 1)), np.tile(dv[:1] / 2, (4 * n, 1)), lat=LAT, lon=LON, alt=ALT, v_n=np.zeros(3), q_nb=Q0, subsamples=4, coning="four_sample")
    assert abs(r4.lat[-1] - LAT) < 1e-14


def test_increments_from_rates() -> None:
    w = np.array([[0.0, 0.0, 0.0], [0.2, 0.4, -0.2], [0.4, 0.8, -0.4]])
    f = 10.0 * w
    th, dv = sd.increments_from_rates(0.5, w, f)
    np.testing.assert_allclose(th, [[0.05, 0.1, -0.05], [0.15, 0.3, -0.15]], rtol=1e-15)
    np.testing.assert_allclose(dv, 10 * th, rtol=1e-15)
    th, _ = sd.increments_from_rates([0.5, 0.5, 1.0], w, f, method="rectangle")
    np.testing.assert_allclose(th, [[0.0, 0.0, 0.0], [0.1, 0.2, -0.1], [0.4, 0.8, -0.4]], rtol=1e-15)


def test_errors_name_argument_shape_and_index() -> None:
    th, dv = _stationary(0.01, 5)
    with pytest.raises(ValueError, match=r"`theta_b` must have shape"):
        sd.integrate(0.01, th[:, :2], dv, **INIT)
    with pytest.raises(ValueError, match=r"`dv_b`"):
        sd.integrate(0.01, th, dv[:4], **INIT)
    bad = th.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"`theta_b` must be finite.*\(3, 1\)"):
        sd.integrate(0.01, bad, dv, **INIT)
    with pytest.raises(ValueError, match=r"`dt` must be positive.*index 2"):
        sd.integrate([0.01, 0.01, 0.0, 0.01, 0.01], th, dv, **INIT)
    with pytest.raises(ValueError, match=r"`dt`"):
        sd.integrate(np.inf, th, dv, **INIT)
    with pytest.raises(ValueError, match=r"`dt` must be a scalar or have shape \(5,\)"):
        sd.integrate([0.01, 0.01], th, dv, **INIT)
    with pytest.raises(ValueError, match=r"`lat`"):
        sd.integrate(0.01, th, dv, **{**INIT, "lat": 2.0})
    with pytest.raises(ValueError, match=r"`q_nb`"):
        sd.integrate(0.01, th, dv, **{**INIT, "q_nb": [2.0, 0, 0, 0]})
    with pytest.raises(ValueError, match=r"`v_n`"):
        sd.integrate(0.01, th, dv, **{**INIT, "v_n": [0.0, 0.0]})
    with pytest.raises(ValueError, match=r"`frame`"):
        sd.integrate(0.01, th, dv, **INIT, frame="enu")
    with pytest.raises(ValueError, match=r"`subsamples`"):
        sd.integrate(0.01, th, dv, **INIT, coning="three_sample")
    with pytest.raises(ValueError, match=r"`outputs`"):
        sd.integrate(0.01, th, dv, **INIT, outputs=("speed",))
    with pytest.raises(ValueError, match=r"`altimeter` must have shape \(5,\)"):
        sd.integrate(0.01, th, dv, **INIT, altimeter=np.zeros(4))
    with pytest.raises(TypeError):
        sd.integrate(0.01, np.array([["a", "b", "c"]]), dv, **INIT)
    # NED cannot cross the pole; the error names the step
    with pytest.raises(ValueError, match=r"(?s)step .*wander|wander.*step"):
        sd.integrate(1.0, np.zeros((5, 3)), np.zeros((5, 3)), lat=np.radians(89.99999), lon=0.0, alt=0.0, v_n=[500.0, 0.0, 0.0], q_nb=[1.0, 0, 0, 0])


def test_navigator_run_altimeter_silently_ignored_without_altimeter_tau() -> None:
    nav = sd.Navigator(lat=0.7, lon=0.1, alt=0.0, v_n=[0.0, 0.0, 0.0], q_nb=[1.0, 0.0, 0.0, 0.0])
    z = np.zeros((4, 3))
    with pytest.raises(ValueError, match="altimeter_tau"):
        nav.run(0.01, z, z, altimeter=np.zeros(4))
    with pytest.raises(ValueError, match="altimeter_tau"):
        nav.step(0.01, z[0], z[0], alt_ref=0.0)
    assert nav.steps == 0  # refused before any step
    damped = sd.Navigator(lat=0.7, lon=0.1, alt=0.0, v_n=[0.0, 0.0, 0.0], q_nb=[1.0, 0.0, 0.0, 0.0], altimeter_tau=100.0)
    damped.run(0.01, z, z, altimeter=np.zeros(4))
    assert damped.steps == 4
