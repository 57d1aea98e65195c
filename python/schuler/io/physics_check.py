"""Checking an IMU log against physics before navigating it.

A log in g instead of m/s², in deg/s instead of rad/s, with z up or swapped axes, navigates
without a complaint into nonsense (10 s at rest in g: v_d = 88 m/s). What every log must show
while the vehicle is at rest is known: the accelerometers sense the reaction to gravity,
``f_b = c_bn (-g_n)`` (magnitude = local normal gravity, direction = up in body axes), and the
gyros sense the earth rate ``w_b = c_bn w_ie_n`` (7.292e-5 rad/s) plus their bias. So:

0. *Always*: the median sample interval must be below 2 s (ms, us or ns read as s are not).
1. *Coarse, always*: over the first ``scan_s`` seconds a median specific-force magnitude
   outside [0.3, 4] g that a unit explains (near 1 m/s²: g; near 1000: mg) is refused; any
   motion stays within it, so this holds for a record that starts moving. (Rates are not
   checked coarsely: coning and rate-table motions reach 10 rad/s, and a car's median rate in
   deg/s read as rad/s is still small.)
2. *Strict, when the record starts at rest* (initial speed < 0.5 m/s; at least two 1-s windows
   from the start with the accelerometer norm steady to 2 % and the same mean vector to 2 %):
   over that static interval (at most ``window_s``), the mean specific force must match local
   gravity within 3 % in magnitude and 5° in direction (against the initial attitude), and the
   mean rate must not exceed 0.35 rad/s (20 deg/s, above any uncalibrated MEMS gyro's offset;
   a deg/s log with a smaller offset is caught only through the earth rate, for gyros good
   enough to see it: 57.3 x the earth rate along its direction).

Each failure says what the data look like (g, mg, ft/s², deg/s, deg/h, z up, a swapped axis,
a tilted start) and how to declare it (``units={"accel": "g"}`` / ``--units accel=g``,
``axes="FLU"`` / ``--axes FLU``, ``--init-roll-deg``); ``--no-physics-check`` skips the check.
The check computes no navigation: it compares means with the earth model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from schuler._validate import FloatArray
from schuler.errors import SchulerError
from schuler.io.units import G0

__all__ = ["PhysicsCheck", "PhysicsCheckError", "check_log_physics", "require_physics", "static_rates"]

#: Relative spread of the accelerometer norm below which a 1-s window counts as static.
STATIC_SPREAD = 0.02
#: Tolerances of the strict check.
GRAVITY_TOL = 0.03
TILT_TOL_DEG = 5.0
RATE_AT_REST_MAX = 0.35  # rad/s (20 deg/s: above the zero-rate offset of any uncalibrated MEMS gyro)
#: Consecutive static 1-s windows needed for the strict check.
MIN_STATIC_WINDOWS = 2
OMEGA_IE = 7.292115e-5  # rad/s, WGS84 (NIMA TR8350.2)


class PhysicsCheckError(SchulerError, ValueError):
    """The log contradicts physics at rest (wrong units or axes); the message says how to declare them."""


@dataclass
class PhysicsCheck:
    """Outcome of :func:`check_log_physics`.

    ``checked``: whether a static start was found for the strict check (the coarse check always
    runs); ``t_static``: (start, end) of the static interval used, s; ``f_mean_b`` (3,) m/s²
    and ``w_mean_b`` (3,) rad/s: means over it (body axes, after declared units and axes);
    ``g_expected`` m/s²; ``problems``: what looked wrong (empty if all agreed); ``notes``: what
    was or could not be checked."""

    checked: bool = False
    t_static: tuple[float, float] | None = None
    f_mean_b: FloatArray | None = None
    w_mean_b: FloatArray | None = None
    g_expected: float = math.nan
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


def static_rates(chunk: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(t, w, f) of a reader chunk as rates: increments over their interval (rad/s, m/s²) at
    the interval ends, or the sampled rates at the interval ends."""
    if chunk.theta_b is not None:
        th, dv = chunk.theta_b, chunk.dv_b
        if th.ndim == 3:
            th, dv = th.sum(axis=1), dv.sum(axis=1)
        return chunk.t, th / chunk.dt[:, None], dv / chunk.dt[:, None]
    return chunk.t, chunk.w_ib_b[1:], chunk.f_ib_b[1:]


