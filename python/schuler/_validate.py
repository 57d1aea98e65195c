"""Input checks shared by the NumPy-facing wrappers.

Every public function funnels its array arguments through :func:`as_array` so that a wrong
shape, a wrong dtype, NaN or infinity is refused with a message that names the argument and the
expected form, before anything reaches the Rust core.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def _shape_text(trailing: tuple[int, ...]) -> str:
    inner = ", ".join(["..."] + [str(t) for t in trailing])
    return f"({inner})" if trailing else "(...)"


def as_array(name: str, value: Any, trailing: tuple[int, ...] = (), *, finite: bool = True) -> FloatArray:
    """Returns ``value`` as a float64 array whose last dimensions are ``trailing``.

    Raises ``TypeError`` for non-numeric input and ``ValueError`` for a wrong trailing shape or
    (with ``finite``) NaN/inf, naming ``name`` and the expected shape.
    """
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise TypeError(f"`{name}` must be a numeric array of shape {_shape_text(trailing)}: {exc}") from None
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise TypeError(f"`{name}` must be a real numeric array of shape {_shape_text(trailing)}, got dtype {arr.dtype}")
    if np.iscomplexobj(arr):
        raise TypeError(f"`{name}` must be real, got complex dtype {arr.dtype}")
    arr = arr.astype(np.float64, copy=False)
    k = len(trailing)
    if k and (arr.ndim < k or tuple(arr.shape[arr.ndim - k :]) != trailing):
        raise ValueError(f"`{name}` must have shape {_shape_text(trailing)}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"`{name}` must be finite, got {arr[tuple(bad)]} at index {tuple(int(i) for i in bad)}")
    return arr


def check_latitude(name: str, lat: FloatArray) -> None:
    """Refuses geodetic latitudes outside [-pi/2, pi/2] rad."""
    if np.any(np.abs(lat) > np.pi / 2):
        bad = lat[np.abs(lat) > np.pi / 2].flat[0]
        raise ValueError(f"`{name}` must lie in [-pi/2, pi/2] rad, got {bad} (degrees? convert with np.radians)")


def broadcast_rows(*arrays: FloatArray, trailing: tuple[tuple[int, ...], ...]) -> tuple[tuple[int, ...], list[FloatArray]]:
    """Broadcasts the leading dimensions of ``arrays`` (each with its own trailing shape) and
    returns the common leading shape and each array flattened to C-contiguous ``(n, *trailing)``."""
    leads = [a.shape[: a.ndim - len(t)] for a, t in zip(arrays, trailing)]
    lead = np.broadcast_shapes(*leads)
    n = int(np.prod(lead, dtype=np.int64))
    out = [
        np.ascontiguousarray(np.broadcast_to(a, lead + t).reshape((n,) + t), dtype=np.float64)
        for a, t in zip(arrays, trailing)
    ]
    return lead, out
