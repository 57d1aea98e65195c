"""Reference trajectories with exact ideal IMU output.

A :class:`Trajectory` is truth motion on the rotating WGS84 earth written as closed-form
functions of time: a :class:`Start`, a sequence of :class:`Segment` joined by smooth ramps and
:class:`Oscillation` superposed on the whole record. :func:`generate` samples it with the Rust
core (``schuler._core.trajectory_generate``): truth position, velocity and attitude at every
sample boundary, and the increments an error-free ISA would output,

* ``theta_b = ∫ w_ib_b dt`` (rad) and ``dv_b = ∫ f_ib_b dt`` (m/s) over each interval (and over
  each of ``subsamples`` equal sub-intervals), by Gauss–Legendre quadrature of the analytic
  rates (never by differencing the truth), converged to ~1e-15 relative;
* ``w_ib_b`` (rad/s) and ``f_ib_b`` (m/s²) sampled at the boundaries for rate-output sensors.

``f_ib_n = v̇_n + (2 w_ie_n + w_en_n) × v_n − g_n`` with the core's exact WGS84 normal gravity
(the one the navigator uses), ``f_ib_b = c_bn f_ib_n``, ``w_ib_b = w_nb_b + c_bn (w_ie_n +
w_en_n)``. Body axes forward-right-down; ``v_n = c_nb @ v_b``; quaternions scalar first.
See ``docs/trajectory.md`` for the derivations and the scenario TOML format.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from numpy.typing import ArrayLike

import schuler.earth
from schuler import _core
from schuler._config import ConfigError, config_error, read_toml, validate
from schuler._validate import FloatArray, as_array

__all__ = [
    "Start",
    "Segment",
    "Oscillation",
    "Trajectory",
    "ImuData",
    "Scenario",
    "stationary",
    "straight",
    "coordinated_turn",
    "climb",
    "figure8",
    "polar_circling",
    "coning",
    "sculling",
    "rocking",
    "from_segments",
    "from_toml",
    "load_scenario",
    "generate",
    "generate_rows",
    "sample_count",
    "columns_of_rows",
    "state",
    "write_scenario",
    "SCENARIO_DIR",
]

#: Example scenario files shipped with the package.
SCENARIO_DIR = Path(__file__).parent / "scenarios"

#: Height range accepted in scenario files, m above the WGS84 ellipsoid: the earth model's
#: stated range (``schuler.earth.validity``), the same as ``schuler earth`` and ``navigate``.
ALT_MIN: float = schuler.earth.ALT_MIN
ALT_MAX: float = schuler.earth.ALT_MAX

#: Rows per chunk when streaming a record to a file.
CHUNK_ROWS = 131_072
#: Relative tolerance on ``duration * rate_hz`` being a whole number of samples.
WHOLE_SAMPLES_RTOL = 1e-9

_EULER_AXES = {"roll": 0, "pitch": 1, "yaw": 2}
_NED_AXES = {"north": 0, "east": 1, "down": 2}


def _finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"`{name}` must be finite, got {value}")
    return v


@dataclass(frozen=True)
class Start:
    """Start of a trajectory (SI units, radians).

    ``heading`` is the track of the velocity (and of body x) from north towards east;
    ``flight_path`` γ is positive climbing. The attitude is yaw = heading + ``yaw_offset``,
    pitch = γ + ``pitch_offset``, roll = atan(V ψ̇ / g0) + ``roll_offset``.
    """

    lat: float
    lon: float = 0.0
    alt: float = 0.0
    speed: float = 0.0
    heading: float = 0.0
    flight_path: float = 0.0
    roll_offset: float = 0.0
    pitch_offset: float = 0.0
    yaw_offset: float = 0.0
    t0: float = 0.0

    def as_array(self) -> FloatArray:
        """The 10 values in the core's order [t0, lat, lon, alt, speed, heading, flight_path,
        roll_offset, pitch_offset, yaw_offset]."""
        names = ("t0", "lat", "lon", "alt", "speed", "heading", "flight_path", "roll_offset", "pitch_offset", "yaw_offset")
        return np.array([_finite(n, getattr(self, n)) for n in names], dtype=np.float64)


@dataclass(frozen=True)
class Segment:
    """One path segment: over its first ``transition`` s (0 ≤ transition ≤ duration) the speed
    rate, heading rate and flight-path angle ramp smoothly (quintic smoothstep, C² rates) from
    the previous values to ``accel`` (m/s²), ``turn_rate`` (rad/s, positive right) and
    ``flight_path`` (rad), then hold for the rest of ``duration`` (s)."""

    duration: float
    transition: float = 0.0
    accel: float = 0.0
    turn_rate: float = 0.0
    flight_path: float = 0.0

    def as_row(self) -> list[float]:
        return [_finite(n, getattr(self, n)) for n in ("duration", "transition", "accel", "turn_rate", "flight_path")]


@dataclass(frozen=True)
class Oscillation:
    """A sinusoid ``amplitude · sin(2π freq_hz t + phase)`` over the whole record.

    ``kind``: ``"roll"``, ``"pitch"``, ``"yaw"`` (added to that Euler angle, amplitude in rad),
    ``"coning"`` (seed Eq. 3.22 about body z: ``c_nb ← c_nb exp([ρ×])``,
    ``ρ = amplitude [cos, sin, 0]``, amplitude = cone angle in rad), or ``"north"``, ``"east"``,
    ``"down"`` (a displacement along that NED axis, amplitude in m).
    """

    kind: Literal["roll", "pitch", "yaw", "coning", "north", "east", "down"]
    amplitude: float
    freq_hz: float
    phase: float = 0.0

    def as_row(self) -> list[float]:
        if self.kind in _EULER_AXES:
            code, axis = 0.0, _EULER_AXES[self.kind]
        elif self.kind == "coning":
            code, axis = 1.0, 0
        elif self.kind in _NED_AXES:
            code, axis = 2.0, _NED_AXES[self.kind]
        else:
            raise ValueError(f"`kind` must be one of roll, pitch, yaw, coning, north, east, down; got {self.kind!r}")
        return [code, float(axis), _finite("amplitude", self.amplitude), _finite("freq_hz", self.freq_hz), _finite("phase", self.phase)]


@dataclass(frozen=True)
class Trajectory:
    """Analytic trajectory: ``start``, ``segments`` (after the last one the motion continues
    with its rates) and ``oscillations``. Build with the constructors of this module."""

    start: Start
    segments: tuple[Segment, ...] = ()
    oscillations: tuple[Oscillation, ...] = ()

    def with_oscillations(self, *osc: Oscillation) -> Trajectory:
        """A copy with ``osc`` added."""
        return replace(self, oscillations=self.oscillations + tuple(osc))

    @property
    def duration(self) -> float:
        """Sum of the segment durations, s (0 without segments)."""
        return float(sum(s.duration for s in self.segments))

    def _arrays(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        seg = np.array([s.as_row() for s in self.segments], dtype=np.float64).reshape(-1, 5)
        osc = np.array([o.as_row() for o in self.oscillations], dtype=np.float64).reshape(-1, 5)
        return self.start.as_array(), np.ascontiguousarray(seg), np.ascontiguousarray(osc)


# ----------------------------------------------------------------------------- constructors


def stationary(*, lat: float, lon: float = 0.0, alt: float = 0.0, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> Trajectory:
    """At rest at (``lat``, ``lon``, ``alt``) (rad, rad, m) with Z-Y-X attitude (rad):
    ``w_ib_b = c_bn w_ie_n``, ``f_ib_b = −c_bn g_n``."""
    return Trajectory(Start(lat=lat, lon=lon, alt=alt, heading=yaw, flight_path=pitch, roll_offset=roll))


def straight(*, lat: float, lon: float = 0.0, alt: float = 0.0, speed: float, heading: float = 0.0, accel: float = 0.0) -> Trajectory:
    """Straight and level at ``speed`` (m/s) on ``heading`` (rad), speed changing at ``accel`` (m/s²)."""
    return Trajectory(Start(lat=lat, lon=lon, alt=alt, speed=speed, heading=heading), (Segment(1.0, 0.0, accel),))


def coordinated_turn(
    *, lat: float, lon: float = 0.0, alt: float = 0.0, speed: float, heading: float = 0.0, turn_rate: float, transition: float = 0.0
) -> Trajectory:
    """Level coordinated turn at ``turn_rate`` (rad/s, positive right) entered over
    ``transition`` s (0: steady turn from the start); bank φ = atan(V ψ̇ / g0)."""
    return Trajectory(
        Start(lat=lat, lon=lon, alt=alt, speed=speed, heading=heading), (Segment(max(transition, 1.0), transition, 0.0, turn_rate),)
    )


def climb(
    *, lat: float, lon: float = 0.0, alt: float = 0.0, speed: float, heading: float = 0.0, flight_path: float, transition: float = 10.0
) -> Trajectory:
    """Level flight pitching to flight-path angle ``flight_path`` (rad; negative descends)
    over ``transition`` s, then holding it."""
    return Trajectory(
        Start(lat=lat, lon=lon, alt=alt, speed=speed, heading=heading),
        (Segment(max(transition, 1.0), transition, 0.0, 0.0, flight_path),),
    )


def figure8(
    *,
    lat: float,
    lon: float = 0.0,
    alt: float = 0.0,
    speed: float,
    heading: float = 0.0,
    turn_rate: float,
    transition: float = 0.0,
    laps: int = 1,
) -> Trajectory:
    """Closed figure-8 at constant ``speed``: legs crossing at 90°, 270° right and left turns at
    ``turn_rate`` (rad/s > 0) rolled in and out over ``transition`` s; ``laps`` laps, then
    straight. Returns to its start (leg length solved in the core so the loops close)."""
    rows = _core.trajectory_figure8_segments(float(speed), float(turn_rate), float(transition), int(laps))
    segs = tuple(Segment(*map(float, r)) for r in rows)
    return Trajectory(Start(lat=lat, lon=lon, alt=alt, speed=speed, heading=heading), segs)


def coning(
    *, lat: float, lon: float = 0.0, alt: float = 0.0, half_angle: float, freq_hz: float, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0
) -> Trajectory:
    """Coning (seed Eq. 3.22) of cone angle ``half_angle`` (rad) at ``freq_hz`` about body z of a
    vehicle at rest with attitude (``roll``, ``pitch``, ``yaw``)."""
    return stationary(lat=lat, lon=lon, alt=alt, roll=roll, pitch=pitch, yaw=yaw).with_oscillations(Oscillation("coning", half_angle, freq_hz))


def sculling(
    *, lat: float, lon: float = 0.0, alt: float = 0.0, angle_amplitude: float, displacement: float, freq_hz: float, phase: float = 0.0
) -> Trajectory:
    """Sculling at rest, level, heading north: roll ``angle_amplitude`` sin(2πft) (rad) about
    body x and an east displacement ``displacement`` sin(2πft + ``phase``) (m) along body y."""
    return stationary(lat=lat, lon=lon, alt=alt).with_oscillations(
        Oscillation("roll", angle_amplitude, freq_hz), Oscillation("east", displacement, freq_hz, phase)
    )


def rocking(
    *,
    lat: float,
    lon: float = 0.0,
    alt: float = 0.0,
    yaw: float = 0.0,
    roll_amplitude: float = math.radians(80.0),
    roll_freq_hz: float = 1.0,
    pitch_amplitude: float = math.radians(15.0),
    pitch_freq_hz: float = 0.8,
) -> Trajectory:
    """Scoresby-style rocking at rest (seed §3.9.1): roll ±80° and pitch ±15° by default,
    periods near 1 s."""
    return stationary(lat=lat, lon=lon, alt=alt, yaw=yaw).with_oscillations(
        Oscillation("roll", roll_amplitude, roll_freq_hz), Oscillation("pitch", pitch_amplitude, pitch_freq_hz)
    )


def from_segments(start: Start, segments: Sequence[Segment] = (), oscillations: Sequence[Oscillation] = ()) -> Trajectory:
    """A trajectory from explicit parts (validated by the core when generated)."""
    return Trajectory(start, tuple(segments), tuple(oscillations))


# ----------------------------------------------------------------------------- generation


@dataclass(frozen=True)
class ImuData:
    """Truth at n+1 boundaries and ideal IMU output over n intervals.

    Attributes (SI, rad; body axes forward-right-down; NED; quaternions scalar first):
    ``t, lat, lon, alt, roll, pitch, yaw`` (n+1,); ``v_n`` (n+1, 3) m/s; ``q_nb`` (n+1, 4)
    with ``v_n = q_nb ⊗ v_b ⊗ q_nb*``; ``w_ib_b`` (n+1, 3) rad/s and ``f_ib_b`` (n+1, 3) m/s²
    sampled at the boundaries; ``theta_b``, ``dv_b`` (n, 3) rad and m/s over each interval;
    ``theta_sub``, ``dv_sub`` (n, k, 3) over each of the k = ``subsamples`` sub-intervals;
    ``dt`` scalar interval, s.
    """

    t: FloatArray
    lat: FloatArray
    lon: FloatArray
    alt: FloatArray
    v_n: FloatArray
    q_nb: FloatArray
    roll: FloatArray
    pitch: FloatArray
    yaw: FloatArray
    w_ib_b: FloatArray
    f_ib_b: FloatArray
    theta_b: FloatArray
    dv_b: FloatArray
    theta_sub: FloatArray
    dv_sub: FloatArray
    dt: float
    subsamples: int
    meta: dict[str, float] = field(default_factory=dict)
    #: ECEF truth (n+1, 3) m, (n+1, 3) m/s, (n+1, 4) ``q_eb``: regular over the poles, where
    #: ``lon``/``v_n``/``q_nb`` depend on the longitude ``ecef_to_lla`` picks on the axis. Set by
    #: :func:`polar_circling` only.
    r_e: FloatArray | None = None
    v_e: FloatArray | None = None
    q_eb: FloatArray | None = None

    def __len__(self) -> int:
        return int(self.theta_b.shape[0])

    def columns(self) -> dict[str, FloatArray]:
        """The file columns, one row per boundary k = 0..n (see ``docs/trajectory.md``).

        Increment columns of row k hold the increments over (t_{k-1}, t_k]; row 0 (the
        initial state) holds zeros there."""
        n, k = len(self), self.subsamples
        cols: dict[str, FloatArray] = {"t": self.t, "lat": self.lat, "lon": self.lon, "alt": self.alt}
        for i, a in enumerate("ned"):
            cols[f"v_{a}"] = self.v_n[:, i]
        for i in range(4):
            cols[f"q{i}"] = self.q_nb[:, i]
        cols.update(roll=self.roll, pitch=self.pitch, yaw=self.yaw)
        pad = np.zeros((1, 3))
        for name, arr in (("theta", self.theta_b), ("dv", self.dv_b)):
            full = np.vstack([pad, arr])
            for i, a in enumerate("xyz"):
                cols[f"{name}_{a}"] = full[:, i]
        for name, arr in (("w", self.w_ib_b), ("f", self.f_ib_b)):
            for i, a in enumerate("xyz"):
                cols[f"{name}_{a}"] = arr[:, i]
        if k > 1:
            for name, arr in (("theta", self.theta_sub), ("dv", self.dv_sub)):
                full = np.vstack([np.zeros((1, k, 3)), arr.reshape(n, k, 3)])
                for j in range(k):
                    for i, a in enumerate("xyz"):
                        cols[f"{name}{j}_{a}"] = full[:, j, i]
        return cols

    def to_csv(self, path: str | Path) -> Path:
        """Writes :meth:`columns` as CSV (header row, full double precision)."""
        p = Path(path)
        cols = self.columns()
        data = np.column_stack(list(cols.values()))
        header = f"# schuler trajectory: dt={self.dt!r} s, subsamples={self.subsamples}\n" + ",".join(cols)
        np.savetxt(p, data, delimiter=",", header=header, comments="", fmt="%.17g")
        return p

    def to_parquet(self, path: str | Path) -> Path:
        """Writes :meth:`columns` as Parquet (float64 columns; ``dt`` and ``subsamples`` in the
        schema metadata)."""
        import pyarrow as pa  # type: ignore[import-untyped]
        import pyarrow.parquet as pq  # type: ignore[import-untyped]

        p = Path(path)
        table = pa.table(self.columns())
        table = table.replace_schema_metadata({"schuler.dt": repr(self.dt), "schuler.subsamples": str(self.subsamples)})
        pq.write_table(table, p)
        return p

    def write(self, path: str | Path) -> Path:
        """Writes CSV or Parquet by the suffix (``.csv`` / ``.parquet``)."""
        p = Path(path)
        if p.suffix.lower() == ".csv":
            return self.to_csv(p)
        if p.suffix.lower() in (".parquet", ".pq"):
            return self.to_parquet(p)
        raise ValueError(f"`out_path` must end in .csv or .parquet, got {p.name!r}")


def sample_count(rate_hz: float, duration: float, *, names: tuple[str, str] = ("rate_hz", "duration"), where: str = "") -> int:
    """Number of sample intervals ``n = duration · rate_hz``, refusing a duration that is not a
    whole number of intervals (within ``WHOLE_SAMPLES_RTOL``) instead of shortening it: the
    message gives the two nearest valid durations. ``names`` are the argument/key names and
    ``where`` (e.g. ``"traj.toml: [output]"``) prefixes the message."""
    rate_name, dur_name = names
    pre = f"{where} " if where else ""  # e.g. "traj.toml: [output]"
    rate_hz = _finite(rate_name, rate_hz)
    duration = _finite(dur_name, duration)
    if rate_hz <= 0:
        raise ValueError(f"{pre}`{rate_name}` must be > 0 Hz, got {rate_hz}")
    if duration < 0:
        raise ValueError(f"{pre}`{dur_name}` must be >= 0 s, got {duration}")
    x = duration * rate_hz
    n = round(x)
    if abs(n - x) > WHOLE_SAMPLES_RTOL * max(1.0, x):
        lo, hi = math.floor(x), math.ceil(x)
        near = " or ".join(f"{k / rate_hz:.12g} s ({k} samples)" for k in (lo, hi) if k > 0)
        what = f"{where} {dur_name}: {duration!r} s" if where else f"`{dur_name}` = {duration!r} s"
        raise ValueError(f"{what} is not a whole number of sample intervals of {1 / rate_hz:.12g} s ({x:.9g} intervals); use {near}")
    return int(n)


def _sample_count(rate_hz: float, duration: float) -> int:
    return sample_count(rate_hz, duration)


def generate(
    traj: Trajectory,
    *,
    rate_hz: float,
    duration: float,
    subsamples: int = 1,
    nodes: int = 8,
    max_step: float | None = None,
    earth_rate: float | None = None,
) -> ImuData:
    """Samples ``traj`` at ``rate_hz`` for ``duration`` s (a whole number of intervals).

    Parameters
    ----------
    traj : Trajectory
    rate_hz : float
        Sample rate, Hz; dt = 1/rate_hz.
    duration : float
        Length of the record, s; n = duration·rate_hz intervals.
    subsamples : int
        Equal sub-intervals per interval for multi-sample coning algorithms (``theta_sub``).
    nodes, max_step : int, float or None
        Quadrature refinement (tests only): Gauss nodes per step and longest step, s. With
        ``nodes <= 8`` each step uses the fewest nodes its length needs (at most ``nodes``);
        above 8 every step uses all of them.
    earth_rate : float or None
        Replaces the WGS84 earth rotation rate, rad/s (tests only, e.g. 0 for a still earth).

    Returns
    -------
    ImuData
    """
    n = _sample_count(rate_hz, duration)
    if not isinstance(subsamples, (int, np.integer)) or subsamples < 1:
        raise ValueError(f"`subsamples` must be an integer >= 1, got {subsamples!r}")
    start, seg, osc = traj._arrays()
    d = _core.trajectory_generate(start, seg, osc, 1.0 / rate_hz, n, int(subsamples), int(nodes), max_step, earth_rate)
    e = d["euler"]
    k = int(subsamples)
    return ImuData(
        t=d["t"],
        lat=d["lat"],
        lon=d["lon"],
        alt=d["alt"],
        v_n=d["v_n"],
        q_nb=d["q_nb"],
        roll=np.ascontiguousarray(e[:, 0]),
        pitch=np.ascontiguousarray(e[:, 1]),
        yaw=np.ascontiguousarray(e[:, 2]),
        w_ib_b=d["w_ib_b"],
        f_ib_b=d["f_ib_b"],
        theta_b=d["theta_b"],
        dv_b=d["dv_b"],
        theta_sub=d["theta_sub"].reshape(n, k, 3),
        dv_sub=d["dv_sub"].reshape(n, k, 3),
        dt=float(d["dt"]),
        subsamples=k,
        meta={"g0": float(d["g0"]), "max_step": float(d["max_step"])},
    )


def _column_units(k: int) -> dict[str, str]:
    units = {"t": "s", "lat": "rad", "lon": "rad", "alt": "m", "v_n": "m/s", "v_e": "m/s", "v_d": "m/s",
             "q0": "1", "q1": "1", "q2": "1", "q3": "1", "roll": "rad", "pitch": "rad", "yaw": "rad"}
    for a in "xyz":
        units.update({f"theta_{a}": "rad", f"dv_{a}": "m/s", f"w_{a}": "rad/s", f"f_{a}": "m/s^2"})
        if k > 1:
            for j in range(k):
                units.update({f"theta{j}_{a}": "rad", f"dv{j}_{a}": "m/s"})
    return units


def columns_of_rows(d: dict[str, FloatArray], subsamples: int) -> dict[str, FloatArray]:
    """The file columns (those of :meth:`ImuData.columns`, in its order) of one chunk of rows
    from ``_core._TrajectoryStream.next_rows``."""
    k = int(subsamples)
    cols: dict[str, FloatArray] = {"t": d["t"], "lat": d["lat"], "lon": d["lon"], "alt": d["alt"]}
    for i, a in enumerate("ned"):
        cols[f"v_{a}"] = d["v_n"][:, i]
    for i in range(4):
        cols[f"q{i}"] = d["q_nb"][:, i]
    e = d["euler"]
    cols.update(roll=e[:, 0], pitch=e[:, 1], yaw=e[:, 2])
    for name, key in (("theta", "theta_b"), ("dv", "dv_b"), ("w", "w_ib_b"), ("f", "f_ib_b")):
        for i, a in enumerate("xyz"):
            cols[f"{name}_{a}"] = d[key][:, i]
    if k > 1:
        m = d["t"].shape[0]
        for name, key in (("theta", "theta_sub"), ("dv", "dv_sub")):
            sub = d[key].reshape(m, k, 3)
            for j in range(k):
                for i, a in enumerate("xyz"):
                    cols[f"{name}{j}_{a}"] = sub[:, j, i]
    return cols


def generate_rows(
    traj: Trajectory,
    *,
    rate_hz: float,
    duration: float,
    subsamples: int = 1,
    chunk_rows: int = CHUNK_ROWS,
    nodes: int = 8,
    max_step: float | None = None,
    earth_rate: float | None = None,
) -> Iterator[dict[str, FloatArray]]:
    """:func:`generate` streamed: yields the file columns of :meth:`ImuData.columns` in chunks
    of at most ``chunk_rows`` rows (n + 1 rows in all, row 0 the start with zero increments),
    so a record of any length is produced in bounded memory. The core generator carries its
    integration state across chunks: the concatenated chunks equal ``generate(...).columns()``
    bit for bit, whatever ``chunk_rows``."""
    n = _sample_count(rate_hz, duration)
    if not isinstance(subsamples, (int, np.integer)) or subsamples < 1:
        raise ValueError(f"`subsamples` must be an integer >= 1, got {subsamples!r}")
    if not isinstance(chunk_rows, (int, np.integer)) or chunk_rows < 1:
        raise ValueError(f"`chunk_rows` must be an integer >= 1, got {chunk_rows!r}")
    for d in _raw_rows(traj, n, 1.0 / rate_hz, int(subsamples), int(chunk_rows), nodes=nodes, max_step=max_step, earth_rate=earth_rate):
        yield columns_of_rows(d, int(subsamples))


def _raw_rows(
    traj: Trajectory, n: int, dt: float, subsamples: int, chunk_rows: int, *, nodes: int = 8, max_step: float | None = None, earth_rate: float | None = None
) -> Iterator[dict[str, FloatArray]]:
    """The n + 1 rows of the core row stream as its dicts (``t``, ``lat``, ``v_n``, ``q_nb``,
    ``euler``, ``theta_b``, ... per row), at most ``chunk_rows`` rows each."""
    start, seg, osc = traj._arrays()
    stream = _core._TrajectoryStream(start, seg, osc, dt, subsamples, int(nodes), max_step, earth_rate)
    left = n + 1
    while left > 0:
        m = min(chunk_rows, left)
        yield stream.next_rows(m)
        left -= m


def polar_circling(
    *,
    rate_hz: float,
    duration: float,
    north: bool = True,
    radius: float = 20_000.0,
    period: float = 600.0,
    lon_rate: float = 2.0 * math.pi / 3600.0,
    alt: float = 1500.0,
    roll_amplitude: float = 0.05,
    subsamples: int = 1,
) -> ImuData:
    """Truth and ideal IMU of a vehicle circling over a pole, formulated in ECEF.

    Latitude ``±pi/2 + (radius/R_pole)·sin(2 pi t/period - pi/2)`` (starts ``radius`` m on the
    near side and crosses the pole twice per period), the meridian plane turning at
    ``lon_rate`` rad/s so each crossing follows another meridian; height ``alt`` m; body x along
    increasing latitude with a roll oscillation of ``roll_amplitude`` rad at 0.2 Hz and pitch a
    quarter of it at 0.13 Hz. Increments come from the same quadrature as :func:`generate`.
    The NED navigator cannot pass the poles; run ``strapdown.integrate(..., frame="wander")`` or
    ``"ecef"`` and compare positions in ECEF (``r_e``), not in latitude/longitude.
    """
    n = _sample_count(rate_hz, duration)
    if not isinstance(subsamples, (int, np.integer)) or subsamples < 1:
        raise ValueError(f"`subsamples` must be an integer >= 1, got {subsamples!r}")
    args = {name: _finite(name, v) for name, v in (("radius", radius), ("period", period), ("lon_rate", lon_rate), ("alt", alt), ("roll_amplitude", roll_amplitude))}
    d = _core.trajectory_polar_circling(bool(north), args["radius"], args["period"], args["lon_rate"], args["alt"], args["roll_amplitude"], 1.0 / rate_hz, n, int(subsamples))
    e = d["euler"]
    k = int(subsamples)
    return ImuData(
        t=d["t"], lat=d["lat"], lon=d["lon"], alt=d["alt"], v_n=d["v_n"], q_nb=d["q_nb"],
        roll=np.ascontiguousarray(e[:, 0]), pitch=np.ascontiguousarray(e[:, 1]), yaw=np.ascontiguousarray(e[:, 2]),
        w_ib_b=d["w_ib_b"], f_ib_b=d["f_ib_b"], theta_b=d["theta_b"], dv_b=d["dv_b"],
        theta_sub=d["theta_sub"].reshape(n, k, 3), dv_sub=d["dv_sub"].reshape(n, k, 3),
        dt=float(d["dt"]), subsamples=k, r_e=d["r_e"], v_e=d["v_e"], q_eb=d["q_eb"],
    )  # fmt: skip


def state(traj: Trajectory, t: ArrayLike, *, earth_rate: float | None = None) -> dict[str, FloatArray]:
    """Truth at arbitrary times ``t`` (m,) s ≥ t0 (position integrated from the start for each
    time): ``lat, lon, alt`` (m,), ``v_n, euler, w_ib_b, f_ib_b`` (m, 3), ``q_nb`` (m, 4)."""
    tt = np.ascontiguousarray(as_array("t", t).reshape(-1))
    start, seg, osc = traj._arrays()
    return dict(_core.trajectory_state(start, seg, osc, tt, earth_rate))


# ----------------------------------------------------------------------------- scenario files



class StartModel(BaseModel):
    """``[start]`` table: position and initial motion (degrees suffixed, else SI)."""

    model_config = ConfigDict(extra="forbid")

    lat_deg: Annotated[float, Field(ge=-89.99, le=89.99, allow_inf_nan=False)]
    lon_deg: Annotated[float, Field(ge=schuler.earth.LON_MIN_DEG, le=schuler.earth.LON_MAX_DEG, allow_inf_nan=False)] = 0.0
    alt: Annotated[float, Field(ge=ALT_MIN, le=ALT_MAX, allow_inf_nan=False)] = 0.0
    speed: Annotated[float, Field(ge=0.0, le=10_000.0, allow_inf_nan=False)] = 0.0
    heading_deg: Annotated[float, Field(ge=-360.0, le=360.0, allow_inf_nan=False)] = 0.0
    flight_path_deg: Annotated[float, Field(gt=-90.0, lt=90.0, allow_inf_nan=False)] = 0.0
    roll_deg: Annotated[float, Field(ge=-180.0, le=180.0, allow_inf_nan=False)] = 0.0
    pitch_deg: Annotated[float, Field(gt=-90.0, lt=90.0, allow_inf_nan=False)] = 0.0
    yaw_deg: Annotated[float, Field(ge=-360.0, le=360.0, allow_inf_nan=False)] = 0.0


class SegmentModel(BaseModel):
    """``[[segment]]``: see :class:`Segment` (turn rate in deg/s)."""

    model_config = ConfigDict(extra="forbid")

    duration: Annotated[float, Field(gt=0.0, le=1e7, allow_inf_nan=False)]
    transition: Annotated[float, Field(ge=0.0, allow_inf_nan=False)] = 0.0
    accel: Annotated[float, Field(ge=-100.0, le=100.0, allow_inf_nan=False)] = 0.0
    turn_rate_dps: Annotated[float, Field(ge=-360.0, le=360.0, allow_inf_nan=False)] = 0.0
    flight_path_deg: Annotated[float, Field(gt=-90.0, lt=90.0, allow_inf_nan=False)] = 0.0

    @model_validator(mode="after")
    def _transition_fits(self) -> SegmentModel:
        if self.transition > self.duration:
            raise ValueError(f"`transition` ({self.transition} s) must not exceed `duration` ({self.duration} s)")
        return self


class OscillationModel(BaseModel):
    """``[[oscillation]]``: see :class:`Oscillation`. Angles in ``amplitude_deg``,
    displacements (north/east/down) in ``amplitude`` (m)."""

    model_config = ConfigDict(extra="forbid")

    kind: Literal["roll", "pitch", "yaw", "coning", "north", "east", "down"]
    amplitude_deg: Annotated[float, Field(ge=0.0, lt=180.0, allow_inf_nan=False)] | None = None
    amplitude: Annotated[float, Field(ge=0.0, le=1000.0, allow_inf_nan=False)] | None = None
    freq_hz: Annotated[float, Field(ge=0.0, le=1e5, allow_inf_nan=False)]
    phase_deg: Annotated[float, Field(ge=-360.0, le=360.0, allow_inf_nan=False)] = 0.0

    @model_validator(mode="after")
    def _amplitude_unit(self) -> OscillationModel:
        linear = self.kind in _NED_AXES
        if linear and (self.amplitude is None or self.amplitude_deg is not None):
            raise ValueError(f"`amplitude` (m) is required for kind {self.kind!r}, and `amplitude_deg` is not allowed")
        if not linear and (self.amplitude_deg is None or self.amplitude is not None):
            raise ValueError(f"`amplitude_deg` is required for kind {self.kind!r}, and `amplitude` (m) is not allowed")
        return self


class Figure8Model(BaseModel):
    """``[figure8]``: a closed figure-8 flown at the start speed before any ``[[segment]]``."""

    model_config = ConfigDict(extra="forbid")

    turn_rate_dps: Annotated[float, Field(gt=0.0, le=360.0, allow_inf_nan=False)]
    transition: Annotated[float, Field(ge=0.0, allow_inf_nan=False)] = 0.0
    laps: Annotated[int, Field(ge=1, le=100_000)] = 1


class OutputModel(BaseModel):
    """``[output]``: sampling of the record."""

    model_config = ConfigDict(extra="forbid")

    rate_hz: Annotated[float, Field(gt=0.0, le=1e6, allow_inf_nan=False)]
    duration: Annotated[float, Field(gt=0.0, le=1e7, allow_inf_nan=False)]
    subsamples: Annotated[int, Field(ge=1, le=64)] = 1


class ScenarioModel(BaseModel):
    """A whole scenario TOML file."""

    model_config = ConfigDict(extra="forbid")

    name: str = ""
    description: str = ""
    start: StartModel
    figure8: Figure8Model | None = None
    segment: list[SegmentModel] = []
    oscillation: list[OscillationModel] = []
    output: OutputModel


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario: the trajectory and how to sample it."""

    name: str
    trajectory: Trajectory
    rate_hz: float
    duration: float
    subsamples: int

    #: The file the scenario was read from (for messages), if any.
    path: Path | None = None

    @property
    def n(self) -> int:
        """Number of sample intervals (rows - 1)."""
        return _sample_count(self.rate_hz, self.duration)

    def generate(self) -> ImuData:
        """The whole record in memory."""
        return generate(self.trajectory, rate_hz=self.rate_hz, duration=self.duration, subsamples=self.subsamples)

    def raw_rows(self, chunk_rows: int = CHUNK_ROWS) -> Iterator[dict[str, FloatArray]]:
        """The record as the core's row dicts (``t``, ``lat``, ``lon``, ``alt`` (m,), ``v_n``,
        ``euler``, ``theta_b``, ``dv_b`` (m, 3), ``q_nb`` (m, 4), ...), row 0 the start."""
        return _raw_rows(self.trajectory, self.n, 1.0 / self.rate_hz, self.subsamples, int(chunk_rows))

    def rows(self, chunk_rows: int = CHUNK_ROWS) -> Iterator[dict[str, FloatArray]]:
        """The record as file-column chunks (:func:`generate_rows`), in bounded memory."""
        return generate_rows(self.trajectory, rate_hz=self.rate_hz, duration=self.duration, subsamples=self.subsamples, chunk_rows=chunk_rows)


