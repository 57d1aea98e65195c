"""schuler.attitude against an independent implementation, scipy.spatial.transform.Rotation.

SciPy stores quaternions scalar LAST (``[x, y, z, w]``); schuler stores them scalar FIRST
(``[q0, q1, q2, q3]``), so every comparison reorders with ``_to_scipy``/``_from_scipy``.
Z-Y-X intrinsic Euler angles are ``Rotation.from_euler('ZYX', [yaw, pitch, roll])``.
Tolerances: 1e-12 on DCM/quaternion elements and angles in rad, 1e-8 relative on Bortz rates
(numerical differentiation).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from schuler import attitude as att

TOL = 1e-12
RNG = np.random.default_rng(20240611)


def _to_scipy(q: np.ndarray) -> np.ndarray:
    return np.asarray(q)[..., [1, 2, 3, 0]]


def _from_scipy(q: np.ndarray) -> np.ndarray:
    return np.asarray(q)[..., [3, 0, 1, 2]]


def _canon(q: np.ndarray) -> np.ndarray:
    """The representative with q0 >= 0 (q and -q are one rotation)."""
    return np.where(q[..., :1] < 0, -q, q)


def _assert_same_rotation(a: np.ndarray, b: np.ndarray, atol: float = TOL) -> None:
    """q and -q are one rotation (at q0 = 0 the canonical sign is a rounding choice)."""
    err = min(np.abs(a - b).max(), np.abs(a + b).max())
    assert err <= atol, (a, b)


def _random_quats(n: int) -> np.ndarray:
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


QUATS = _random_quats(200)  # about half have q0 < 0


# --- against SciPy ------------------------------------------------------------------------


def test_dcm_from_quat_matches_scipy() -> None:
    expect = Rotation.from_quat(_to_scipy(QUATS)).as_matrix()
    np.testing.assert_allclose(att.dcm_from_quat(QUATS), expect, rtol=0, atol=TOL)


def test_quat_from_dcm_matches_scipy_and_is_canonical() -> None:
    c = Rotation.from_quat(_to_scipy(QUATS)).as_matrix()
    q = att.quat_from_dcm(c)
    assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(q, _canon(_from_scipy(Rotation.from_matrix(c).as_quat())), rtol=0, atol=TOL)
    np.testing.assert_allclose(q, _canon(QUATS), rtol=0, atol=TOL)


def test_rotvec_matches_scipy() -> None:
    rv = Rotation.from_quat(_to_scipy(QUATS)).as_rotvec()  # angle <= pi
    np.testing.assert_allclose(att.rotvec_from_quat(QUATS), rv, rtol=0, atol=TOL)
    np.testing.assert_allclose(att.rotvec_from_dcm(att.dcm_from_quat(QUATS)), rv, rtol=0, atol=TOL)
    np.testing.assert_allclose(att.quat_from_rotvec(rv), _canon(QUATS), rtol=0, atol=TOL)
    np.testing.assert_allclose(att.dcm_from_rotvec(rv), Rotation.from_rotvec(rv).as_matrix(), rtol=0, atol=TOL)


def test_euler_zyx_matches_scipy() -> None:
    n = 200
    roll, yaw = RNG.uniform(-np.pi, np.pi, (2, n))
    pitch = RNG.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, n)
    r = Rotation.from_euler("ZYX", np.column_stack([yaw, pitch, roll]))
    np.testing.assert_allclose(att.dcm_from_euler(roll=roll, pitch=pitch, yaw=yaw), r.as_matrix(), rtol=0, atol=TOL)
    np.testing.assert_allclose(att.quat_from_euler(roll=roll, pitch=pitch, yaw=yaw), _canon(_from_scipy(r.as_quat())), rtol=0, atol=TOL)
    got = att.euler_from_dcm(r.as_matrix())
    ypr = r.as_euler("ZYX")
    for k, angle in enumerate((yaw, pitch, roll)):
        np.testing.assert_allclose(ypr[:, k], angle, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got[0], roll, rtol=0, atol=1e-9)  # conditioning ~1/cos(pitch) <= 1e3
    np.testing.assert_allclose(got[1], pitch, rtol=0, atol=TOL)
    np.testing.assert_allclose(got[2], yaw, rtol=0, atol=1e-9)
    q_got = att.euler_from_quat(_from_scipy(r.as_quat()))
    for a, b in zip(q_got, got):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


def test_euler_sequence_is_explicit_rz_ry_rx() -> None:
    roll, pitch, yaw = 0.3, -0.4, 2.0
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    np.testing.assert_allclose(att.dcm_from_euler(roll=roll, pitch=pitch, yaw=yaw), rz @ ry @ rx, rtol=0, atol=1e-15)


def test_multiply_and_rotate_match_scipy() -> None:
    p, q = QUATS[:100], QUATS[100:]
    pq = att.quat_multiply(p, q)
    expect = (Rotation.from_quat(_to_scipy(p)) * Rotation.from_quat(_to_scipy(q))).as_quat()
    np.testing.assert_allclose(_canon(pq), _canon(_from_scipy(expect)), rtol=0, atol=TOL)
    v = RNG.normal(size=(100, 3))
    np.testing.assert_allclose(att.quat_rotate(q, v), Rotation.from_quat(_to_scipy(q)).apply(v), rtol=0, atol=TOL)
    # composition order: q_ab = q_an ⊗ q_nb  <=>  c_ab = c_an @ c_nb
    np.testing.assert_allclose(att.dcm_from_quat(pq), att.dcm_from_quat(p) @ att.dcm_from_quat(q), rtol=0, atol=TOL)


def test_hamilton_not_jpl() -> None:
    i, j, k = np.eye(4)[1], np.eye(4)[2], np.eye(4)[3]
    np.testing.assert_array_equal(att.quat_multiply(i, j), k)


def test_conjugate_and_normalize() -> None:
    q = QUATS[:10]
    np.testing.assert_array_equal(att.quat_conjugate(q), q * [1, -1, -1, -1])
    ident = att.quat_multiply(q, att.quat_conjugate(q))
    np.testing.assert_allclose(ident, np.tile([1.0, 0, 0, 0], (10, 1)), rtol=0, atol=TOL)
    np.testing.assert_allclose(att.quat_normalize(3.5 * q), q, rtol=0, atol=1e-15)


# --- hard cases ------------------------------------------------------------------------------


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 1e-3 * (1 - 1e-9), 1e-3 * (1 + 1e-9), 1.0, np.pi - 1e-9, np.pi])
def test_hard_angles_against_closed_form(angle: float) -> None:
    u = np.array([2.0, -1.0, 2.0]) / 3.0
    rv = angle * u
    q = att.quat_from_rotvec(rv)
    np.testing.assert_allclose(q, np.r_[np.cos(angle / 2), u * np.sin(angle / 2)], rtol=0, atol=5e-16)
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    rodrigues = np.eye(3) + np.sin(angle) * k + 2 * np.sin(angle / 2) ** 2 * (k @ k)
    np.testing.assert_allclose(att.dcm_from_rotvec(rv), rodrigues, rtol=0, atol=5e-16)
    for back in (att.rotvec_from_quat(q), att.rotvec_from_dcm(rodrigues), att.rotvec_from_quat(-q)):
        err = np.abs(back - rv).max()
        if angle == np.pi:  # u and -u are the same rotation at exactly pi
            err = min(err, np.abs(back + rv).max())
        assert err <= 1e-15 * max(angle, 1.0), (angle, back)


@pytest.mark.parametrize("pitch", [np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9])
def test_gimbal_lock_decomposition_reproduces_dcm(pitch: float) -> None:
    roll = np.array([0.4, -2.9, 0.0, 3.0])
    yaw = np.array([-1.1, 3.0, 0.0, 1.0])
    c = Rotation.from_euler("ZYX", np.column_stack([yaw, np.full(4, pitch), roll])).as_matrix()
    r, p, y = att.euler_from_dcm(c)
    assert np.all(np.abs(p) <= np.pi / 2)
    np.testing.assert_allclose(att.dcm_from_euler(roll=r, pitch=p, yaw=y), c, rtol=0, atol=TOL)


# --- Bortz rate -------------------------------------------------------------------------------


def _numeric_bortz(rho: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Central difference (plus one Richardson step) of rho(t+h) = log(exp(rho) exp(omega h)),
    composed with SciPy."""

    def compose(h: float) -> np.ndarray:
        return (Rotation.from_rotvec(rho) * Rotation.from_rotvec(omega * h)).as_rotvec()

    def d(h: float) -> np.ndarray:
        return (compose(h) - compose(-h)) / (2 * h)

    return (4 * d(5e-4) - d(1e-3)) / 3


