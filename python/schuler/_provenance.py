"""Provenance of every file and report schuler writes: software version, creation time (UTC,
ISO 8601) and the command line, so a result can be traced to what made it."""

from __future__ import annotations

import datetime as _dt
import os
import shlex
import sys

from schuler import __version__

__all__ = ["provenance"]


def provenance() -> dict[str, str]:
    """``{"schuler.version", "schuler.created", "schuler.command"}`` of this process now:
    ``schuler.__version__``, the UTC time in ISO 8601 (seconds) and ``sys.argv`` joined with
    :func:`shlex.join` (argv[0] by its file name, so a virtual environment's path does not
    show)."""
    argv = list(sys.argv)
    if argv:
        argv[0] = os.path.basename(argv[0]) or argv[0]
    return {
        "schuler.version": __version__,
        "schuler.created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "schuler.command": shlex.join(argv),
    }
