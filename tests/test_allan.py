"""Allan-variance analysis against published values (NIST SP1065 NBS14, Stable32 1.60 results
for PHASE.DAT in ../shared/vectors/allan/), closed forms within chi-squared bounds from the
EDF, and a simulated 6 h / 100 Hz gyro whose ARW, bias instability and RRW are known."""

from __future__ import annotations

import json
from functools import partial
import math
from pathlib import Path

import numpy as np
import pytest

import schuler.allan as al

VECTORS = Path(__file__).resolve().parents[1].parent / "shared" / "vectors" / "allan"
DEG = math.pi / 180.0


def _vectors() -> Path:
    if not (VECTORS / "allan_reference_values.json").exists():
        pytest.skip(f"shared Allan vectors not found at {VECTORS} (expected ../shared beside the repository)")
    return VECTORS


def _ref() -> dict:
    return json.loads((_vectors() / "allan_reference_values.json").read_text())


def _stable32(name: str) -> np.ndarray:
    """Rows [AF, tau, n, alpha, min, sigma, max] of a Stable32 results file."""
    return np.loadtxt(_vectors() / name, comments="#")


def _phase_dat() -> np.ndarray:
    return np.loadtxt(_vectors() / "PHASE.DAT", comments="#")


# --- published values --------------------------------------------------------------------


def test_nbs14_10_point_frequency_and_phase() -> None:
    r = _ref()["NBS14_10point"]
    y, x = np.array(r["freq"]), np.array(r["phase"])
    devs = r["devs_tau1_tau2"]
    def kind(k: str):  # the generic entry point for the kinds without their own function
        return partial(al.deviation, kind=k), partial(al.deviation, kind=k, phase=True)

    for fn, fn_phase, key in [
        (al.adev, al.adev_from_phase, "OADEV"),
        (al.mdev, al.mdev_from_phase, "MDEV"),
        (al.hdev, al.hdev_from_phase, "OHDEV"),
        (*kind("adev_nonoverlapping"), "ADEV"),
        (*kind("hdev_nonoverlapping"), "HDEV"),
        (*kind("tdev"), "TDEV"),
        (*kind("totdev"), "TOTDEV"),
    ]:
        want = np.array(devs[key])
        _, got = fn(y, 1.0, [1.0, 2.0])
        np.testing.assert_allclose(got, want, rtol=1e-6)  # published to 7 digits
        # the printed phase is rounded to 1e-5: the phase route agrees to 1e-4
        _, got_x = fn_phase(x, 1.0, [1.0, 2.0])
        np.testing.assert_allclose(got_x, want, rtol=1e-4)


def test_nbs14_1000_point() -> None:
    r = _ref()["NBS14_1000point"]
    n = [1234567890]
    for _ in range(999):
        n.append((16807 * n[-1]) % 2147483647)
    assert n[1:4] == [395529916, 1209410747, 633705974]
    y = np.array(n, dtype=float) / 2147483647.0
    devs = r["devs_tau_1_10_100"]
    for fn, key in [(al.adev, "OADEV"), (al.mdev, "MDEV"), (al.hdev, "OHDEV"), (al.tdev, "TDEV"), (al.totdev, "TOTDEV")]:
        _, got = fn(y, 1.0, [1.0, 10.0, 100.0])
        np.testing.assert_allclose(got, devs[key], rtol=1e-6)
    for kind, key in [("adev_nonoverlapping", "ADEV"), ("hdev_nonoverlapping", "HDEV")]:
        _, got = al.deviation(y, 1.0, [1.0, 10.0, 100.0], kind=kind)
        np.testing.assert_allclose(got, devs[key], rtol=1e-6)


