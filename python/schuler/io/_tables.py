"""Column-table plumbing shared by the IMU-log and solution files: format by suffix, streaming
CSV/Parquet writers with units, and the CSV preamble (comment lines, ``# units:`` line, header).

No navigation math here: values pass through unchanged (CSV floats are written in Arrow's
shortest round-trip form, so a write/read round trip is bit-exact)."""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO, Literal

import numpy as np
import pyarrow as pa  # type: ignore[import-untyped]
import pyarrow.csv as pacsv  # type: ignore[import-untyped]
import pyarrow.parquet as pq  # type: ignore[import-untyped]

Format = Literal["csv", "parquet"]

#: Schema-metadata key of the column units in Parquet files (a JSON object column -> unit).
PARQUET_UNITS_KEY = "units"
#: Prefix of the CSV comment line holding the column units.
CSV_UNITS_PREFIX = "# units:"


def file_format(path: Path, arg: str = "path") -> Format:
    """``"csv"`` for ``.csv``, ``"parquet"`` for ``.parquet`` / ``.pq`` (case-insensitive)."""
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return "csv"
    if suffix in (".parquet", ".pq"):
        return "parquet"
    raise ValueError(f"`{arg}` must end in .csv or .parquet (.pq), got {path.name!r}")


def normalize_unit(unit: str) -> str:
    """Canonical spelling of a unit for comparison: ``m/s²``, ``m/s2``, ``m s^-2`` → ``m/s^2``."""
    u = unit.strip().lower().replace("²", "^2").replace("**", "^").replace(" ", "")
    aliases = {"m/s2": "m/s^2", "ms^-2": "m/s^2", "ms-2": "m/s^2", "m/s/s": "m/s^2", "rad/sec": "rad/s",
               "ms^-1": "m/s", "sec": "s", "radians": "rad", "-": "1", "": "1"}
    return aliases.get(u, u)


@dataclass(frozen=True)
class CsvPreamble:
    """What precedes the data rows of a CSV file."""

    comments: tuple[str, ...]
    """Comment lines (without the leading ``#``), in order."""
    units: dict[str, str]
    """Units declared by a ``# units: col=unit, ...`` comment line."""
    columns: tuple[str, ...]
    """Header row."""
    lines_before_data: int
    """Number of file lines before the first data row (comments and the header)."""
    first_row: dict[str, str]
    """Text of each field of the first data row (empty if there is none), for sniffing."""


def read_csv_preamble(path: Path) -> CsvPreamble | None:
    """Reads the leading ``#`` comment lines and the header row; ``None`` for an empty file
    (nothing but blank or comment lines)."""
    comments: list[str] = []
    units: dict[str, str] = {}
    n = 0
    # utf-8-sig: a byte-order mark (as spreadsheet programs write) is not part of the first name.
    with path.open("r", encoding="utf-8-sig", newline="") as fh:
        for line in fh:
            n += 1
            stripped = line.strip()
            if stripped.startswith("#"):
                comments.append(stripped[1:].strip())
                if stripped.lower().startswith(CSV_UNITS_PREFIX):
                    units.update(_parse_units(stripped[len(CSV_UNITS_PREFIX) :]))
                continue
            if not stripped:
                raise ValueError(f"line {n} is blank; only `#` comment lines may precede the header row")
            header = tuple(c.strip() for c in next(csv.reader([line])))
            first: dict[str, str] = {}
            for nxt in fh:
                if nxt.strip():
                    first = dict(zip(header, next(csv.reader([nxt]), [])))
                    break
            return CsvPreamble(tuple(comments), units, header, n, first)
    return None