def _scenario_from_model(m: ScenarioModel) -> Scenario:
    s = m.start
    start = Start(
        lat=math.radians(s.lat_deg),
        lon=math.radians(s.lon_deg),
        alt=s.alt,
        speed=s.speed,
        heading=math.radians(s.heading_deg) + (math.radians(s.yaw_deg) if s.speed == 0 else 0.0),
        flight_path=math.radians(s.flight_path_deg) + (math.radians(s.pitch_deg) if s.speed == 0 else 0.0),
        roll_offset=math.radians(s.roll_deg),
        pitch_offset=0.0 if s.speed == 0 else math.radians(s.pitch_deg),
        yaw_offset=0.0 if s.speed == 0 else math.radians(s.yaw_deg),
    )
    segs: list[Segment] = []
    if m.figure8 is not None:
        if s.speed <= 0:
            raise ValueError(f"[start] speed: must be > 0 m/s for a [figure8], got {s.speed!r}")
        f8 = figure8(lat=start.lat, speed=s.speed, turn_rate=math.radians(m.figure8.turn_rate_dps), transition=m.figure8.transition, laps=m.figure8.laps)
        segs.extend(f8.segments)
    segs.extend(Segment(g.duration, g.transition, g.accel, math.radians(g.turn_rate_dps), math.radians(g.flight_path_deg)) for g in m.segment)
    osc = [
        Oscillation(
            o.kind,
            (o.amplitude or 0.0) if o.kind in _NED_AXES else math.radians(o.amplitude_deg or 0.0),
            o.freq_hz,
            math.radians(o.phase_deg),
        )
        for o in m.oscillation
    ]
    out = m.output
    return Scenario(m.name, Trajectory(start, tuple(segs), tuple(osc)), out.rate_hz, out.duration, out.subsamples)


