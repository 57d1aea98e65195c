"""Allan-variance noise analysis of inertial sensor records.

Deviations are computed in the Rust core (``schuler._core``) from the phase
``x_0 = 0, x_{k+1} = x_k + (y_k - mean(y))·dt`` of the rate samples ``y`` in O(N) per averaging
time ``tau = m·dt`` (IEEE Std 952-1997 Annex C, IEEE Std 1293, NIST SP1065):

- :func:`adev`, :func:`mdev`, :func:`hdev`: overlapping Allan, modified Allan and overlapping
  Hadamard deviation of rate samples (rad/s, deg/s, m/s², ...); the result has the input's units.
- :func:`tdev`, :func:`totdev`, :func:`deviation`: time and total deviation, and every kind by
  name (also the non-overlapping Allan and Hadamard deviations), from rate or phase data.
- :func:`tau_grid`: the default log-spaced (or octave) averaging times for a record length.
- :func:`adev_from_phase` etc.: the same from phase data (rad, m/s, or clock time error in s).
- :func:`confidence_interval`, :func:`adev_ci`: chi-squared intervals from the Greenhall-Riley
  equivalent degrees of freedom (as Stable32), or the NIST SP1065 Table 5 closed forms.
- :func:`identify`: the five-term model
  ``sigma²(tau) = 3Q²/tau² + N²/tau + (2 ln2/pi)·B² + K²·tau/3 + R²·tau²/2`` fitted to
  ``ln sigma²`` with EDF-based errors (or the slope-line method), in SI and in the units users
  quote, each term with its interval and the fit with its reduced chi-square.
- :func:`plot`: log-log figure with intervals, fitted asymptotes and the parameter table.
- :func:`welch_psd`: one-sided power spectral density with units.

Arrays: ``(n,)`` for one axis or ``(n, k)`` for k axes (one column per axis, time along the
first axis; a 2-D array with fewer rows than columns is refused: pass ``.T``); deviations come
back as ``(n_tau,)`` or ``(n_tau, k)``.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import as_array

FloatArray = NDArray[np.float64]
Taus = ArrayLike | Literal["decade", "octave"] | None
DevKind = Literal["adev", "mdev", "hdev", "adev_nonoverlapping", "hdev_nonoverlapping", "tdev", "totdev", "pdev", "stddev", "htotdev"]
#: Deviations whose largest factor is (N-1)/2 (the rest: (N-1)/3).
_HALF_RANGE = ("adev", "adev_nonoverlapping", "totdev", "pdev", "stddev")

#: Standard gravity, m/s² (CGPM 1901), used only to express accelerations in µg.
G0 = 9.80665
_DEG = math.pi / 180.0

#: SI factor of the accepted rate units: value_SI = value · factor.
RATE_UNITS: dict[str, dict[str, float]] = {
    "gyro": {"rad/s": 1.0, "deg/s": _DEG, "deg/h": _DEG / 3600.0},
    "accel": {"m/s^2": 1.0, "m/s2": 1.0, "g": G0, "mg": 1e-3 * G0, "ug": 1e-6 * G0},
}

#: 68.27 % two-sided: the "1-sigma" confidence factor Stable32 prints as 0.683.
ONE_SIGMA = math.erf(1.0 / math.sqrt(2.0))


# --------------------------------------------------------------------------------------------
# input handling


def _check_dt(dt: Any) -> float:
    try:
        v = float(dt)
    except (TypeError, ValueError):
        raise TypeError(f"`dt` must be a number of seconds, got {dt!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"`dt` must be a finite sampling interval > 0 s, got {v}")
    return v


def _samples(name: str, value: Any, min_rows: int) -> tuple[FloatArray, bool]:
    """Returns C-contiguous (n, k) float64 rows and whether the input was 1-D.

    NaN/inf are left to the core, which finds them in a pass it makes anyway (see
    :func:`_deviation`): a separate check here costs 10 % of a long record's run."""
    arr = as_array(name, value, finite=False)
    if arr.ndim not in (1, 2):
        raise ValueError(f"`{name}` must have shape (n,) or (n, channels), got {arr.shape}")
    if arr.ndim == 2 and arr.shape[0] < arr.shape[1]:
        # time runs along axis 0: a (3, n) array would be read as 3 samples of n channels
        raise ValueError(
            f"`{name}` must have shape (n,) or (n, channels) with time along the first axis, got {arr.shape} "
            f"({arr.shape[0]} samples of {arr.shape[1]} channels?); for channels-first data pass `{name}.T`"
        )
    one_d = arr.ndim == 1
    rows = np.ascontiguousarray(arr.reshape(-1, 1) if one_d else arr, dtype=np.float64)
    if rows.shape[0] < min_rows:
        raise ValueError(f"`{name}` needs at least {min_rows} samples along axis 0, got {rows.shape[0]}")
    if rows.shape[1] < 1:
        raise ValueError(f"`{name}` must have at least one column, got shape {arr.shape}")
    return rows, one_d