def _collect(reader: Any, scan_s: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    ts, ws, fs = [], [], []
    for chunk in reader:
        t, w, f = static_rates(chunk)
        ts.append(t)
        ws.append(w)
        fs.append(f)
        if t[-1] - ts[0][0] >= scan_s:
            break
    t, w, f = np.concatenate(ts), np.concatenate(ws), np.concatenate(fs)
    keep = t - t[0] <= scan_s
    return t[keep], w[keep], f[keep]


def _unit_guess(magnitude: float, expected: float, candidates: dict[str, float], tol: float) -> str | None:
    for name, factor in candidates.items():
        if abs(magnitude * factor / expected - 1.0) < tol:
            return name
    return None


def check_log_physics(
    reader: Any,
    *,
    lat: float | None = None,
    alt: float = 0.0,
    c_nb: FloatArray | None = None,
    v_n: Any = (0.0, 0.0, 0.0),
    scan_s: float = 60.0,
    window_s: float = 10.0,
) -> PhysicsCheck:
    """Checks the first ``scan_s`` seconds of the log of ``reader`` (a
    :class:`schuler.io.ImuLogReader`, read anew) against gravity and the earth rate.

    ``lat``, ``alt`` (rad, m): the initial position (``None``: gravity taken as 9.806 m/s²);
    ``c_nb``: the initial attitude (``v_n = c_nb @ v_b``; ``None``: the direction is not
    checked); ``v_n`` the initial NED velocity, m/s (the strict check needs a start at rest).
    Returns a :class:`PhysicsCheck`; raises nothing (see :func:`require_physics`)."""
    from schuler.earth import earth_rate_n, gravity_n

    out = PhysicsCheck()
    t, w, f = _collect(reader, scan_s)
    if lat is None:
        g_n = np.array([0.0, 0.0, 9.806])
        w_ie_n = None
    else:
        g_n = np.asarray(gravity_n(lat, alt), dtype=np.float64)
        w_ie_n = np.asarray(earth_rate_n(lat), dtype=np.float64)
    g = float(np.linalg.norm(g_n))
    out.g_expected = g
    fn = np.linalg.norm(f, axis=1)
    span = f"t = {t[0]:.6g}..{t[-1]:.6g} s"
    accel_units = {"g": G0, "mg": G0 * 1e-3, "ft/s^2": 0.3048, "ug": G0 * 1e-6}
    # 0. the sample interval: an IMU samples at 0.5 Hz to 100 kHz; ms/us/ns read as s do not.
    dt_med = float(np.median(np.diff(t))) if len(t) > 1 else math.nan
    if dt_med > 2.0:
        guess = next((u for u, k in (("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)) if 1e-5 <= dt_med * k <= 2.0), None)
        like = f"; t looks like it is in {guess}: declare it (--units t={guess})" if guess else "; declare the time unit (--units t=...)"
        out.problems.append(f"the median sample interval is {dt_med:.6g} s as read (t in s), far longer than an IMU's{like}")
        return out  # rates made from these intervals say nothing about the sensor units
    # 1. coarse, whatever the motion: a median specific force near 1 (or 1000) m/s^2 is a
    # specific force in g (mg): no vehicle's stays that far below gravity for long.
    med_f = float(np.median(fn))
    coarse = {"g": G0, "mg": G0 * 1e-3, "ug": G0 * 1e-6}
    guess = _unit_guess(med_f, g, coarse, 0.3) if not 0.3 * g <= med_f <= 4.0 * g else None
    if guess is not None:
        out.problems.append(f"the median specific force over {span} is {med_f:.6g} m/s^2 as read, not within [0.3, 4] x gravity ({g:.4f} m/s^2); "
                            f"it looks like {guess}: declare it (--units accel={guess})")  # fmt: skip
    elif not 0.3 * g <= med_f <= 4.0 * g:
        out.notes.append(f"the median specific force over {span} is {med_f:.6g} m/s^2 ({med_f / g:.3g} g): unusual, but no unit explains it")
    # 2. strict: a static start.
    speed = float(np.linalg.norm(np.asarray(v_n, dtype=np.float64)))
    if speed >= 0.5:
        out.notes.append(f"the record starts moving ({speed:.3g} m/s): units checked only coarsely")
        return out
    rate = 1.0 / float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    per = max(10, int(round(rate)))  # samples per 1-s window (at least 10)
    n_win = min(len(t) // per, int(window_s * rate / per) if rate else 0)
    # Static: each 1-s window's accelerometer norm steady, and every window's mean specific
    # force equal to the first's (a constant acceleration is steady too, but changes the mean).
    static = 0
    ref: FloatArray | None = None
    for k in range(max(n_win, 0)):
        seg = fn[k * per : (k + 1) * per]
        mean = float(np.mean(seg))
        if mean <= 0.0 or float(np.std(seg)) > STATIC_SPREAD * mean:
            break
        vec = f[k * per : (k + 1) * per].mean(axis=0)
        if ref is None:
            ref = vec
        elif float(np.linalg.norm(vec - ref)) > STATIC_SPREAD * float(np.linalg.norm(ref)):
            break
        static += 1
    if static < MIN_STATIC_WINDOWS:
        out.notes.append(f"the record does not start static for {MIN_STATIC_WINDOWS} s (accelerometer norm or mean changes by more than "
                         f"{STATIC_SPREAD:.0%}): units and axes checked only coarsely")  # fmt: skip
        return out
    sl = slice(0, static * per)
    out.checked = True
    out.t_static = (float(t[sl][0]), float(t[sl][-1]))
    f_mean, w_mean = f[sl].mean(axis=0), w[sl].mean(axis=0)
    out.f_mean_b, out.w_mean_b = f_mean, w_mean
    span = f"the static start t = {out.t_static[0]:.6g}..{out.t_static[1]:.6g} s"
    mf, mw = float(np.linalg.norm(f_mean)), float(np.linalg.norm(w_mean))
    if abs(mf / g - 1.0) > GRAVITY_TOL and not out.problems:
        guess = _unit_guess(mf, g, accel_units, GRAVITY_TOL)
        like = (f": the accelerometer columns look like {guess}; declare it (--units accel={guess}, or units={{'accel': '{guess}'}})" if guess
                else ": check the accelerometer unit or scale (--units accel=...)")  # fmt: skip
        out.problems.append(f"at rest over {span} the mean specific force is {mf:.6g} m/s^2 as read, but local gravity is {g:.6g} m/s^2{like}")
    if mw > RATE_AT_REST_MAX:
        deg = mw * math.pi / 180.0
        if deg <= RATE_AT_REST_MAX:
            out.problems.append(f"at rest over {span} the mean angular rate is {mw:.6g} rad/s as read; as deg/s it would be {deg:.3g} rad/s, "
                                "a plausible gyro bias plus earth rate: the gyro columns look like deg/s; declare it (--units gyro=deg/s)")  # fmt: skip
        else:
            out.problems.append(f"at rest over {span} the mean angular rate is {mw:.6g} rad/s as read, far above any gyro bias; check the gyro unit "
                                "(--units gyro=...) or whether the record really starts at rest")  # fmt: skip
    elif w_ie_n is not None and c_nb is not None:
        w_exp = c_nb.T @ w_ie_n
        ratio = mw / OMEGA_IE
        cos = float(w_mean @ w_exp) / (mw * OMEGA_IE) if mw > 0 else 0.0
        if abs(ratio * math.pi / 180.0 - 1.0) < 0.1 and cos > 0.98:
            out.problems.append(f"at rest over {span} the gyros read {ratio:.4g} x the earth rate along its direction: the gyro columns "
                                "look like deg/s; declare it (--units gyro=deg/s)")  # fmt: skip
    if c_nb is not None and not out.problems:
        f_exp = c_nb.T @ (-g_n)
        angle = math.degrees(math.acos(max(-1.0, min(1.0, float(f_mean @ f_exp) / (mf * g)))))
        if angle > TILT_TOL_DEG:
            out.problems.append(_direction_problem(f_mean, f_exp, angle, span))
    return out


def _direction_problem(f_mean: FloatArray, f_exp: FloatArray, angle: float, span: str) -> str:
    """What a gravity direction off by ``angle`` degrees looks like, and the declaration to fix it."""
    up = f_mean / np.linalg.norm(f_mean)  # the sensed 'up' in the file's (declared) body axes
    k = int(np.argmax(np.abs(up)))
    axis, sign = "xyz"[k], "+" if up[k] > 0 else "-"
    head = (f"at rest over {span} gravity is sensed {angle:.1f} deg away from where the initial attitude puts it "
            f"(mean specific force {np.array2string(f_mean, precision=4)} m/s^2, expected {np.array2string(f_exp, precision=4)} m/s^2)")
    exp_k = int(np.argmax(np.abs(f_exp)))
    if abs(up[k]) > 0.9 and k == exp_k == 2 and np.sign(up[k]) != np.sign(f_exp[k]):
        return head + ": the z axis points up (as in FLU/ENU-style logs); declare the axes (--axes FLU for x forward, y left, z up, or --axes RFU for x right, y forward, z up)"
    if abs(up[k]) > 0.9 and k != exp_k:
        return head + (f": up is sensed along the file's {sign}{axis} axis: the axes look swapped (or the IMU is mounted on its side); declare "
                       "the file's axes (--axes with three letters F/B, R/L, D/U for its x, y, z, or a 3x3 matrix)")  # fmt: skip
    roll = math.degrees(math.atan2(-f_mean[1], -f_mean[2]))
    pitch = math.degrees(math.atan2(f_mean[0], math.hypot(f_mean[1], f_mean[2])))
    return head + (f": the IMU is tilted (or it was not at rest); the accelerometers say roll {roll:+.2f} deg, pitch {pitch:+.2f} deg "
                   f"if it was: give the initial attitude (--init-roll-deg {roll:.2f} --init-pitch-deg {pitch:.2f})")


def require_physics(check: PhysicsCheck, path: Any) -> None:
    """Raises :class:`PhysicsCheckError` listing the problems of ``check`` (if any)."""
    if check.problems:
        raise PhysicsCheckError(f"{path}: " + "; and ".join(check.problems) + " (or skip this check with --no-physics-check)")
