"""Provenance of every file and report schuler writes: software version, creation time (UTC,
ISO 8601) and the command line, so a result can be traced to what made it."""

from __future__ import annotations

import datetime as _dt
import shlex
import sys

from schuler import __version__

__all__ = ["provenance"]


def provenance() -> dict[str, str]:
    """``{"schuler.version", "schuler.created", "schuler.command"}`` of this process now."""
    argv = [("schuler" if i == 0 and a.endswith(("schuler", "__main__.py")) else a) for i, a in enumerate(sys.argv)]
    return {
        "schuler.version": __version__,
        "schuler.created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "schuler.command": shlex.join(argv) if argv else "",
    }
