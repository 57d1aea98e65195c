"""`schuler compare` on real data: the NaveGo "planetary" rover record (../shared/data/navego_canada,
LGPL-3.0, from NaveGo's examples): the 20 Hz RTK reference track `gnss_planetary_r.mat`
(lat/lon rad, h m, t s from 0) against the ground truth `posecov_gt_data.csv` (UTM zone 18N
easting/northing m, height m, Unix time s + ns, about 2.2 Hz), written as the CSV files a user
would have.

What is checked: the two time bases are refused as they come (Unix against time since start),
naming both files; put on one time base (the ground truth's first epoch as 0) the RTK track
agrees with the ground truth to centimetres (RMS < 5 cm, the rover moving at 0.4 m/s, one
20 Hz sample is 2 cm); and a 1 s lag between the files shows as a horizontal error of about
speed × 1 s, so the comparison does see time misalignment.

The UTM inverse here is the Krüger series to third order in n (Karney 2011, J. Geodesy 85,
eqs. 11, 15, 19, 21), whose truncation error is below 0.1 mm in a zone."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from schuler.cli import main
from schuler.evaluation import compare_files

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "navego_canada"
pytestmark = pytest.mark.skipif(not (DATA / "posecov_gt_data.csv").is_file() or not (DATA / "gnss_planetary_r.mat").is_file(),
                                reason=f"the NaveGo planetary data are not at {DATA} (the repository's sibling ../shared)")  # fmt: skip


def _utm_inverse(easting: np.ndarray, northing: np.ndarray, zone: int) -> tuple[np.ndarray, np.ndarray]:
    """Geodetic lat, lon (rad) of UTM northern-hemisphere coordinates (m), WGS84."""
    a, f, k0 = 6378137.0, 1 / 298.257223563, 0.9996
    n = f / (2 - f)
    big_a = a / (1 + n) * (1 + n**2 / 4 + n**4 / 64)
    beta = (n / 2 - 2 * n**2 / 3 + 37 * n**3 / 96, n**2 / 48 + n**3 / 15, 17 * n**3 / 480)
    delta = (2 * n - 2 * n**2 / 3 - 2 * n**3, 7 * n**2 / 3 - 8 * n**3 / 5, 56 * n**3 / 15)
    xi, eta = northing / (k0 * big_a), (easting - 500_000.0) / (k0 * big_a)
    xp = xi - sum(b * np.sin(2 * j * xi) * np.cosh(2 * j * eta) for j, b in enumerate(beta, 1))
    ep = eta - sum(b * np.cos(2 * j * xi) * np.sinh(2 * j * eta) for j, b in enumerate(beta, 1))
    chi = np.arcsin(np.sin(xp) / np.cosh(ep))
    lat = chi + sum(d * np.sin(2 * j * chi) for j, d in enumerate(delta, 1))
    lon = math.radians(6 * zone - 183) + np.arctan2(np.sinh(ep), np.cos(xp))
    return lat, lon


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    import scipy.io as sio

    out = tmp_path_factory.mktemp("navego")
    g = sio.loadmat(DATA / "gnss_planetary_r.mat", squeeze_me=True, struct_as_record=False)["gnss_planetary_r"]
    rtk = np.column_stack([g.t, np.degrees(g.lat), np.degrees(g.lon), g.h, np.asarray(g.vel)])
    p_rtk = out / "rtk.csv"
    np.savetxt(p_rtk, rtk, delimiter=",", fmt="%.17g", comments="",
               header="# NaveGo gnss_planetary_r.mat\n# units: t=s, lat_deg=deg, lon_deg=deg, alt=m, v_n=m/s, v_e=m/s, v_d=m/s\nt,lat_deg,lon_deg,alt,v_n,v_e,v_d")  # fmt: skip
    # frame;child;seq;sec;nsec;x (easting);y (northing);z;qx;qy;qz;qw
    gt = np.genfromtxt(DATA / "posecov_gt_data.csv", delimiter=";", usecols=range(3, 8))
    t_unix = gt[:, 0] + gt[:, 1] * 1e-9
    lat, lon = _utm_inverse(gt[:, 2], gt[:, 3], zone=18)
    paths = {"rtk": p_rtk}
    for name, t in (("gt_unix", t_unix), ("gt", t_unix - t_unix[0]), ("gt_lag", t_unix - t_unix[0] + 1.0)):
        p = out / f"{name}.csv"
        np.savetxt(p, np.column_stack([t, np.degrees(lat), np.degrees(lon), gt[:, 4]]), delimiter=",", fmt="%.17g",
                   comments="", header="t,lat_deg,lon_deg,alt")  # fmt: skip
        paths[name] = p
    return paths


def test_unix_time_against_time_since_start_is_refused(files: dict[str, Path]) -> None:
    with pytest.raises(ValueError, match=r"time bases differ: .*rtk\.csv starts at t = 0 s .*gt_unix\.csv starts at t = 1536097410\.9"):
        compare_files(files["rtk"], files["gt_unix"])
    r = CliRunner().invoke(main, ["compare", str(files["rtk"]), str(files["gt_unix"])])
    assert r.exit_code == 2 and "time bases differ" in r.output


def test_rtk_track_agrees_with_the_ground_truth(files: dict[str, Path], tmp_path: Path) -> None:
    res = compare_files(files["rtk"], files["gt"])
    assert res.n_reference == 800 and res.n_used == 799 and res.n_outside == 1  # the last truth epoch is 0.1 s past the track
    assert res.reference.kind == "track" and res.vel_err_ned is None and res.att_err is None
    w = res.stats[0]
    assert w.series["horizontal"].rms < 0.05 and w.series["horizontal"].max_abs < 0.2  # m
    assert w.series["vertical"].rms < 0.01 and w.cep_m < 0.05
    # a 1 s lag costs about the rover's speed (0.38 m/s median, 0.63 m/s 99th percentile) x 1 s
    lag = compare_files(files["rtk"], files["gt_lag"]).stats[0]
    assert 0.3 < lag.series["horizontal"].rms < 0.6
    png = tmp_path / "navego.png"
    r = CliRunner().invoke(main, ["compare", str(files["rtk"]), str(files["gt"]), "--plot", str(png), "--every", "120"])
    assert r.exit_code == 0, r.output
    assert png.read_bytes()[:4] == b"\x89PNG" and "reference epochs used: 799 of 800" in r.output
