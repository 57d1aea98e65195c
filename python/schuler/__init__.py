"""schuler: a software inertial navigation system.

The numerics live in the Rust core (``schuler._core``); this package holds the NumPy-facing
API, the CLI, file I/O, plots and reports. Conventions (frames, rotation names, quaternion
order, units, shapes) are in ``docs/conventions.md``.
"""

from schuler._core import __version__
from schuler.errors import SchulerError

__all__ = ["__version__", "SchulerError"]
