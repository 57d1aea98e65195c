"""Attitude algebra: rotation vectors, unit quaternions, direction cosine matrices and Euler
angles, with every conversion, and the Bortz rotation-vector rate (seed §3.7.5, Eqs. 3.29-3.30).

Conventions (the same in every function; see ``docs/attitude.md``):

- A DCM ``c_nb`` maps body vectors into NED: ``v_n = c_nb @ v_b``.
- A quaternion ``q_nb = [q0, q1, q2, q3]`` is Hamilton, **scalar first**, and the same rotation:
  ``v_n = q_nb ⊗ v_b ⊗ q_nb*``. Products compose like DCMs: ``q_ab = q_an ⊗ q_nb``.
  SciPy's ``Rotation.as_quat()`` (and Eigen) store the scalar LAST: ``[q1, q2, q3, q0]``.
- A rotation vector ``rv = θ u`` (rad) rotates by ``θ = |rv|`` about ``u``:
  ``c = exp([rv×])``. Logarithms return ``θ ≤ π``.
- Euler angles are intrinsic Z-Y-X (yaw, then pitch, then roll) producing
  ``c_nb = Rz(yaw) @ Ry(pitch) @ Rx(roll)``; SciPy equivalent:
  ``Rotation.from_euler('ZYX', [yaw, pitch, roll])``. Always passed by keyword.
- All angles in rad, all arrays float64. Leading dimensions broadcast; a single rotation in
  gives a single rotation out.

Input checks: wrong shape or dtype, NaN or inf raise ``ValueError``/``TypeError`` naming the
argument and the expected shape. A quaternion that is used as a rotation must be unit length
within ``UNIT_TOLERANCE = 1e-6`` (``| |q| - 1 | <= 1e-6``; it is then renormalized silently);
a DCM must be orthonormal within 1e-6 (``max |c.T @ c - I| <= 1e-6``) with ``det = +1``.
Anything worse is refused with a ``ValueError`` naming the argument.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from schuler import _core
from schuler._validate import FloatArray, as_array, broadcast_rows

__all__ = [
    "UNIT_TOLERANCE",
    "bortz_rate",
    "dcm_from_euler",
    "dcm_from_quat",
    "dcm_from_rotvec",
    "euler_from_dcm",
    "euler_from_quat",
    "quat_conjugate",
    "quat_from_dcm",
    "quat_from_euler",
    "quat_from_rotvec",
    "quat_multiply",
    "quat_normalize",
    "quat_rotate",
    "rotvec_from_dcm",
    "rotvec_from_quat",
]

#: Tolerance on the unit length of input quaternions and the orthonormality of input DCMs
#: (enforced by the Rust core, ``schuler::attitude::UNIT_TOLERANCE``).
UNIT_TOLERANCE = 1e-6

_Q = (4,)
_V = (3,)
_C = (3, 3)

Angles = tuple[Any, Any, Any]


def _unary(fn: Any, name: str, value: ArrayLike, trailing: tuple[int, ...], out: tuple[int, ...]) -> FloatArray:
    """Checks ``value`` (..., *trailing), calls ``fn`` once on the flattened rows, reshapes to (..., *out)."""
    arr = as_array(name, value, trailing)
    lead, (rows,) = broadcast_rows(arr, trailing=(trailing,))
    res: FloatArray = fn(rows.reshape(rows.shape[0], int(np.prod(trailing))))
    return res.reshape(lead + out)


def _binary(
    fn: Any, a: tuple[str, ArrayLike, tuple[int, ...]], b: tuple[str, ArrayLike, tuple[int, ...]], out: tuple[int, ...]
) -> FloatArray:
    xa = as_array(a[0], a[1], a[2])
    xb = as_array(b[0], b[1], b[2])
    try:
        lead, (ra, rb) = broadcast_rows(xa, xb, trailing=(a[2], b[2]))
    except ValueError:
        raise ValueError(
            f"`{a[0]}` (shape {xa.shape}) and `{b[0]}` (shape {xb.shape}) must broadcast over their "
            f"leading dimensions (trailing shapes {a[2]} and {b[2]})"
        ) from None
    res: FloatArray = fn(ra, rb)
    return res.reshape(lead + out)


def _euler_rows(roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> tuple[tuple[int, ...], list[FloatArray]]:
    arrs = [as_array(n, v) for n, v in (("roll", roll), ("pitch", pitch), ("yaw", yaw))]
    try:
        return broadcast_rows(*arrs, trailing=((), (), ()))
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in arrs)
        raise ValueError(f"`roll`, `pitch` and `yaw` must broadcast together, got shapes {shapes}") from None


def _angles_out(lead: tuple[int, ...], r: FloatArray, p: FloatArray, y: FloatArray) -> Angles:
    if lead == ():
        return float(r[0]), float(p[0]), float(y[0])
    return r.reshape(lead), p.reshape(lead), y.reshape(lead)


def dcm_from_euler(*, roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> FloatArray:
    """DCM ``c_nb`` of intrinsic Z-Y-X Euler angles.

    ``c_nb = Rz(yaw) @ Ry(pitch) @ Rx(roll)``, so that ``v_n = c_nb @ v_b`` (SciPy:
    ``Rotation.from_euler('ZYX', [yaw, pitch, roll]).as_matrix()``).

    Parameters
    ----------
    roll, pitch, yaw : array_like, shape (...), rad
        Keyword-only; broadcast together.

    Returns
    -------
    c_nb : ndarray, shape (..., 3, 3)
    """
    lead, (r, p, y) = _euler_rows(roll, pitch, yaw)
    res: FloatArray = _core.dcm_from_euler(r, p, y)
    return res.reshape(lead + _C)


def euler_from_dcm(c_nb: ArrayLike) -> Angles:
    """Intrinsic Z-Y-X Euler angles of a DCM ``c_nb`` (``v_n = c_nb @ v_b``).

    Inverse of :func:`dcm_from_euler`: ``c_nb = Rz(yaw) @ Ry(pitch) @ Rx(roll)``. At gimbal lock
    (pitch = ±π/2) yaw is taken from the first column and roll solved consistently with it, so
    the angles always reproduce ``c_nb``.

    Parameters
    ----------
    c_nb : array_like, shape (..., 3, 3)
        Orthonormal within 1e-6 with det +1, else ``ValueError``.

    Returns
    -------
    roll, pitch, yaw : ndarray, shape (...), rad (python floats for a single matrix)
        roll and yaw in (-π, π], pitch in [-π/2, π/2].
    """
    arr = as_array("c_nb", c_nb, _C)
    lead, (rows,) = broadcast_rows(arr, trailing=(_C,))
    r, p, y = _core.euler_from_dcm(rows.reshape(-1, 9))
    return _angles_out(lead, r, p, y)


def quat_from_euler(*, roll: ArrayLike, pitch: ArrayLike, yaw: ArrayLike) -> FloatArray:
    """Quaternion ``q_nb`` (scalar first) of intrinsic Z-Y-X Euler angles.

    ``q_nb = qz(yaw) ⊗ qy(pitch) ⊗ qx(roll)``, the rotation of
    ``c_nb = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (``v_n = q_nb ⊗ v_b ⊗ q_nb*``), returned with
    ``q0 >= 0``. SciPy's ``as_quat()`` is scalar LAST.

    Parameters
    ----------
    roll, pitch, yaw : array_like, shape (...), rad
        Keyword-only; broadcast together.

    Returns
    -------
    q_nb : ndarray, shape (..., 4), ``[q0, q1, q2, q3]``
    """
    lead, (r, p, y) = _euler_rows(roll, pitch, yaw)
    res: FloatArray = _core.quat_from_euler(r, p, y)
    return res.reshape(lead + _Q)


def euler_from_quat(q: ArrayLike) -> Angles:
    """Intrinsic Z-Y-X Euler angles of a unit quaternion ``q_nb`` (scalar first).

    ``v_n = q_nb ⊗ v_b ⊗ q_nb*`` and ``c_nb = Rz(yaw) @ Ry(pitch) @ Rx(roll)``; computed
    through the DCM, so gimbal lock is handled as in :func:`euler_from_dcm`.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        ``[q0, q1, q2, q3]`` (SciPy order is scalar LAST); unit within 1e-6.

    Returns
    -------
    roll, pitch, yaw : ndarray, shape (...), rad (python floats for a single quaternion)
    """
    arr = as_array("q", q, _Q)
    lead, (rows,) = broadcast_rows(arr, trailing=(_Q,))
    r, p, y = _core.euler_from_quat(rows)
    return _angles_out(lead, r, p, y)


def quat_from_dcm(c: ArrayLike) -> FloatArray:
    """Unit quaternion (scalar first, ``q0 >= 0``) of a DCM, by Shepperd's largest-pivot method.

    For ``c = c_nb`` (``v_n = c_nb @ v_b``) the result is ``q_nb`` with
    ``v_n = q_nb ⊗ v_b ⊗ q_nb*``. SciPy's ``as_quat()`` is scalar LAST.

    Parameters
    ----------
    c : array_like, shape (..., 3, 3)
        Orthonormal within 1e-6 with det +1, else ``ValueError``.

    Returns
    -------
    q : ndarray, shape (..., 4), ``[q0, q1, q2, q3]``
    """
    return _unary(_core.quat_from_dcm, "c", c, _C, _Q)


def dcm_from_quat(q: ArrayLike) -> FloatArray:
    """DCM of a unit quaternion (scalar first): ``c @ v = q ⊗ v ⊗ q*``.

    For ``q = q_nb`` the result is ``c_nb`` with ``v_n = c_nb @ v_b``:
    ``c_nb = (q0² - |q_v|²) I + 2 q_v q_vᵀ + 2 q0 [q_v×]`` (seed Eq. 3.41 prints the transpose).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        ``[q0, q1, q2, q3]`` (SciPy order is scalar LAST); unit within 1e-6.

    Returns
    -------
    c : ndarray, shape (..., 3, 3)
    """
    return _unary(_core.dcm_from_quat, "q", q, _Q, _C)


def quat_from_rotvec(rv: ArrayLike) -> FloatArray:
    """Exponential map: unit quaternion ``[cos(θ/2), u sin(θ/2)]`` of a rotation vector ``rv = θ u``.

    Exact at θ = 0 (series below 1e-3 rad). With ``rv`` turning n into b, the result is
    ``q_nb`` (``v_n = q_nb ⊗ v_b ⊗ q_nb*``, ``v_n = c_nb @ v_b``). Scalar first; SciPy's
    ``as_quat()`` is scalar LAST.

    Parameters
    ----------
    rv : array_like, shape (..., 3), rad

    Returns
    -------
    q : ndarray, shape (..., 4), ``[q0, q1, q2, q3]``
    """
    return _unary(_core.quat_from_rotvec, "rv", rv, _V, _Q)


def rotvec_from_quat(q: ArrayLike) -> FloatArray:
    """Logarithm map: rotation vector (rad, angle in [0, π]) of a unit quaternion (scalar first).

    ``q`` and ``-q`` give the same vector (the one with angle ≤ π); the axis stays accurate at
    angles near π. Frames as in :func:`quat_from_rotvec` (``v_n = c_nb @ v_b``).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        ``[q0, q1, q2, q3]`` (SciPy order is scalar LAST); unit within 1e-6.

    Returns
    -------
    rv : ndarray, shape (..., 3), rad
    """
    return _unary(_core.rotvec_from_quat, "q", q, _Q, _V)


def dcm_from_rotvec(rv: ArrayLike) -> FloatArray:
    """DCM ``exp([rv×]) = I + sin θ [u×] + (1 - cos θ) [u×]²`` of a rotation vector ``rv = θ u``.

    With ``rv`` turning n into b the result is ``c_nb`` (``v_n = c_nb @ v_b``). Exact at
    θ = 0 (series below 1e-3 rad).

    Parameters
    ----------
    rv : array_like, shape (..., 3), rad

    Returns
    -------
    c : ndarray, shape (..., 3, 3)
    """
    return _unary(_core.dcm_from_rotvec, "rv", rv, _V, _C)


def rotvec_from_dcm(c: ArrayLike) -> FloatArray:
    """Logarithm of a DCM: rotation vector (rad, angle in [0, π]), accurate near π.

    Inverse of :func:`dcm_from_rotvec` (``v_n = c_nb @ v_b``); computed through the
    Shepperd quaternion.

    Parameters
    ----------
    c : array_like, shape (..., 3, 3)
        Orthonormal within 1e-6 with det +1, else ``ValueError``.

    Returns
    -------
    rv : ndarray, shape (..., 3), rad
    """
    return _unary(_core.rotvec_from_dcm, "c", c, _C, _V)


def quat_multiply(p: ArrayLike, q: ArrayLike) -> FloatArray:
    """Hamilton product ``p ⊗ q`` (scalar first), broadcasting over leading dimensions.

    Composes like DCMs: ``q_ab = quat_multiply(q_an, q_nb)`` ⇔ ``c_ab = c_an @ c_nb``
    (``v_a = q_ab ⊗ v_b ⊗ q_ab*``). Plain quaternion algebra: no unit-norm requirement.
    SciPy stores scalar LAST.

    Parameters
    ----------
    p, q : array_like, shape (..., 4)
        ``[q0, q1, q2, q3]``.

    Returns
    -------
    pq : ndarray, shape (..., 4)
    """
    return _binary(_core.quat_multiply, ("p", p, _Q), ("q", q, _Q), _Q)


def quat_conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``[q0, -q1, -q2, -q3]``; for a unit ``q_nb`` it is ``q_bn`` (``v_b = q_bn ⊗ v_n ⊗ q_bn*``).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Scalar first (SciPy order is scalar LAST); any finite quaternion.

    Returns
    -------
    q_conj : ndarray, shape (..., 4)
    """
    return _unary(_core.quat_conjugate, "q", q, _Q, _Q)