@pytest.mark.parametrize(
    "fname, fn, kind",
    [
        ("phase_dat_oadev_octave.txt", al.adev_from_phase, "adev"),
        ("phase_dat_mdev_octave.txt", al.mdev_from_phase, "mdev"),
        ("phase_dat_ohdev_octave.txt", al.hdev_from_phase, "hdev"),
        ("phase_dat_adev_octave.txt", partial(al.deviation, kind="adev_nonoverlapping", phase=True), "adev_nonoverlapping"),
        ("phase_dat_hdev_octave.txt", partial(al.deviation, kind="hdev_nonoverlapping", phase=True), "hdev_nonoverlapping"),
        ("phase_dat_tdev_octave.txt", partial(al.deviation, kind="tdev", phase=True), "tdev"),
        # TOTDEV's interval: SP1065's EDF b·T/tau - c, T = (N-1)·tau0
        ("phase_dat_totdev_octave.txt", partial(al.deviation, kind="totdev", phase=True), "totdev"),
    ],
)
def test_stable32_phase_dat_octave_with_confidence(fname: str, fn, kind: str) -> None:
    x = _phase_dat()
    assert x.size == 1001
    rows = _stable32(fname)
    taus, got = fn(x, 1.0, rows[:, 1])  # Stable32 stops its octave grid at N/8
    # Stable32 prints 5 significant digits: half a unit in the last place is <= 5e-5 relative
    np.testing.assert_allclose(got, rows[:, 5], rtol=1e-4)
    # 68.3 % chi-squared interval with Greenhall EDF for the noise type Stable32 names (alpha 0),
    # around Stable32's own sigma: the half-widths agree to 1 % (Stable32's EDF differs from
    # the published Greenhall-Riley algorithm by up to ~1 %; allantools' does the same)
    sig = rows[:, 5]
    lo, hi, _ = al.confidence_interval(taus, sig, dt=1.0, n_phase=x.size, deviation=kind, alpha=rows[:, 3].astype(int), confidence=0.683)
    np.testing.assert_allclose(sig - lo, sig - rows[:, 4], rtol=1e-2)
    np.testing.assert_allclose(hi - sig, rows[:, 6] - sig, rtol=1e-2)


def test_stable32_phase_dat_all_taus() -> None:
    x = _phase_dat()
    rows = _stable32("phase_dat_oadev.txt")
    _, got = al.adev_from_phase(x, 1.0, rows[:, 1])
    np.testing.assert_allclose(got, rows[:, 5], rtol=1e-4)
    # the same data as rate: y_k = (x_{k+1} - x_k)/dt gives the same deviations
    _, from_rate = al.adev(np.diff(x), 1.0, rows[:, 1])
    np.testing.assert_allclose(from_rate, rows[:, 5], rtol=1e-4)


def test_edf_simple_table5_and_ci_bounds() -> None:
    # SP1065 Table 5 white FM, N = 1001, m = 1 by hand; then the 68.3 % interval by hand
    _, _, edf = al.confidence_interval([1.0], [1.0], dt=1.0, n_phase=1001, alpha=0, edf_method="simple")
    want = (1500.0 - 2.0 * 999.0 / 1001.0) * 4.0 / 9.0
    assert edf[0] == pytest.approx(want, rel=1e-12)


# --- closed forms ------------------------------------------------------------------------