def _parse_units(text: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for item in text.split(","):
        if not item.strip():
            continue
        if "=" not in item:
            raise ValueError(f"the `# units:` line must read `# units: column=unit, ...`, got item {item.strip()!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def parquet_units(schema: pa.Schema) -> dict[str, str]:
    """Units from the schema metadata (``units`` JSON object) and per-field ``unit`` metadata."""
    units: dict[str, str] = {}
    meta = schema.metadata or {}
    raw = meta.get(PARQUET_UNITS_KEY.encode())
    if raw is not None:
        try:
            decoded = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"the Parquet schema metadata `{PARQUET_UNITS_KEY}` is not a JSON object: {exc}") from None
        if not isinstance(decoded, dict):
            raise ValueError(f"the Parquet schema metadata `{PARQUET_UNITS_KEY}` must be a JSON object column -> unit")
        units.update({str(k): str(v) for k, v in decoded.items()})
    for f in schema:
        if f.metadata and b"unit" in f.metadata:
            u = f.metadata[b"unit"].decode("utf-8")
            if f.name in units and normalize_unit(units[f.name]) != normalize_unit(u):
                # Either could be the stale one: refuse rather than let one silently win.
                raise ValueError(f"conflicting units for column {f.name!r}: the schema metadata `{PARQUET_UNITS_KEY}` says "
                                 f"{units[f.name]!r}, the field metadata `unit` says {u!r}; declare one")
            units[f.name] = u
    return units


class TableWriter:
    """Streams column chunks to CSV or Parquet (format by suffix), all columns float64 unless a
    dtype is given. CSV: ``#`` comment lines, ``# key: value`` metadata lines, a ``# units:``
    line, the header, then rows. Parquet: units in the schema metadata ``units`` (JSON) and in
    each field's ``unit``, and the metadata as schema metadata.

    Nothing is destroyed on failure: rows go to a hidden temporary file beside ``path``, which
    replaces ``path`` only when :meth:`close` is reached without an error. Leaving the ``with``
    block by an exception (or calling :meth:`abort`) deletes the temporary file and keeps any
    previous ``path``; with ``keep_partial=True`` the rows written so far are kept as
    ``NAME.partial.SUFFIX`` instead (:attr:`partial_path`). Every file records the provenance
    of :func:`schuler._provenance.provenance` (version, UTC time, command line) in its metadata.
    """

    def __init__(
        self,
        path: str | Path,
        columns: Sequence[str],
        *,
        units: Mapping[str, str],
        comments: Sequence[str] = (),
        metadata: Mapping[str, str] | None = None,
        dtypes: Mapping[str, Any] | None = None,
        arg: str = "path",
        keep_partial: bool = False,
    ) -> None:
        from schuler._provenance import provenance

        self.path = Path(path)
        self.format = file_format(self.path, arg)
        self.columns = tuple(columns)
        if len(set(self.columns)) != len(self.columns):
            raise ValueError(f"duplicate column names in {self.columns}")
        self.keep_partial = bool(keep_partial)
        self.partial_path: Path | None = None
        dtypes = dict(dtypes or {})
        self._types = {c: pa.from_numpy_dtype(np.dtype(dtypes.get(c, np.float64))) for c in self.columns}
        fields = []
        for c in self.columns:
            u = units.get(c)
            fields.append(pa.field(c, self._types[c], metadata={"unit": u} if u is not None else None))
        meta = {**provenance(), **(metadata or {})}
        self.metadata = dict(meta)
        meta = {PARQUET_UNITS_KEY: json.dumps({c: units[c] for c in self.columns if c in units}), **meta}
        self.schema = pa.schema(fields, metadata=meta)
        self.rows = 0
        self._fh: BinaryIO | None = None
        self._csv: pacsv.CSVWriter | None = None
        self._pq: pq.ParquetWriter | None = None
        # Beside the real file (through a symlink), so the rename replaces the target, not the link.
        self._target = self.path.resolve() if self.path.is_symlink() else self.path
        self._tmp = self._target.with_name(f".{self._target.stem}.{os.getpid()}.tmp{self._target.suffix}")
        if self.format == "csv":
            fh = self._tmp.open("wb")
            self._fh = fh
            lines = [f"# {c}" for c in comments]
            for k, v in self.metadata.items():
                lines.append(f"# {k}: {' '.join(str(v).split())}")
            unit_items = [f"{c}={units[c]}" for c in self.columns if c in units]
            if unit_items:
                lines.append(CSV_UNITS_PREFIX + " " + ", ".join(unit_items))
            lines.append(",".join(self.columns))
            fh.write(("\n".join(lines) + "\n").encode("utf-8"))
            self._csv = pacsv.CSVWriter(fh, pa.schema([pa.field(c, self._types[c]) for c in self.columns]),
                                        write_options=pacsv.WriteOptions(include_header=False))
        else:
            self._pq = pq.ParquetWriter(self._tmp, self.schema)

    def write(self, values: Mapping[str, Any]) -> None:
        """Appends rows: ``values`` maps every column to a 1-D array of one common length
        (a ``pyarrow.Array`` with nulls is written as empty fields / nulls)."""
        missing = [c for c in self.columns if c not in values]
        if missing:
            raise ValueError(f"missing columns {missing}")
        arrays = []
        n = None
        for c in self.columns:
            v = values[c]
            if isinstance(v, pa.Array):
                a = v.cast(self._types[c])
            else:
                a = pa.array(np.ascontiguousarray(v), type=self._types[c])
            if n is None:
                n = len(a)
            elif len(a) != n:
                raise ValueError(f"column {c!r} has {len(a)} rows, expected {n}")
            arrays.append(a)
        batch = pa.record_batch(arrays, schema=pa.schema([pa.field(c, self._types[c]) for c in self.columns]))
        if self._csv is not None:
            self._csv.write_batch(batch)
        elif self._pq is not None:
            self._pq.write_batch(pa.record_batch(arrays, schema=self.schema))
        self.rows += n or 0

    def _close_handles(self) -> None:
        if self._csv is not None:
            self._csv.close()
            self._csv = None
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        if self._pq is not None:
            self._pq.close()
            self._pq = None

    def close(self) -> None:
        """Finishes the file and moves it to :attr:`path` (replacing a previous file, whose
        permissions it takes). If finishing fails (a full disk), nothing replaces ``path``."""
        if not self._tmp.exists() and self._fh is None and self._pq is None:
            return  # already closed or aborted
        try:
            self._close_handles()
            if self._target.exists():
                os.chmod(self._tmp, self._target.stat().st_mode & 0o7777)
            os.replace(self._tmp, self._target)
        except BaseException:
            self.abort()
            raise

    def abort(self, *, keep_partial: bool | None = None) -> Path | None:
        """Abandons the file: the temporary file is deleted (any previous :attr:`path` stays
        as it was), or with ``keep_partial`` moved to ``NAME.partial.SUFFIX``, whose path is
        returned and kept in :attr:`partial_path`."""
        keep = self.keep_partial if keep_partial is None else keep_partial
        try:
            self._close_handles()
        except (OSError, pa.ArrowException):
            pass  # a broken file is discarded anyway
        if not self._tmp.exists():
            return None
        if keep:
            self.partial_path = self.path.with_name(f"{self.path.stem}.partial{self.path.suffix}")
            os.replace(self._tmp, self.partial_path)
            return self.partial_path
        self._tmp.unlink(missing_ok=True)
        return None

    def __enter__(self) -> TableWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def read_table(path: str | Path) -> tuple[dict[str, np.ndarray[Any, Any]], dict[str, str]]:
    """Reads a whole CSV/Parquet table written by :class:`TableWriter` (for small files and
    tests): columns as NumPy arrays (nulls as NaN) and the declared units."""
    p = Path(path)
    fmt = file_format(p)
    if fmt == "parquet":
        table = pq.read_table(p)
        units = parquet_units(table.schema)
    else:
        pre = read_csv_preamble(p)
        if pre is None:
            raise ValueError(f"{p} is empty")
        table = pacsv.read_csv(
            p,
            read_options=pacsv.ReadOptions(skip_rows=pre.lines_before_data, column_names=list(pre.columns)),
            convert_options=pacsv.ConvertOptions(null_values=[""], strings_can_be_null=False),
        )
        units = pre.units
    out: dict[str, np.ndarray[Any, Any]] = {}
    for name in table.column_names:
        col = table.column(name)
        if pa.types.is_floating(col.type) or pa.types.is_integer(col.type):
            out[name] = col.to_numpy(zero_copy_only=False) if col.null_count == 0 else col.cast(pa.float64()).fill_null(np.nan).to_numpy()
        else:
            out[name] = np.asarray(col.to_pylist(), dtype=object)
    return out, units


def read_table_info(path: str | Path) -> tuple[int, tuple[str, ...]]:
    """(number of data rows, column names) of a CSV/Parquet table, without loading it whole
    (CSV rows are counted by lines)."""
    p = Path(path)
    if file_format(p) == "parquet":
        pf = pq.ParquetFile(p)
        return pf.metadata.num_rows, tuple(pf.schema_arrow.names)
    pre = read_csv_preamble(p)
    if pre is None:
        return 0, ()
    with p.open("rb") as fh:
        lines = sum(buf.count(b"\n") for buf in iter(lambda: fh.read(1 << 20), b""))
    return lines - pre.lines_before_data, pre.columns
