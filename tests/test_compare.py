"""`schuler.evaluation.compare` and `schuler compare`.

Oracles: a reference from `schuler.trajectory` and a solution built from it with a known NED
position error (an offset plus a linear drift, placed with `schuler.earth.ned_to_lla`), a known
velocity bias (carried into the displaced position's NED frame), and a known attitude error
(Euler offsets, or a rotation in NED); the errors, RMS, max, final, CEP, CEP rate and drift then
have closed forms over the uniform epochs (sums of k and k²). Interpolation is checked against
the generator's own state at mid-sample times (`schuler.trajectory.state`) within the linear
interpolation bound a·Δt²/8, across ±180° longitude. The exact normal CEP is checked against
its two limits and an independent polar-coordinate quadrature."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from schuler import trajectory as tr
from schuler.attitude import dcm_from_euler, dcm_from_quat, euler_from_quat, quat_from_dcm, quat_from_euler, quat_from_rotvec, quat_multiply
from schuler.cli import main
from schuler.earth import dcm_ecef_to_ned, ned_to_lla
from schuler.evaluation import Track, bins, cep_normal, compare, compare_files, read_track
from schuler.io import write_solution
from schuler.performance import M_S_PER_NMI_H, cep_isotropic

LAT, LON, ALT = math.radians(45.0), math.radians(7.0), 1000.0
RATE, T_END = 10.0, 1200.0  # Hz, s: n = 12000 intervals, 12001 epochs (odd: a single median)
N = int(RATE * T_END)

# Known errors: horizontal along the unit vector U, radius R0 + C t; down D0; velocity bias;
# Euler offsets (the heading offset moves every heading across ±180° somewhere on the figure-8).
U = np.array([0.6, 0.8])
R0, C_M_H, D0 = 5.0, 36.0, -2.0  # m, m/h, m (down: the solution is 2 m high)
C = C_M_H / 3600.0  # m/s
V_BIAS = np.array([0.03, -0.02, 0.01])  # m/s NED
D_ROLL, D_PITCH, D_YAW = math.radians(0.1), math.radians(-0.05), math.radians(0.3)
PHI = np.array([1e-3, -2e-3, 3e-3])  # rad, NED rotation error


@pytest.fixture(scope="module")
def figure8() -> tr.ImuData:
    traj = tr.figure8(lat=LAT, lon=LON, alt=ALT, speed=100.0, heading=math.radians(30.0), turn_rate=math.radians(3.0),
                      transition=10.0, laps=3)  # fmt: skip
    return tr.generate(traj, rate_hz=RATE, duration=T_END)


def _displaced(ref: tr.ImuData, *, attitude: str = "euler") -> dict[str, np.ndarray]:
    """The solution: ref displaced by the known errors."""
    t = ref.t
    r = R0 + C * t
    d_ned = np.column_stack([U[0] * r, U[1] * r, np.full_like(t, D0)])
    lat, lon, alt = ned_to_lla(d_ned, lat0=ref.lat, lon0=ref.lon, alt0=ref.alt)
    # v_sol resolved in the solution's own NED: c_ne(sol) c_en(ref) (v_ref + bias)
    c = np.einsum("kij,kjl->kil", dcm_ecef_to_ned(lat, lon), np.swapaxes(dcm_ecef_to_ned(ref.lat, ref.lon), 1, 2))
    v_n = np.einsum("kij,kj->ki", c, ref.v_n + V_BIAS)
    if attitude == "euler":
        q = quat_from_euler(roll=ref.roll + D_ROLL, pitch=ref.pitch + D_PITCH, yaw=ref.yaw + D_YAW)
    else:  # c_ne(ref) c_eb(sol) = exp([phi x]) c_nb(ref), written in the solution's own NED
        c_nb = np.einsum("kij,kjl->kil", c, dcm_from_quat(quat_multiply(quat_from_rotvec(PHI), ref.q_nb)))
        q = quat_from_dcm(c_nb)
    return {"t": t, "lat": lat, "lon": lon, "alt": alt, "v_n": v_n, "q_nb": q}


def test_known_errors_give_the_closed_form_statistics(figure8: tr.ImuData) -> None:
    res = compare(_displaced(figure8), figure8)
    assert res.n_used == res.n_reference == N + 1 and res.n_outside == res.n_in_gaps == 0
    t = figure8.t
    r = R0 + C * t
    # errors, per epoch
    np.testing.assert_allclose(res.pos_err_ned[:, :2], np.outer(r, U), rtol=0, atol=1e-8)  # m
    np.testing.assert_allclose(res.pos_err_ned[:, 2], D0, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.vertical, -D0, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.vel_err_ned, np.tile(V_BIAS, (N + 1, 1)), rtol=0, atol=1e-11)  # m/s
    assert res.att_err is not None
    np.testing.assert_allclose(res.att_err, np.tile([D_ROLL, D_PITCH, D_YAW], (N + 1, 1)), rtol=0, atol=1e-12)  # rad
    # the heading offset was added to headings on both sides of ±180° and still reads D_YAW
    assert np.any(figure8.yaw + D_YAW > math.pi) and np.any(np.abs(figure8.yaw) < 1.0)
    # statistics: sums over k = 0..N of t_k = k dt
    dt = 1.0 / RATE
    s1, s2 = N * (N + 1) / 2, N * (N + 1) * (2 * N + 1) / 6
    n = N + 1
    rms_r = math.sqrt((n * R0**2 + 2 * R0 * C * dt * s1 + (C * dt) ** 2 * s2) / n)
    w = res.stats[0]
    h = w.series["horizontal"]
    assert h.rms == pytest.approx(rms_r, rel=1e-9)
    assert h.max_abs == pytest.approx(R0 + C * T_END, rel=1e-9) and h.final == pytest.approx(R0 + C * T_END, rel=1e-9)
    assert h.mean == pytest.approx(R0 + C * T_END / 2, rel=1e-9)
    for q, v in (("north", U[0]), ("east", U[1])):
        assert w.series[q].rms == pytest.approx(v * rms_r, rel=1e-9)
    assert w.series["vertical"].rms == pytest.approx(abs(D0), rel=1e-9) and w.series["down"].final == pytest.approx(D0, rel=1e-9)
    for i, q in enumerate(("v_n", "v_e", "v_d")):
        assert w.series[q].rms == pytest.approx(abs(V_BIAS[i]), rel=1e-9)
        assert w.series[q].mean == pytest.approx(V_BIAS[i], rel=1e-9)
    assert w.series["heading"].max_abs == pytest.approx(D_YAW, rel=1e-9)
    # CEP: the median of an odd number of increasing radii is the middle one, R0 + C T/2
    assert w.cep_m == pytest.approx(R0 + C * T_END / 2, rel=1e-9)
    # every error along U: sigma_minor = 0, sigma_major = the radius RMS
    assert w.sigma_major_m == pytest.approx(rms_r, rel=1e-9) and w.sigma_minor_m == pytest.approx(0.0, abs=1e-6)
    assert w.cep_gaussian_m == pytest.approx(math.sqrt(2 * math.log(2)) / 2 * rms_r, rel=1e-6)  # the core's "0.5887"
    assert w.cep_normal_m == pytest.approx(0.6744897501960817 * rms_r, rel=1e-6)  # sigma Phi^-1(3/4)
    # drift: the LSQ slope of an exactly linear radius is its slope
    assert w.drift_m_h == pytest.approx(C_M_H, rel=1e-9) and w.drift_ne_m_h == pytest.approx(C_M_H, rel=1e-9)
    # CEP rate through the origin: k = sum t r / sum t^2 = C + R0 sum t / sum t^2
    k = C + R0 * (dt * s1) / (dt**2 * s2)
    assert w.cep_rate_m_s == pytest.approx(k, rel=1e-9)
    assert w.cep_rate_nmi_h == pytest.approx(k / M_S_PER_NMI_H, rel=1e-12)


def test_attitude_error_as_a_rotation_in_ned(figure8: tr.ImuData) -> None:
    # c_ne(ref) c_eb(sol) = exp([phi x]) c_nb(ref)  =>  att_err_rotvec_n = phi; the Euler
    # differences, each attitude in its own NED, differ by the frames' angle (position error / R)
    res = compare(_displaced(figure8, attitude="rotvec"), figure8)
    assert res.att_err_rotvec_n is not None and res.att_err is not None
    np.testing.assert_allclose(res.att_err_rotvec_n, np.tile(PHI, (N + 1, 1)), rtol=0, atol=1e-12)
    frames = (R0 + C * T_END) / 6.36e6  # rad, the largest angle between the two NED frames
    carried = np.column_stack(euler_from_quat(quat_multiply(quat_from_rotvec(PHI), figure8.q_nb)))
    expected = np.angle(np.exp(1j * (carried - np.column_stack([figure8.roll, figure8.pitch, figure8.yaw]))))
    gap = np.max(np.abs(res.att_err - expected))
    assert 0.3 * frames < gap < 1.5 * frames


def test_identical_tracks_have_no_error(figure8: tr.ImuData) -> None:
    res = compare(figure8, figure8)
    assert np.max(np.abs(res.pos_err_ned)) < 1e-8 and np.max(np.abs(res.vel_err_ned)) < 1e-12
    assert np.max(np.abs(res.att_err)) < 1e-12 and res.stats[0].cep_m < 1e-8


def _mid_sample_reference(traj: tr.Trajectory, t_end: float, rate: float) -> dict[str, np.ndarray]:
    t = (np.arange(int(t_end * rate)) + 0.5) / rate
    s = tr.state(traj, t)
    return {"t": t, "lat": s["lat"], "lon": s["lon"], "alt": s["alt"], "v_n": s["v_n"], "q_nb": s["q_nb"]}


def test_interpolation_across_the_antimeridian_is_right() -> None:
    # East along the equator at 250 m/s through lon = 180 deg, climbing at 10 m/s after a 10 s
    # pull-up; both tracks carry longitudes in (-pi, pi], so the solution's longitude jumps by
    # -2 pi mid-record. After the pull-up the truth is a great circle at a height linear in
    # time, which the interpolation reproduces (a naive longitude interpolation would put the
    # point near lon 0, 20 000 km away)...
    traj = tr.climb(lat=0.0, lon=math.radians(179.9), alt=1000.0, speed=250.0, heading=math.pi / 2, flight_path=math.asin(0.04))
    sol = tr.generate(traj, rate_hz=1.0, duration=100.0)
    lon_wrapped = np.angle(np.exp(1j * sol.lon))
    assert lon_wrapped.max() > 3.14 and lon_wrapped.min() < -3.14
    ref = _mid_sample_reference(traj, 100.0, 1.0)
    ref["lon"] = np.angle(np.exp(1j * ref["lon"]))
    ref = {k: v[11:] for k, v in ref.items()}  # t >= 11.5 s, past the pull-up
    solution = {"t": sol.t, "lat": sol.lat, "lon": lon_wrapped, "alt": sol.alt, "v_n": sol.v_n, "q_nb": sol.q_nb}
    res = compare(solution, ref)
    assert res.n_used == 89 and res.n_outside == 0
    crossing = np.flatnonzero(np.diff(np.sign(ref["lon"])) != 0)
    assert crossing.size == 1  # the reference epochs straddle the antimeridian
    # ... but for the one second-order term of the truth: the longitude rate v_e/(R+h) falls as
    # the height rises, so the truth leads the mid-sample point by v_e h_dot dt^2 / (8 R)
    lead = 250.0 * 10.0 / (8 * 6378137.0)  # 4.9e-5 m
    east = res.pos_err_ned[:, 1]
    assert np.all((-1.01 * lead < east) & (east < -0.99 * lead)) and np.max(np.abs(res.pos_err_ned[:, 0])) < 1e-9
    assert res.stats[0].series["vertical"].max_abs < 1e-7
    # velocity is interpolated in ECEF, where it turns by L/R per step: the chord shortens it by
    # v (L/R)^2 / 8 at mid-sample (4.8e-8 m/s at 250 m/s, L = 250 m)
    assert np.max(np.abs(res.vel_err_ned)) <= 1.01 * 250.0 * (250.0 / 6378137.0) ** 2 / 8
    assert np.max(np.abs(res.att_err)) < 1e-12


def test_interpolation_over_the_pole() -> None:
    # Circling over the north pole (20 km radius, 10 min period, ~210 m/s): between two 1 s
    # samples next to the pole the longitude, the NED frame and the heading turn by up to tens
    # of degrees, so lat/lon or NED-component interpolation would fail; the ECEF chord, the
    # ECEF velocity and the slerp of q_eb stay within the manoeuvre's a dt^2/8 terms.
    d = tr.polar_circling(rate_hz=2.0, duration=600.0, roll_amplitude=0.0)
    sol = {k: getattr(d, k)[0::2] for k in ("t", "lat", "lon", "alt", "v_n", "q_nb")}  # 1 Hz
    ref = {k: getattr(d, k)[1::2] for k in ("t", "lat", "lon", "alt", "v_n", "q_nb")}  # the half-seconds
    near = np.degrees(np.abs(np.diff(np.unwrap(sol["lon"])))).max()
    assert near > 20.0  # deg of longitude in one solution step
    res = compare(sol, ref)
    assert res.n_used == 600
    # Linear interpolation misses the mid-sample value by f'' dt^2 / 8, which the 2 Hz truth's
    # second difference about that sample gives: (f[k-1] - 2 f[k] + f[k+1]) / 2 (step dt/2).
    assert d.r_e is not None and d.v_e is not None
    for x, err in ((d.r_e, res.pos_err_ned), (d.v_e, res.vel_err_ned)):
        second = np.linalg.norm(x[:-2:2] - 2 * x[1:-1:2] + x[2::2], axis=1) / 2
        e = np.linalg.norm(err, axis=1)
        assert np.all(e <= 1.02 * second + 1e-9), np.max(e / second)
        assert np.max(e) > 0.5 * np.max(second)  # the bound is tight: interpolation happened
    assert np.max(np.abs(res.pos_err_ned[:, 2])) < 1e-3 and res.stats[0].series["horizontal"].max_abs < 0.3  # m
    assert np.max(np.linalg.norm(res.att_err_rotvec_n, axis=1)) < 1e-5  # rad


def test_interpolation_error_within_the_linear_bound(figure8: tr.ImuData) -> None:
    # mid-sample truth against the 10 Hz solution: |e| <= a dt^2 / 8 with a = v w (100 m/s, 3 deg/s)
    traj = tr.figure8(lat=LAT, lon=LON, alt=ALT, speed=100.0, heading=math.radians(30.0), turn_rate=math.radians(3.0),
                      transition=10.0, laps=3)  # fmt: skip
    ref = _mid_sample_reference(traj, 300.0, RATE)
    res = compare(figure8, ref)
    bound = 100.0 * math.radians(3.0) / RATE**2 / 8  # 6.5 mm
    assert res.stats[0].series["horizontal"].max_abs <= 1.01 * bound
    assert res.stats[0].series["horizontal"].max_abs > 0.5 * bound  # and the bound is tight: interpolation happened
    # slerp: the same bound for the rotation, |w_dot| dt^2 / 8, w_dot from the truth's body rates
    w_dot = np.max(np.linalg.norm(np.diff(figure8.w_ib_b, axis=0), axis=1)) * RATE
    rot = np.max(np.linalg.norm(res.att_err_rotvec_n, axis=1))
    assert 0.5 * w_dot / RATE**2 / 8 < rot <= 1.01 * w_dot / RATE**2 / 8  # 3.9e-5 rad in the roll-in


def test_windows_and_bins(figure8: tr.ImuData) -> None:
    sol = _displaced(figure8)
    res = compare(sol, figure8, windows=[(0.0, 600.0), (600.0, 1200.0)])
    assert [w.label for w in res.stats] == ["all", "0:600", "600:1200"]
    w1 = res.stats[1]
    assert w1.n_epochs == 6001 and w1.t_first == 0.0 and w1.t_last == 600.0
    r = R0 + C * figure8.t[: 6001]
    assert w1.series["horizontal"].rms == pytest.approx(math.sqrt(np.mean(r**2)), rel=1e-9)
    assert w1.series["horizontal"].final == pytest.approx(R0 + C * 600.0, rel=1e-9)
    assert w1.drift_m_h == pytest.approx(C_M_H, rel=1e-9) and res.stats[2].drift_m_h == pytest.approx(C_M_H, rel=1e-9)
    # bins: [0, 500) [500, 1000) [1000, 1200]; a boundary epoch belongs to the later bin
    rb = compare(sol, figure8, every=500.0)
    assert [w.label for w in rb.stats[1:]] == ["0:500", "500:1000", "1000:1500"]
    assert [w.n_epochs for w in rb.stats[1:]] == [5000, 5000, 2001]
    assert bins(1200.0, 600.0) == [(0.0, 600.0), (600.0, 1200.0)]
    with pytest.raises(ValueError, match="window 2000:3000 s holds no reference epoch"):
        compare(sol, figure8, windows=[(2000.0, 3000.0)])


def test_reference_epochs_outside_the_solution_and_in_gaps_are_counted(figure8: tr.ImuData) -> None:
    sol = _displaced(figure8)
    keep = (figure8.t >= 100.0) & ((figure8.t <= 500.0) | (figure8.t >= 510.0))  # a 10 s gap
    part = {k: v[keep] for k, v in sol.items()}
    res = compare(part, figure8)
    assert res.n_outside == 1000  # t < 100 s
    assert res.n_in_gaps == 99  # 500 < t < 510 s: the gap exceeds 5 x the 0.1 s interval
    assert res.n_used == N + 1 - 1000 - 99 and res.t0 == 100.0
    # with a longer max_gap the gap is interpolated
    assert compare(part, figure8, max_gap=20.0).n_in_gaps == 0
    # exact_epochs: only reference epochs on solution epochs
    dec = {k: v[::10] for k, v in sol.items()}
    ex = compare(dec, figure8, exact_epochs=True)
    assert ex.n_used == N // 10 + 1 and ex.n_off_epochs == N - N // 10
    assert ex.stats[0].series["horizontal"].max_abs == pytest.approx(R0 + C * T_END, rel=1e-9)


def test_refuses_no_overlap_and_different_time_bases(figure8: tr.ImuData) -> None:
    sol = _displaced(figure8)
    later = dict(sol, t=sol["t"] + 5000.0)
    with pytest.raises(ValueError, match="no common time span: solution covers t = 5000 .. 6200 s and reference covers t = 0 .. 1200 s"):
        compare(later, figure8)
    unix = dict(sol, t=sol["t"] + 1.7e9)
    with pytest.raises(ValueError, match=r"time bases differ: solution starts at t = 1700000000 s \(an absolute epoch"):
        compare(unix, figure8)
    with pytest.raises(ValueError, match="reference: time must increase strictly"):
        compare(sol, dict(sol, t=np.r_[sol["t"][:5], sol["t"][4], sol["t"][6:]]))
    with pytest.raises(ValueError, match=r"solution: missing \['alt'\]"):
        compare({k: v for k, v in sol.items() if k != "alt"}, figure8)


def test_cep_normal_limits_and_an_independent_quadrature() -> None:
    assert cep_normal(2.0, 2.0) == pytest.approx(cep_isotropic(2.0), rel=1e-11)  # sigma sqrt(2 ln 2)
    assert cep_normal(3.0, 0.0) == pytest.approx(3.0 * 0.6744897501960817, rel=1e-11)  # median of |N(0, 3^2)|
    assert cep_normal(0.0, 0.0) == 0.0

    # polar form: P(r) = 1/(2 pi s1 s2) int_0^2pi (1 - exp(-r^2 a/2)) / a dtheta,
    # a = cos^2/s1^2 + sin^2/s2^2 (trapezoid on a periodic integrand), solved by bisection
    def polar(s1: float, s2: float) -> float:
        th = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False)
        a = np.cos(th) ** 2 / s1**2 + np.sin(th) ** 2 / s2**2
        lo, hi = 0.0, 3.0 * s1
        for _ in range(80):
            r = 0.5 * (lo + hi)
            p = np.mean((1 - np.exp(-(r**2) * a / 2)) / a) / (s1 * s2)
            lo, hi = (r, hi) if p < 0.5 else (lo, r)
        return 0.5 * (lo + hi)

    for s2 in (0.05, 0.3, 0.7):
        assert cep_normal(1.0, s2) == pytest.approx(polar(1.0, s2), rel=1e-9)
    with pytest.raises(ValueError, match="sigma_major >= sigma_minor"):
        cep_normal(1.0, 2.0)


# ------------------------------------------------------------------------------------- files


def _write_pair(tmp_path: Path, ref: tr.ImuData, sol: dict[str, np.ndarray], fmt: str = "csv") -> tuple[Path, Path]:
    ref_path = ref.write(tmp_path / f"truth.{fmt}")
    sol_path = write_solution(tmp_path / f"sol.{fmt}", t=sol["t"], lat=sol["lat"], lon=sol["lon"], alt=sol["alt"], v_n=sol["v_n"],
                              q_nb=sol["q_nb"], comments=("schuler navigate truth: frame=ned",),
                              metadata={"schuler.version": "9.9.9", "schuler.navigate.init": '{"lat_deg": 45.0}'})  # fmt: skip
    return sol_path, ref_path


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_files_give_the_same_errors_and_keep_the_metadata(tmp_path: Path, figure8: tr.ImuData, fmt: str) -> None:
    sol = _displaced(figure8)
    sol_path, ref_path = _write_pair(tmp_path, figure8, sol, fmt)
    res = compare_files(sol_path, ref_path)
    # the solution file holds degrees: the round trip through np.degrees/np.radians costs ~1 ulp
    np.testing.assert_allclose(res.pos_err_ned[:, :2], np.outer(R0 + C * figure8.t, U), rtol=0, atol=1e-6)
    np.testing.assert_allclose(res.att_err[:, 2], D_YAW, rtol=0, atol=1e-12)
    assert res.solution.kind == "solution" and res.reference.kind == "truth"
    assert res.solution.metadata["schuler.version"] == "9.9.9"
    assert res.solution.metadata["schuler.navigate.init"] == '{"lat_deg": 45.0}'
    if fmt == "csv":
        assert "schuler navigate truth: frame=ned" in res.solution.comments


def test_gnss_track_without_attitude_at_a_lower_rate(tmp_path: Path, figure8: tr.ImuData) -> None:
    # an RTK-like reference: t, lat_deg, lon_deg, alt at 1 Hz, no velocity, no attitude
    k = slice(0, None, 10)
    p = tmp_path / "rtk.csv"
    cols = np.column_stack([figure8.t[k], np.degrees(figure8.lat[k]), np.degrees(figure8.lon[k]), figure8.alt[k]])
    np.savetxt(p, cols, delimiter=",", header="t,lat_deg,lon_deg,alt", comments="", fmt="%.17g")
    sol_path, _ = _write_pair(tmp_path, figure8, _displaced(figure8))
    res = compare_files(sol_path, p)
    assert res.reference.kind == "track" and res.vel_err_ned is None and res.att_err is None
    assert res.n_used == N // 10 + 1 and "heading" not in res.stats[0].series
    assert res.stats[0].drift_m_h == pytest.approx(C_M_H, rel=1e-6)


def test_file_refusals_name_the_file(tmp_path: Path, figure8: tr.ImuData) -> None:
    p = tmp_path / "bad.csv"
    p.write_text("t,lat_deg,lon_deg\n0,45,7\n1,45,7\n")
    with pytest.raises(ValueError, match=r"bad\.csv: missing column 'alt'"):
        read_track(p)
    q = tmp_path / "nopos.csv"
    q.write_text("t,x,y\n0,1,2\n")
    with pytest.raises(ValueError, match=r"nopos\.csv: missing position columns"):
        read_track(q)
    u = tmp_path / "unix.csv"
    u.write_text("t,lat_deg,lon_deg,alt\n1536097410,45,7,0\n1536097411,45,7,0\n")
    sol_path, _ = _write_pair(tmp_path, figure8, _displaced(figure8))
    with pytest.raises(ValueError, match=r"the time bases differ: .*sol\.csv starts at t = 0 s .* .*unix\.csv starts at t = 1536097410 s"):
        compare_files(sol_path, u)


# ------------------------------------------------------------------------------------- CLI


def _run(args: list[str]) -> tuple[int, str]:
    r = CliRunner().invoke(main, args, terminal_width=200)
    return r.exit_code, r.output


def test_cli_writes_the_plot_and_the_statistics(tmp_path: Path, figure8: tr.ImuData) -> None:
    sol_path, ref_path = _write_pair(tmp_path, figure8, _displaced(figure8))
    png, stats = tmp_path / "errors.png", tmp_path / "stats.csv"
    code, text = _run(["compare", str(sol_path), str(ref_path), "--plot", str(png), "--out", str(stats), "--window", "0:600", "--window", "600:1200"])
    assert code == 0, text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    assert "reference epochs used: 12001 of 12001" in text
    assert "schuler.version: 9.9.9" in text  # the writer's metadata is shown
    assert "CEP, median" in text and "drift, radius" in text and "0:600" in text
    # heading in degrees at the edge: 0.3 deg
    assert re.search(r"heading\s*│\s*deg\s*│\s*0\.3\s*│\s*0\.3\s*│\s*0\.3\s*│", text), text
    rows = stats.read_text().splitlines()
    assert rows[0] == "window,start_s,end_s,n_epochs,quantity,unit,rms,max_abs,final,mean,value"
    drift = next(r for r in rows if r.startswith("all,") and ",drift,m/h," in r)
    assert float(drift.split(",")[-1]) == pytest.approx(C_M_H, rel=1e-6)
    code, text = _run(["compare", str(sol_path), str(ref_path), "--json", "--every", "400"])
    assert code == 0, text
    doc = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))
    assert doc["used"] == 12001 and {r["window"] for r in doc["stats"]} == {"all", "0:400", "400:800", "800:1200"}


def test_cli_refusals_are_one_line_with_exit_code_2(tmp_path: Path, figure8: tr.ImuData) -> None:
    sol = _displaced(figure8)
    sol_path, ref_path = _write_pair(tmp_path, figure8, sol)
    code, text = _run(["compare", str(sol_path), str(ref_path), "--plot", str(tmp_path / "errors.txt")])
    assert code == 2 and "--plot: must end in .png" in text
    code, text = _run(["compare", str(sol_path), str(ref_path), "--window", "600"])
    assert code == 2 and "--window: must read START:END" in text
    code, text = _run(["compare", str(sol_path), str(ref_path), "--window", "0:600", "--every", "60"])
    assert code == 2 and "--every: give --window or --every, not both" in text
    code, text = _run(["compare", str(sol_path), str(ref_path), "--window", "5000:6000"])
    assert code == 2 and "the window 5000:6000 s holds no reference epoch" in text
    late = write_solution(tmp_path / "late.csv", t=sol["t"] + 1e4, lat=sol["lat"], lon=sol["lon"], alt=sol["alt"], v_n=sol["v_n"], q_nb=sol["q_nb"])
    code, text = _run(["compare", str(late), str(ref_path), "--plot", str(tmp_path / "e.png")])
    assert code == 2 and "no common time span" in text and "late.csv" in text and "truth.csv" in text
    assert len(text.strip().splitlines()) == 1 and not (tmp_path / "e.png").exists()


def test_cli_compare_has_help() -> None:
    code, text = _run(["compare", "--help"])
    assert code == 0 and "solution minus reference" in text


def test_track_accepts_a_track_and_checks_quaternions(figure8: tr.ImuData) -> None:
    t = Track(t=figure8.t, lat=figure8.lat, lon=figure8.lon, alt=figure8.alt, q_nb=2 * figure8.q_nb, name="x.csv")
    with pytest.raises(ValueError, match=r"x\.csv: `q_nb` must be unit quaternions"):
        compare(figure8, t)
    # the heading of euler_from_quat is what a solution file stores
    r, p, y = euler_from_quat(figure8.q_nb[:3])
    np.testing.assert_allclose(dcm_from_euler(roll=r, pitch=p, yaw=y)[0], dcm_from_euler(roll=figure8.roll[0], pitch=figure8.pitch[0], yaw=figure8.yaw[0]), atol=1e-15)
