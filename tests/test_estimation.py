"""Tests of schuler.estimation (filter, batch run, smoother, UD, measurement models) through the
Python API, against closed forms and independent NumPy/SciPy computations."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.stats import chi2

from schuler import estimation as est
from schuler.strapdown import Navigator


def cv(n_axes: int, dt: float, qa: float) -> tuple[np.ndarray, np.ndarray]:
    n = 2 * n_axes
    phi = np.eye(n)
    q = np.zeros((n, n))
    for a in range(n_axes):
        phi[a, n_axes + a] = dt
        q[a, a] = qa * dt**3 / 3
        q[a, n_axes + a] = q[n_axes + a, a] = qa * dt**2 / 2
        q[n_axes + a, n_axes + a] = qa * dt
    return phi, q


def test_constant_closed_form() -> None:
    s0, r, x0 = 3.0, 0.5, -1.0
    rng = np.random.default_rng(1)
    zs = 2.0 + np.sqrt(r) * rng.standard_normal(50)
    kf = est.KalmanFilter([x0], [[s0**2]])
    for k, z in enumerate(zs, 1):
        kf.predict([[1.0]], [[0.0]], t=float(k))
        res = kf.update([z], [[1.0]], [[r]])
        assert res.accepted and res.correction is None
        assert kf.P[0, 0] == pytest.approx(s0**2 * r / (r + k * s0**2), rel=1e-13)
        want = (x0 / s0**2 + zs[:k].sum() / r) / (1 / s0**2 + k / r)
        assert kf.x[0] == pytest.approx(want, rel=1e-12)
    assert kf.t == 50.0
    assert kf.nis.nis.shape == (50,)


def test_sequential_equals_batch_and_numpy_joseph() -> None:
    rng = np.random.default_rng(2)
    n, m = 8, 5
    a = rng.standard_normal((n, n))
    p0 = a @ a.T / n + np.eye(n)
    h = rng.standard_normal((m, n))
    rd = 0.2 + rng.random(m)
    z = rng.standard_normal(m)
    one = est.KalmanFilter(np.zeros(n), p0)
    two = est.KalmanFilter(np.zeros(n), p0)
    r1 = one.update(z, h, np.diag(rd))
    r2 = two.update_sequential(z, h, rd)
    # independent NumPy Joseph update
    s = h @ p0 @ h.T + np.diag(rd)
    k = p0 @ h.T @ np.linalg.inv(s)
    i_kh = np.eye(n) - k @ h
    p_want = i_kh @ p0 @ i_kh.T + k @ np.diag(rd) @ k.T
    np.testing.assert_allclose(one.P, p_want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(one.x, k @ z, rtol=0, atol=1e-12)
    np.testing.assert_allclose(two.P, one.P, rtol=0, atol=1e-11)
    np.testing.assert_allclose(two.x, one.x, rtol=0, atol=1e-11)
    assert r1.nis == pytest.approx(z @ np.linalg.solve(s, z), rel=1e-12)
    assert r2.nis == pytest.approx(r1.nis, rel=1e-12)


def test_chi2_quantile_matches_scipy() -> None:
    for p in (0.001, 0.025, 0.5, 0.95, 0.975, 0.999, 0.999999):
        for k in (1, 2, 3, 6, 10, 21, 100, 1000):
            assert est.chi2_quantile(p, k) == pytest.approx(chi2.ppf(p, k), rel=1e-11), (p, k)
    with pytest.raises(ValueError, match="probability"):
        est.chi2_quantile(0.0, 3)


def test_gate_records_rejections() -> None:
    kf = est.KalmanFilter(np.zeros(2), np.eye(2), gate_probability=0.99)
    h, r = np.eye(2), np.eye(2)
    kf.update([0.5, 0.5], h, r, t=1.0, label="gnss")
    x, p = kf.x.copy(), kf.P.copy()
    res = kf.update([20.0, 0.0], h, r, t=2.0, label="gnss")
    assert not res.accepted
    np.testing.assert_array_equal(kf.x, x)
    np.testing.assert_array_equal(kf.P, p)
    (rej,) = kf.rejected
    s = p + r
    nu = np.array([20.0, 0.0]) - x
    assert rej.nis == pytest.approx(nu @ np.linalg.solve(s, nu), rel=1e-12)
    assert rej.threshold == pytest.approx(chi2.ppf(0.99, 2), rel=1e-11)
    assert (rej.t, rej.label, rej.index) == (2.0, "gnss", 1)
    assert list(kf.nis.accepted) == [True, False]


def test_closed_loop_returns_corrections() -> None:
    phi, q = cv(1, 0.5, 0.1)
    kf = est.KalmanFilter(np.zeros(2), np.eye(2), feedback="closed")
    ol = est.KalmanFilter(np.zeros(2), np.eye(2))
    applied = np.zeros(2)
    rng = np.random.default_rng(3)
    for k in range(1, 20):
        for f in (kf, ol):
            f.predict(phi, q, t=0.5 * k)
        applied = phi @ applied
        z = rng.standard_normal(1) + 1.0
        ol.update(z, [[1.0, 0.0]], [[0.3]])
        res = kf.update(z - applied[:1], [[1.0, 0.0]], [[0.3]])
        assert res.correction is not None
        applied = applied + res.correction
        np.testing.assert_allclose(applied, ol.x, rtol=0, atol=1e-12)
        assert np.all(kf.x == 0)


def _record(rng: np.random.Generator, big_n: int = 300, every: int = 50):
    phi, q = cv(3, 0.02, 0.2)
    n = 6
    phi_seq = np.repeat(phi[None], big_n, axis=0)
    epochs = np.arange(every, big_n + 1, every)
    k = len(epochs)
    z = rng.standard_normal((k, n))
    h = np.repeat(np.eye(n)[None], k, axis=0)
    r = np.repeat(np.diag([1.0, 1.0, 2.0, 0.01, 0.01, 0.02])[None], k, axis=0)
    return phi, q, phi_seq, epochs, z, h, r


def test_run_filter_equals_streaming_and_smoother_equals_numpy_rts() -> None:
    rng = np.random.default_rng(4)
    phi, q, phi_seq, epochs, z, h, r = _record(rng)
    n = 6
    x0, p0 = np.full(n, 0.1), 10 * np.eye(n)
    run = est.run_filter(phi_seq, q, x0=x0, P0=p0, dt=0.02, meas_epoch=epochs, z=z, H=h, R=r, history=True, labels=["pv"] * len(epochs))
    kf = est.KalmanFilter(x0, p0, history=True)
    j = 0
    for k in range(1, len(phi_seq) + 1):
        kf.predict(phi, q, t=0.02 * k)
        if j < len(epochs) and epochs[j] == k:
            kf.update(z[j], h[j], r[j])
            np.testing.assert_allclose(run.x_post[j], kf.x, rtol=0, atol=1e-12)
            np.testing.assert_allclose(run.p_post[j], kf.P, rtol=0, atol=1e-12)
            j += 1
    np.testing.assert_allclose(run.x, kf.x, rtol=0, atol=1e-12)
    seq = est.run_filter(phi_seq, q, x0=x0, P0=p0, dt=0.02, meas_epoch=epochs, z=z, H=h, R=r, sequential=True)
    np.testing.assert_allclose(seq.P, run.P, rtol=0, atol=1e-12)
    # the smoother against an independent NumPy RTS over the same history
    hist = run.history
    assert hist is not None
    sm = est.rts_smooth(hist)
    xs, ps = hist.x_post[-1].copy(), hist.p_post[-1].copy()
    for k in range(len(hist.t) - 2, -1, -1):
        c = hist.p_post[k] @ hist.phi[k + 1].T @ np.linalg.inv(hist.p_prior[k + 1])
        xs = hist.x_post[k] + c @ (xs - hist.x_prior[k + 1])
        ps = hist.p_post[k] + c @ (ps - hist.p_prior[k + 1]) @ c.T
        if k % 37 == 0:
            np.testing.assert_allclose(sm.x[k], xs, rtol=0, atol=1e-8 * max(1, np.abs(xs).max()))
            np.testing.assert_allclose(sm.p[k], ps, rtol=0, atol=1e-8 * np.abs(ps).max())
    np.testing.assert_array_equal(run.filter.smooth().x, sm.x)


def test_run_filter_simpson_accumulation_is_close() -> None:
    rng = np.random.default_rng(5)
    _, q, phi_seq, epochs, z, h, r = _record(rng)
    kw = dict(x0=np.zeros(6), P0=10 * np.eye(6), dt=0.02, meas_epoch=epochs, z=z, H=h, R=r)
    exact = est.run_filter(phi_seq, q, **kw)  # type: ignore[arg-type]
    acc = est.run_filter(phi_seq, q, accumulate="simpson", **kw)  # type: ignore[arg-type]
    assert np.abs(acc.P - exact.P).max() < 2e-3 * np.abs(exact.P).max()


def test_ud_filter_equals_kalman() -> None:
    rng = np.random.default_rng(6)
    n = 7
    a = rng.standard_normal((n, n))
    p0 = a @ a.T / n + np.eye(n)
    kf, ud = est.KalmanFilter(np.zeros(n), p0), est.UdFilter(np.zeros(n), p0)
    for k in range(1, 30):
        phi = np.eye(n) + 0.05 * rng.standard_normal((n, n))
        b = rng.standard_normal((n, n))
        q = 1e-3 * (b @ b.T + np.eye(n))
        kf.predict(phi, q, t=k)
        ud.predict(phi, q, t=k)
        h = rng.standard_normal((2, n))
        rr = np.array([[0.5, 0.1], [0.1, 0.3]])
        zz = rng.standard_normal(2)
        kf.update(zz, h, rr)
        ud.update(zz, h, rr)
        np.testing.assert_allclose(ud.P, kf.P, rtol=0, atol=1e-10 * np.abs(kf.P).max())
        np.testing.assert_allclose(ud.x, kf.x, rtol=0, atol=1e-10 * max(1, np.abs(kf.x).max()))
    assert np.all(ud.D > 0)
    np.testing.assert_allclose(np.tril(ud.U, -1), 0)


def test_monte_carlo_nees_in_band() -> None:
    """100 runs of a 1-D constant-velocity model with known truth through run_filter: the
    run-averaged NEES stays inside its 95 % chi-square band at >= 90 % of the update epochs."""
    rng = np.random.default_rng(7)
    runs, big_n, dt = 100, 60, 1.0
    phi, q = cv(1, dt, 0.05)
    lq = np.linalg.cholesky(q)
    p0 = np.diag([4.0, 1.0])
    nees = np.zeros(big_n)
    phi_seq = np.repeat(phi[None], big_n, axis=0)
    for _ in range(runs):
        x = np.linalg.cholesky(p0) @ rng.standard_normal(2)
        truth, zs = [], []
        for _k in range(big_n):
            x = phi @ x + lq @ rng.standard_normal(2)
            truth.append(x)
            zs.append([x[0] + rng.standard_normal()])
        res = est.run_filter(phi_seq, q, x0=np.zeros(2), P0=p0, dt=dt, meas_epoch=np.arange(1, big_n + 1), z=np.array(zs), H=np.tile([[[1.0, 0.0]]], (big_n, 1, 1)), R=np.ones((big_n, 1, 1)))
        e = res.x_post - np.array(truth)
        nees += np.einsum("ki,kij,kj->k", e, np.linalg.inv(res.p_post), e) / runs
    lo, hi = chi2.ppf(0.025, 2 * runs) / runs, chi2.ppf(0.975, 2 * runs) / runs
    assert np.mean((nees >= lo) & (nees <= hi)) >= 0.9


# ------------------------------------------------------------------ measurement models


def _nav():
    c = Rotation.from_euler("ZYX", [2.0, -0.2, 0.1]).as_matrix()
    q = Rotation.from_matrix(c).as_quat()[[3, 0, 1, 2]]  # SciPy is scalar last
    return {"lat": 0.7, "lon": 0.2, "alt": 120.0, "v_n": np.array([10.0, -3.0, 0.5]), "q_nb": q}, c


def test_measurement_models_signs() -> None:
    nav, c = _nav()
    n = 15
    # position: a fix 1 m north of and 2 m below the estimate: est - meas in NED = (-1, 0, -2)
    # (the estimate is 2 m higher, i.e. -2 m in the down axis)
    from schuler.earth import radii

    rm, _ = radii(nav["lat"])
    fix = (nav["lat"] + 1.0 / (rm + nav["alt"]), nav["lon"], nav["alt"] - 2.0)
    m = est.position_measurement(nav, fix, [1.0, 1.0, 2.0], n_states=n)
    np.testing.assert_allclose(m.z, [-1.0, 0.0, -2.0], atol=1e-6)
    np.testing.assert_array_equal(m.H[:, :3], np.eye(3))
    np.testing.assert_allclose(m.R, np.diag([1.0, 1.0, 4.0]))
    l_b = np.array([1.0, 0.5, -0.3])
    ml = est.position_measurement(nav, fix, [1.0, 1.0, 2.0], n_states=n, lever_arm_b=l_b)
    np.testing.assert_allclose(ml.z - m.z, c @ l_b, atol=1e-9)
    u = c @ l_b
    np.testing.assert_allclose(ml.H[:, 6:9], [[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]], atol=1e-15)
    v = est.velocity_measurement(nav, [9.0, -3.0, 0.0], [0.1] * 3, n_states=n)
    np.testing.assert_allclose(v.z, [1.0, 0.0, 0.5], atol=1e-12)
    zu = est.zupt_measurement(nav, [0.01] * 3, n_states=9)
    np.testing.assert_allclose(zu.z, nav["v_n"])
    hgt = est.height_measurement(nav, 100.0, 0.5, n_states=n)
    assert hgt.z[0] == pytest.approx(20.0) and hgt.H[0, 2] == -1.0
    # attitude: the reference is the estimate rotated by +phi -> z = phi
    phi = np.array([1e-3, -2e-3, 3e-3])
    c_ref = Rotation.from_rotvec(phi).as_matrix() @ c
    a = est.attitude_measurement(nav, c_ref, [1e-3] * 3, n_states=n)
    np.testing.assert_allclose(a.z, phi, atol=1e-12)
    small = 1e-2 * phi  # heading is first order in phi: second-order terms ~|phi|^2
    yaw_ref = Rotation.from_matrix(Rotation.from_rotvec(small).as_matrix() @ c).as_euler("ZYX")[0]
    hd = est.heading_measurement(nav, yaw_ref, 1e-2, n_states=n)
    assert hd.z[0] == pytest.approx(hd.H[0, 6:9] @ small, abs=1e-9)


def test_measurement_from_navigator_state() -> None:
    nav = Navigator(lat=0.5, lon=0.1, alt=10.0, v_n=np.zeros(3), q_nb=np.array([1.0, 0, 0, 0]), frame="ned", coning="two_sample", subsamples=1)
    m = est.zupt_measurement(nav.state(), [0.02] * 3, n_states=21)
    assert m.H.shape == (3, 21) and np.all(m.z == 0)


# ------------------------------------------------------------------ refusals


def test_bad_input_refused_with_messages() -> None:
    with pytest.raises(ValueError, match="`p0`.*must be symmetric"):
        est.KalmanFilter(np.zeros(2), [[1.0, 0.5], [0.0, 1.0]])
    with pytest.raises(ValueError, match="`p0`.*positive definite"):
        est.KalmanFilter(np.zeros(2), [[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(ValueError, match=r"`P0` must have shape \(2, 2\)"):
        est.KalmanFilter(np.zeros(2), np.eye(3))
    with pytest.raises(ValueError, match="`feedback`"):
        est.KalmanFilter(np.zeros(2), np.eye(2), feedback="sideways")
    kf = est.KalmanFilter(np.zeros(2), np.eye(2), t0=5.0)
    with pytest.raises(ValueError, match="`z` must be finite"):
        kf.update([np.nan, 0.0], np.eye(2), np.eye(2))
    with pytest.raises(ValueError, match="`h` must have shape"):
        kf.update([0.0, 0.0], np.eye(3), np.eye(2))
    with pytest.raises(ValueError, match="`r` must be finite"):
        kf.update([0.0, 0.0], np.eye(2), [[np.inf, 0], [0, 1]])
    with pytest.raises(ValueError, match="earlier than the filter time"):
        kf.update([0.0, 0.0], np.eye(2), np.eye(2), t=4.0)
    with pytest.raises(ValueError, match=r"`phi` must have shape \(2, 2\)"):
        kf.predict(np.eye(3), np.eye(2))
    with pytest.raises(ValueError, match="`q_d` must be finite"):
        kf.predict(np.eye(2), [[np.nan, 0], [0, 0]])
    assert kf.t == 5.0 and np.all(kf.x == 0) and np.array_equal(kf.P, np.eye(2))
    with pytest.raises(ValueError, match="`meas_epoch`"):
        est.run_filter(np.repeat(np.eye(2)[None], 3, 0), np.eye(2), x0=np.zeros(2), P0=np.eye(2), dt=1.0, meas_epoch=[2, 1], z=np.zeros((2, 1)), H=np.zeros((2, 1, 2)), R=np.ones((2, 1, 1)))
    nav, _ = _nav()
    with pytest.raises(ValueError, match="`sigma`"):
        est.position_measurement(nav, (0.7, 0.2, 0.0), [1.0, -1.0, 1.0], n_states=9)
    with pytest.raises(ValueError, match="`n_states`"):
        est.zupt_measurement(nav, [1.0] * 3, n_states=6)


def test_smoother_beats_filter_and_is_consistent_monte_carlo() -> None:
    """100 runs of a 1-D constant-velocity model through the streaming filter with history: the
    smoother's RMS error is below the filter's, and both normalized errors average ~ the state
    dimension (NEES grand means inside the 99.9 % chi-square band of the filter's total)."""
    rng = np.random.default_rng(8)
    runs, big_n = 100, 40
    phi, q = cv(1, 1.0, 0.05)
    lq = np.linalg.cholesky(q)
    p0 = np.diag([4.0, 1.0])
    se_f = se_s = nees_f = nees_s = 0.0
    for _ in range(runs):
        x = np.linalg.cholesky(p0) @ rng.standard_normal(2)
        kf = est.KalmanFilter(np.zeros(2), p0, history=True)
        truth, filt = [x], []
        kf.update([x[0] + rng.standard_normal()], [[1.0, 0.0]], [[1.0]])
        filt.append((kf.x, kf.P))
        for k in range(1, big_n + 1):
            x = phi @ x + lq @ rng.standard_normal(2)
            truth.append(x)
            kf.predict(phi, q, t=float(k))
            kf.update([x[0] + rng.standard_normal()], [[1.0, 0.0]], [[1.0]])
            filt.append((kf.x, kf.P))
        sm = kf.smooth()
        for k, xt in enumerate(truth):
            ef, es = filt[k][0] - xt, sm.x[k] - xt
            se_f += ef @ ef
            se_s += es @ es
            nees_f += ef @ np.linalg.solve(filt[k][1], ef)
            nees_s += es @ np.linalg.solve(sm.p[k], es)
    total = runs * (big_n + 1)
    assert np.sqrt(se_s / total) < 0.9 * np.sqrt(se_f / total)
    lo, hi = chi2.ppf(0.0005, 2 * total) / total, chi2.ppf(0.9995, 2 * total) / total
    assert lo <= nees_f / total <= hi
    assert abs(nees_s / total - 2.0) < 0.2


def test_measurement_model_feeds_update_unchanged() -> None:
    """A position fix of the truth, evaluated at an estimate 3 m north, 2 m west and 1 m high,
    is estimated as that error: the residual's sign is the error state's."""
    nav, _ = _nav()
    from schuler.earth import radii

    rm, rt = radii(nav["lat"])
    est_nav = dict(nav, lat=nav["lat"] + 3.0 / (rm + nav["alt"]), lon=nav["lon"] - 2.0 / ((rt + nav["alt"]) * np.cos(nav["lat"])), alt=nav["alt"] + 1.0)
    kf = est.KalmanFilter(np.zeros(9), 100 * np.eye(9))
    kf.update(*est.position_measurement(est_nav, (nav["lat"], nav["lon"], nav["alt"]), [0.01] * 3, n_states=9))
    np.testing.assert_allclose(kf.x[:3], [3.0, -2.0, -1.0], atol=1e-3)


def test_run_filter_refuses_nan_measurement_before_running() -> None:
    z = np.zeros((2, 1))
    z[1, 0] = np.nan
    with pytest.raises(ValueError, match="`z` must be finite"):
        est.run_filter(np.repeat(np.eye(2)[None], 3, 0), np.eye(2), x0=np.zeros(2), P0=np.eye(2), dt=1.0, meas_epoch=[1, 2], z=z, H=np.zeros((2, 1, 2)), R=np.ones((2, 1, 1)))


def test_run_filter_closed_loop_corrections_sum_to_open_loop() -> None:
    rng = np.random.default_rng(9)
    _, q, phi_seq, epochs, z, h, r = _record(rng)
    kw = dict(x0=np.zeros(6), P0=10 * np.eye(6), dt=0.02, meas_epoch=epochs, z=z, H=h, R=r)
    op = est.run_filter(phi_seq, q, **kw)  # type: ignore[arg-type]
    cl = est.run_filter(phi_seq, q, feedback="closed", **kw)  # type: ignore[arg-type]
    s = np.zeros(6)
    last = 0
    for j, ep in enumerate(cl.epoch):
        for k in range(last, ep):
            s = phi_seq[k] @ s
        last = ep
        s = s + cl.corrections[j]
        np.testing.assert_allclose(s, op.x_post[j], rtol=0, atol=1e-12)
    assert np.all(cl.x == 0)
    np.testing.assert_allclose(cl.P, op.P, rtol=0, atol=1e-14)