def _within_ci(taus, dev, expected, dt, n_phase, alpha, conf=0.99999) -> None:
    lo, hi, _ = al.confidence_interval(taus, dev, dt=dt, n_phase=n_phase, alpha=alpha, confidence=conf)
    # expected lies within the interval around the estimate <=> estimate within the interval
    # around expected (same EDF): check the former
    assert np.all((lo <= expected) & (expected <= hi)), np.c_[taus, dev / expected, lo / expected, hi / expected]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_white_rate_gives_n_over_sqrt_tau(seed: int) -> None:
    dt, n, N = 0.01, 200_000, 3e-4  # N rad/sqrt(s): samples of std N/sqrt(dt)
    y = np.random.default_rng(seed).normal(size=n) * N / math.sqrt(dt)
    taus, dev = al.adev(y, dt, "octave")
    keep = taus <= n * dt / 10
    _within_ci(taus[keep], dev[keep], N / np.sqrt(taus[keep]), dt, n + 1, alpha=0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_rate_random_walk_gives_k_sqrt_tau_over_3(seed: int) -> None:
    dt, n, K = 0.1, 100_000, 2e-5  # K rad/s/sqrt(s): increments of std K sqrt(dt)
    y = np.cumsum(np.random.default_rng(seed).normal(size=n)) * K * math.sqrt(dt)
    taus, dev = al.adev(y, dt, "octave")
    keep = (taus >= 10 * dt) & (taus <= n * dt / 10)  # discrete-sampling correction is O(dt/tau)
    _within_ci(taus[keep], dev[keep], K * np.sqrt(taus[keep] / 3.0), dt, n + 1, alpha=-2)


@pytest.mark.parametrize("seed", [1, 2])
def test_quantization_gives_sqrt3_q_over_tau(seed: int) -> None:
    # white angle error of rms Q on the integrated angle: sigma = sqrt(3)·Q/tau
    dt, n, Q = 0.01, 100_000, 1e-5
    angle = np.random.default_rng(seed).normal(size=n + 1) * Q
    taus, dev = al.adev_from_phase(angle, dt, "octave")
    keep = taus <= n * dt / 10
    _within_ci(taus[keep], dev[keep], math.sqrt(3.0) * Q / taus[keep], dt, n + 1, alpha=2)


def test_ramp_is_exact_and_hadamard_removes_it() -> None:
    dt, R = 0.05, 3e-6
    y = R * dt * np.arange(10_000)
    taus, dev = al.adev(y, dt, "octave")
    np.testing.assert_allclose(dev, R * taus / math.sqrt(2.0), rtol=1e-9)
    _, h = al.hdev(y, dt, "octave")
    assert np.all(h < 1e-9 * R)


def test_multi_axis_matches_columns_and_deg_units() -> None:
    rng = np.random.default_rng(7)
    y = rng.normal(size=(5000, 3)) * [1.0, 2.0, 3.0]
    taus, dev = al.adev(y, 0.01, "octave")
    assert dev.shape == (taus.size, 3)
    for k in range(3):
        np.testing.assert_allclose(dev[:, k], al.adev(y[:, k], 0.01, "octave")[1], rtol=1e-13)
    # units: the same record in deg/s identifies the same SI coefficients
    t, d = al.adev(y[:, 0] * 1e-3, 0.01)
    p_rad = al.identify(t, d, units="rad/s")
    p_deg = al.identify(t, d / DEG, units="deg/s")
    assert p_deg.random_walk == pytest.approx(p_rad.random_walk, rel=1e-9)
    assert p_rad.arw_deg_rt_h == pytest.approx(p_rad.random_walk / DEG * 60.0, rel=1e-12)


# --- round trip: simulated gyro ----------------------------------------------------------


def _simulate_gyro(seed: int, n: int, dt: float, N: float, B: float, K: float) -> np.ndarray:
    """White rate (ARW N rad/sqrt(s)) + flicker rate (bias instability B rad/s: one-sided PSD
    B²/(pi f), IEEE 952's two-sided B²/(2 pi f), shaped by FFT) + rate random walk K rad/s/sqrt(s)."""
    rng = np.random.default_rng(seed)
    white = rng.normal(size=n) * N / math.sqrt(dt)
    rrw = np.cumsum(rng.normal(size=n)) * K * math.sqrt(dt)
    f = np.fft.rfftfreq(n, dt)
    gain = np.zeros_like(f)
    # a unit white sequence has one-sided PSD 2·dt: scale to B²/(pi f)
    gain[1:] = np.sqrt(B**2 / (math.pi * f[1:]) / (2.0 * dt))
    flicker = np.fft.irfft(np.fft.rfft(rng.normal(size=n)) * gain, n)
    return white + flicker + rrw


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_round_trip_identifies_arw_bias_instability_rrw(seed: int) -> None:
    # 6 h at 100 Hz; ARW 0.02 deg/sqrt(h), BI 2 deg/h, RRW 40 deg/h/sqrt(h): the RRW dominates
    # from tau ~ 12 s, so the fit sees it over three decades (over 16 seeds its scatter was
    # 2.8 % 1-sigma, BI 0.8 %, ARW 0.2 %: the 10 % / 20 % bounds are > 3.5 sigma)
    arw, bi, rrw = 0.02, 2.0, 40.0
    N, B, K = arw * DEG / 60.0, bi * DEG / 3600.0, rrw * DEG / 3600.0 / 60.0
    dt = 0.01
    y = _simulate_gyro(seed, int(6 * 3600 / dt), dt, N, B, K)
    taus, dev, lo, hi, edf = al.adev_ci(y, dt)
    p = al.identify(taus, dev, kind="gyro", edf=edf)
    assert p.arw_deg_rt_h == pytest.approx(arw, rel=0.10)
    assert p.rrw_deg_h_rt_h == pytest.approx(rrw, rel=0.10)
    assert p.bias_instability_dph == pytest.approx(bi, rel=0.20)
    assert p.random_walk == pytest.approx(N, rel=0.10)  # SI field, rad/sqrt(s)
    assert "deg/sqrt(h)" in p.table()


def test_accel_units_and_fields() -> None:
    dt, n = 0.01, 100_000
    N = 1e-3 / 60.0  # 1e-3 m/s/sqrt(h) in m/s/sqrt(s)
    y = np.random.default_rng(4).normal(size=n) * N / math.sqrt(dt)
    t, d, lo, hi, edf = al.adev_ci(y, dt)
    p = al.identify(t, d, kind="accel", edf=edf, terms=("random_walk", "bias_instability", "rate_random_walk"))
    assert p.vrw_m_s_rt_h == pytest.approx(1e-3, rel=0.05)
    assert p.quantization == 0.0
    _, d_g = al.adev(y / al.G0, dt)
    p_g = al.identify(t, d_g, kind="accel", units="g", edf=edf, terms=("random_walk", "bias_instability", "rate_random_walk"))
    assert p_g.vrw_m_s_rt_h == pytest.approx(p.vrw_m_s_rt_h, rel=1e-9)


def test_slope_method_on_exact_curve() -> None:
    taus = np.logspace(-2, 4, 61)
    N, K = 1e-4, 1e-6
    dev = np.sqrt(N**2 / taus + K**2 * taus / 3.0)
    p = al.identify(taus, dev, method="slope")
    assert p.random_walk == pytest.approx(N, rel=0.02)
    assert p.rate_random_walk == pytest.approx(K, rel=0.02)


# --- plot and PSD ------------------------------------------------------------------------


def test_plot_writes_png_and_welch_units(tmp_path: Path) -> None:
    dt, n, N = 0.01, 60_000, 2e-4
    y = np.random.default_rng(9).normal(size=n) * N / math.sqrt(dt)
    t, d, lo, hi, edf = al.adev_ci(y, dt)
    p = al.identify(t, d, edf=edf)
    out = tmp_path / "adev.png"
    fig = al.plot(t, d, lo=lo, hi=hi, params=p, path=str(out), title="white rate")
    assert out.stat().st_size > 10_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert fig.axes[0].get_xscale() == "log"
    f, psd, unit = al.welch_psd(y, dt, nperseg=4096)
    assert unit == "(rad/s)^2/Hz"
    # one-sided PSD of white rate = 2 N²; averaged over ~1000 bins x 29 segments
    assert np.mean(psd[1:-1]) == pytest.approx(2.0 * N**2, rel=0.03)


# --- refusals ----------------------------------------------------------------------------


def test_refuses_bad_input_with_named_argument() -> None:
    y = np.ones(100)
    with pytest.raises(ValueError, match="`dt`"):
        al.adev(y, 0.0)
    with pytest.raises(ValueError, match="`dt`"):
        al.adev(y, -1.0)
    with pytest.raises(ValueError, match="`rate_samples`"):
        al.adev(np.array([1.0, np.nan, 2.0, 3.0]), 1.0)
    with pytest.raises(ValueError, match="`rate_samples`"):
        al.adev(np.array([1.0]), 1.0)
    with pytest.raises(ValueError, match="`rate_samples`"):
        al.hdev(np.array([1.0, 2.0]), 1.0)
    with pytest.raises(ValueError, match="`rate_samples`"):
        al.adev(np.ones((2, 2, 2)), 1.0)
    with pytest.raises(ValueError, match="`taus`"):
        al.adev(y, 1.0, [1.5])
    with pytest.raises(ValueError, match="`taus`"):
        al.adev(y, 1.0, [60.0])  # beyond n·dt/2
    with pytest.raises(ValueError, match="`phase`"):
        al.adev_from_phase(np.array([0.0, 1.0]), 1.0)
    with pytest.raises(ValueError, match="`units`"):
        al.identify([1.0, 2.0], [1.0, 0.7], units="furlong/s")
    with pytest.raises(ValueError, match="`adev`"):
        al.identify([1.0, 2.0], [1.0, -0.7])


def test_tau_grid_is_the_default_grid_and_rounds_long_factors() -> None:
    dt = 0.01
    y = np.random.default_rng(3).standard_normal(20_000)
    taus, _ = al.adev(y, dt)
    np.testing.assert_array_equal(al.tau_grid(y.size, dt), taus)
    np.testing.assert_array_equal(np.rint(al.tau_grid(1000, 1.0, per_decade=None)), [1, 2, 4, 8, 16, 32, 64, 128, 256])  # m <= 500
    m = np.rint(al.tau_grid(10**8, dt, per_decade=13) / dt).astype(np.int64)
    assert m.size == 96 and m[-1] <= 10**8 // 2
    long = m[m >= 65536]
    assert np.all(long % 1024 == 0) and np.all(np.diff(m) > 0)
    # within 0.8 % of the log-spaced value 10^(i/13) nearest to each
    ideal = 10.0 ** (np.arange(0, 13 * 8 + 1) / 13.0)
    assert np.max(np.min(np.abs(long[:, None] / ideal[None, :] - 1.0), axis=1)) <= 0.008
    with pytest.raises(ValueError, match="`n`"):
        al.tau_grid(0, dt)
    with pytest.raises(ValueError, match="`per_decade`"):
        al.tau_grid(100, dt, per_decade=0)
    with pytest.raises(ValueError, match="`dt`"):
        al.tau_grid(100, -1.0)


def test_nan_in_a_column_is_named_by_row_and_column() -> None:
    y = np.ones((50, 3))
    y[17, 2] = np.nan
    with pytest.raises(ValueError, match=r"`rate_samples` must be finite, got nan at index \(17, 2\)"):
        al.adev(y, 0.1)
    y[17, 2] = np.inf
    with pytest.raises(ValueError, match=r"index \(17, 2\)"):
        al.hdev(y, 0.1)


def test_tdev_totdev_relations_and_refusals() -> None:
    y = np.random.default_rng(5).standard_normal(4000)
    taus, md = al.mdev(y, 0.5)
    t2, td = al.tdev(y, 0.5)
    np.testing.assert_array_equal(taus, t2)
    np.testing.assert_allclose(td, taus / np.sqrt(3.0) * md, rtol=1e-13)
    # m = 1: total = overlapping = non-overlapping Allan (every definition has the same terms
    # there except the two reflected ones of totdev: N - 2 = N - 2m terms)
    np.testing.assert_allclose(al.totdev(y, 0.5, [0.5])[1], al.adev(y, 0.5, [0.5])[1], rtol=1e-13)
    np.testing.assert_allclose(al.deviation(y, 0.5, [0.5], kind="adev_nonoverlapping")[1], al.adev(y, 0.5, [0.5])[1], rtol=1e-13)
    t, d, lo, hi, edf = al.adev_ci(y, 0.5, deviation="totdev", alpha=0)
    assert np.all(lo < d) and np.all(d < hi)
    np.testing.assert_allclose(edf, 1.5 * y.size / np.rint(t / 0.5))  # b·T/tau, T = n·dt
    with pytest.raises(ValueError, match="`kind`"):
        al.deviation(y, 0.5, kind="qdev")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="`alpha`"):
        al.adev_ci(y, 0.5, deviation="totdev", alpha=2)
    with pytest.raises(ValueError, match="`taus`"):
        al.tdev(y, 0.5, [0.5 * 1400])  # beyond (N-1)·dt/3


