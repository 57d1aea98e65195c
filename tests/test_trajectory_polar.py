"""The ECEF-formulated pole-crossing truth from Python, and the wander-azimuth and ECEF
navigators flown across the north and south poles with it (issue 3: no singularity, the
manoeuvring bounds hold; NED is refused with a pointer to the wander frame)."""

from __future__ import annotations

import numpy as np
import pytest

import schuler.strapdown as sd
import schuler.trajectory as tr
from schuler.attitude import quat_conjugate, quat_from_dcm, quat_multiply, rotvec_from_quat
from schuler.earth import dcm_ecef_to_ned, lla_to_ecef

RATE = 100.0
DURATION = 300.0  # one crossing: the latitude reaches the pole at t = period/4 = 150 s


@pytest.fixture(scope="module", params=[True, False], ids=["north", "south"])
def record(request: pytest.FixtureRequest) -> tr.ImuData:
    return tr.polar_circling(rate_hz=RATE, duration=DURATION, north=request.param)


def _ecef(lat: np.ndarray, lon: np.ndarray, alt: np.ndarray, q_nb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """r_e and q_eb = q_en ⊗ q_nb of geodetic states (consistent on the axis whatever λ is)."""
    q_en = quat_from_dcm(np.transpose(dcm_ecef_to_ned(lat, lon), (0, 2, 1)))
    return lla_to_ecef(lat, lon, alt), quat_multiply(q_en, q_nb)


def test_truth_passes_over_the_pole_and_is_self_consistent(record: tr.ImuData) -> None:
    d = record
    n = len(d)
    assert d.r_e is not None and d.q_eb is not None and d.v_e is not None
    assert d.r_e.shape == (n + 1, 3) and d.q_eb.shape == (n + 1, 4) and d.theta_b.shape == (n, 3)
    # within 10 m of the polar axis at the crossing, 20 km away at the start
    axis = np.hypot(d.r_e[:, 0], d.r_e[:, 1])
    assert axis.min() < 10.0 and axis[0] > 19_000.0
    assert np.max(np.abs(d.lat)) > np.pi / 2 - 2e-6
    # the NED form agrees with the ECEF truth (independent conversion back)
    r, q = _ecef(d.lat, d.lon, d.alt, d.q_nb)
    np.testing.assert_allclose(r, d.r_e, atol=1e-7)
    dq = rotvec_from_quat(quat_multiply(quat_conjugate(d.q_eb), q))
    assert np.max(np.linalg.norm(dq, axis=1)) < 1e-9
    # v_e is the derivative of r_e (central differences of the sampled truth, O(dt²) = 1e-4 m/s)
    v_fd = (d.r_e[2:] - d.r_e[:-2]) * (RATE / 2.0)
    np.testing.assert_allclose(v_fd, d.v_e[1:-1], atol=2e-3)


@pytest.mark.parametrize("frame", ["wander", "ecef", "eci"])
def test_navigators_cross_the_pole_within_the_manoeuvring_bounds(record: tr.ImuData, frame: str) -> None:
    d = record
    res = sd.integrate(
        d.dt, d.theta_b, d.dv_b, lat=d.lat[0], lon=d.lon[0], alt=d.alt[0], v_n=d.v_n[0], q_nb=d.q_nb[0],
        frame=frame, coning="two_sample", altimeter=d.alt[1:], altimeter_tau=100.0,
    )  # fmt: skip
    r, q = _ecef(res.lat, res.lon, res.alt, res.q_nb)
    assert np.all(np.isfinite(r)) and np.all(np.isfinite(q))
    err = r - d.r_e
    up = d.r_e / np.linalg.norm(d.r_e, axis=1)[:, None]
    horiz = np.linalg.norm(err - (err * up).sum(axis=1)[:, None] * up, axis=1)
    att = np.linalg.norm(rotvec_from_quat(quat_multiply(quat_conjugate(d.q_eb), q)), axis=1)
    assert horiz.max() < 0.01, f"{frame}: horizontal {horiz.max()} m"  # issue 3: 1 cm
    assert att.max() < 2e-9, f"{frame}: attitude {att.max()} rad"  # issue 3: 2e-9 rad


def test_ned_is_refused_over_the_pole_naming_the_wander_frame(record: tr.ImuData) -> None:
    d = record
    with pytest.raises(ValueError, match="wander"):
        sd.integrate(d.dt, d.theta_b, d.dv_b, lat=d.lat[0], lon=d.lon[0], alt=d.alt[0], v_n=d.v_n[0], q_nb=d.q_nb[0], frame="ned", altimeter=d.alt[1:])


def test_polar_circling_refuses_bad_arguments() -> None:
    with pytest.raises(ValueError, match="radius|period"):
        tr.polar_circling(rate_hz=10.0, duration=1.0, radius=-5.0)
    with pytest.raises(ValueError, match="`alt`"):
        tr.polar_circling(rate_hz=10.0, duration=1.0, alt=float("nan"))
    with pytest.raises(ValueError, match="`subsamples`"):
        tr.polar_circling(rate_hz=10.0, duration=1.0, subsamples=0)
