"""Solution files: degrees only at the file edge (exactly np.degrees of the radian values),
Euler angles of the quaternion, exact round trip in both formats, chunked writes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from schuler.attitude import quat_from_euler
from schuler.io import QUATERNION_COLUMNS, SOLUTION_COLUMNS, SolutionWriter, read_solution, write_solution


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_solution_round_trip_degrees_and_euler(tmp_path: Path, fmt: str) -> None:
    rng = np.random.default_rng(7)
    n = 25
    lat = rng.uniform(-1.5, 1.5, n)
    lon = rng.uniform(-np.pi, np.pi, n)
    alt = rng.uniform(-400, 20_000, n)
    v_n = rng.standard_normal((n, 3)) * 100
    # Known Euler angles (away from gimbal lock) -> q_nb; the file must give them back in degrees.
    roll, pitch, yaw = rng.uniform(-3, 3, n), rng.uniform(-1.4, 1.4, n), rng.uniform(-3, 3, n)
    q = quat_from_euler(roll=roll, pitch=pitch, yaw=yaw)
    t = 1000.0 + np.arange(n) * 0.01
    p = tmp_path / f"sol.{fmt}"
    with SolutionWriter(p) as w:  # two chunks
        w.write(t=t[:10], lat=lat[:10], lon=lon[:10], alt=alt[:10], v_n=v_n[:10], q_nb=q[:10])
        w.write(t=t[10:], lat=lat[10:], lon=lon[10:], alt=alt[10:], v_n=v_n[10:], q_nb=q[10:])
        assert w.rows == n
    sol = read_solution(p)
    assert tuple(sol) == SOLUTION_COLUMNS + QUATERNION_COLUMNS
    np.testing.assert_array_equal(sol["t"], t)
    np.testing.assert_array_equal(sol["lat_deg"], np.degrees(lat))
    np.testing.assert_array_equal(sol["lon_deg"], np.degrees(lon))
    np.testing.assert_array_equal(sol["alt"], alt)
    np.testing.assert_array_equal(np.column_stack([sol["v_n"], sol["v_e"], sol["v_d"]]), v_n)
    np.testing.assert_array_equal(np.column_stack([sol[c] for c in QUATERNION_COLUMNS]), q)
    for name, ref in (("roll_deg", roll), ("pitch_deg", pitch), ("yaw_deg", yaw)):
        np.testing.assert_allclose(sol[name], np.degrees(ref), rtol=0, atol=1e-10)


def test_solution_without_quaternion_and_shape_errors(tmp_path: Path) -> None:
    p = write_solution(tmp_path / "s.csv", t=[0.0], lat=[0.1], lon=[0.2], alt=[3.0], v_n=[[0, 0, 0]], q_nb=[[1, 0, 0, 0]], quaternion=False)
    sol = read_solution(p)
    assert "q0" not in sol and sol["lat_deg"][0] == np.degrees(0.1)
    text = p.read_text()
    assert "# units: t=s, lat_deg=deg, lon_deg=deg, alt=m, v_n=m/s" in text
    with pytest.raises(ValueError, match=r"`v_n` must have 2 rows \(the length of `t`\), got 1"):
        write_solution(tmp_path / "x.csv", t=[0.0, 1.0], lat=[0, 0], lon=[0, 0], alt=[0, 0], v_n=[[0, 0, 0]], q_nb=[[1, 0, 0, 0]] * 2)
    with pytest.raises(ValueError, match=r"must end in .csv or .parquet"):
        SolutionWriter(tmp_path / "x.txt")