def _factors(taus: Taus, dt: float, n_phase: int, kind: DevKind) -> NDArray[np.int64]:
    """Averaging factors m for ``taus`` (s), or the default decade (10 per decade) / octave grid."""
    if taus is None or (isinstance(taus, str) and taus == "decade"):
        return _core.allan_m_grid(kind, n_phase, 10)
    if isinstance(taus, str):
        if taus == "octave":
            return _core.allan_m_grid(kind, n_phase, 0)
        raise ValueError(f'`taus` must be an array of seconds, "decade" or "octave", got {taus!r}')
    t = as_array("taus", taus)
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"`taus` must have shape (n_tau,) with n_tau >= 1, got {t.shape}")
    m = np.rint(t / dt)
    bad = np.abs(m * dt - t) > 1e-9 * np.maximum(t, dt)
    if np.any(bad) or np.any(m < 1):
        raise ValueError(f"`taus` must be positive integer multiples of dt = {dt} s, got {t[bad | (m < 1)][0]}")
    return np.ascontiguousarray(m, dtype=np.int64)


def _deviation(kind: DevKind, name: str, data: Any, dt: float, taus: Taus, *, phase: bool) -> tuple[FloatArray, FloatArray]:
    dt = _check_dt(dt)
    need_phase = 3 if kind in _HALF_RANGE else 4  # phase points for m = 1
    rows, one_d = _samples(name, data, need_phase if phase else need_phase - 1)
    n_phase = rows.shape[0] if phase else rows.shape[0] + 1
    m = _factors(taus, dt, n_phase, kind)
    fn = _core.allan_dev_phase if phase else _core.allan_dev
    try:
        dev = fn(kind, rows, dt, m)
    except ValueError:
        as_array(name, rows)  # a NaN/inf: name it with its (row, column) index
        raise
    return (m * dt).astype(np.float64), (dev[:, 0] if one_d else dev)


# --------------------------------------------------------------------------------------------
# deviations


def tau_grid(n: int, dt: float, *, per_decade: int | None = 10, kind: DevKind = "adev", phase: bool = False) -> FloatArray:
    """Averaging times (s) of the default grid for ``n`` samples taken every ``dt`` s.

    ``per_decade`` log-spaced values ``tau = m·dt`` with ``m = round(10^(i/per_decade))``
    (``None``: octaves ``m = 2^j``) from ``dt`` to the largest usable ``m`` (``(N-1)/2`` for
    adev, ``(N-1)/3`` for mdev/hdev; ``N = n + 1`` phase points for rate samples, ``n`` with
    ``phase=True``). From ``m = 65536`` on, ``m`` is rounded to a multiple of 1024 (tau moves
    by at most 0.8 %): the core evaluates such factors on a cache-friendly row layout, about
    three times faster on long records. ``taus="decade"`` is this grid with 10 per decade.
    """
    dt = _check_dt(dt)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"`n` must be a positive number of samples, got {n!r}")
    if per_decade is not None and (isinstance(per_decade, bool) or not isinstance(per_decade, (int, np.integer)) or per_decade < 1):
        raise ValueError(f"`per_decade` must be a positive integer or None (octaves), got {per_decade!r}")
    n_phase = int(n) if phase else int(n) + 1
    return (_core.allan_m_grid(kind, n_phase, 0 if per_decade is None else int(per_decade)) * dt).astype(np.float64)


def adev(rate_samples: ArrayLike, dt: float, taus: Taus = None) -> tuple[FloatArray, FloatArray]:
    """Overlapping Allan deviation of rate samples.

    ``sigma²(tau) = sum_i (x_{i+2m} - 2x_{i+m} + x_i)² / (2 tau² (N-2m))`` with the phase
    ``x = cumsum(y)·dt`` (N = n + 1 points) and ``tau = m·dt`` (NIST SP1065 eq. 14).

    Parameters
    ----------
    rate_samples : array_like, shape (n,) or (n, k)
        Rate samples (gyro rad/s or deg/s, accelerometer m/s², ...), one column per axis,
        sampled every ``dt``. NaN/inf refused.
    dt : float
        Sampling interval, s (> 0).
    taus : array_like of s, "decade" or "octave", optional
        Averaging times, integer multiples of ``dt``; default ``"decade"`` (about 10 per decade
        from ``dt`` to ``n·dt/2``); ``"octave"`` gives ``dt·2^j``.

    Returns
    -------
    taus : ndarray, shape (n_tau,)
        Averaging times, s.
    adev : ndarray, shape (n_tau,) or (n_tau, k)
        Allan deviation in the units of ``rate_samples``.
    """
    return _deviation("adev", "rate_samples", rate_samples, dt, taus, phase=False)


def mdev(rate_samples: ArrayLike, dt: float, taus: Taus = None) -> tuple[FloatArray, FloatArray]:
    """Modified Allan deviation of rate samples (NIST SP1065 eq. 15); as :func:`adev`, with
    ``taus`` up to ``n·dt/3``. Units of ``rate_samples``."""
    return _deviation("mdev", "rate_samples", rate_samples, dt, taus, phase=False)


def hdev(rate_samples: ArrayLike, dt: float, taus: Taus = None) -> tuple[FloatArray, FloatArray]:
    """Overlapping Hadamard deviation of rate samples (NIST SP1065 eq. 18), insensitive to a
    constant rate ramp; as :func:`adev`, with ``taus`` up to ``n·dt/3``. Units of the input."""
    return _deviation("hdev", "rate_samples", rate_samples, dt, taus, phase=False)


