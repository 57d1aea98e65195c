"""Per-sensor random-noise intensities (issue 4 §1 "per axis"): a number applies to every
sensor of the cluster, a list gives each sensor its own value. Scalar configurations keep the
output of the scalar-only code bit for bit."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import pydantic
import pytest

import schuler.allan as al
import schuler.imu as imu
from schuler import _core

DEG = math.pi / 180.0
G0 = 9.80665

_GYRO = {"gm_sigma_dph": 0.3, "gm_tau_s": 20.0, "bias_rw_dph_rt_h": 0.01, "scale_rw_ppm_rt_h": 5.0}
_ACCEL = {"gm_sigma_ug": 30.0, "gm_tau_s": 5.0, "bias_rw_ug_rt_h": 50.0, "scale_rw_ppm_rt_h": 3.0}
# sha256 of gyro + accel + flags bytes for the configuration below, computed with the scalar-only
# code of main (b6fb3f8) before the intensities became per sensor.
_SCALAR_SHA256 = "65f1b0ff03fb3135ce87cca9c460772100118813eb9b4b350172bd753d63120d"


def _motion(n: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) * dt
    th = np.stack([0.1 * np.sin(t) * dt, np.full(n, 0.05 * dt), -0.2 * np.cos(2 * t) * dt], axis=1)
    dv = np.stack([np.full(n, 0.3 * dt), -0.1 * np.cos(t) * dt, np.full(n, -G0 * dt)], axis=1)
    return th, dv


def _digest(o: imu.ImuOutput) -> str:
    return hashlib.sha256(o.gyro.tobytes() + o.accel.tobytes() + o.flags.tobytes()).hexdigest()


def test_scalar_config_is_bit_identical_to_the_scalar_only_code() -> None:
    th, dv = _motion(500, 0.01)
    cfg = imu.ImuConfig.from_preset("tactical-fog", turn_on=2, gyro=_GYRO, accel=_ACCEL)
    assert _digest(imu.simulate(th, dv, 0.01, model=cfg, seed=2024)) == _SCALAR_SHA256


def test_list_of_equal_values_equals_the_scalar() -> None:
    th, dv = _motion(500, 0.01)
    tf = imu.presets["tactical-fog"]
    gyro = {k: [v] * 3 for k, v in _GYRO.items()} | {"arw_deg_rt_h": [tf.gyro.arw_deg_rt_h] * 3}
    accel = {k: [v] * 3 for k, v in _ACCEL.items()} | {"vrw_m_s_rt_h": (tf.accel.vrw_m_s_rt_h,) * 3}
    cfg = imu.ImuConfig.from_preset("tactical-fog", turn_on=2, gyro=gyro, accel=accel)
    assert isinstance(cfg.gyro.arw_deg_rt_h, list) and cfg.gyro.gm_tau_s == [20.0] * 3
    assert _digest(imu.simulate(th, dv, 0.01, model=cfg, seed=2024)) == _SCALAR_SHA256


def test_scalar_stays_scalar_and_per_sensor_broadcasts() -> None:
    c = imu.ImuConfig(gyro={"axes": imu.cone_axes(5).tolist(), "arw_deg_rt_h": 0.2, "gm_tau_s": [1, 2, 3, 4, 5]})
    assert c.gyro.arw_deg_rt_h == 0.2
    assert c.gyro.per_sensor("arw_deg_rt_h") == [0.2] * 5
    assert c.gyro.per_sensor("gm_tau_s") == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert c.to_core()["gyro"]["arw_deg_rt_h"] == 0.2
    # The core broadcasts the scalar over the 5 gyros and keeps the list.
    spec = _core._imu_check_spec(c.to_core())
    assert spec["gyro"]["arw_deg_rt_h"] == 0.2 and spec["gyro"]["gm_tau_s"] == [1.0, 2.0, 3.0, 4.0, 5.0]
    with pytest.raises(ValueError, match="not a per-sensor noise intensity"):
        c.gyro.per_sensor("bias_dph")
    # Presets stay scalar.
    assert imu.presets["navigation-rlg"].accel.vrw_m_s_rt_h == 0.004


def test_toml_list_and_scalar(tmp_path: Path) -> None:
    p = tmp_path / "imu.toml"
    p.write_text('[imu]\npreset = "industrial-mems"\n[imu.gyro]\narw_deg_rt_h = [0.3, 0.3, 0.6]\n'
                 "[imu.accel]\nbias_rw_ug_rt_h = 2.0\ngm_sigma_ug = [1, 2, 3]\n")
    c = imu.load_config(p)
    assert c.gyro.arw_deg_rt_h == [0.3, 0.3, 0.6] and c.accel.bias_rw_ug_rt_h == 2.0
    assert c.accel.gm_sigma_ug == [1.0, 2.0, 3.0]
    assert c.gyro.bias_instability_dph == 5.0  # from the preset, scalar


@pytest.mark.parametrize(
    ("text", "needles"),
    [
        ("[imu.gyro]\narw_deg_rt_h = [0.1, 0.2]\n", ("arw_deg_rt_h", "list of 3 values", "got 2")),
        ("[imu.gyro]\naxes = [[1,0,0],[0,1,0],[0,0,1],[0.6,0.8,0]]\nbias_rw_dph_rt_h = [1, 2, 3]\n",
         ("bias_rw_dph_rt_h", "list of 4 values")),
        ("[imu.accel]\nvrw_m_s_rt_h = []\n", ("vrw_m_s_rt_h", "list of 3 values", "got 0")),
        ("[imu.accel]\nvrw_m_s_rt_h = [0.1, -0.1, 0.1]\n", ("vrw_m_s_rt_h", ">= 0", "sensor 1")),
        ("[imu.gyro]\ngm_sigma_dph = [0.1, nan, 0.1]\n", ("gm_sigma_dph", "finite", "sensor 1")),
        ("[imu.gyro]\nbias_instability_dph = -1\n", ("bias_instability_dph", ">= 0")),
        ("[imu.accel]\ngm_tau_s = [5.0, 5.0, 0.0]\n", ("gm_tau_s", "> 0", "sensor 2")),
        ("[imu.gyro]\nscale_rw_ppm_rt_h = \"high\"\n", ("scale_rw_ppm_rt_h", "number or a list")),
        ("[imu.gyro]\nscale_rw_ppm_rt_h = [1, true, 1]\n", ("scale_rw_ppm_rt_h",)),
        ("[imu.gyro]\narw_deg_rt_h = [0.1, 0.1, 0.1]\nbogus = 1\n", ("bogus",)),
    ],
)
def test_per_sensor_rejections_name_the_field(tmp_path: Path, text: str, needles: tuple[str, ...]) -> None:
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(pydantic.ValidationError) as e:
        imu.load_config(p)
    for needle in needles:
        assert needle in str(e.value), (needle, str(e.value))


def test_assignment_is_validated_too() -> None:
    c = imu.ImuConfig()
    c.gyro.arw_deg_rt_h = [0.1, 0.2, 0.3]
    with pytest.raises(pydantic.ValidationError, match="list of 3 values"):
        c.gyro.arw_deg_rt_h = [0.1, 0.2]


def test_core_refuses_wrong_length_and_type_by_name() -> None:
    with pytest.raises(ValueError, match=r"`arw_deg_rt_h` must have length 3"):
        _core._ImuSimulator({"gyro": {"arw_deg_rt_h": [0.1, 0.2]}}, 0.01, 0)
    with pytest.raises(ValueError, match=r"`bias_rw_ug_rt_h`.*sensor 2"):
        _core._ImuSimulator({"accel": {"bias_rw_ug_rt_h": [0.1, 0.2, -1.0]}}, 0.01, 0)
    with pytest.raises(TypeError, match=r"`gm_tau_s` must be a float or a list of floats"):
        _core._ImuSimulator({"gyro": {"gm_tau_s": "long"}}, 0.01, 0)


def test_per_axis_arw_and_vrw_identified_by_allan_from_one_hour_at_100_hz() -> None:
    # 1 h at 100 Hz of pure white rate noise, a different intensity on each sensor: the Allan fit
    # of the random-walk term alone (sd of the estimate ~0.5 % here) returns each sensor's own
    # value; the three differ by factors 6 or more, so sharing one value cannot pass.
    dt, n = 0.01, 360_000
    arw, vrw = [0.05, 0.3, 2.0], [0.01, 0.08, 0.5]
    cfg = imu.ImuConfig(gyro={"arw_deg_rt_h": arw}, accel={"vrw_m_s_rt_h": vrw})
    out = imu.simulate_rates(np.zeros((n, 3)), np.zeros((n, 3)), dt, model=cfg, seed=31)
    for i in range(3):
        taus, dev, _, _, edf = al.adev_ci(out.gyro[:, i], dt)
        g = al.identify(taus, dev, kind="gyro", edf=edf, terms=("random_walk",))
        assert g.arw_deg_rt_h == pytest.approx(arw[i], rel=0.03), i
        # Closed form at tau = 1 s: sigma = N / sqrt(tau).
        t1 = int(np.argmin(np.abs(taus - 1.0)))
        assert dev[t1] == pytest.approx(arw[i] * DEG / 60.0 / math.sqrt(taus[t1]), rel=5 / math.sqrt(2 * edf[t1]))
        taus, dev, _, _, edf = al.adev_ci(out.accel[:, i], dt)
        a = al.identify(taus, dev, kind="accel", edf=edf, terms=("random_walk",))
        assert a.vrw_m_s_rt_h == pytest.approx(vrw[i], rel=0.03), i


def test_per_axis_gauss_markov_variance_and_correlation() -> None:
    dt, n = 0.1, 200_000
    sigma_ug, tau = [5.0, 50.0, 0.0], [1.0, 5.0, 100.0]
    cfg = imu.ImuConfig(accel={"gm_sigma_ug": sigma_ug, "gm_tau_s": tau})
    x = imu.simulate_rates(np.zeros((n, 3)), np.zeros((n, 3)), dt, model=cfg, seed=8).accel
    for i in range(2):
        s2 = (sigma_ug[i] * 1e-6 * G0) ** 2
        phi = math.exp(-dt / tau[i])
        n_eff = n * (1 - phi**2) / (1 + phi**2)
        v = x[:, i].var(ddof=1)
        assert abs(v - s2) < 5 * s2 * math.sqrt(2 / (n_eff - 1)), (i, v, s2)
        xc = x[:, i] - x[:, i].mean()
        r1 = float(xc[1:] @ xc[:-1]) / ((n - 1) * v)
        assert abs(r1 - phi) < 5 * math.sqrt((1 - phi**2) / n), (i, r1, phi)
    assert np.all(x[:, 2] == 0.0)
