"""INS performance standards (seed §3.8): CEP, CEP rate, Table 3.2 grades, and the Monte Carlo
of free-inertial runs that measures them.

- :func:`cep` — circular error probable of horizontal error radii: the radius holding half of
  them (§3.8.2), the exact sample median; :func:`cep_gaussian` and :func:`cep_isotropic` give
  the Gaussian approximation for comparison; :func:`cep_over_time` is CEP(t) across runs.
- :func:`horizontal_errors` — [north, east] errors (m) of geodetic positions against the truth.
- :func:`cep_rate` — least-squares slope of CEP(t), through the origin by default, in m/s and
  nmi/h (1 nmi = 1852 m).
- :func:`grade` — "high", "medium" or "low" by the decades of Table 3.2 (nearest decade on a
  log scale, boundaries 10^±0.5 × 1 nmi/h; see ``docs/performance_standards.md``).
- :func:`monte_carlo` — N seeded runs of an IMU error model on one reference trajectory,
  free-inertial with the vertical channel held by a perfect altimeter (the truth height), in
  parallel over processes (or threads, serially, or any executor with ``submit`` such as a
  ``dask.distributed.Client``), with a progress bar; :func:`standards_check` runs it for
  every Table 3.2 preset on the stationary and figure-8 trajectories.

The math (median, fits, classification, error geometry) lives in the Rust core
(``schuler._core.performance_*``).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from schuler import _core
from schuler._validate import FloatArray, as_array, broadcast_rows, check_latitude

__all__ = [
    "cep_normal",
    "NMI",
    "M_S_PER_NMI_H",
    "TABLE_3_2_PRESETS",
    "CepRate",
    "GaussianCep",
    "McTrajectory",
    "MonteCarloResult",
    "cep",
    "cep_over_time",
    "cep_gaussian",
    "cep_isotropic",
    "horizontal_errors",
    "cep_rate",
    "grade",
    "grade_gyro_bias",
    "grade_accel_bias",
    "default_trajectories",
    "monte_carlo",
    "standards_check",
]

#: The SI nautical mile, m.
NMI: float = _core.PERFORMANCE_NMI
#: One nautical mile per hour in m/s (1852/3600).
M_S_PER_NMI_H: float = _core.PERFORMANCE_M_S_PER_NMI_H
#: The IMU presets of Table 3.2, by grade.
TABLE_3_2_PRESETS: dict[str, str] = {"high": "table3.2-high", "medium": "table3.2-medium", "low": "table3.2-low"}


# --------------------------------------------------------------------------------------------
# CEP math (thin wrappers of the core)


def cep(radii: ArrayLike) -> float:
    """CEP (m) of horizontal error radii ``radii`` (n,) m ≥ 0: their sample median, the radius
    with as many errors inside as outside (odd n: the middle radius; even n: the mean of the two
    middle ones)."""
    r = as_array("radii", radii)
    if r.ndim != 1:
        raise ValueError(f"`radii` must have shape (n,), got {r.shape}")
    return float(_core.performance_cep(np.ascontiguousarray(r)))


def cep_over_time(radii: ArrayLike) -> FloatArray:
    """CEP(t) (n_times,) m across Monte Carlo runs: the median over axis 0 of ``radii``
    (n_runs, n_times) m, one row per run on a common time grid."""
    r = as_array("radii", radii)
    if r.ndim != 2:
        raise ValueError(f"`radii` must have shape (n_runs, n_times), got {r.shape}")
    return _core.performance_cep_over_time(np.ascontiguousarray(r))


@dataclass(frozen=True)
class GaussianCep:
    """Gaussian-approximation CEP: principal RMS values of the errors about the truth (m) and
    ``cep = 0.5887 (sigma_major + sigma_minor)`` (m)."""

    sigma_major: float
    sigma_minor: float
    cep: float


def cep_gaussian(errors_ne: ArrayLike) -> GaussianCep:
    """Gaussian-approximation CEP of horizontal errors ``errors_ne`` (n, 2) [north, east] m.

    The second moments are taken about the origin (a common bias counts as spread, as in the
    sample-median CEP); ``0.5887 (σ₁ + σ₂)`` equals ``σ √(2 ln 2)`` when σ₁ = σ₂ and is within
    about 3 % of the Gaussian CEP for σ₂/σ₁ ≥ 0.3."""
    e = as_array("errors_ne", errors_ne, (2,))
    if e.ndim != 2:
        raise ValueError(f"`errors_ne` must have shape (n, 2), got {e.shape}")
    return GaussianCep(*_core.performance_cep_gaussian(np.ascontiguousarray(e)))


def cep_normal(sigma_major: ArrayLike, sigma_minor: ArrayLike) -> Any:
    """Exact CEP (m) of zero-mean 2-D normal distributions with principal standard deviations
    ``sigma_major`` ≥ ``sigma_minor`` ≥ 0 (m, arrays broadcast): the radius r with
    P(|e| ≤ r) = 1/2, solved in the core (``schuler::performance::cep_normal``) on the
    Craig-type form ``P(r) = 1 − (1/2π) ∫ exp(−r² / (2σ₁² (cos²φ + q² sin²φ))) dφ``,
    q = σ₂/σ₁, to 1e-13 relative. Limits: σ₂ = σ₁ = σ gives ``σ √(2 ln 2)``
    (:func:`cep_isotropic`), σ₂ = 0 gives ``σ₁ Φ⁻¹(3/4) = 0.6744897 σ₁``; the 0.5887 (σ₁ + σ₂)
    rule is within 2.1 % of this for σ₂/σ₁ ≥ 0.2 and 12.7 % low at σ₂ = 0. Returns a float
    for scalar input, else an array of the broadcast shape."""
    s1, s2 = np.broadcast_arrays(as_array("sigma_major", sigma_major), as_array("sigma_minor", sigma_minor))
    out = _core.performance_cep_normal(np.ascontiguousarray(s1.reshape(-1)), np.ascontiguousarray(s2.reshape(-1))).reshape(s1.shape)
    return float(out) if out.ndim == 0 else out


def cep_isotropic(sigma: float) -> float:
    """CEP (m) of a zero-mean isotropic 2-D Gaussian, ``sigma`` m per axis: ``σ √(2 ln 2)``."""
    return float(_core.performance_cep_isotropic(float(sigma)))


def horizontal_errors(lat: ArrayLike, lon: ArrayLike, alt: ArrayLike, lat_true: ArrayLike, lon_true: ArrayLike, alt_true: ArrayLike) -> FloatArray:
    """Horizontal errors (..., 2) [north, east] m of estimated positions against the truth: the
    estimate's offset ``c_ne(true) (r_e − r_e,true)`` resolved in the true local NED frame
    (exact chord, no small-angle approximation). Inputs broadcast; rad, rad, m on WGS84."""
    arrs = [as_array(n, v) for n, v in (("lat", lat), ("lon", lon), ("alt", alt), ("lat_true", lat_true), ("lon_true", lon_true), ("alt_true", alt_true))]
    check_latitude("lat", arrs[0])
    check_latitude("lat_true", arrs[3])
    lead, flat = broadcast_rows(*arrs, trailing=((),) * 6)
    lla = np.ascontiguousarray(np.column_stack(flat[:3]))
    lla_t = np.ascontiguousarray(np.column_stack(flat[3:]))
    return _core.performance_horizontal_errors(lla, lla_t).reshape(lead + (2,))


@dataclass(frozen=True)
class CepRate:
    """A fitted CEP rate: ``rate_m_s`` (m/s) and ``rate_nmi_h`` (nmi/h), ``offset_m`` (m, 0 for
    a fit through the origin), ``rms_residual_m`` (m), ``fit`` ("origin" or "offset")."""

    rate_m_s: float
    rate_nmi_h: float
    offset_m: float
    rms_residual_m: float
    fit: str


def cep_rate(t: ArrayLike, cep_m: ArrayLike, *, fit: Literal["origin", "offset"] = "origin") -> CepRate:
    """Least-squares CEP rate of CEP(t).

    Parameters
    ----------
    t : (n,) s, strictly increasing.  cep_m : (n,) m.
    fit : "origin" — ``CEP ≈ k (t − t[0])`` (the INS starts on the truth, CEP(t[0]) = 0), the
        default; "offset" — ``CEP ≈ c₀ + k (t − t[0])``.
    """
    tt = as_array("t", t)
    cc = as_array("cep_m", cep_m)
    if tt.ndim != 1 or cc.shape != tt.shape:
        raise ValueError(f"`t` and `cep_m` must have the same shape (n,), got {tt.shape} and {cc.shape}")
    if fit not in ("origin", "offset"):
        raise ValueError(f'`fit` must be "origin" or "offset", got {fit!r}')
    k, c0, rms = _core.performance_cep_rate(np.ascontiguousarray(tt), np.ascontiguousarray(cc), fit)
    return CepRate(rate_m_s=k, rate_nmi_h=k / M_S_PER_NMI_H, offset_m=c0, rms_residual_m=rms, fit=fit)


def grade(cep_rate_m_s: float) -> str:
    """Table 3.2 grade of an INS by its CEP rate (m/s): "high" below 10^-0.5 nmi/h (≈ 0.316),
    "medium" up to 10^0.5 nmi/h (≈ 3.16), "low" above — the order of magnitude the standards
    quote (0.1, 1, 10 nmi/h)."""
    return _core.performance_classify("cep_rate", float(cep_rate_m_s))


def grade_gyro_bias(bias: float) -> str:
    """Table 3.2 grade of a gyro bias (rad/s): decades about 1e-3, 1e-2, 1e-1 deg/h."""
    return _core.performance_classify("gyro_bias", float(bias))


def grade_accel_bias(bias: float) -> str:
    """Table 3.2 grade of an accelerometer bias (m/s²): decades about 1e-7, 1e-6, 1e-5 g."""
    return _core.performance_classify("accel_bias", float(bias))


# --------------------------------------------------------------------------------------------
# Monte Carlo


@dataclass(frozen=True)
class McTrajectory:
    """A reference trajectory with the sample rate (Hz) its Monte Carlo runs use."""

    name: str
    trajectory: Any  # schuler.trajectory.Trajectory (frozen, hashable)
    rate_hz: float


def default_trajectories() -> dict[str, McTrajectory]:
    """The two trajectories of the standards check, at 45° N.

    - "stationary": at rest, level, heading north, at 10 Hz;
    - "figure-8": 100 m/s at 1 km, heading 30°, 3 deg/s turns rolled in over 10 s (the
      manoeuvring case of the strapdown tests), laps repeated past 2 h, at 20 Hz.

    The rates are the lowest that keep the algorithm error negligible against the best grade:
    with ideal sensors the 2 h horizontal error is 8e-5 m (stationary, 10 Hz) and 0.11 m
    (figure-8, 20 Hz; 1.1 m at 10 Hz, 0.012 m at 50 Hz), below 1 % of the high-grade CEP
    after 2 h (about 330 m and 30 m; see ``docs/performance_standards.md``)."""
    from schuler import trajectory as tr

    lat = math.radians(45.0)
    return {
        "stationary": McTrajectory("stationary", tr.stationary(lat=lat, lon=math.radians(7.0)), 10.0),
        "figure-8": McTrajectory(
            "figure-8",
            tr.figure8(lat=lat, lon=math.radians(7.0), alt=1000.0, speed=100.0, heading=math.radians(30.0),
                       turn_rate=math.radians(3.0), transition=10.0, laps=30),
            20.0,
        ),
    }  # fmt: skip


@dataclass
class MonteCarloResult:
    """Monte Carlo of one IMU model on one trajectory.

    ``t`` (m,) s; ``radii`` (runs, m) horizontal error radius of each run, m; ``errors_ne``
    (runs, m, 2) [north, east] m (estimated minus true); ``heading_errors`` (runs, m) rad, the
    heading component of φ with ``c_nb_true = exp([φ×]) c_nb_est``; ``cep`` (m,) CEP(t) across
    runs, m; ``fit`` the CEP rate (through the origin); ``fit_offset`` the same with an offset;
    ``grade`` of ``fit``; ``seeds``; ``wall_s`` wall time, s."""

    trajectory: str
    model: str
    rate_hz: float
    duration: float
    t: FloatArray
    radii: FloatArray
    errors_ne: FloatArray
    cep: FloatArray
    fit: CepRate
    fit_offset: CepRate
    grade: str
    seeds: list[int]
    wall_s: float
    truth_track: dict[str, FloatArray] = field(default_factory=dict)
    heading_errors: FloatArray = field(default_factory=lambda: np.empty((0, 0)))


_TRUTH_CACHE: dict[tuple[Any, float, float], Any] = {}


def _truth(traj: Any, rate_hz: float, duration: float) -> Any:
    """The reference trajectory sampled at ``rate_hz`` (cached per process: one generation per
    worker, not per run)."""
    from schuler import trajectory as tr

    key = (traj, float(rate_hz), float(duration))
    if key not in _TRUTH_CACHE:
        _TRUTH_CACHE.clear()  # keep one record per process (2 h at 20 Hz is ~40 MB)
        _TRUTH_CACHE[key] = tr.generate(traj, rate_hz=rate_hz, duration=duration)
    return _TRUTH_CACHE[key]


def _one_run(traj: Any, rate_hz: float, duration: float, model: Any, seed: int, every: int) -> FloatArray:
    """One free-inertial run: simulated IMU → strapdown (altimeter = truth height) → [north
    (m), east (m), heading (rad)] errors (m_out, 3) at every ``every``-th boundary (estimated
    minus true; heading: the down component of φ, ``q_true = exp(φ) ⊗ q_est``)."""
    from schuler import imu, strapdown
    from schuler.attitude import quat_conjugate, quat_multiply, rotvec_from_quat

    d = _truth(traj, rate_hz, duration)
    out = imu.simulate(d.theta_b, d.dv_b, d.dt, model=model, seed=seed)
    sol = strapdown.integrate(d.dt, out.gyro, out.accel, lat=float(d.lat[0]), lon=float(d.lon[0]), alt=float(d.alt[0]),
                              v_n=d.v_n[0], q_nb=d.q_nb[0], altimeter=d.alt[1:], output_every=every)  # fmt: skip
    k = slice(0, None, every)
    ne = horizontal_errors(sol.lat, sol.lon, sol.alt, d.lat[k], d.lon[k], d.alt[k])
    heading = np.asarray(rotvec_from_quat(quat_multiply(d.q_nb[k], quat_conjugate(sol.q_nb))))[:, 2]
    return np.column_stack([ne, heading])


def _executor(scheduler: str | Executor | Any, workers: int | None) -> tuple[Any, bool]:
    """(executor, owned) for ``scheduler``."""
    if not isinstance(scheduler, str):
        if not hasattr(scheduler, "submit"):
            raise TypeError("`scheduler` must be 'processes', 'threads', 'serial' or an object with submit() (an Executor, a dask Client)")
        return scheduler, False
    n = workers or max(1, min(os.cpu_count() or 1, 8))
    if scheduler == "processes":
        return ProcessPoolExecutor(max_workers=n), True
    if scheduler == "threads":
        return ThreadPoolExecutor(max_workers=n), True
    if scheduler == "serial":
        return None, False
    raise ValueError(f"`scheduler` must be 'processes', 'threads', 'serial' or an executor, got {scheduler!r}")


def _model_label(model: Any) -> str:
    return model if isinstance(model, str) else getattr(model, "preset", None) or "custom"


def monte_carlo(
    trajectory: McTrajectory,
    *,
    model: Any,
    runs: int = 20,
    duration: float = 7200.0,
    seeds: Sequence[int] | None = None,
    output_interval: float = 10.0,
    scheduler: str | Executor | Any = "processes",
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> MonteCarloResult:
    """Monte Carlo of free-inertial navigation with IMU error model ``model``.

    Each run simulates the IMU (:func:`schuler.imu.simulate`, seed ``seeds[i]``) on the ideal
    increments of ``trajectory``, navigates with :func:`schuler.strapdown.integrate` from the
    true initial state (NED, two-sample coning/sculling, vertical channel held by a perfect
    altimeter = truth height), and records the horizontal error every ``output_interval`` s.

    Parameters
    ----------
    trajectory : McTrajectory
        Trajectory and sample rate (:func:`default_trajectories`).
    model : preset name, ImuConfig or dict
    runs : int
        Number of runs (ignored when ``seeds`` is given); seeds default to 0..runs-1.
    duration : float
        Length of each run, s (a whole number of ``output_interval``).
    output_interval : float
        Spacing of the error samples, s (a whole number of sample intervals).
    scheduler : "processes" (default), "threads" (the core releases the GIL), "serial", or an
        object with ``submit(fn, *args)`` returning futures with ``result()`` (a
        ``concurrent.futures.Executor``, a ``dask.distributed.Client``).
    workers : int, optional
        Pool size for "processes"/"threads" (default: the CPU count).
    progress : callable, optional
        Called with 1 after each finished run (e.g. a rich progress bar's advance).
    """
    seed_list = [int(s) for s in (seeds if seeds is not None else range(int(runs)))]
    if not seed_list or any(s < 0 for s in seed_list):
        raise ValueError(f"`runs` must be >= 1 and `seeds` non-negative, got runs={runs!r}, seeds={seeds!r}")
    every_f = output_interval * trajectory.rate_hz
    every = round(every_f)
    if every < 1 or abs(every - every_f) > 1e-9 * every_f:
        raise ValueError(f"`output_interval` ({output_interval} s) must be a whole number of sample intervals (1/{trajectory.rate_hz} s)")
    n_int = round(duration * trajectory.rate_hz)
    if n_int % every:
        raise ValueError(f"`duration` ({duration} s) must be a whole number of `output_interval` ({output_interval} s)")
    # the core's model must cross process boundaries: pass a plain dict
    from schuler.imu import ImuConfig

    label = _model_label(model)
    cfg = model if isinstance(model, str) else (model.model_dump(exclude_none=True) if isinstance(model, ImuConfig) else dict(model))
    args = (trajectory.trajectory, trajectory.rate_hz, float(duration), cfg)
    t_start = time.perf_counter()
    ex, owned = _executor(scheduler, workers)
    try:
        if ex is None:
            rows = []
            for s in seed_list:
                rows.append(_one_run(*args, s, every))
                if progress:
                    progress(1)
        else:
            futures = [ex.submit(_one_run, *args, s, every) for s in seed_list]
            rows = []
            for f in futures:
                rows.append(f.result())
                if progress:
                    progress(1)
    finally:
        if owned:
            ex.shutdown()
    stacked = np.stack(rows)
    errors, heading = np.ascontiguousarray(stacked[..., :2]), np.ascontiguousarray(stacked[..., 2])
    radii = np.ascontiguousarray(np.hypot(errors[..., 0], errors[..., 1]))
    t = np.arange(errors.shape[1], dtype=np.float64) * output_interval
    c = cep_over_time(radii)
    fit = cep_rate(t, c, fit="origin")
    return MonteCarloResult(
        trajectory=trajectory.name, model=label, rate_hz=trajectory.rate_hz, duration=float(duration), t=t, radii=radii,
        errors_ne=errors, cep=c, fit=fit, fit_offset=cep_rate(t, c, fit="offset"), grade=grade(max(fit.rate_m_s, 0.0)),
        seeds=seed_list, wall_s=time.perf_counter() - t_start, heading_errors=heading,
    )  # fmt: skip


def standards_check(
    *,
    presets: Mapping[str, str] = TABLE_3_2_PRESETS,
    trajectories: Mapping[str, McTrajectory] | None = None,
    runs: int = 20,
    duration: float = 7200.0,
    output_interval: float = 10.0,
    scheduler: str | Executor | Any = "processes",
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[MonteCarloResult]:
    """:func:`monte_carlo` for every preset (grade → preset name) on every trajectory (default
    :func:`default_trajectories`), the same seeds 0..runs-1 everywhere. One pool serves all."""
    trajs = dict(trajectories or default_trajectories())
    ex, owned = _executor(scheduler, workers)
    sched: Any = "serial" if ex is None else ex
    try:
        return [
            monte_carlo(tj, model=name, runs=runs, duration=duration, output_interval=output_interval, scheduler=sched, progress=progress)
            for tj in trajs.values()
            for name in presets.values()
        ]
    finally:
        if owned:
            ex.shutdown()