def adev_from_phase(phase: ArrayLike, dt: float, taus: Taus = None) -> tuple[FloatArray, FloatArray]:
    """Overlapping Allan deviation of phase data ``x`` (rad, m/s, or clock time error in s)
    sampled every ``dt`` s, shape (n,) or (n, k); result in phase units per second (rad/s, m/s²,
    or fractional frequency). ``taus`` as in :func:`adev` (up to ``(n-1)·dt/2``)."""
    return _deviation("adev", "phase", phase, dt, taus, phase=True)


def mdev_from_phase(phase: ArrayLike, dt: float, taus: Taus = None) -> tuple[FloatArray, FloatArray]:
    """Modified Allan deviation of phase data; see :func:`adev_from_phase`."""
    return _deviation("mdev", "phase", phase, dt, taus, phase=True)


def hdev_from_phase(phase: ArrayLike, dt: float, taus: Taus = None) -> tuple[FloatArray, FloatArray]:
    """Overlapping Hadamard deviation of phase data; see :func:`adev_from_phase`."""
    return _deviation("hdev", "phase", phase, dt, taus, phase=True)


def tdev(rate_samples: ArrayLike, dt: float, taus: Taus = None) -> tuple[FloatArray, FloatArray]:
    """Time deviation ``TDEV = tau/sqrt(3) · MDEV`` of rate samples (NIST SP1065 eq. 17), in
    phase units: rad for a gyro in rad/s, m/s for an accelerometer in m/s², s for fractional
    frequency. ``taus`` as in :func:`mdev` (up to ``n·dt/3``)."""
    return _deviation("tdev", "rate_samples", rate_samples, dt, taus, phase=False)


def totdev(rate_samples: ArrayLike, dt: float, taus: Taus = None) -> tuple[FloatArray, FloatArray]:
    """Total deviation of rate samples (NIST SP1065 eq. 25): the overlapping Allan deviation of
    the phase extended by reflection about both ends, so every tau uses N - 2 terms (better
    confidence at long tau). Units of ``rate_samples``; ``taus`` as in :func:`adev`."""
    return _deviation("totdev", "rate_samples", rate_samples, dt, taus, phase=False)


def deviation(
    data: ArrayLike, dt: float, taus: Taus = None, *, kind: DevKind = "adev", phase: bool = False
) -> tuple[FloatArray, FloatArray]:
    """Any of the deviations by name, from rate samples or (``phase=True``) phase data.

    ``kind``: ``"adev"`` (overlapping Allan), ``"mdev"`` (modified Allan), ``"hdev"``
    (overlapping Hadamard), ``"adev_nonoverlapping"`` and ``"hdev_nonoverlapping"`` (starts
    ``m`` samples apart, the original definitions), ``"tdev"`` (time deviation, phase units)
    , ``"totdev"`` (total deviation), ``"pdev"`` (parabolic deviation, Vernotte et al. 2016;
    = adev at ``m = 1``) or ``"stddev"`` (sample standard deviation of non-overlapping
    tau-averages, N-1 denominator; not a stable statistic for drifting noise) or ``"htotdev"``
    (Hadamard total deviation, SP1065 §5.2.14, without the bias correction SP1065's tables
    apply; O(N·m) per tau, for short records). Same shapes,
    units and ``taus`` rules as :func:`adev` / :func:`adev_from_phase`; the largest usable
    tau is ``(N-1)·dt/3`` for mdev, hdev, hdev_nonoverlapping, tdev and htotdev and
    ``(N-1)·dt/2`` for the others (N phase points). No confidence intervals for pdev, stddev and
    htotdev.
    """
    if kind not in typing.get_args(DevKind):
        raise ValueError(f"`kind` must be one of {', '.join(typing.get_args(DevKind))}; got {kind!r}")
    return _deviation(kind, "phase" if phase else "rate_samples", data, dt, taus, phase=phase)


# --------------------------------------------------------------------------------------------
# confidence intervals