def test_pdev_sigmatheta_and_stddev_nbs14() -> None:
    r = _ref()["NBS14_1000point"]
    n = [1234567890]
    for _ in range(999):
        n.append((16807 * n[-1]) % 2147483647)
    y = np.array(n, dtype=float) / 2147483647.0
    _, got = al.deviation(y, 1.0, r["PDEV_SigmaTheta_taus"], kind="pdev")
    np.testing.assert_allclose(got, r["PDEV"], rtol=1e-11)  # SigmaTheta, 15+ digits
    _, got = al.deviation(y, 1.0, [1.0, 10.0, 100.0], kind="stddev")
    np.testing.assert_allclose(got, r["devs_tau_1_10_100"]["STDDEV_sample"], rtol=1e-6)
    with pytest.raises(ValueError, match="pdev"):
        al.adev_ci(y, 1.0, deviation="pdev")


def test_htotdev_nbs14_published_with_the_white_fm_bias_correction() -> None:
    r = _ref()["NBS14_10point"]
    _, got = al.deviation(np.array(r["freq"]), 1.0, [1.0, 2.0], kind="htotdev")
    want = np.array(r["devs_tau1_tau2"]["HTOTDEV_published"])
    # tau = tau0 is the plain Hadamard deviation; beyond it SP1065 prints the value divided by
    # sqrt(1 - 0.005), its white-FM bias correction, which the core does not apply
    np.testing.assert_allclose(got / np.array([1.0, np.sqrt(1.0 - 0.005)]), want, rtol=2e-7)


