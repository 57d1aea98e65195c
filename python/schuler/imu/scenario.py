"""The ``[scenario]`` table of an IMU simulation TOML file (see :func:`simulate_scenario`)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from schuler._validate import FloatArray, as_array
from schuler.imu.config import ImuConfig

if TYPE_CHECKING:
    from schuler.trajectory import ImuData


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

    def truth(self, base: Path) -> dict[str, FloatArray] | None:
        """Truth of the ``trajectory`` source at the n + 1 sample boundaries (``lat``, ``lon``,
        ``alt``, ``v_n``, ``q_nb``; rad, m, m/s), or None for the other sources."""
        if self.trajectory is None:
            return None
        d = self._trajectory_data(base)
        return {"lat": d.lat, "lon": d.lon, "alt": d.alt, "v_n": d.v_n, "q_nb": d.q_nb}

    def _trajectory_data(self, base: Path) -> ImuData:
        from schuler import trajectory as tj

        assert self.trajectory is not None
        p = Path(self.trajectory)
        sc = tj.load_scenario(p if p.is_absolute() else base / p)
        if abs(sc.rate_hz * self.dt_s - 1.0) > 1e-12:
            raise ValueError(f"`dt_s` = {self.dt_s} s differs from the trajectory's 1/rate_hz = {1.0 / sc.rate_hz} s")
        # the IMU samples whole intervals: the interval increments, whatever the sub-sampling
        return sc.generate()

    def inputs(self, base: Path) -> tuple[FloatArray, FloatArray, FloatArray | None]:
        """Ideal ``theta_b``, ``dv_b`` (n, 3) and the temperature (n,) or None."""
        if self.trajectory is not None:
            d = self._trajectory_data(base)
            th, dv, temp = d.theta_b, d.dv_b, None
        elif self.input_npz is not None:
            p = Path(self.input_npz)
            data = np.load(p if p.is_absolute() else base / p)
            th = as_array("theta_b", data["theta_b"], (3,))
            dv = as_array("dv_b", data["dv_b"], (3,))
            temp = as_array("temperature", data["temperature"]) if "temperature" in data else None
        else:
            assert self.duration_s is not None and self.w_ib_b is not None and self.f_ib_b is not None
            n = int(round(self.duration_s / self.dt_s))
            th = np.tile(np.asarray(self.w_ib_b) * self.dt_s, (n, 1))
            dv = np.tile(np.asarray(self.f_ib_b) * self.dt_s, (n, 1))
            temp = None
        if temp is None and self.temperature_c is not None:
            temp = np.full(th.shape[0], self.temperature_c)
        return th, dv, temp


def load_scenario(path: Path) -> tuple[ImuConfig, ScenarioConfig]:
    """Reads ``[imu]`` and ``[scenario]`` of a TOML file; unknown top-level tables are refused."""
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    extra = set(data) - {"imu", "scenario"}
    if extra:
        raise ValueError(f"unknown table(s) {sorted(extra)} in {path}; expected [imu] and [scenario]")
    if "scenario" not in data:
        raise ValueError(f"{path} lacks the [scenario] table")
    return ImuConfig.model_validate(data.get("imu", {})), ScenarioConfig.model_validate(data["scenario"])
