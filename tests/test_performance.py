"""CEP, CEP rate and Table 3.2 grades (seed §3.8) against closed forms, and the Monte Carlo
standards check of the Table 3.2 presets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from schuler import earth, imu
from schuler import performance as perf

SQRT_2LN2 = math.sqrt(2.0 * math.log(2.0))


# ------------------------------------------------------------------ CEP of a set of errors


def test_cep_of_isotropic_gaussian_is_sigma_sqrt_2ln2() -> None:
    # Rayleigh median sigma*sqrt(2 ln 2); the sample median's standard error is
    # sqrt(p(1-p)/n) / f(median) with f(median) = (m/sigma^2) exp(-m^2/2sigma^2) = 0.5887/sigma.
    rng = np.random.default_rng(7)
    n, sigma = 200_000, 2.5
    e = rng.normal(0.0, sigma, (n, 2))
    r = np.hypot(e[:, 0], e[:, 1])
    se = 0.5 / math.sqrt(n) / (0.5 * SQRT_2LN2 / sigma)
    assert abs(perf.cep(r) - sigma * SQRT_2LN2) < 4 * se
    assert perf.cep_isotropic(sigma) == pytest.approx(sigma * SQRT_2LN2, rel=1e-15)
    g = perf.cep_gaussian(e)
    # RMS per axis: relative standard error 1/sqrt(2n) each.
    assert g.sigma_major == pytest.approx(sigma, rel=4 / math.sqrt(2 * n) * 2)
    assert g.sigma_minor == pytest.approx(sigma, rel=4 / math.sqrt(2 * n) * 2)
    assert g.cep == pytest.approx(0.5 * SQRT_2LN2 * (g.sigma_major + g.sigma_minor), rel=1e-14)


def test_cep_gaussian_of_a_thin_ellipse_uses_principal_axes() -> None:
    # Errors along one rotated line, +/-3 and +/-1 on the other axis: sigma^2 = 4.5 and 0.5.
    a = math.radians(-20.0)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    e = np.array([[3.0, 0.0], [-3.0, 0.0], [0.0, 1.0], [0.0, -1.0]]) @ rot.T
    g = perf.cep_gaussian(e)
    assert g.sigma_major == pytest.approx(math.sqrt(4.5), rel=1e-14)
    assert g.sigma_minor == pytest.approx(math.sqrt(0.5), rel=1e-14)


def test_cep_is_the_exact_sample_median() -> None:
    assert perf.cep([5.0, 1.0, 3.0]) == 3.0
    assert perf.cep([4.0, 1.0, 3.0, 2.0]) == 2.5
    rng = np.random.default_rng(1)
    r = rng.rayleigh(1.0, (17, 33))
    np.testing.assert_array_equal(perf.cep_over_time(r), np.median(r, axis=0))
    assert perf.cep(r[:, 0]) == np.median(r[:, 0])


@pytest.mark.parametrize(
    "bad, match",
    [([], "at least one"), ([1.0, -0.5], ">= 0"), ([1.0, np.nan], "finite"), ([[1.0]], r"shape \(n,\)")],
)
def test_cep_refuses_bad_radii(bad: list, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        perf.cep(bad)


def test_horizontal_errors_against_an_independent_ned_rotation() -> None:
    # Oracle: ECEF difference rotated by the textbook NED matrix written out here.
    rng = np.random.default_rng(3)
    lat_t = rng.uniform(-1.4, 1.4, 50)
    lon_t = rng.uniform(-3.0, 3.0, 50)
    alt_t = rng.uniform(-100.0, 10_000.0, 50)
    lat = lat_t + rng.normal(0, 1e-4, 50)
    lon = lon_t + rng.normal(0, 1e-4, 50)
    alt = alt_t + rng.normal(0, 10.0, 50)
    d = earth.lla_to_ecef(lat, lon, alt) - earth.lla_to_ecef(lat_t, lon_t, alt_t)
    sl, cl, so, co = np.sin(lat_t), np.cos(lat_t), np.sin(lon_t), np.cos(lon_t)
    north = -sl * co * d[:, 0] - sl * so * d[:, 1] + cl * d[:, 2]
    east = -so * d[:, 0] + co * d[:, 1]
    e = perf.horizontal_errors(lat, lon, alt, lat_t, lon_t, alt_t)
    assert e.shape == (50, 2)
    np.testing.assert_allclose(e[:, 0], north, atol=1e-8)
    np.testing.assert_allclose(e[:, 1], east, atol=1e-8)


# ------------------------------------------------------------------ CEP rate


def test_cep_rate_recovers_a_linear_growth() -> None:
    t = np.linspace(0.0, 7200.0, 721)
    k = 0.3  # m/s
    fit = perf.cep_rate(t, k * t)
    assert fit.rate_m_s == pytest.approx(k, rel=1e-14)
    assert fit.rate_nmi_h == pytest.approx(k * 3600.0 / 1852.0, rel=1e-14)
    off = perf.cep_rate(t, 50.0 + k * t, fit="offset")
    assert off.rate_m_s == pytest.approx(k, rel=1e-12) and off.offset_m == pytest.approx(50.0, rel=1e-10)


def test_cep_rate_of_rayleigh_errors_growing_linearly() -> None:
    # Errors N(0, (a t)^2) per axis over 400 runs: CEP(t) = sqrt(2 ln 2) a t; the median's
    # relative SE per time is 0.85/sqrt(400)/1.1774 = 1.8 %, and the fit averages 60 times.
    rng = np.random.default_rng(11)
    a = 0.2
    t = np.linspace(120.0, 7200.0, 60)
    e = rng.normal(0.0, 1.0, (400, t.size, 2)) * (a * t)[None, :, None]
    c = perf.cep_over_time(np.hypot(e[..., 0], e[..., 1]))
    fit = perf.cep_rate(np.concatenate([[0.0], t]), np.concatenate([[0.0], c]))
    assert fit.rate_m_s == pytest.approx(SQRT_2LN2 * a, rel=0.02)


def test_cep_rate_refuses_bad_times() -> None:
    with pytest.raises(ValueError, match="increase"):
        perf.cep_rate([0.0, 1.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="fit"):
        perf.cep_rate([0.0, 1.0], [0.0, 1.0], fit="slope")  # type: ignore[arg-type]


# ------------------------------------------------------------------ grades


NMI_H = 1852.0 / 3600.0


@pytest.mark.parametrize(
    "rate_nmi_h, expected",
    [(0.0, "high"), (0.05, "high"), (0.1, "high"), (0.31, "high"), (0.32, "medium"), (1.0, "medium"),
     (3.16, "medium"), (3.17, "low"), (10.0, "low"), (100.0, "low")],
)  # fmt: skip
def test_grade_by_decade_of_table_3_2(rate_nmi_h: float, expected: str) -> None:
    assert perf.grade(rate_nmi_h * NMI_H) == expected


def test_sensor_grades_of_table_3_2() -> None:
    dph = math.radians(1.0) / 3600.0
    assert [perf.grade_gyro_bias(x * dph) for x in (1e-3, 1e-2, 1e-1)] == ["high", "medium", "low"]
    assert [perf.grade_accel_bias(x * 9.80665) for x in (1e-7, 1e-6, 1e-5)] == ["high", "medium", "low"]
    with pytest.raises(ValueError, match="rate"):
        perf.grade(-1.0)