# --- regressions of issue 8 ---------------------------------------------------------------


@pytest.mark.parametrize(
    "fn",
    [al.adev, al.mdev, al.hdev, al.tdev, al.totdev, al.adev_from_phase, al.mdev_from_phase, al.hdev_from_phase,
     partial(al.deviation, kind="pdev"), partial(al.deviation, kind="adev_nonoverlapping"), al.adev_ci,
     lambda y, dt: al.welch_psd(y, dt, nperseg=8)],
)  # fmt: skip
def test_adev_refuses_channels_first_array(fn) -> None:  # noqa: ANN001
    """The bug: a (3, n) array was read as 3 samples of n channels and gave garbage. Time must
    run along the first axis; a 2-D shape whose first dimension is smaller is refused, naming
    the argument, the expected shapes and the fix."""
    y = np.random.default_rng(0).normal(size=(3, 1000))
    with pytest.raises(ValueError) as e:
        fn(y, 0.01)
    msg = str(e.value)
    assert "(n,)" in msg and "(n, channels)" in msg and ".T`" in msg and "(3, 1000)" in msg, msg
    assert "`rate_samples`" in msg or "`phase`" in msg, msg
    # the transpose is accepted and equals the columns one by one
    if fn is al.adev:
        t, d = al.adev(y.T, 0.01)
        for k in range(3):
            assert np.array_equal(d[:, k], al.adev(y[k], 0.01)[1])


