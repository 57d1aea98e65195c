"""Reading configuration TOML files with one-line errors that name the file and the key.

Every scenario/config file of the package goes through :func:`read_toml` and
:func:`validate`, so a wrong key, a wrong type, a value out of range or a missing key reads

    sim.toml: [imu.gyro] arw_deg_rt_h: must be >= 0, got -1
    traj.toml: [[segment]] #2 transition: must be >= 0, got -3.0
    traj.toml: [output] rate_hz: is required

instead of pydantic's multi-line report (whose model and type names are internal).
No navigation math here.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

__all__ = ["ConfigError", "read_toml", "validate", "where", "config_error"]

M = TypeVar("M", bound=BaseModel)


class ConfigError(ValueError):
    """A bad configuration file: the message names the file and the key."""


def read_toml(path: str | Path) -> dict[str, Any]:
    """The parsed TOML of ``path``; a syntax error names the file and the position."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML: {exc}") from None


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return "an array" if len(v) > 6 else "[" + ", ".join(_fmt(x) for x in v) + "]"
    return repr(v)


def where(loc: Sequence[str | int], data: Any, prefix: Sequence[str] = ()) -> str:
    """``[table.sub] key`` (``[[array]] #i key`` for arrays of tables, ``key[j]`` for list
    elements) of a location ``loc`` inside ``data`` (the parsed table of ``prefix``)."""
    tables: list[str] = list(prefix)
    array_index: int | None = None
    key: list[str] = []
    node: Any = data
    parts = list(loc)
    i = 0
    while i < len(parts):
        c = parts[i]
        if not key and isinstance(c, str) and isinstance(node, dict) and isinstance(node.get(c), dict):
            tables.append(c)
            node = node[c]
            array_index = None
        elif (
            not key
            and isinstance(c, str)
            and isinstance(node, dict)
            and isinstance(node.get(c), list)
            and i + 1 < len(parts)
            and isinstance(parts[i + 1], int)
            and all(isinstance(x, dict) for x in node[c])
            and node[c]
        ):
            tables.append(c)
            array_index = int(parts[i + 1])
            node = node[c][array_index] if array_index < len(node[c]) else {}
            i += 1
        elif isinstance(c, int):
            if key:
                key.append(f"[{c}]")
        elif not key:
            key.append(c)
            node = node.get(c) if isinstance(node, dict) else None
        # str components after the key (pydantic's union-member tags) are dropped
        i += 1
    table = ".".join(tables)
    if array_index is not None:
        head = f"[[{table}]] #{array_index + 1}"
    elif table:
        head = f"[{table}]"
    else:
        head = ""
    name = "".join(key)
    return " ".join(x for x in (head, name) if x)


_BOUNDS = {"greater_than_equal": (">=", "ge"), "greater_than": (">", "gt"), "less_than_equal": ("<=", "le"), "less_than": ("<", "lt")}
_TYPES = {
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "int_type": "must be an integer",
    "int_parsing": "must be an integer",
    "int_from_float": "must be an integer",
    "finite_number": "must be finite",
    "string_type": "must be a string",
    "list_type": "must be an array",
    "bool_type": "must be true or false",
    "bool_parsing": "must be true or false",
    "model_type": "must be a table",
    "model_attributes_type": "must be a table",
    "dict_type": "must be a table",
    "too_short": "has too few values",
    "too_long": "has too many values",
}


def _message(err: Any) -> tuple[str, bool]:
    """(text, whether to append the offending value)."""
    kind = err.get("type", "")
    ctx = err.get("ctx") or {}
    if kind in _BOUNDS:
        op, k = _BOUNDS[kind]
        return f"must be {op} {_fmt(ctx.get(k))}", True
    if kind == "missing":
        return "is required", False
    if kind == "extra_forbidden":
        return "unknown key", False
    if kind == "literal_error":
        return f"must be one of {ctx.get('expected', '')}", True
    if kind in _TYPES:
        return _TYPES[kind], True
    msg = str(err.get("msg", ""))
    for p in ("Value error, ", "Assertion failed, "):
        if msg.startswith(p):
            msg = msg[len(p) :]
    return msg, False


def validate(model: type[M], data: Any, *, path: str | Path, prefix: Sequence[str] = ()) -> M:
    """``model.model_validate(data)``, with a failure raised as one :class:`ConfigError` line
    ``FILE: [table] key: problem, got VALUE`` (further problems appended after ``;``)."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        lines = []
        for err in errors[:3]:
            text, show = _message(err)
            loc = tuple(err.get("loc", ()))
            m = re.match(r"`(\w+)` (?:must|is|has) ", text) if err.get("type") == "value_error" else None
            if m and not (loc and loc[-1] == m.group(1)):
                # a model-level check about one key: name the key, drop it from the text
                loc, text = (*loc, m.group(1)), text[len(m.group(1)) + 3 :]
            at = where(loc, data, prefix)
            got = f", got {_fmt(err['input'])}" if show and "input" in err and not isinstance(err["input"], dict) else ""
            lines.append(f"{at}: {text}{got}" if at else f"{text}{got}")
        more = f" (and {len(errors) - 3} more)" if len(errors) > 3 else ""
        raise ConfigError(f"{path}: " + "; ".join(lines) + more) from None


def config_error(path: str | Path, at: str, message: str) -> ConfigError:
    """``FILE: AT: MESSAGE`` as a :class:`ConfigError`."""
    return ConfigError(f"{path}: {at}: {message}" if at else f"{path}: {message}")