@pytest.mark.parametrize("norm", [0.0, 1e-9, 1e-5, 0.1 * (1 - 1e-6), 0.1 * (1 + 1e-6), 0.5, np.pi / 2, 2.0, 3.0])
def test_bortz_rate_against_numerical_differentiation(norm: float) -> None:
    omega = np.array([0.3, -0.5, 0.8])
    rho = norm * np.array([-2.0, 1.0, 2.0]) / 3.0
    expect = _numeric_bortz(rho, omega)
    got = att.bortz_rate(rho, omega)
    assert got.shape == (3,)
    assert np.linalg.norm(got - expect) <= 1e-8 * np.linalg.norm(expect)


def test_bortz_rate_refuses_two_pi() -> None:
    with pytest.raises(ValueError, match=r"`rho`.*2 pi"):
        att.bortz_rate([2 * np.pi, 0, 0], [0, 1, 0])


# --- shapes and broadcasting ------------------------------------------------------------------


def test_single_in_single_out() -> None:
    assert att.dcm_from_euler(roll=0.1, pitch=0.2, yaw=0.3).shape == (3, 3)
    assert att.quat_from_euler(roll=0.1, pitch=0.2, yaw=0.3).shape == (4,)
    r, p, y = att.euler_from_dcm(np.eye(3))
    assert all(isinstance(a, float) for a in (r, p, y))
    assert all(isinstance(a, float) for a in att.euler_from_quat([1.0, 0, 0, 0]))
    assert att.quat_from_dcm(np.eye(3)).shape == (4,)
    assert att.rotvec_from_dcm(np.eye(3)).shape == (3,)
    assert att.quat_multiply([1.0, 0, 0, 0], [1.0, 0, 0, 0]).shape == (4,)