def noise_exponent(taus: ArrayLike, dev: ArrayLike, *, deviation: DevKind = "adev") -> NDArray[np.int64]:
    """Dominant power-law noise at each tau from the local log-log slope ``s`` of the curve.

    Returns alpha, the exponent of the rate PSD ``S_y(f) ∝ f^alpha``: 2 quantization (white
    angle), 1 flicker angle, 0 angle/velocity random walk, -1 bias instability, -2 rate random
    walk (and -3, -4 for the Hadamard deviation). The slope is fitted over half a decade of tau
    either side of each point. ADEV/HDEV slope ``s = -(alpha+1)/2``
    (alpha = 2 for ``s < -0.75`` within the first decade of tau); MDEV ``s = -(alpha+1)/2`` down to alpha = 2 at ``s = -1.5``.
    Zero deviations (noise-free data) are named from the positive points; with fewer than two
    positive points every alpha is 0.
    """
    t = as_array("taus", taus)
    d = as_array("dev", dev)
    if t.ndim != 1 or d.shape != t.shape or t.size < 2:
        raise ValueError(f"`dev` must have the shape of `taus` (n_tau,) with n_tau >= 2, got {d.shape} and {t.shape}")
    if np.any(d < 0.0):
        raise ValueError(f"`dev` must be >= 0, got {d[d < 0.0][0]}")
    if np.any(t <= 0.0):
        raise ValueError(f"`taus` must be > 0 s, got {t[t <= 0.0][0]}")
    # slope of a straight line through the points within half a decade either side: the
    # point-to-point slope of a long-tau tail is too noisy to name the noise
    # TDEV = tau/sqrt(3)·MDEV: one more in the log-log slope; the other kinds share their
    # family's slopes (non-overlapping and total as adev, hdev_nonoverlapping as hdev)
    if deviation == "tdev":
        d = d / t
    # A zero deviation (noise-free or fully quantized-away data) has no slope: name the noise
    # from the positive points only; with fewer than two, white rate (alpha = 0), whose EDF
    # does not matter since a zero deviation has a zero-width interval.
    pos = d > 0.0
    if np.count_nonzero(pos) < 2:
        return np.zeros(t.size, dtype=np.int64)
    if not np.all(pos):
        full = np.zeros(t.size, dtype=np.int64)
        full[pos] = noise_exponent(t[pos], d[pos], deviation=deviation)
        # a zero point takes the exponent of its nearest positive neighbour (in log tau)
        idx = np.flatnonzero(pos)
        for iz in np.flatnonzero(~pos):
            full[iz] = full[idx[np.argmin(np.abs(np.log(t[idx] / t[iz])))]]
        return full
    family = {
        "tdev": "mdev", "pdev": "mdev", "totdev": "adev", "stddev": "adev",
        "adev_nonoverlapping": "adev", "hdev_nonoverlapping": "hdev", "htotdev": "hdev",
    }  # fmt: skip
    deviation = family.get(deviation, deviation)  # type: ignore[assignment]
    lt, ld = np.log10(t), np.log10(d)
    s = np.empty_like(lt)
    for i in range(lt.size):
        w = np.abs(lt - lt[i]) <= 0.5
        if np.count_nonzero(w) < 2:
            w = np.zeros_like(w)
            w[max(i - 1, 0) : i + 2] = True
        s[i] = np.polyfit(lt[w], ld[w], 1)[0]
    alpha = np.rint(-2.0 * s - 1.0)
    lo = -4 if deviation == "hdev" else -2
    if deviation == "mdev":
        alpha = np.clip(alpha, lo, 2)
    else:
        # white/flicker angle noise dominates only at short tau: beyond the first decade a
        # steep tail is scatter, and naming it white phase would inflate the EDF tenfold
        first_decade = t <= 10.0 * t[0]
        alpha = np.where((s < -0.75) & first_decade, 2, np.clip(alpha, lo, 0))
    return np.ascontiguousarray(alpha, dtype=np.int64)


