"""Evaluation of navigation results against a reference: :mod:`.compare` interpolates a
solution to a reference's epochs and reports position, velocity and attitude errors (solution
minus reference, reference's local NED) with RMS, max, final, CEP, CEP rate and drift per hour,
over the whole common span and over time windows (``docs/compare.md``)."""

from schuler.evaluation.compare import *  # noqa: F403
from schuler.evaluation.compare import __all__ as _compare_all

__all__ = [*_compare_all]