def test_broadcasting_over_leading_dimensions() -> None:
    p = _random_quats(5).reshape(5, 1, 4)
    q = _random_quats(3)
    pq = att.quat_multiply(p, q)
    assert pq.shape == (5, 3, 4)
    np.testing.assert_allclose(pq[4, 2], att.quat_multiply(p[4, 0], q[2]), rtol=0, atol=0)
    c = att.dcm_from_euler(roll=0.1, pitch=np.zeros((2, 3)), yaw=np.array([0.0, 1.0, 2.0]))
    assert c.shape == (2, 3, 3, 3)
    np.testing.assert_array_equal(c[1, 2], att.dcm_from_euler(roll=0.1, pitch=0.0, yaw=2.0))
    r, p_, y = att.euler_from_dcm(c)
    assert r.shape == p_.shape == y.shape == (2, 3)
    assert att.quat_rotate(q[0], np.ones((7, 3))).shape == (7, 3)
    assert att.bortz_rate(np.zeros((4, 1, 3)), np.ones((2, 3))).shape == (4, 2, 3)
    assert att.dcm_from_quat(np.tile(q, (2, 1, 1))).shape == (2, 3, 3, 3)
    assert att.quat_from_rotvec(np.zeros((0, 3))).shape == (0, 4)


# --- errors name the argument and the expected shape ------------------------------------------


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: att.dcm_from_quat(np.zeros(3)), r"`q` must have shape \(\.\.\., 4\), got \(3,\)"),
        (lambda: att.quat_from_dcm(np.zeros((2, 3))), r"`c` must have shape \(\.\.\., 3, 3\), got \(2, 3\)"),
        (lambda: att.euler_from_dcm(np.zeros(9)), r"`c_nb` must have shape \(\.\.\., 3, 3\)"),
        (lambda: att.quat_from_rotvec([[0.0, 1.0]]), r"`rv` must have shape \(\.\.\., 3\), got \(1, 2\)"),
        (lambda: att.quat_rotate([1.0, 0, 0, 0], [1.0, 2.0]), r"`v` must have shape \(\.\.\., 3\)"),
        (lambda: att.bortz_rate([0.0, 0, 0], [np.nan, 0, 0]), r"`omega` must be finite"),
        (lambda: att.quat_multiply(np.zeros((2, 4)), np.zeros((3, 4))), r"`p`.*`q`.*broadcast"),
        (lambda: att.dcm_from_euler(roll=[0.0, 1.0], pitch=[0.0, 1.0, 2.0], yaw=0.0), r"`roll`, `pitch` and `yaw` must broadcast"),
        (lambda: att.dcm_from_euler(roll=0.0, pitch=np.inf, yaw=0.0), r"`pitch` must be finite"),
        (lambda: att.dcm_from_quat([1.1, 0, 0, 0]), r"`q`.*unit quaternion"),
        (lambda: att.rotvec_from_quat([[1.0, 0, 0, 0], [0.5, 0, 0, 0]]), r"`q`.*row 1.*unit quaternion"),
        (lambda: att.quat_rotate([0.0, 0, 0, 2.0], [1.0, 0, 0]), r"`q`.*unit quaternion"),
        (lambda: att.euler_from_quat([1.0, 2e-3, 0, 0]), r"`q`.*unit quaternion"),
        (lambda: att.quat_from_dcm(np.eye(3) * 1.01), r"`c`.*rotation matrix"),
        (lambda: att.rotvec_from_dcm(np.diag([1.0, 1.0, -1.0])), r"`c`.*det"),
        (lambda: att.euler_from_dcm(np.eye(3) + 1e-5), r"`c_nb`.*rotation matrix"),
        (lambda: att.quat_normalize([0.0, 0, 0, 0]), r"`q`.*norm 0"),
    ],
)
def test_bad_input_raises_value_error_naming_argument(call, pattern: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=pattern):
        call()