def load_scenario(path: str | Path) -> Scenario:
    """Reads and validates a scenario TOML (``[start]``, optional ``[figure8]``,
    ``[[segment]]``, ``[[oscillation]]``, ``[output]``; see ``docs/trajectory.md``).

    Raises :class:`schuler._config.ConfigError` (a ``ValueError``) in one line naming the file
    and the key, e.g. ``traj.toml: [[segment]] #2 transition: must be >= 0, got -1.0``, for
    unknown or missing keys, wrong types, out-of-range values and a duration that is not a
    whole number of sample intervals."""
    p = Path(path)
    m = validate(ScenarioModel, read_toml(p), path=p)
    try:
        sc = _scenario_from_model(m)
    except ConfigError:
        raise
    except ValueError as exc:
        raise config_error(p, "", str(exc)) from None
    sample_count(sc.rate_hz, sc.duration, names=("rate_hz", "duration"), where=f"{p}: [output]")
    return replace(sc, path=p)


def from_toml(path: str | Path) -> Trajectory:
    """The trajectory of a scenario TOML (see :func:`load_scenario`)."""
    return load_scenario(path).trajectory


def write_scenario(
    scenario_path: str | Path,
    out_path: str | Path,
    *,
    chunk_rows: int = CHUNK_ROWS,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Generates the scenario at ``scenario_path`` and streams truth and ideal IMU to
    ``out_path`` (``.csv`` or ``.parquet``, the columns of :meth:`ImuData.columns` with their
    units) in chunks of ``chunk_rows`` rows, so memory stays bounded whatever the duration;
    ``progress(rows_done, rows_total)`` is called after each chunk. For
    ``schuler trajectory SCENARIO.toml --out``."""
    from schuler.io._tables import TableWriter, file_format

    out = Path(out_path)
    file_format(out, "out_path")
    sc = load_scenario(scenario_path)
    total = sc.n + 1
    k = sc.subsamples
    units = _column_units(k)
    meta = {"schuler.dt": repr(1.0 / sc.rate_hz), "schuler.subsamples": str(k), "schuler.scenario": Path(scenario_path).name}
    writer: TableWriter | None = None
    done = 0
    try:
        for cols in sc.rows(chunk_rows):
            if writer is None:
                writer = TableWriter(out, list(cols), units=units, metadata=meta, arg="out_path")
            writer.write(cols)
            done += len(cols["t"])
            if progress is not None:
                progress(done, total)
    finally:
        if writer is not None:
            writer.close()
    return out
