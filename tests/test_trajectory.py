"""schuler.trajectory: independent checks of the generated truth and ideal IMU output.

Oracles: SciPy (solve_ivp DOP853 of the strapdown kinematics, quad of the rates), closed forms
(stationary), central differences, and the TOML validation contract.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from schuler import trajectory as tj
from schuler.attitude import dcm_from_euler, dcm_from_quat
from schuler.earth.gravity import gravity_n

OMEGA = 7.292115e-5  # rad/s, WGS84
A, F = 6378137.0, 1 / 298.257223563
E2 = F * (2 - F)


def radii(lat: float) -> tuple[float, float]:
    w2 = 1 - E2 * math.sin(lat) ** 2
    rt = A / math.sqrt(w2)
    return rt * (1 - E2) / w2, rt


def w_in_n(lat: float, alt: float, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rm, rt = radii(lat)
    w_ie = OMEGA * np.array([math.cos(lat), 0.0, -math.sin(lat)])
    w_en = np.array([v[1] / (rt + alt), -v[0] / (rm + alt), -v[1] * math.tan(lat) / (rt + alt)])
    return w_ie, w_en


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def manoeuvre(scale: float = 1.0) -> tj.Trajectory:
    """Accelerating climb, turn, decelerating descent (10 s · scale) with roll and vertical
    oscillations superposed: every term of the generator is exercised."""
    start = tj.Start(lat=0.7, lon=0.2, alt=300.0, speed=80.0, heading=0.4)
    s = scale
    segs = [tj.Segment(3.0 * s, 2.0 * s, 1.5, 0.0, 0.05), tj.Segment(4.0 * s, 2.0 * s, 0.0, 0.12, 0.0), tj.Segment(3.0 * s, 1.5 * s, -1.0, -0.05, -0.03)]
    osc = [tj.Oscillation("roll", 0.05, 2.0), tj.Oscillation("down", 0.01, 3.0, 0.3)]
    return tj.from_segments(start, segs, osc)


def test_rates_integrate_to_truth_with_solve_ivp() -> None:
    """Strapdown kinematics driven by the generated w_ib_b and f_ib_b (queried at any time),
    integrated by DOP853 at rtol 1e-12, reproduce the reported attitude, velocity and position."""
    tr = manoeuvre(0.3)  # short: each rhs call integrates the truth from t0
    T = 3.0
    s0 = tj.state(tr, [0.0])

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        c = y[:9].reshape(3, 3)
        v, lat, lon, alt = y[9:12], y[12], y[13], y[14]
        st = tj.state(tr, [t])
        w_b, f_b = st["w_ib_b"][0], st["f_ib_b"][0]
        w_ie, w_en = w_in_n(lat, alt, v)
        g = gravity_n(lat, alt)
        dc = c @ skew(w_b) - skew(w_ie + w_en) @ c
        dv = c @ f_b - np.cross(2 * w_ie + w_en, v) + g
        rm, rt = radii(lat)
        dpos = [v[0] / (rm + alt), v[1] / ((rt + alt) * math.cos(lat)), -v[2]]
        return np.concatenate([dc.reshape(-1), dv, dpos])

    c0 = dcm_from_quat(s0["q_nb"][0])
    y0 = np.concatenate([c0.reshape(-1), s0["v_n"][0], [s0["lat"][0], s0["lon"][0], s0["alt"][0]]])
    sol = solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=1e-12, atol=1e-13)
    assert sol.success
    y = sol.y[:, -1]
    truth = tj.state(tr, [T])
    c_true = dcm_from_quat(truth["q_nb"][0])
    c_err = y[:9].reshape(3, 3) @ c_true.T - np.eye(3)
    assert np.max(np.abs(c_err)) < 1e-9  # rad
    assert np.max(np.abs(y[9:12] - truth["v_n"][0])) < 1e-7  # m/s
    rm, rt = radii(truth["lat"][0])
    assert abs(y[12] - truth["lat"][0]) * rm < 1e-6  # m
    assert abs(y[13] - truth["lon"][0]) * rt < 1e-6
    assert abs(y[14] - truth["alt"][0]) < 1e-6


def test_increments_equal_quadrature_of_rates() -> None:
    """theta_b and dv_b of an interval equal scipy.quad of the rates over it (1e-12 relative)."""
    tr = manoeuvre()
    d = tj.generate(tr, rate_hz=10.0, duration=6.0, subsamples=3)
    for i in (0, 17, 29, 44):
        a, b = d.t[i], d.t[i + 1]
        for k in range(3):
            th = quad(lambda t: tj.state(tr, [t])["w_ib_b"][0][k], a, b, epsabs=1e-17, epsrel=1e-13, limit=200)[0]
            dv = quad(lambda t: tj.state(tr, [t])["f_ib_b"][0][k], a, b, epsabs=1e-17, epsrel=1e-13, limit=200)[0]
            assert abs(d.theta_b[i, k] - th) <= 1e-12 * np.max(np.abs(d.theta_b[i])), (i, k)
            assert abs(d.dv_b[i, k] - dv) <= 1e-12 * np.max(np.abs(d.dv_b[i])), (i, k)
    np.testing.assert_allclose(d.theta_sub.sum(axis=1), d.theta_b, rtol=0, atol=1e-16)


def test_stationary_closed_form() -> None:
    lat, alt, roll, pitch, yaw = math.radians(45.0), 50.0, 0.1, -0.2, 1.0
    d = tj.generate(tj.stationary(lat=lat, alt=alt, roll=roll, pitch=pitch, yaw=yaw), rate_hz=100.0, duration=1.0)
    c_bn = dcm_from_euler(roll=roll, pitch=pitch, yaw=yaw).T
    w_b = c_bn @ (OMEGA * np.array([math.cos(lat), 0, -math.sin(lat)]))
    f_b = -c_bn @ gravity_n(lat, alt)
    np.testing.assert_allclose(d.theta_b, np.tile(w_b * 0.01, (100, 1)), rtol=0, atol=1e-13 * np.max(np.abs(w_b * 0.01)))
    np.testing.assert_allclose(d.dv_b, np.tile(f_b * 0.01, (100, 1)), rtol=0, atol=1e-13 * 0.098)
    np.testing.assert_allclose(d.w_ib_b, np.tile(w_b, (101, 1)), rtol=0, atol=1e-18)
    assert np.all(d.lat == lat) and np.all(d.v_n == 0.0)
    np.testing.assert_allclose([d.roll[-1], d.pitch[-1], d.yaw[-1]], [roll, pitch, yaw], atol=1e-15)


def test_velocity_is_derivative_of_position_and_figure8_closes() -> None:
    v, r, tau = 120.0, 0.08, 4.0
    tr = tj.figure8(lat=0.6, lon=-0.3, alt=500.0, speed=v, heading=1.0, turn_rate=r, transition=tau)
    period = tr.duration
    h = 0.01
    n = round(period / h)
    d = tj.generate(tr, rate_hz=1 / h, duration=n * h)
    rm, rt = radii(0.6)
    vn = (d.lat[2:] - d.lat[:-2]) / (2 * h) * (rm + 500.0)
    ve = (d.lon[2:] - d.lon[:-2]) / (2 * h) * (rt + 500.0) * np.cos(d.lat[1:-1])
    tol = 1.5 * h * h / 6 * v * r * r + 3e-3 * 1e-3  # truncation + radii of the start latitude (1e-6 rel)
    assert np.max(np.abs(vn - d.v_n[1:-1, 0])) < tol + 2e-6 * v
    assert np.max(np.abs(ve - d.v_n[1:-1, 1])) < tol + 2e-6 * v
    # closes: back at the start (to the mm; see the Rust test for the curved-earth residual)
    end_t = tj.state(tr, [period])
    miss = math.hypot((end_t["lat"][0] - 0.6) * rm, (end_t["lon"][0] + 0.3) * rt * math.cos(0.6))
    assert miss < 1e-3
    np.testing.assert_allclose(end_t["v_n"][0], d.v_n[0], atol=1e-10)


def test_coordinated_turn_has_no_lateral_force() -> None:
    v, r = 150.0, 0.06
    d = tj.generate(tj.coordinated_turn(lat=0.8, alt=3000.0, speed=v, turn_rate=r, transition=3.0), rate_hz=20.0, duration=20.0)
    bound = 2 * OMEGA * v + v * v / 6.3e6  # Coriolis and transport terms left out of atan(V r / g0)
    assert np.max(np.abs(d.f_ib_b[60:, 1])) < bound
    assert bound < 0.02 * v * r  # versus the unbanked lateral force V r
    assert abs(d.roll[-1] - math.atan(v * r / d.meta["g0"])) < 1e-12


def test_coning_rate_matches_derivation_not_seed() -> None:
    """ω_b = [−Ω sinθ sinΩt, Ω sinθ cosΩt, −Ω(1 − cosθ)] on a still earth; seed Eq. 3.27 prints
    θ cosθ and θ sinθ in place of sinθ and (1 − cosθ)."""
    th, f = 0.2, 5.0
    om = 2 * math.pi * f
    d = tj.generate(tj.coning(lat=0.5, half_angle=th, freq_hz=f), rate_hz=100.0, duration=0.5, earth_rate=0.0)
    t = d.t
    exact = np.column_stack([-om * math.sin(th) * np.sin(om * t), om * math.sin(th) * np.cos(om * t), np.full_like(t, -om * (1 - math.cos(th)))])
    np.testing.assert_allclose(d.w_ib_b, exact, rtol=0, atol=1e-13 * om)
    seed_axial = -th * math.sin(th) * om
    assert abs(seed_axial - exact[0, 2]) > 0.5 * abs(exact[0, 2])


def test_shipped_scenarios_load() -> None:
    names = sorted(p.stem for p in tj.SCENARIO_DIR.glob("*.toml"))
    assert {"stationary", "figure8", "climb_turn", "scoresby", "coning", "sculling"} <= set(names)
    for name in names:
        sc = tj.load_scenario(tj.SCENARIO_DIR / f"{name}.toml")
        d = tj.generate(sc.trajectory, rate_hz=sc.rate_hz, duration=20 / sc.rate_hz, subsamples=sc.subsamples)
        assert d.theta_sub.shape == (20, sc.subsamples, 3) and np.all(np.isfinite(d.dv_b))


BASE = """
[start]
lat_deg = 45.0
speed = 50.0
[[segment]]
duration = 10.0
transition = 2.0
turn_rate_dps = 3.0
[output]
rate_hz = 100.0
duration = 1.0
"""


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        (BASE.replace("speed = 50.0", "speed = 50.0\nspeeed = 3.0"), "speeed"),
        (BASE.replace("lat_deg = 45.0", "lat_deg = 95.0"), "lat_deg"),
        (BASE.replace("transition = 2.0", "transition = 20.0"), "transition"),
        (BASE.replace("duration = 10.0", "duration = -1.0"), "duration"),
        (BASE.replace("rate_hz = 100.0", "rate_hz = 0.0"), "rate_hz"),
        (BASE + '[[oscillation]]\nkind = "roll"\namplitude = 1.0\nfreq_hz = 1.0\n', "amplitude_deg"),
        (BASE + '[[oscillation]]\nkind = "wobble"\namplitude_deg = 1.0\nfreq_hz = 1.0\n', "kind"),
    ],
)
def test_bad_toml_is_refused_naming_the_key(tmp_path: Path, edit: str, key: str) -> None:
    p = tmp_path / "s.toml"
    p.write_text(edit)
    with pytest.raises(ValueError, match=key):
        tj.load_scenario(p)


def test_valid_toml_and_writers(tmp_path: Path) -> None:
    p = tmp_path / "s.toml"
    p.write_text(BASE.replace("[output]", '[[oscillation]]\nkind = "pitch"\namplitude_deg = 1.0\nfreq_hz = 2.0\n[output]').replace("duration = 1.0", "duration = 1.0\nsubsamples = 2"))
    sc = tj.load_scenario(p)
    assert sc.trajectory.segments[0].turn_rate == pytest.approx(math.radians(3.0), rel=1e-15)
    csv = tj.write_scenario(p, tmp_path / "out.csv")
    pq = tj.write_scenario(p, tmp_path / "out.parquet")
    d = sc.generate()
    from schuler.io._tables import read_table

    table, units = read_table(csv)
    assert table["t"].shape == (101,)
    assert units["theta_x"] == "rad" and units["f_z"] == "m/s^2" and units["dv1_z"] == "m/s"
    np.testing.assert_array_equal(table["theta_x"][1:], d.theta_b[:, 0])
    np.testing.assert_array_equal(table["dv1_z"][1:], d.dv_sub[:, 1, 2])
    assert table["theta_x"][0] == 0.0
    import pyarrow.parquet as papq

    t = papq.read_table(pq)
    np.testing.assert_array_equal(t.column("q0").to_numpy(), d.q_nb[:, 0])
    assert t.schema.metadata[b"schuler.subsamples"] == b"2"
    with pytest.raises(ValueError, match="out_path"):
        tj.write_scenario(p, tmp_path / "out.txt")


def test_bad_arguments() -> None:
    tr = tj.stationary(lat=0.5)
    with pytest.raises(ValueError, match="duration"):
        tj.generate(tr, rate_hz=100.0, duration=0.0155)
    with pytest.raises(ValueError, match="rate_hz"):
        tj.generate(tr, rate_hz=-1.0, duration=1.0)
    with pytest.raises(ValueError, match="subsamples"):
        tj.generate(tr, rate_hz=10.0, duration=1.0, subsamples=0)
    with pytest.raises(ValueError, match="lat"):
        tj.generate(tj.stationary(lat=2.0), rate_hz=10.0, duration=1.0)
    with pytest.raises(ValueError, match="transition"):
        tj.generate(tj.from_segments(tj.Start(lat=0.1), [tj.Segment(1.0, 2.0)]), rate_hz=10.0, duration=1.0)