def test_wrong_dtype_raises_type_error() -> None:
    with pytest.raises(TypeError, match="`q`"):
        att.dcm_from_quat(["a", "b", "c", "d"])
    with pytest.raises(TypeError, match="`rv`"):
        att.quat_from_rotvec(np.array([1j, 0, 0]))


def test_unit_tolerance_boundary() -> None:
    # within 1e-6 of unit length: renormalized silently
    c = att.dcm_from_quat([1.0 + 0.9e-6, 0, 0, 0])
    np.testing.assert_array_equal(c, np.eye(3))
    with pytest.raises(ValueError, match="`q`"):
        att.dcm_from_quat([1.0 + 1.1e-6, 0, 0, 0])
    m = np.eye(3)
    m[0, 1] = 0.9e-6
    att.quat_from_dcm(m)
    m[0, 1] = 1.1e-6
    with pytest.raises(ValueError, match="`c`"):
        att.quat_from_dcm(m)


def test_row_major_layout_of_dcms() -> None:
    """NumPy is row-major, nalgebra column-major: a non-symmetric DCM must not come back transposed."""
    c = Rotation.from_euler("ZYX", [1.2, 0.3, -0.4]).as_matrix()
    assert abs(c[0, 1] - c[1, 0]) > 0.1
    np.testing.assert_allclose(att.dcm_from_euler(roll=-0.4, pitch=0.3, yaw=1.2), c, rtol=0, atol=TOL)
    np.testing.assert_allclose(att.dcm_from_quat(att.quat_from_dcm(c)), c, rtol=0, atol=TOL)
    # non-contiguous (transposed view) input is copied, not misread
    ct = np.asfortranarray(c)
    np.testing.assert_allclose(att.quat_from_dcm(ct), att.quat_from_dcm(c), rtol=0, atol=0)


# --- hypothesis properties --------------------------------------------------------------------

finite = st.floats(-1.0, 1.0, allow_nan=False)
quat_st = arrays(np.float64, 4, elements=finite).filter(lambda q: np.linalg.norm(q) > 0.1).map(lambda q: q / np.linalg.norm(q))
rotvec_st = arrays(np.float64, 3, elements=st.floats(-1.8, 1.8, allow_nan=False)).filter(lambda v: np.linalg.norm(v) < np.pi - 1e-6)


@settings(max_examples=200, deadline=None)
@given(quat_st)
def test_property_round_trips(q: np.ndarray) -> None:
    c = att.dcm_from_quat(q)
    np.testing.assert_allclose(c.T @ c, np.eye(3), rtol=0, atol=TOL)
    assert abs(np.linalg.det(c) - 1.0) < TOL
    _assert_same_rotation(att.quat_from_dcm(c), q)
    assert att.quat_from_dcm(c)[0] >= 0
    rv = att.rotvec_from_quat(q)
    assert np.linalg.norm(rv) <= np.pi + 1e-15
    np.testing.assert_allclose(att.dcm_from_rotvec(rv), c, rtol=0, atol=TOL)  # exp(log R) = R
    rv_c = att.rotvec_from_dcm(c)
    err = np.abs(rv_c - rv).max()
    if np.pi - np.linalg.norm(rv) < 1e-9:  # at angle pi, rv and -rv are the same rotation
        err = min(err, np.abs(rv_c + rv).max())
    assert err <= TOL, (rv_c, rv)
    r, p, y = att.euler_from_quat(q)
    np.testing.assert_allclose(att.dcm_from_euler(roll=r, pitch=p, yaw=y), c, rtol=0, atol=TOL)
    _assert_same_rotation(att.quat_from_euler(roll=r, pitch=p, yaw=y), q)


@settings(max_examples=200, deadline=None)
@given(rotvec_st)
def test_property_log_exp(rv: np.ndarray) -> None:
    np.testing.assert_allclose(att.rotvec_from_quat(att.quat_from_rotvec(rv)), rv, rtol=0, atol=TOL)
    np.testing.assert_allclose(att.rotvec_from_dcm(att.dcm_from_rotvec(rv)), rv, rtol=0, atol=TOL)


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, (5, 4), elements=finite).filter(lambda a: np.all(np.linalg.norm(a, axis=1) > 0.1)))
def test_property_batch_equals_singles(a: np.ndarray) -> None:
    q = a / np.linalg.norm(a, axis=1, keepdims=True)
    batch = att.dcm_from_quat(q)
    for k in range(5):
        np.testing.assert_array_equal(batch[k], att.dcm_from_quat(q[k]))
    pq = att.quat_multiply(q, q[::-1])
    for k in range(5):
        np.testing.assert_array_equal(pq[k], att.quat_multiply(q[k], q[4 - k]))
