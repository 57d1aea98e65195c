"""Evaluation of navigation results against a reference: :mod:`.compare` interpolates a
solution to a reference's epochs and reports position, velocity and attitude errors (solution
minus reference, reference's local NED) with RMS, max, final, CEP, CEP rate and drift per hour,
over the whole common span and over time windows (``docs/compare.md``)."""

from schuler.evaluation.compare import (
    ABSOLUTE_TIME_THRESHOLD,
    SERIES,
    SERIES_UNITS,
    CompareResult,
    SeriesStats,
    Track,
    WindowStats,
    bins,
    cep_normal,
    compare,
    compare_files,
    read_track,
    track,
)

__all__ = [
    "ABSOLUTE_TIME_THRESHOLD",
    "SERIES",
    "SERIES_UNITS",
    "CompareResult",
    "SeriesStats",
    "Track",
    "WindowStats",
    "bins",
    "cep_normal",
    "compare",
    "compare_files",
    "read_track",
    "track",
]
