"""File I/O: IMU logs (:mod:`schuler.io.imu_log`) and navigation solutions
(:mod:`schuler.io.solution`), CSV or Parquet by suffix. Formats: ``docs/file_formats.md``."""

from schuler.io.imu_log import (
    COLUMN_UNITS,
    GAP_FACTOR,
    TRUTH_COLUMNS,
    ImuChunk,
    ImuLog,
    ImuLogError,
    ImuLogReader,
    open_imu_log,
    read_imu_log,
    write_imu_log,
)
from schuler.io.solution import (
    QUATERNION_COLUMNS,
    SOLUTION_COLUMNS,
    SOLUTION_UNITS,
    SolutionWriter,
    read_solution,
    write_solution,
)

__all__ = [
    "COLUMN_UNITS",
    "GAP_FACTOR",
    "TRUTH_COLUMNS",
    "ImuChunk",
    "ImuLog",
    "ImuLogError",
    "ImuLogReader",
    "open_imu_log",
    "read_imu_log",
    "write_imu_log",
    "QUATERNION_COLUMNS",
    "SOLUTION_COLUMNS",
    "SOLUTION_UNITS",
    "SolutionWriter",
    "read_solution",
    "write_solution",
]
