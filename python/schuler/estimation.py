"""The estimation core's filter and smoother: a Kalman filter over a state of any size, driven by
given transition matrices ``phi`` and discrete process noise ``q_d``, with measurements given as
``(z, H, R)`` (or from the measurement models below); the RTS smoother; a UD-factorized filter;
and a batch run over a whole record in one call (GIL released).

Conventions (``docs/kalman.md``, ``docs/conventions.md``): the error state is
``x = [dr_n (3) m NED = r_est - r_true, dv_n (3) m/s = v_est - v_true, phi (3) rad with
c_nb_true = exp([phi x]) c_nb_est, sensor-error blocks...]`` (indices 0..3, 3..6, 6..9). Every
measurement model returns ``z ~ H x + v``: ``predicted - measured`` for position, velocity, height
and ZUPT, the rotation from estimated to measured for attitude and heading. Matrices are
row-major NumPy arrays, float64.

- :class:`KalmanFilter` -- streaming: :meth:`~KalmanFilter.predict`,
  :meth:`~KalmanFilter.update` (Joseph form), :meth:`~KalmanFilter.update_sequential` (scalar
  updates for a diagonal ``R``, same numbers), NIS gating, closed/open loop, history + smoother.
- :func:`run_filter` -- the same filter over a whole record (``phi_seq`` (N, n, n), ``qd_seq``
  (N, n, n) or (n, n), measurements attached to epochs), optionally accumulating the transitions
  between measurement epochs (``accumulate="simpson"``).
- :func:`rts_smooth` -- fixed-interval Rauch-Tung-Striebel smoother of a stored history.
- :class:`UdFilter` -- Bierman/Thornton UD filter for badly conditioned problems.
- measurement models: :func:`position_measurement`, :func:`velocity_measurement`,
  :func:`attitude_measurement`, :func:`zupt_measurement`, :func:`heading_measurement`,
  :func:`height_measurement`; each returns a :class:`Measurement` ``(z, H, R)``, so
  ``kf.update(*position_measurement(nav, lla, sigma, n_states=kf.n), t=t)`` applies it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, NamedTuple, Optional, Sequence

import numpy as np

from schuler import _core
from schuler._validate import FloatArray, as_array

__all__ = [
    "FilterHistory",
    "FilterRun",
    "KalmanFilter",
    "Measurement",
    "NisHistory",
    "Rejection",
    "Smoothed",
    "UdFilter",
    "UpdateResult",
    "attitude_measurement",
    "chi2_quantile",
    "heading_measurement",
    "height_measurement",
    "position_measurement",
    "rts_smooth",
    "run_filter",
    "velocity_measurement",
    "zupt_measurement",
]


def _c(a: FloatArray) -> FloatArray:
    return np.ascontiguousarray(a, dtype=np.float64)


def _vec(name: str, value: Any, n: Optional[int] = None) -> FloatArray:
    a = as_array(name, value, finite=False)
    if a.ndim != 1 or (n is not None and a.shape[0] != n):
        raise ValueError(f"`{name}` must have shape ({n if n is not None else 'm'},), got {a.shape}")
    return _c(a)


def _mat(name: str, value: Any, shape: Optional[tuple[int, int]] = None) -> FloatArray:
    a = as_array(name, value, finite=False)
    if a.ndim != 2 or (shape is not None and a.shape != shape):
        want = shape if shape is not None else "(m, k)"
        raise ValueError(f"`{name}` must have shape {want}, got {a.shape}")
    return _c(a)


@dataclass(frozen=True)
class UpdateResult:
    """What one update did: ``accepted`` (False if the NIS gate refused it), ``nis``
    (``nu^T S^-1 nu``), ``threshold`` (the gate's chi-square quantile or None) and, in closed loop,
    ``correction`` (n,) -- the estimated error to remove from the navigator (x was reset to 0)."""

    accepted: bool
    nis: float
    threshold: Optional[float]
    correction: Optional[FloatArray]


@dataclass(frozen=True)
class Rejection:
    """A measurement refused by the NIS gate: time (s), NIS, threshold, label, update number."""

    t: float
    nis: float
    threshold: float
    label: str
    index: int


@dataclass(frozen=True)
class NisHistory:
    """NIS of every update: ``t`` (k,) s, ``nis`` (k,), ``dof`` (k,), ``accepted`` (k,), ``label``."""

    t: FloatArray
    nis: FloatArray
    dof: np.ndarray
    accepted: np.ndarray
    label: list[str]


@dataclass(frozen=True)
class FilterHistory:
    """Stored epochs: ``t`` (N,), ``phi`` (N, n, n) (Phi into each epoch; identity for row 0),
    prior and posterior ``x_prior``, ``x_post`` (N, n) and ``p_prior``, ``p_post`` (N, n, n)."""

    t: FloatArray
    phi: FloatArray
    x_prior: FloatArray
    p_prior: FloatArray
    x_post: FloatArray
    p_post: FloatArray


@dataclass(frozen=True)
class Smoothed:
    """RTS-smoothed states ``x`` (N, n) and covariances ``p`` (N, n, n) at times ``t`` (N,)."""

    t: FloatArray
    x: FloatArray
    p: FloatArray


class KalmanFilter:
    """Kalman filter over ``n`` states (``docs/kalman.md``).

    Parameters
    ----------
    x0 : (n,) initial state; P0 : (n, n) symmetric positive definite initial covariance.
    t0 : initial time, s. Times never run backwards: a prediction or measurement earlier than
        the filter time is refused; an update moves the clock to its time.
    feedback : ``"open"`` (x carries the estimate) or ``"closed"`` (each applied update returns
        its estimate as ``correction`` and resets x to 0).
    gate_probability : NIS gate, e.g. 0.999: a measurement whose NIS exceeds the chi-square
        quantile of this probability (dof = len(z)) is not applied and is listed in
        :attr:`rejected`. None: no gate.
    history : store prior/posterior/Phi per epoch for :meth:`smooth` (memory grows with the
        epochs; off, the memory is fixed apart from one NIS record per update).
    form : ``"joseph"`` (default) or ``"plain"`` (``P = (I - KH) P``; only for comparison).
    """

    def __init__(
        self,
        x0: Any,
        P0: Any,
        *,
        t0: float = 0.0,
        feedback: str = "open",
        gate_probability: Optional[float] = None,
        history: bool = False,
        form: str = "joseph",
    ) -> None:
        x = _vec("x0", x0)
        n = x.shape[0]
        p = _mat("P0", P0, (n, n))
        self._kf = _core._KalmanFilter(float(t0), x, p, feedback=feedback, gate_probability=gate_probability, history=history, form=form)

    @property
    def n(self) -> int:
        """Number of states."""
        return self._kf.n

    @property
    def x(self) -> FloatArray:
        """State estimate (n,)."""
        return self._kf.x

    @property
    def P(self) -> FloatArray:
        """Covariance (n, n)."""
        return self._kf.P

    @property
    def t(self) -> float:
        """Filter time, s."""
        return self._kf.t

    def predict(self, phi: Any, q_d: Any, *, t: Optional[float] = None) -> None:
        """``x = phi x``, ``P = phi P phi^T + q_d`` (both (n, n)); ``t`` the time at the end of the
        interval (s, >= the filter time; None keeps the clock)."""
        n = self.n
        self._kf.predict(_mat("phi", phi, (n, n)), _mat("q_d", q_d, (n, n)), None if t is None else float(t))

    def update(self, z: Any, H: Any, R: Any, *, t: Optional[float] = None, label: str = "") -> UpdateResult:
        """Joseph-form update with ``z`` (m,) ~ ``H`` (m, n) x + v, ``v ~ N(0, R)`` (m, m)."""
        d = self._kf.update(self.t if t is None else float(t), _vec("z", z), _mat("H", H), _mat("R", R), label)
        return UpdateResult(**d)

    def update_sequential(self, z: Any, H: Any, r_diag: Any, *, t: Optional[float] = None, label: str = "") -> UpdateResult:
        """Scalar updates for ``R = diag(r_diag)``: the numbers of :meth:`update`, O(m n^2)."""
        d = self._kf.update_sequential(self.t if t is None else float(t), _vec("z", z), _mat("H", H), _vec("r_diag", r_diag), label)
        return UpdateResult(**d)

    @property
    def nis(self) -> NisHistory:
        """NIS of every update so far."""
        d = self._kf.nis()
        return NisHistory(t=d["t"], nis=d["nis"], dof=np.asarray(d["dof"], dtype=np.int64), accepted=np.asarray(d["accepted"], dtype=bool), label=list(d["label"]))

    @property
    def rejected(self) -> list[Rejection]:
        """Measurements refused by the NIS gate."""
        return [Rejection(**r) for r in self._kf.rejected()]

    def history(self) -> FilterHistory:
        """The stored epochs (empty arrays without ``history=True``)."""
        return FilterHistory(**self._kf.history())

    def smooth(self) -> Smoothed:
        """RTS smoothing of the stored history (needs ``history=True``)."""
        return Smoothed(**self._kf.smooth())


def rts_smooth(history: FilterHistory | Mapping[str, Any]) -> Smoothed:
    """Fixed-interval Rauch-Tung-Striebel smoother of a filter history (:meth:`KalmanFilter.history`
    or a mapping with the same keys: ``t`` (N,), ``phi`` (N, n, n), ``x_prior``, ``x_post``
    (N, n), ``p_prior``, ``p_post`` (N, n, n)). Returns the smoothed states and covariances."""
    h = history if isinstance(history, Mapping) else history.__dict__
    arrays = {k: _c(as_array(k, h[k])) for k in ("t", "phi", "x_prior", "p_prior", "x_post", "p_post")}
    return Smoothed(**_core.estimation_rts_smooth(**arrays))


@dataclass(frozen=True)
class FilterRun:
    """Result of :func:`run_filter`: per measurement epoch (after its updates) ``epoch`` (k,),
    ``x_post`` (k, n), ``p_post`` (k, n, n), ``corrections`` (k, n) (closed loop; zeros open);
    the final ``x``, ``P``; ``nis`` and ``rejected``; ``history`` (or None) and ``filter``
    itself (to continue streaming or smooth)."""

    epoch: np.ndarray
    x_post: FloatArray
    p_post: FloatArray
    corrections: FloatArray
    x: FloatArray
    P: FloatArray
    nis: NisHistory
    rejected: list[Rejection]
    history: Optional[FilterHistory]
    filter: KalmanFilter


def run_filter(
    phi_seq: Any,
    qd_seq: Any,
    *,
    x0: Any,
    P0: Any,
    t: Any = None,
    dt: Optional[float] = None,
    t0: float = 0.0,
    meas_epoch: Any = (),
    z: Any = None,
    H: Any = None,
    R: Any = None,
    labels: Optional[Sequence[str]] = None,
    sequential: bool = False,
    accumulate: str = "none",
    feedback: str = "open",
    gate_probability: Optional[float] = None,
    history: bool = False,
) -> FilterRun:
    """A Kalman filter over a whole record in one call (GIL released).

    ``phi_seq`` (N, n, n): transition of each prediction; ``qd_seq`` (N, n, n) or (n, n) (the same
    for every epoch); ``t`` (N,) time at the end of each prediction, or ``dt`` (s) for
    ``t = t0 + dt * (1..N)``. Measurements: ``meas_epoch`` (k,) -- applied after prediction
    ``meas_epoch[j]`` (0 = at ``t0``, non-decreasing; several per epoch allowed), ``z`` (k, m),
    ``H`` (k, m, n), ``R`` (k, m, m) (only the diagonal with ``sequential=True``).
    ``accumulate="simpson"`` multiplies the transitions between measurement epochs and predicts
    P once per measurement epoch, Simpson's rule for Q (``docs/kalman.md``: faster, P approximate);
    ``"none"`` is exact and gives the streaming filter's numbers.

    The residuals ``z`` of a record are those of the navigation solution without feedback (it
    exists before the run). With ``feedback="closed"`` each is taken relative to the corrected
    navigator, ``z - H s`` with ``s`` the propagated sum of the corrections returned so far, so
    ``corrections[j]`` is what a closed-loop navigator would have been given at ``epoch[j]``.
    """
    x = _vec("x0", x0)
    n = x.shape[0]
    phi = _c(as_array("phi_seq", phi_seq, (n, n), finite=False))  # the core checks NaN/inf (vectorised)
    if phi.ndim != 3:
        raise ValueError(f"`phi_seq` must have shape (N, {n}, {n}), got {phi.shape}")
    big_n = phi.shape[0]
    qd = _c(as_array("qd_seq", qd_seq, (n, n), finite=False))
    if qd.ndim == 2:
        qd = qd[None]
    if qd.ndim != 3 or qd.shape[0] not in (1, big_n):
        raise ValueError(f"`qd_seq` must have shape ({big_n}, {n}, {n}) or ({n}, {n}), got {qd.shape}")
    if t is None:
        if dt is None:
            raise ValueError("give `t` (N,) or `dt` (s)")
        times = float(t0) + float(dt) * np.arange(1, big_n + 1, dtype=np.float64)
    else:
        times = _vec("t", t, big_n)
    epochs = np.asarray(meas_epoch, dtype=np.int64).reshape(-1)
    k = epochs.shape[0]
    if np.any(epochs < 0):
        raise ValueError("`meas_epoch` must be non-negative")
    if k:
        zz = _c(as_array("z", z, finite=False))
        if zz.ndim != 2 or zz.shape[0] != k:
            raise ValueError(f"`z` must have shape ({k}, m), got {zz.shape}")
        m = zz.shape[1]
        hh = _c(as_array("H", H, (m, n), finite=False))
        rr = _c(as_array("R", R, (m, m), finite=False))
        if hh.shape != (k, m, n) or rr.shape != (k, m, m):
            raise ValueError(f"`H` must have shape ({k}, {m}, {n}) and `R` ({k}, {m}, {m}), got {hh.shape} and {rr.shape}")
    else:
        zz, hh, rr = np.zeros((0, 1)), np.zeros((0, 1, n)), np.zeros((0, 1, 1))
    names = [""] * k if labels is None else [str(s) for s in labels]
    f = KalmanFilter(x, P0, t0=t0, feedback=feedback, gate_probability=gate_probability, history=history)
    out = f._kf.run(times, phi, qd, [int(e) for e in epochs], zz, hh, rr, sequential=sequential, accumulate=accumulate, labels=names)
    return FilterRun(
        epoch=np.asarray(out["epoch"], dtype=np.int64),
        x_post=out["x_post"],
        p_post=out["p_post"],
        corrections=out["corrections"],
        x=f.x,
        P=f.P,
        nis=f.nis,
        rejected=f.rejected,
        history=f.history() if history else None,
        filter=f,
    )


class UdFilter:
    """UD-factorized filter ``P = U D U^T`` (Bierman update, Thornton time update); same numbers as
    :class:`KalmanFilter` on well-conditioned problems, positive definite where the covariance
    forms are not (``docs/kalman.md``)."""

    def __init__(self, x0: Any, P0: Any, *, t0: float = 0.0) -> None:
        x = _vec("x0", x0)
        n = x.shape[0]
        self._ud = _core._UdFilter(float(t0), x, _mat("P0", P0, (n, n)))
        self._n = n

    @property
    def x(self) -> FloatArray:
        return self._ud.x

    @property
    def P(self) -> FloatArray:
        return self._ud.P

    @property
    def U(self) -> FloatArray:
        return self._ud.u

    @property
    def D(self) -> FloatArray:
        return self._ud.d

    @property
    def t(self) -> float:
        return self._ud.t

    def predict(self, phi: Any, q_d: Any, *, t: Optional[float] = None) -> None:
        n = self._n
        self._ud.predict(_mat("phi", phi, (n, n)), _mat("q_d", q_d, (n, n)), self.t if t is None else float(t))

    def update(self, z: Any, H: Any, R: Any, *, t: Optional[float] = None) -> None:
        self._ud.update(self.t if t is None else float(t), _vec("z", z), _mat("H", H), _mat("R", R))


def chi2_quantile(probability: float, dof: int) -> float:
    """The ``probability`` quantile of the chi-square distribution with ``dof`` degrees of freedom
    (Wilson-Hilferty start, Newton on the regularized gamma; ~1e-14 relative)."""
    return _core.estimation_chi2_quantile(float(probability), int(dof))


class Measurement(NamedTuple):
    """A linearized measurement: residual ``z`` (m,), ``H`` (m, n), ``R`` (m, m)."""

    z: FloatArray
    H: FloatArray
    R: FloatArray


def _nav(nav: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    def get(key: str) -> Any:
        return nav[key] if isinstance(nav, Mapping) else getattr(nav, key)

    lla = np.array([np.ravel(get(k))[-1] for k in ("lat", "lon", "alt")], dtype=np.float64)
    v = np.asarray(get("v_n"), dtype=np.float64).reshape(-1, 3)[-1]
    q = np.asarray(get("q_nb"), dtype=np.float64).reshape(-1, 4)[-1]
    return _c(lla), _c(v), _c(q)


def _model(kind: str, nav: Any, value: Any, sigma: Any, n_states: int, lever_arm_b: Any = None, w_ib_b: Any = None) -> Measurement:
    lla, v, q = _nav(nav)
    z = np.zeros(3) if lever_arm_b is None else _vec("lever_arm_b", lever_arm_b, 3)
    w = np.zeros(3) if w_ib_b is None else _vec("w_ib_b", w_ib_b, 3)
    val = _c(np.atleast_1d(as_array("value", value)).reshape(-1))
    sig = _c(np.atleast_1d(as_array("sigma", sigma)).reshape(-1))
    return Measurement(*_core.estimation_measurement(kind, lla, v, q, val, sig, _c(z), _c(w), int(n_states)))


def position_measurement(nav: Any, lla: Any, sigma: Any, *, n_states: int, lever_arm_b: Any = None) -> Measurement:
    """Position fix ``lla`` = (lat rad, lon rad, alt m) of the antenna at lever arm ``lever_arm_b``
    (body frame, m) with 1-sigma ``sigma`` (3,) NED m. ``z = (r_est + c_nb l_b) - r_meas`` in NED m,
    ``H = [I, 0, [(c_nb l_b) x]]``. ``nav`` has ``lat, lon, alt, v_n, q_nb`` (a navigator state)."""
    return _model("position", nav, lla, sigma, n_states, lever_arm_b)


def velocity_measurement(nav: Any, v_n: Any, sigma: Any, *, n_states: int, lever_arm_b: Any = None, w_ib_b: Any = None) -> Measurement:
    """Velocity fix ``v_n`` (3,) NED m/s, 1-sigma ``sigma`` (3,) m/s; with a lever arm the sensor
    moves at ``v + c_nb (w_ib_b x l_b)``. ``z = predicted - measured``, ``H = [0, I, [(c_nb (w x l)) x]]``."""
    return _model("velocity", nav, v_n, sigma, n_states, lever_arm_b, w_ib_b)


def attitude_measurement(nav: Any, c_nb: Any, sigma: Any, *, n_states: int) -> Measurement:
    """Attitude fix from a reference ``c_nb`` (3, 3) (``v_n = c_nb v_b``), 1-sigma ``sigma`` (3,)
    rad. ``z = log(c_nb_meas c_nb_est^T)`` (rotation from estimated to measured), ``H = [0, 0, I]``."""
    c = _mat("c_nb", c_nb, (3, 3))
    return _model("attitude", nav, c.reshape(-1), sigma, n_states)


def zupt_measurement(nav: Any, sigma: Any, *, n_states: int) -> Measurement:
    """Zero-velocity update: ``z = v_est``, ``H = [0, I, 0]``, 1-sigma ``sigma`` (3,) m/s."""
    return _model("zupt", nav, np.zeros(0), sigma, n_states)


def heading_measurement(nav: Any, yaw: float, sigma: float, *, n_states: int) -> Measurement:
    """Heading fix ``yaw`` rad (Z-Y-X yaw of c_nb), 1-sigma ``sigma`` rad. ``z = wrap(yaw_meas -
    yaw_est)``, ``H_phi = [cos(yaw) tan(pitch), sin(yaw) tan(pitch), 1]``."""
    return _model("heading", nav, [yaw], [sigma], n_states)


def height_measurement(nav: Any, alt: float, sigma: float, *, n_states: int) -> Measurement:
    """Height fix ``alt`` m (ellipsoidal, up), 1-sigma ``sigma`` m. ``z = alt_est - alt_meas``,
    ``H = [0, 0, -1, 0, ...]`` (dr_n is down)."""
    return _model("height", nav, [alt], [sigma], n_states)