def test_adev_ci_on_zeros_gives_zero_width_intervals() -> None:
    """The bug: `adev_ci` on zeros raised "alpha out of range" (log of a zero slope)."""
    t, d, lo, hi, edf = al.adev_ci(np.zeros(1000), 0.01)
    assert np.all(d == 0.0) and np.all(lo == 0.0) and np.all(hi == 0.0)
    assert np.all(np.isfinite(edf)) and np.all(edf > 0)
    assert np.all(al.noise_exponent(t, d) == 0)
    # a partly zero curve (a constant record quantized away at long tau) keeps its other points
    dev = np.where(t < 0.1, 1e-3 / np.sqrt(t), 0.0)
    lo, hi, _ = al.confidence_interval(t, dev, dt=0.01, n_phase=1001)
    assert np.all((lo == 0) == (dev == 0)) and np.all(lo[dev > 0] < dev[dev > 0])


def test_identify_on_noise_free_data_says_no_noise(tmp_path: Path) -> None:
    t, d, lo, hi, edf = al.adev_ci(np.full(1000, 7.3e-5), 0.01)  # a constant rate: ADEV exactly 0
    assert np.all(d == 0.0)
    p = al.identify(t, d, edf=edf)
    assert p.method.startswith("none") and "no noise" in p.table()
    assert all(v == 0.0 for _, v, _ in p.quoted()) and np.all(p.intervals == 0.0)
    fig = al.plot(t, d, lo=lo, hi=hi, params=p, path=str(tmp_path / "z.png"))
    assert (tmp_path / "z.png").read_bytes()[:4] == b"\x89PNG" and fig.axes[0].get_yscale() == "log"


def test_identify_intervals_hold_white_noise_truth_and_chi2_is_near_one() -> None:
    """White rate noise of known N: the fitted model is right, so the reduced chi-square against
    the EDF errors is of order 1 (0.2..3 over 6 seeds, the tau points are correlated) and the
    3-sigma interval of N holds the truth on every seed."""
    dt, n, N = 0.01, 100_000, 1e-4
    for seed in range(6):
        y = np.random.default_rng(100 + seed).normal(size=n) * N / math.sqrt(dt)
        t, d, lo, hi, edf = al.adev_ci(y, dt)
        p = al.identify(t, d, edf=edf, confidence=0.9973)
        assert 0.2 < p.reduced_chi2 < 3.0, (seed, p.reduced_chi2)
        assert p.intervals[1, 0] <= N <= p.intervals[1, 1], (seed, p.random_walk, p.intervals[1])
