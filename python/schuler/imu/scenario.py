"""The tables of an IMU simulation TOML file (see :func:`schuler.imu.simulate_scenario`):
``[imu]`` (an :class:`ImuConfig`), ``[scenario]`` (:class:`ScenarioConfig`, the ideal inputs)
and the optional ``[altimeter]`` (:class:`AltimeterConfig`, the ``alt_aiding`` column).

Every error names the file and the key in one line
(``sim.toml: [imu.gyro] arw_deg_rt_h: must be >= 0, got -1``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from schuler._config import ConfigError, config_error, read_toml, validate
from schuler._validate import FloatArray, as_array
from schuler.imu.config import ImuConfig

if TYPE_CHECKING:
    from schuler.trajectory import ImuData, Scenario

#: Rows per chunk when streaming a simulation to a file.
CHUNK_ROWS = 131_072


class ScenarioConfig(BaseModel):
    """Ideal inputs of a simulation: constant rates, an ``.npz`` of increments, or a reference
    trajectory scenario TOML (``trajectory = "figure8.toml"``, see ``docs/trajectory.md``) whose
    exact ideal increments are used (its sample interval must equal ``dt_s``)."""

    model_config = ConfigDict(extra="forbid")

    dt_s: Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
    duration_s: Annotated[float, Field(gt=0.0, allow_inf_nan=False)] | None = None
    seed: Annotated[int, Field(ge=0)] = 0
    w_ib_b: list[float] | None = None
    f_ib_b: list[float] | None = None
    input_npz: str | None = None
    trajectory: str | None = None
    temperature_c: Annotated[float, Field(allow_inf_nan=False)] | None = None

    @model_validator(mode="after")
    def _one_source(self) -> ScenarioConfig:
        if self.trajectory is not None:
            others = [k for k in ("input_npz", "w_ib_b", "f_ib_b", "duration_s") if getattr(self, k) is not None]
            if others:
                raise ValueError(f"`trajectory` gives the inputs and the duration; drop {others}")
            return self
        if self.input_npz is None:
            if self.duration_s is None or self.w_ib_b is None or self.f_ib_b is None:
                raise ValueError("give `input_npz`, or `duration_s` with constant `w_ib_b` and `f_ib_b`")
            for name in ("w_ib_b", "f_ib_b"):
                v = getattr(self, name)
                if len(v) != 3 or not all(math.isfinite(x) for x in v):
                    raise ValueError(f"`{name}` must be 3 finite values, got {v}")
        elif self.w_ib_b is not None or self.f_ib_b is not None:
            raise ValueError("give either `input_npz` or constant `w_ib_b`/`f_ib_b`, not both")
        return self

    def constant_samples(self, where: str = "") -> int:
        """Samples of the constant-rate source: ``duration_s / dt_s``, refused (with the two
        nearest valid durations) unless a whole number."""
        from schuler.trajectory import sample_count

        assert self.duration_s is not None
        return sample_count(1.0 / self.dt_s, self.duration_s, names=("dt_s", "duration_s"), where=where)

    def truth(self, base: Path) -> dict[str, FloatArray] | None:
        """Truth of the ``trajectory`` source at the n + 1 sample boundaries (``lat``, ``lon``,
        ``alt``, ``v_n``, ``q_nb``; rad, m, m/s), or None for the other sources."""
        if self.trajectory is None:
            return None
        d = self._trajectory_data(base)
        return {"lat": d.lat, "lon": d.lon, "alt": d.alt, "v_n": d.v_n, "q_nb": d.q_nb}

    def trajectory_scenario(self, base: Path) -> Scenario:
        """The loaded ``trajectory`` scenario, its rate checked against ``dt_s``."""
        from schuler import trajectory as tj

        assert self.trajectory is not None
        p = Path(self.trajectory)
        sc = tj.load_scenario(p if p.is_absolute() else base / p)
        if abs(sc.rate_hz * self.dt_s - 1.0) > 1e-12:
            raise ValueError(f"`dt_s` = {self.dt_s} s differs from the trajectory's 1/rate_hz = {1.0 / sc.rate_hz} s")
        return sc

    def _trajectory_data(self, base: Path) -> ImuData:
        # the IMU samples whole intervals: the interval increments, whatever the sub-sampling
        return self.trajectory_scenario(base).generate()

    def _npz(self, base: Path) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        assert self.input_npz is not None
        p = Path(self.input_npz)
        data = np.load(p if p.is_absolute() else base / p)
        th = as_array("theta_b", data["theta_b"], (3,))
        dv = as_array("dv_b", data["dv_b"], (3,))
        temp = as_array("temperature", data["temperature"]) if "temperature" in data else None
        return th, dv, temp

    def inputs(self, base: Path) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        """Ideal ``theta_b``, ``dv_b`` (n, 3) and the temperature (n,) or None, whole."""
        if self.trajectory is not None:
            d = self._trajectory_data(base)
            th, dv, temp = d.theta_b, d.dv_b, None
        elif self.input_npz is not None:
            th, dv, temp = self._npz(base)
        else:
            assert self.w_ib_b is not None and self.f_ib_b is not None
            n = self.constant_samples()
            th = np.tile(np.asarray(self.w_ib_b) * self.dt_s, (n, 1))
            dv = np.tile(np.asarray(self.f_ib_b) * self.dt_s, (n, 1))
            temp = None
        if temp is None and self.temperature_c is not None:
            temp = np.full(th.shape[0], self.temperature_c)
        return th, dv, temp


class AltimeterConfig(BaseModel):
    """``[altimeter]``: the reference height column ``alt_aiding`` (m above the WGS84
    ellipsoid at each row time) taken from the truth of the ``trajectory`` source, plus white
    noise of standard deviation ``sigma`` (m), seeded by ``[scenario] seed``."""

    model_config = ConfigDict(extra="forbid")

    sigma: Annotated[float, Field(ge=0.0, le=1e5, allow_inf_nan=False)] = 0.0


#: Sub-stream tag of the altimeter noise (``numpy`` PCG64 seeded by ``[seed, ALT_STREAM]``):
#: independent of the IMU noise streams of the core.
ALT_STREAM = 0x616C74


@dataclass(frozen=True)
class Simulation:
    """A loaded simulation file."""

    path: Path
    imu: ImuConfig
    scenario: ScenarioConfig
    altimeter: AltimeterConfig | None

    @property
    def base(self) -> Path:
        """Directory relative paths are resolved against."""
        return self.path.parent

    def samples(self) -> int:
        """Number of IMU samples n (the file has n + 1 rows)."""
        sc = self.scenario
        if sc.trajectory is not None:
            return sc.trajectory_scenario(self.base).n
        if sc.input_npz is not None:
            return int(self._npz_shape()[0])
        return sc.constant_samples(where=f"{self.path}: [scenario]")

    def _npz_shape(self) -> tuple[int, ...]:
        return self.scenario._npz(self.base)[0].shape

    def input_rows(self, chunk_rows: int = CHUNK_ROWS) -> Iterator[dict[str, Any]]:
        """The ideal inputs in file-row form, chunk by chunk: ``t`` (m,) s, ``theta_b``,
        ``dv_b`` (m, 3) over the interval ending at the row (row 0: zeros), ``temperature`` (m,)
        °C or absent, and with the ``trajectory`` source the truth ``lat``, ``lon``, ``alt``
        (m,), ``v_n``, ``euler`` (m, 3), ``q_nb`` (m, 4) at the row time."""
        sc = self.scenario
        dt = sc.dt_s
        if sc.trajectory is not None:
            for d in sc.trajectory_scenario(self.base).raw_rows(chunk_rows):
                row = {k: d[k] for k in ("t", "theta_b", "dv_b", "lat", "lon", "alt", "v_n", "euler", "q_nb")}
                if sc.temperature_c is not None:
                    row["temperature"] = np.full(d["t"].shape[0], sc.temperature_c)
                yield row
            return
        th: FloatArray | None
        dv: FloatArray | None
        temp: FloatArray | None
        if sc.input_npz is not None:
            th, dv, temp = sc._npz(self.base)
            if dv.shape != th.shape or th.ndim != 2:
                raise ValueError(f"{self.path}: [scenario] input_npz: `dv_b` must have the shape of `theta_b` (n, 3), got {dv.shape} and {th.shape}")
            n = th.shape[0]
        else:
            assert sc.w_ib_b is not None and sc.f_ib_b is not None
            n = sc.constant_samples(where=f"{self.path}: [scenario]")
            th = dv = temp = None
        for r0 in range(0, n + 1, chunk_rows):
            r1 = min(r0 + chunk_rows, n + 1)
            m = r1 - r0
            s0, s1 = max(r0, 1) - 1, r1 - 1  # samples ending at rows max(r0, 1) .. r1 - 1
            pad = 1 if r0 == 0 else 0
            if th is None:
                assert sc.w_ib_b is not None and sc.f_ib_b is not None
                thc = np.tile(np.asarray(sc.w_ib_b) * dt, (m, 1))
                dvc = np.tile(np.asarray(sc.f_ib_b) * dt, (m, 1))
                if pad:
                    thc[0] = 0.0
                    dvc[0] = 0.0
            else:
                assert dv is not None
                thc = np.concatenate([np.zeros((pad, 3)), th[s0:s1]])
                dvc = np.concatenate([np.zeros((pad, 3)), dv[s0:s1]])
            row = {"t": np.arange(r0, r1, dtype=np.float64) * dt, "theta_b": thc, "dv_b": dvc}
            if temp is not None:
                row["temperature"] = np.concatenate([np.full(pad, temp[0] if temp.size else 0.0), temp[s0:s1]])
            elif sc.temperature_c is not None:
                row["temperature"] = np.full(m, sc.temperature_c)
            yield row


def load_simulation(path: str | Path) -> Simulation:
    """Reads ``[imu]``, ``[scenario]`` and the optional ``[altimeter]`` of a TOML file; any
    error is one line naming the file and the key."""
    p = Path(path)
    data = read_toml(p)
    extra = sorted(set(data) - {"imu", "scenario", "altimeter"})
    if extra:
        raise config_error(p, f"[{extra[0]}]", "unknown table; expected [imu], [scenario] and optionally [altimeter]")
    if "scenario" not in data:
        raise config_error(p, "[scenario]", "is required (dt_s and the input source)")
    imu = validate(ImuConfig, data.get("imu", {}), path=p, prefix=("imu",))
    sc = validate(ScenarioConfig, data["scenario"], path=p, prefix=("scenario",))
    alt = validate(AltimeterConfig, data["altimeter"], path=p, prefix=("altimeter",)) if "altimeter" in data else None
    if alt is not None and sc.trajectory is None:
        raise config_error(p, "[altimeter]", "needs the truth height of a `trajectory` source in [scenario]")
    if sc.trajectory is not None:
        try:
            sc.trajectory_scenario(p.parent)
        except ConfigError:
            raise
        except ValueError as exc:
            raise config_error(p, "[scenario]", str(exc)) from None
    elif sc.input_npz is None:
        sc.constant_samples(where=f"{p}: [scenario]")
    return Simulation(p, imu, sc, alt)


def load_scenario(path: Path) -> tuple[ImuConfig, ScenarioConfig]:
    """``[imu]`` and ``[scenario]`` of a simulation file (see :func:`load_simulation`)."""
    s = load_simulation(path)
    return s.imu, s.scenario
