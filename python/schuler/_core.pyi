# Hand-written stubs of the native module schuler._core, checked by `mypy.stubtest` in the tests.
# All arrays are float64 and C-contiguous; (n, k) arrays are row-major.
import numpy as np
from numpy.typing import NDArray

__version__: str

def _double_rows(x: NDArray[np.float64]) -> NDArray[np.float64]: ...

# --- attitude ---

# --- earth: ellipsoid, radii, geodetic, frames ---

# --- earth: gravity and gravitation ---

# --- earth: geoid ---
