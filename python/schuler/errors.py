"""Exceptions of schuler. Bad input raises the builtin ``ValueError``/``TypeError`` naming the
argument and the expected form; failures of the computation itself raise subclasses of
:class:`SchulerError`."""


class SchulerError(Exception):
    """Base class of the domain failures of schuler (not of bad input)."""


class NoConvergenceError(SchulerError, RuntimeError):
    """An iterative algorithm did not converge."""
