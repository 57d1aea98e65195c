"""IMU log files: exact write/read round trips (CSV and Parquet, increments and rates, chunked
or not), and every defect refused with a message naming the column and the data row."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa  # type: ignore[import-untyped]
import pyarrow.parquet as pq  # type: ignore[import-untyped]
import pytest

from schuler.io import GAP_FACTOR, ImuLogError, open_imu_log, read_imu_log, write_imu_log

FORMATS = ["csv", "parquet"]


def _increments(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    # Values spanning many decades, negative zero and awkward binary fractions.
    theta = rng.standard_normal((n, 3)) * 10.0 ** rng.integers(-12, 1, (n, 3))
    dv = rng.standard_normal((n, 3)) * 10.0 ** rng.integers(-9, 2, (n, 3))
    theta[0, 0] = -0.0
    dv[1, 2] = 0.1 + 0.2
    t = 1.0e5 + np.arange(n + 1) / 400.0  # a GPS-week-like epoch, 400 Hz
    return t, theta, dv


def _csv_lines(*rows: str, header: str = "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z") -> str:
    return "\n".join([header, *rows]) + "\n"


def _good_rows(n: int) -> list[str]:
    rows = ["0,0,0,0,0,0,0"]
    rows += [f"{0.01 * k:.2f},1e-6,2e-6,3e-6,0,0,-0.098" for k in range(1, n)]
    return rows


def _write_csv(path: Path, rows: list[str], comment: str | None = "# a comment line") -> Path:
    text = _csv_lines(*rows)
    if comment is not None:
        text = comment + "\n" + text
    path.write_text(text)
    return path


def _to_parquet(csv_rows: list[str], path: Path) -> Path:
    header = "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z".split(",")
    vals = [[float(x) if x != "" else None for x in r.split(",")] for r in csv_rows]
    pq.write_table(pa.table({c: [v[i] for v in vals] for i, c in enumerate(header)}), path)
    return path


# --- round trips ---------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("chunk_rows", [2, 7, 65_536])
def test_increments_round_trip_is_exact(tmp_path: Path, fmt: str, chunk_rows: int) -> None:
    t, theta, dv = _increments(50)
    alt = np.linspace(-400.0, 12_000.0, 50)
    lat = np.linspace(-1.5, 1.5, 51)
    p = write_imu_log(tmp_path / f"log.{fmt}", t=t, theta_b=theta, dv_b=dv, alt_aiding=alt, extra={"lat": lat})
    log = read_imu_log(p, chunk_rows=chunk_rows)
    assert log.source == "increments"
    np.testing.assert_array_equal(log.t, t)
    np.testing.assert_array_equal(log.theta_b, theta)
    np.testing.assert_array_equal(log.dv_b, dv)
    assert log.theta_b is not None and np.signbit(log.theta_b[0, 0])  # -0.0 survives
    np.testing.assert_array_equal(log.alt_aiding, alt)
    np.testing.assert_array_equal(log.truth["lat"], lat)
    np.testing.assert_array_equal(log.dt, np.diff(t))
    assert log.units["dtheta_x"] == "rad" and log.units["dv_z"] == "m/s" and log.units["t"] == "s"


@pytest.mark.parametrize("fmt", FORMATS)
def test_rates_round_trip_is_exact_and_chunks_share_the_boundary_sample(tmp_path: Path, fmt: str) -> None:
    rng = np.random.default_rng(3)
    n = 40
    t = np.cumsum(np.full(n, 0.005))
    w, f = rng.standard_normal((n, 3)), rng.standard_normal((n, 3)) * 9.8
    p = write_imu_log(tmp_path / f"rates.{fmt}", t=t, w_ib_b=w, f_ib_b=f)
    log = read_imu_log(p)
    assert log.source == "rates"
    np.testing.assert_array_equal(log.w_ib_b, w)
    np.testing.assert_array_equal(log.f_ib_b, f)
    np.testing.assert_array_equal(log.t, t)
    # Streaming: each chunk carries m + 1 boundary samples, the first being the previous chunk's last.
    chunks = list(open_imu_log(p, chunk_rows=6))
    assert len(chunks) > 3
    assert sum(len(c) for c in chunks) == n - 1
    for c in chunks:
        assert c.w_ib_b is not None and c.w_ib_b.shape == (len(c) + 1, 3)
        k = c.first_row - 1  # 1-based data row of the start sample
        np.testing.assert_array_equal(c.w_ib_b, w[k - 1 : k + len(c)])


def test_parquet_chunks_are_bounded(tmp_path: Path) -> None:
    t, theta, dv = _increments(20_000)
    p = write_imu_log(tmp_path / "big.parquet", t=t, theta_b=theta, dv_b=dv)
    sizes = [len(c) for c in open_imu_log(p, chunk_rows=1000)]
    assert max(sizes) <= 1000 and sum(sizes) == 20_000 and len(sizes) >= 20


def test_trajectory_spelling_and_subsample_columns_are_read(tmp_path: Path) -> None:
    n, k = 6, 3
    rng = np.random.default_rng(5)
    sub_th, sub_dv = rng.standard_normal((n, k, 3)), rng.standard_normal((n, k, 3))
    cols: dict[str, np.ndarray] = {"t": np.arange(n + 1) * 0.03}
    for name, arr in (("theta", sub_th), ("dv", sub_dv)):
        full = np.vstack([np.zeros((1, k, 3)), arr])
        for i, a in enumerate("xyz"):
            cols[f"{name}_{a}"] = full[:, :, i].sum(axis=1)
            for j in range(k):
                cols[f"{name}{j}_{a}"] = full[:, j, i]
    p = tmp_path / "traj.parquet"
    pq.write_table(pa.table(cols), p)
    log = read_imu_log(p, subsamples=k)
    np.testing.assert_array_equal(log.theta_b, sub_th)
    np.testing.assert_array_equal(log.dv_b, sub_dv)
    with pytest.raises(ImuLogError, match=r"subsamples=4 needs the sub-sample columns \['theta3_x'"):
        read_imu_log(p, subsamples=4)


def test_csv_units_line_is_checked(tmp_path: Path) -> None:
    rows = _good_rows(4)
    p = _write_csv(tmp_path / "u.csv", rows, comment="# units: t=s, dtheta_x=rad, dv_z=m s^-2")
    # a specific force where a velocity increment belongs: a different dimension, refused
    with pytest.raises(ImuLogError, match=r"column 'dv_z' is declared in 'm s\^-2', a specific force, but it holds a velocity \(unit 'm/s'\)"):
        open_imu_log(p)
    p2 = _write_csv(tmp_path / "u2.csv", rows, comment="# units: t=s, dtheta_x=rad, dv_z=m/s")
    assert read_imu_log(p2).units["dv_z"] == "m/s"


def test_parquet_units_metadata_is_checked(tmp_path: Path) -> None:
    p = _to_parquet(_good_rows(4), tmp_path / "u.parquet")
    table = pq.read_table(p)
    pq.write_table(table.replace_schema_metadata({"units": '{"dtheta_y": "deg/s"}'}), p)
    with pytest.raises(ImuLogError, match=r"column 'dtheta_y' is declared in 'deg/s', an angular rate, but it holds an angle"):
        open_imu_log(p)


# --- defects -------------------------------------------------------------------------------


def _fails(path: Path, pattern: str, **kw: object) -> ImuLogError:
    with pytest.raises(ImuLogError, match=pattern) as info:
        read_imu_log(path, **kw)  # type: ignore[arg-type]
    return info.value


@pytest.mark.parametrize("fmt", FORMATS)
def test_missing_columns_are_listed_with_the_accepted_sets(tmp_path: Path, fmt: str) -> None:
    p = tmp_path / f"m.{fmt}"
    write_imu_log(p, t=[0.0, 1.0], theta_b=[[0, 0, 0]], dv_b=[[0, 0, 0]])
    table = pq.read_table(p) if fmt == "parquet" else None
    if fmt == "parquet":
        pq.write_table(table.drop(["dv_y", "dtheta_z"]), p)  # type: ignore[union-attr]
    else:
        lines = p.read_text().splitlines()
        keep = [i for i, c in enumerate(lines[-3].split(",")) if c not in ("dv_y", "dtheta_z")]
        p.write_text("\n".join(",".join(line.split(",")[i] for i in keep) for line in lines[-3:]) + "\n")
    e = _fails(p, r"missing columns: \['dtheta_z', 'dv_y'\] for increments, or \['w_x'.*'f_z'\] for rates; accepted column sets")
    assert e.column == "dtheta_z"


def test_missing_time_column(tmp_path: Path) -> None:
    p = tmp_path / "no_t.csv"
    p.write_text("time,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z\n0,0,0,0,0,0,0\n")
    _fails(p, r"missing column 't' \(time, s\)")


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("chunk_rows", [3, 65_536])
@pytest.mark.parametrize("bad", ["nan", "inf", "-inf"])
def test_non_finite_value_names_column_and_row(tmp_path: Path, fmt: str, chunk_rows: int, bad: str) -> None:
    rows = _good_rows(10)
    fields = rows[6].split(",")
    fields[5] = bad  # dv_y of data row 7
    rows[6] = ",".join(fields)
    p = _write_csv(tmp_path / "x.csv", rows) if fmt == "csv" else _to_parquet(rows, tmp_path / "x.parquet")
    where = r"data row 7 \(line 9\)" if fmt == "csv" else r"data row 7"
    e = _fails(p, rf"column 'dv_y' at {where} is -?(nan|inf); values must be finite", chunk_rows=chunk_rows)
    assert (e.row, e.column) == (7, "dv_y")


@pytest.mark.parametrize("fmt", FORMATS)
def test_empty_value_names_column_and_row(tmp_path: Path, fmt: str) -> None:
    rows = _good_rows(8)
    fields = rows[4].split(",")
    fields[2] = ""
    rows[4] = ",".join(fields)
    p = _write_csv(tmp_path / "e.csv", rows, comment=None) if fmt == "csv" else _to_parquet(rows, tmp_path / "e.parquet")
    where = r"data row 5 \(line 6\)" if fmt == "csv" else r"data row 5"
    _fails(p, rf"column 'dtheta_y' at {where} is empty \(null\)")


def test_blank_line_in_the_data_is_an_empty_row_not_skipped(tmp_path: Path) -> None:
    rows = _good_rows(6)
    rows.insert(3, "")
    p = _write_csv(tmp_path / "b.csv", rows)
    _fails(p, r"column 't' at data row 4 \(line 6\) is empty")


@pytest.mark.parametrize("chunk_rows", [2, 65_536])
def test_unparseable_value_names_column_row_and_text(tmp_path: Path, chunk_rows: int) -> None:
    rows = _good_rows(12)
    rows[9] = rows[9].replace("2e-6", "2e-6x", 1)
    p = _write_csv(tmp_path / "u.csv", rows)
    e = _fails(p, r"column 'dtheta_y' at data row 10 \(line 12\): cannot parse '2e-6x' as a number", chunk_rows=chunk_rows)
    assert e.row == 10


def test_wrong_field_count_names_the_row(tmp_path: Path) -> None:
    rows = _good_rows(6)
    rows[3] = rows[3] + ",7"
    p = _write_csv(tmp_path / "f.csv", rows)
    _fails(p, r"data row 4 \(line 6\) has 8 fields, the header has 7")


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("chunk_rows", [2, 3, 65_536])
def test_repeated_time_names_the_row_and_both_times(tmp_path: Path, fmt: str, chunk_rows: int) -> None:
    rows = _good_rows(10)
    rows[5] = "0.04" + rows[5][4:]  # data row 6 repeats t = 0.04 of data row 5
    p = _write_csv(tmp_path / "r.csv", rows) if fmt == "csv" else _to_parquet(rows, tmp_path / "r.parquet")
    e = _fails(p, r"t = 0.04 s at data row 6.* follows t = 0.04 s at data row 5.*\(repeated\)", chunk_rows=chunk_rows)
    assert (e.row, e.column) == (6, "t")


@pytest.mark.parametrize("chunk_rows", [2, 65_536])
def test_backwards_time_names_the_row_and_both_times(tmp_path: Path, chunk_rows: int) -> None:
    rows = _good_rows(10)
    rows[8] = "0.05" + rows[8][4:]
    p = _write_csv(tmp_path / "r.csv", rows)
    _fails(p, r"t = 0.05 s at data row 9 \(line 11\) follows t = 0.07 s at data row 8 \(line 10\) \(goes backwards\)", chunk_rows=chunk_rows)


@pytest.mark.parametrize("fmt", FORMATS)
def test_gap_is_refused_naming_the_row_unless_allowed(tmp_path: Path, fmt: str) -> None:
    rows = _good_rows(12)
    # Data rows 8.. shifted by 0.006 s: the interval ending at row 8 is 0.016 s > 1.5 x 0.01 s.
    for i in range(7, 12):
        f = rows[i].split(",")
        f[0] = f"{float(f[0]) + 0.006:.3f}"
        rows[i] = ",".join(f)
    p = _write_csv(tmp_path / "g.csv", rows) if fmt == "csv" else _to_parquet(rows, tmp_path / "g.parquet")
    e = _fails(p, r"gap at data row 8.*t jumps from 0.06 s .* to 0.076 s, dt = 0.016.* more than 1.5 x the nominal interval 0.01")
    assert e.row == 8
    log = read_imu_log(p, allow_gaps=True)
    assert log.dt[6] == pytest.approx(0.016, abs=1e-15) and len(log) == 11
    # A step just under the limit is no gap.
    assert GAP_FACTOR == 1.5


def test_epoch_row_with_increments_is_refused(tmp_path: Path) -> None:
    rows = _good_rows(4)
    rows[0] = "0,0,0,0,0,0,-0.098"
    p = _write_csv(tmp_path / "ep.csv", rows)
    e = _fails(p, r"column 'dv_z' at data row 1 \(line 3\) is -0.098, but data row 1 is the epoch row")
    assert e.row == 1
    # Empty increment fields on the epoch row are fine.
    rows[0] = "0,,,,,,"
    log = read_imu_log(_write_csv(tmp_path / "ep2.csv", rows))
    assert log.t[0] == 0.0 and len(log) == 3


def test_empty_files(tmp_path: Path) -> None:
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    _fails(empty, r"the file is empty")
    only_comments = tmp_path / "c.csv"
    only_comments.write_text("# nothing\n")
    _fails(only_comments, r"the file is empty")
    header = tmp_path / "h.csv"
    header.write_text(_csv_lines())
    _fails(header, r"a header but no data rows")
    one = tmp_path / "one.csv"
    one.write_text(_csv_lines("0,0,0,0,0,0,0"))
    _fails(one, r"a single data row \(the epoch row\)")
    pq_empty = tmp_path / "e.parquet"
    pq.write_table(pa.table({c: pa.array([], pa.float64()) for c in "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y,dv_z".split(",")}), pq_empty)
    _fails(pq_empty, r"a header but no data rows")
    garbage = tmp_path / "g.parquet"
    garbage.write_bytes(b"not parquet at all")
    with pytest.raises(ImuLogError, match="not a readable Parquet file"):
        open_imu_log(garbage)


def test_parquet_string_column_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "s.parquet"
    cols = {c: [0.0, 1.0] for c in "t,dtheta_x,dtheta_y,dtheta_z,dv_x,dv_y".split(",")}
    pq.write_table(pa.table({**cols, "dv_z": ["0", "x"]}), p)
    with pytest.raises(ImuLogError, match=r"column 'dv_z' has type string; numbers \(float64\) expected"):
        open_imu_log(p)


def test_wrong_suffix_and_conflicting_spellings(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"must end in .csv or .parquet"):
        open_imu_log(tmp_path / "log.txt")
    p = tmp_path / "both.csv"
    p.write_text("t,dtheta_x,dtheta_y,dtheta_z,theta_x,theta_y,theta_z,dv_x,dv_y,dv_z\n0,0,0,0,0,0,0,0,0,0\n")
    _fails(p, r"both dtheta_x/y/z and theta_x/y/z are present")


def test_writer_refuses_bad_arrays(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"`theta_b` must have shape \(N - 1, 3\) = \(2, 3\)"):
        write_imu_log(tmp_path / "w.csv", t=[0, 1, 2], theta_b=np.zeros((3, 3)), dv_b=np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"`t` must increase strictly, got t\[2\] = 1.0 after t\[1\] = 1.0"):
        write_imu_log(tmp_path / "w.csv", t=[0, 1, 1], theta_b=np.zeros((2, 3)), dv_b=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"`dv_b` must be finite"):
        write_imu_log(tmp_path / "w.csv", t=[0, 1], theta_b=np.zeros((1, 3)), dv_b=[[0, np.nan, 0]])