def quat_normalize(q: ArrayLike) -> FloatArray:
    """``q / |q|`` (scalar first; same rotation, ``v_n = q ⊗ v_b ⊗ q*``); zero norm raises ``ValueError``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Any finite, nonzero quaternion (no tolerance applies here).

    Returns
    -------
    q_unit : ndarray, shape (..., 4)
    """
    return _unary(_core.quat_normalize, "q", q, _Q, _Q)


def quat_rotate(q: ArrayLike, v: ArrayLike) -> FloatArray:
    """Rotates vectors: ``q ⊗ [0, v] ⊗ q*``; with ``q = q_nb`` this is ``v_n = c_nb @ v_b``.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Unit quaternion within 1e-6, scalar first (SciPy order is scalar LAST).
    v : array_like, shape (..., 3)
        Any unit; leading dimensions broadcast with those of ``q``.

    Returns
    -------
    v_rotated : ndarray, shape (..., 3), units of ``v``
    """
    return _binary(_core.quat_rotate, ("q", q, _Q), ("v", v, _V), _V)


def bortz_rate(rho: ArrayLike, omega: ArrayLike) -> FloatArray:
    """Rate of the rotation vector, seed Eq. 3.29: ``rho_dot = omega + f_Bortz(rho, omega)``.

    ``f_Bortz = ½ rho × omega + (1/|rho|²)(1 - |rho| sin|rho| / (2(1 - cos|rho|))) rho × (rho × omega)``
    (Eq. 3.30; series below |rho| = 0.1 rad, coefficient → 1/12). Here ``c_nb = exp([rho×])``
    (``v_n = c_nb @ v_b``) turns with the body-frame rate ``omega = w_nb_b``
    (``d/dt c_nb = c_nb [omega×]``). Valid for ``|rho| < 2π`` (the true singularity; the seed's
    Eq. 3.31 bound π/2 is only conservative); ``|rho| >= 2π`` raises ``ValueError``.

    Parameters
    ----------
    rho : array_like, shape (..., 3), rad
    omega : array_like, shape (..., 3), rad/s
        Leading dimensions broadcast.

    Returns
    -------
    rho_dot : ndarray, shape (..., 3), rad/s
    """
    return _binary(_core.bortz_rate, ("rho", rho, _V), ("omega", omega, _V), _V)