def confidence_interval(
    taus: ArrayLike,
    dev: ArrayLike,
    *,
    dt: float,
    n_phase: int,
    deviation: DevKind = "adev",
    alpha: int | ArrayLike | Literal["auto"] = "auto",
    confidence: float = ONE_SIGMA,
    edf_method: Literal["greenhall", "simple"] = "greenhall",
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Chi-squared confidence interval of a deviation curve (NIST SP1065 eq. 45).

    ``edf·s²/chi2(1-p/2, edf) <= sigma² <= edf·s²/chi2(p/2, edf)`` with ``p = 1 - confidence``
    and the equivalent degrees of freedom of Greenhall & Riley (PTTI 2003; what Stable32 uses)
    or the SP1065 Table 5 closed forms (``edf_method="simple"``, ADEV only).

    Parameters
    ----------
    taus : (n_tau,) s;  dev : (n_tau,) deviation in any units.
    dt : sampling interval, s.  n_phase : number of phase points (rate samples + 1).
    alpha : noise exponent(s) of the rate PSD (see :func:`noise_exponent`), or "auto".
    confidence : two-sided probability, default 0.6827 (1 sigma).

    Returns
    -------
    lo, hi : (n_tau,) bounds in the units of ``dev`` (``[0, 0]`` where ``dev`` is 0: noise-free
        data);  edf : (n_tau,) degrees of freedom.
    """
    from scipy.stats import chi2

    dt = _check_dt(dt)
    t = as_array("taus", taus)
    d = as_array("dev", dev)
    if t.ndim != 1 or d.shape != t.shape:
        raise ValueError(f"`dev` must have the shape of `taus` (n_tau,), got {d.shape} and {t.shape}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"`confidence` must lie in (0, 1), got {confidence}")
    m = _factors(t, dt, int(n_phase), deviation)
    if isinstance(alpha, str):
        if alpha != "auto":
            raise ValueError(f'`alpha` must be an integer noise exponent or "auto", got {alpha!r}')
        a = noise_exponent(t, d, deviation=deviation) if t.size >= 2 else np.zeros(t.size, np.int64)
    else:
        a = np.ascontiguousarray(np.broadcast_to(np.asarray(alpha, dtype=np.int64), t.shape))
    if edf_method == "simple":
        if deviation != "adev":
            raise ValueError('`edf_method="simple"` (SP1065 Table 5) applies to deviation="adev" only')
        edf = _core.allan_edf_simple(a, m, int(n_phase))
    else:
        edf = _core.allan_edf(deviation, a, m, int(n_phase))
    p = 0.5 * (1.0 - confidence)
    # a zero deviation (no noise) has the zero-width interval [0, 0]
    lo = d * np.sqrt(edf / chi2.ppf(1.0 - p, edf))
    hi = d * np.sqrt(edf / chi2.ppf(p, edf))
    return lo, hi, edf


def adev_ci(
    rate_samples: ArrayLike,
    dt: float,
    taus: Taus = None,
    *,
    confidence: float = ONE_SIGMA,
    alpha: int | ArrayLike | Literal["auto"] = "auto",
    deviation: DevKind = "adev",
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Deviation of 1-D rate samples with its confidence interval.

    Returns ``(taus, dev, lo, hi, edf)``: s, then the deviation (``deviation``, any kind of
    :func:`deviation`) and its bounds in the units of ``rate_samples`` (phase units for tdev),
    then the EDF (totdev: SP1065's ``b·T/tau - c``, rate noises only).
    """
    rows, one_d = _samples("rate_samples", rate_samples, 2)
    if not one_d and rows.shape[1] != 1:
        raise ValueError(f"`rate_samples` must have shape (n,) for adev_ci, got {np.shape(rate_samples)}; call it per axis")
    t, d = _deviation(deviation, "rate_samples", rows[:, 0], dt, taus, phase=False)
    lo, hi, edf = confidence_interval(t, d, dt=dt, n_phase=rows.shape[0] + 1, deviation=deviation, alpha=alpha, confidence=confidence)
    return t, d, lo, hi, edf


# --------------------------------------------------------------------------------------------
# noise identification

_RT_H = 60.0  # sqrt(3600 s/h)


@dataclass(frozen=True)
class NoiseParameters:
    """Identified noise terms of one sensor axis.

    SI fields (the rate's SI unit ``U`` is rad/s for a gyro, m/s² for an accelerometer):
    ``quantization`` Q [U·s], ``random_walk`` N [U·√s], ``bias_instability`` B [U],
    ``rate_random_walk`` K [U/√s], ``rate_ramp`` R [U/s]; 0 where the fit found no such term,
    NaN where the slope method found no segment of that slope. ``taus`` (s) and ``asymptotes``
    (n_tau, 6: Q, N, B, K, R and their root-sum-square) are the fitted curves in the units of the
    input deviation, for plotting.

    Uncertainty (``method="fit"``): ``intervals`` (5, 2) holds ``[lo, hi]`` of Q, N, B, K, R in
    SI at probability ``confidence`` (two-sided, from the fit covariance; for a term the fit left
    at 0 the upper end is the level the curve excludes); ``chi2`` over ``dof`` is the goodness
    of fit against the EDF errors alone (``reduced_chi2`` ≈ 1: the model explains the curve
    within its statistical scatter; ≫ 1: it does not, and ``model_error``, the rms misfit of
    ``ln sigma²`` added to every point's error, is included in the intervals). NaN where not
    defined (slope method; ``chi2`` without ``edf`` is the sum of squared log residuals).
    """

    kind: str
    units: str
    method: str
    quantization: float
    random_walk: float
    bias_instability: float
    rate_random_walk: float
    rate_ramp: float
    taus: FloatArray = field(repr=False)
    asymptotes: FloatArray = field(repr=False)
    intervals: FloatArray = field(repr=False, default_factory=lambda: np.full((5, 2), np.nan))
    confidence: float = ONE_SIGMA
    chi2: float = math.nan
    dof: int = 0
    model_error: float = math.nan

    #: (row name, term index 0..4 = Q N B K R, SI -> quoted factor, unit) of the quoted rows.
    _QUOTE: typing.ClassVar[tuple[tuple[str, int, float, str], ...]] = ()

    @property
    def reduced_chi2(self) -> float:
        """``chi2 / dof`` (NaN if ``dof == 0``)."""
        return self.chi2 / self.dof if self.dof > 0 else math.nan

    def quoted(self) -> list[tuple[str, float, str]]:
        """(name, value, unit) rows in the units users quote."""
        si = (self.quantization, self.random_walk, self.bias_instability, self.rate_random_walk, self.rate_ramp)
        return [(name, si[j] * f, unit) for name, j, f, unit in self._QUOTE]

    def quoted_intervals(self) -> list[tuple[str, float, float, float, str]]:
        """(name, value, lo, hi, unit) rows in the units users quote, at ``confidence``."""
        return [(name, v, float(self.intervals[j, 0]) * f, float(self.intervals[j, 1]) * f, unit)
                for (name, v, unit), (_, j, f, _) in zip(self.quoted(), self._QUOTE)]  # fmt: skip

    def fit_summary(self) -> str:
        """One line on the goodness of fit."""
        if self.method.startswith("none"):
            return "no noise: the deviation is 0 at every tau"
        if not math.isfinite(self.chi2):
            return f"{self.method}: no goodness of fit"
        if not math.isfinite(self.model_error):
            return f"fit: sum of squared ln-variance residuals {self.chi2:.3g} over {self.dof} dof (no EDF given)"
        text = f"fit: reduced chi-square {self.reduced_chi2:.3g} ({self.chi2:.4g} / {self.dof} dof, EDF errors)"
        if self.model_error > 0.0:
            text += (f"; the five-term model misses the curve by {50.0 * self.model_error:.2g} % rms in ADEV, "
                     "included in the intervals")  # fmt: skip
        return text

    def table(self) -> str:
        """Plain-text table of the identified parameters with their intervals and units."""
        rows = self.quoted_intervals()
        w = max(len(r[0]) for r in rows)
        pct = f"{100.0 * self.confidence:.3g} %"
        lines = [f"{self.kind} noise ({self.method}, input {self.units}); interval {pct}"]
        for name, value, lo, hi, unit in rows:
            iv = f"  [{lo:.4g}, {hi:.4g}]" if math.isfinite(lo) and math.isfinite(hi) else ""
            lines.append(f"{name:<{w}}  {value:12.5g}{iv}  {unit}")
        lines.append(self.fit_summary())
        return "\n".join(lines)


_TO_DEG = 180.0 / math.pi
_UG = 1e-6 * G0


@dataclass(frozen=True)
class GyroNoise(NoiseParameters):
    """Gyro noise: SI fields (rad, rad/√s, rad/s, rad/s/√s, rad/s²) and quoted units:
    ``quantization_urad`` (µrad), ``arw_deg_rt_h`` (deg/√h = N·(180/π)·60),
    ``bias_instability_dph`` (deg/h = B·(180/π)·3600), ``rrw_deg_h_rt_h`` (deg/h/√h =
    K·(180/π)·3600·60), ``rate_ramp_deg_h2`` (deg/h² = R·(180/π)·3600²)."""

    quantization_urad: float = 0.0
    arw_deg_rt_h: float = 0.0
    bias_instability_dph: float = 0.0
    rrw_deg_h_rt_h: float = 0.0
    rate_ramp_deg_h2: float = 0.0

    _QUOTE: typing.ClassVar[tuple[tuple[str, int, float, str], ...]] = (
        ("angle quantization Q", 0, 1e6, "urad"),
        ("angle random walk N", 1, _TO_DEG * _RT_H, "deg/sqrt(h)"),
        ("bias instability B", 2, _TO_DEG * 3600.0, "deg/h"),
        ("rate random walk K", 3, _TO_DEG * 3600.0 * _RT_H, "deg/h/sqrt(h)"),
        ("rate ramp R", 4, _TO_DEG * 3600.0**2, "deg/h^2"),
    )


@dataclass(frozen=True)
class AccelNoise(NoiseParameters):
    """Accelerometer noise: SI fields (m/s, m/s/√s, m/s², m/s²/√s, m/s³) and quoted units:
    ``quantization_m_s`` (m/s), ``vrw_m_s_rt_h`` (m/s/√h = N·60), ``bias_instability_ug``
    (µg = B/(1e-6·9.80665)), ``rrw_m_s2_rt_s`` (m/s²/√s = K), ``rrw_ug_rt_h`` (µg/√h =
    K·60/(1e-6·g0)), ``rate_ramp_m_s3`` (m/s³ = R)."""

    quantization_m_s: float = 0.0
    vrw_m_s_rt_h: float = 0.0
    bias_instability_ug: float = 0.0
    rrw_m_s2_rt_s: float = 0.0
    rrw_ug_rt_h: float = 0.0
    rate_ramp_m_s3: float = 0.0

    _QUOTE: typing.ClassVar[tuple[tuple[str, int, float, str], ...]] = (
        ("velocity quantization Q", 0, 1.0, "m/s"),
        ("velocity random walk N", 1, _RT_H, "m/s/sqrt(h)"),
        ("bias instability B", 2, 1.0 / _UG, "ug"),
        ("rate random walk K", 3, 1.0, "m/s^2/sqrt(s)"),
        ("rate random walk K", 3, _RT_H / _UG, "ug/sqrt(h)"),
        ("rate ramp R", 4, 1.0, "m/s^3"),
    )


_TERMS = ("quantization", "random_walk", "bias_instability", "rate_random_walk", "rate_ramp")


def identify(
    taus: ArrayLike,
    adev: ArrayLike,
    *,
    kind: Literal["gyro", "accel"] = "gyro",
    units: str | None = None,
    edf: ArrayLike | None = None,
    method: Literal["fit", "slope"] = "fit",
    terms: tuple[str, ...] = _TERMS,
    confidence: float = ONE_SIGMA,
) -> GyroNoise | AccelNoise:
    """Identifies quantization, random walk, bias instability, rate random walk and rate ramp
    from an Allan-deviation curve (IEEE Std 952-1997 Annex C).

    ``method="fit"``: least squares of the model
    ``sigma² = 3Q²/tau² + N²/tau + (2 ln2/pi)·B² + K²·tau/3 + R²·tau²/2`` on ``ln sigma²``, each
    point with the exact log-chi-squared mean and variance of its ``edf`` (``psi(edf/2) -
    ln(edf/2)``, ``psi'(edf/2)``), plus a model-error variance where the EDF errors alone do not
    explain the residuals; all coefficients >= 0, the terms kept by Schwarz's criterion (BIC) (see
    ``docs/allan.md``). Without ``edf``, equal weights in ``ln sigma²`` and intervals from the
    residual scatter. ``method="slope"``: slope-line readings (N at tau = 1 s on the -1/2
    line, K at tau = 3 s on the +1/2 line, Q at sqrt(3) s on the -1 line, R at sqrt(2) s on the
    +1 line, B = min / 0.6643), no intervals. A curve that is 0 at every tau (noise-free data)
    gives every term 0 and ``method="none (no noise)"``; zero points of a partly zero curve are
    left out of the fit.

    Parameters
    ----------
    taus : (n_tau,) s.  adev : (n_tau,) Allan deviation in ``units`` (>= 0).
    kind : "gyro" or "accel".
    units : rate units of ``adev``: gyro "rad/s" (default), "deg/s", "deg/h"; accel "m/s^2"
        (default), "g", "mg", "ug".
    edf : (n_tau,) equivalent degrees of freedom (e.g. from :func:`confidence_interval`).
    terms : the model terms to fit (subset of ``quantization, random_walk, bias_instability,
        rate_random_walk, rate_ramp``); the others are held at 0.
    confidence : two-sided probability of the coefficient intervals (default 1 sigma).
    """
    from statistics import NormalDist

    if kind not in RATE_UNITS:
        raise ValueError(f'`kind` must be "gyro" or "accel", got {kind!r}')
    units = units or ("rad/s" if kind == "gyro" else "m/s^2")
    if units not in RATE_UNITS[kind]:
        raise ValueError(f"`units` for kind={kind!r} must be one of {sorted(RATE_UNITS[kind])}, got {units!r}")
    bad_terms = [t for t in terms if t not in _TERMS]
    if bad_terms:
        raise ValueError(f"`terms` must be a subset of {_TERMS}, got {bad_terms}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"`confidence` must lie in (0, 1), got {confidence}")
    t = np.ascontiguousarray(as_array("taus", taus))
    a = np.ascontiguousarray(as_array("adev", adev))
    if t.ndim != 1 or a.shape != t.shape:
        raise ValueError(f"`adev` must have the shape of `taus` (n_tau,), got {a.shape} and {t.shape}")
    if np.any(a < 0.0):
        raise ValueError(f"`adev` must be >= 0, got {a[a < 0.0][0]}")
    e = None if edf is None else np.ascontiguousarray(as_array("edf", edf))
    if e is not None and e.shape != t.shape:
        raise ValueError(f"`edf` must have the shape of `taus` (n_tau,), got {e.shape} and {t.shape}")
    z = NormalDist().inv_cdf(0.5 + 0.5 * confidence)
    scale = RATE_UNITS[kind][units]
    used: str = method
    intervals = np.full((5, 2), np.nan)
    chi2, dof, model_error = math.nan, 0, math.nan
    pos = a > 0.0
    if method not in ("fit", "slope"):
        raise ValueError(f'`method` must be "fit" or "slope", got {method!r}')
    if np.count_nonzero(pos) < 2:
        # noise-free data: ADEV 0 everywhere (at most one positive point carries no slope)
        c = np.zeros(5)
        intervals = np.zeros((5, 2))
        used, chi2, dof, model_error = "none (no noise)", 0.0, 0, 0.0
    elif method == "fit":
        enabled = [name in terms for name in _TERMS]
        tp, ap = np.ascontiguousarray(t[pos]), np.ascontiguousarray(a[pos])
        ep = None if e is None else np.ascontiguousarray(e[pos])
        try:
            c, lo_c, hi_c, chi2, dof, model_error = _core.allan_fit(tp, ap, ep, enabled, z)
            intervals = np.column_stack([lo_c, hi_c]) * scale
        except RuntimeError:
            c, used = _core.allan_slope_method(tp, ap), "slope (fit found no term)"
        if not np.all(pos):
            used += f" ({np.count_nonzero(~pos)} zero points left out)"
    else:
        c = _core.allan_slope_method(t[pos], a[pos])
    asym = _core.allan_asymptotes(np.ascontiguousarray(c, dtype=np.float64), t)
    si = np.asarray(c, dtype=np.float64) * scale
    base: dict[str, Any] = dict(zip(_TERMS, (float(v) for v in si)))
    base.update(kind=kind, units=units, method=used, taus=t, asymptotes=asym, intervals=intervals, confidence=confidence,
                chi2=float(chi2), dof=int(dof), model_error=float(model_error))  # fmt: skip
    q, n, b, k, r = (float(v) for v in si)
    if kind == "gyro":
        return GyroNoise(
            **base,
            quantization_urad=q * 1e6,
            arw_deg_rt_h=n * _TO_DEG * _RT_H,
            bias_instability_dph=b * _TO_DEG * 3600.0,
            rrw_deg_h_rt_h=k * _TO_DEG * 3600.0 * _RT_H,
            rate_ramp_deg_h2=r * _TO_DEG * 3600.0**2,
        )
    return AccelNoise(
        **base,
        quantization_m_s=q,
        vrw_m_s_rt_h=n * _RT_H,
        bias_instability_ug=b / _UG,
        rrw_m_s2_rt_s=k,
        rrw_ug_rt_h=k * _RT_H / _UG,
        rate_ramp_m_s3=r,
    )


# --------------------------------------------------------------------------------------------
# spectra and plots


def welch_psd(
    rate_samples: ArrayLike, dt: float, *, nperseg: int | None = None, units: str = "rad/s"
) -> tuple[FloatArray, FloatArray, str]:
    """One-sided power spectral density of rate samples by Welch's method (scipy.signal.welch,
    Hann window, 50 % overlap, mean removed).

    Returns ``(freq_hz, psd, psd_units)``: frequencies in Hz, shape (n_f,); PSD in
    ``units²/Hz``, shape (n_f,) or (n_f, k); and that unit as text. White rate noise of
    IEEE 952 random-walk coefficient N (units·√s) has a flat one-sided PSD of ``2·N²``.
    """
    from scipy.signal import welch

    dt = _check_dt(dt)
    rows, one_d = _samples("rate_samples", rate_samples, 8)
    seg = int(nperseg) if nperseg is not None else min(rows.shape[0], 1 << 14)
    if not 8 <= seg <= rows.shape[0]:
        raise ValueError(f"`nperseg` must lie in 8..={rows.shape[0]}, got {seg}")
    f, p = welch(rows, fs=1.0 / dt, nperseg=seg, axis=0, detrend="constant", scaling="density")
    return f, (p[:, 0] if one_d else p), f"({units})^2/Hz"


def plot(
    taus: ArrayLike,
    adev: ArrayLike,
    *,
    lo: ArrayLike | None = None,
    hi: ArrayLike | None = None,
    params: NoiseParameters | None = None,
    units: str = "rad/s",
    title: str | None = None,
    path: str | None = None,
    metadata: dict[str, str] | None = None,
) -> Any:
    """Log-log Allan-deviation figure: the curve, confidence error bars (``lo``, ``hi``), the
    fitted asymptotes and total of ``params`` (the root-sum-square of the terms: variances
    add), and a table of the identified parameters with their intervals and goodness of fit.
    Zero deviations (noise-free data) are left off the log axis and said so. ``metadata``
    (e.g. software version, date, command line) is printed small in the corner and written
    into the PNG's text chunks when saving to ``path``.

    Uses a backend-free :class:`matplotlib.figure.Figure` (Agg canvas); saves a PNG to ``path``
    if given and returns the Figure.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t = as_array("taus", taus)
    a = as_array("adev", adev)
    if t.ndim != 1 or a.shape != t.shape:
        raise ValueError(f"`adev` must have the shape of `taus` (n_tau,), got {a.shape} and {t.shape}")
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    pos = a > 0.0  # a zero deviation (noise-free data) has no place on a log axis
    if lo is not None and hi is not None:
        lo_a, hi_a = as_array("lo", lo), as_array("hi", hi)
        ax.errorbar(t[pos], a[pos], yerr=np.vstack([a - lo_a, hi_a - a])[:, pos], fmt="o", ms=3, capsize=2, color="C0",
                    label="ADEV (1σ CI)")  # fmt: skip
    else:
        ax.plot(t[pos], a[pos], "o", ms=3, color="C0", label="ADEV")
    if params is not None and np.any(pos):
        names = ["Q (slope −1)", "N (slope −½)", "B (flat)", "K (slope +½)", "R (slope +1)"]
        for j, name in enumerate(names):
            col = params.asymptotes[:, j]
            if np.any(col > 0):
                ax.plot(params.taus, col, "--", lw=1, label=name)
        # the model is the root-sum-square of the terms (variances add), not the sum of the lines
        ax.plot(params.taus, params.asymptotes[:, 5], "-", color="k", lw=1.2, label="model total")
    if params is not None:
        rows = params.quoted_intervals()
        text = "\n".join(
            f"{name}: {value:.4g} [{lo_v:.3g}, {hi_v:.3g}] {unit}" if math.isfinite(lo_v) else f"{name}: {value:.4g} {unit}"
            for name, value, lo_v, hi_v, unit in rows
        )
        text += f"\n[{100.0 * params.confidence:.3g} % intervals]\n" + params.fit_summary().replace("; ", "\n")
        ax.text(0.02, 0.02, text, transform=ax.transAxes, fontsize=7, family="monospace", va="bottom",
                bbox={"facecolor": "white", "alpha": 0.85, "edgecolor": "0.7"})  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    if np.any(pos):
        top = float(np.max(hi)) if hi is not None else float(np.max(a))
        ax.set_ylim(float(np.min(a[pos])) / 30.0, top * 3.0)  # asymptotes far below the data are clipped
    else:
        ax.set_ylim(1e-3, 1.0)
        ax.text(0.5, 0.6, "ADEV = 0 at every τ: no noise", transform=ax.transAxes, ha="center", fontsize=12)
    ax.set_xlim(float(np.min(t)) / 1.5, float(np.max(t)) * 1.5)
    ax.set_xlabel("averaging time τ [s]")
    ax.set_ylabel(f"Allan deviation [{units}]")
    ax.grid(True, which="both", alpha=0.3)
    if np.any(pos):
        ax.legend(fontsize=8, loc="lower right")
    if title:
        ax.set_title(title)
    if metadata:
        fig.text(0.995, 0.002, " · ".join(metadata.values()), fontsize=5, color="0.5", ha="right", va="bottom")
    if path is not None:
        fig.savefig(path, dpi=110, metadata=_png_metadata(metadata))
    return fig


def _png_metadata(metadata: dict[str, str] | None) -> dict[str, str] | None:
    """PNG text chunks (matplotlib's Agg writer takes any key) for ``metadata``."""
    return None if not metadata else {k: str(v) for k, v in metadata.items()}
