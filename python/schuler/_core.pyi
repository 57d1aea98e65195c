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

from typing import final

@final
class GeoidGrid:
    """Global grid of geoid heights N (m above WGS84); rows south to north, lat/lon in rad."""

    def __new__(
        cls, values: NDArray[np.float64], *, lat0: float, lon0: float, dlat: float, dlon: float
    ) -> GeoidGrid: ...
    @property
    def rows(self) -> int: ...
    @property
    def cols(self) -> int: ...
    @property
    def lat0(self) -> float: ...
    @property
    def lon0(self) -> float: ...
    @property
    def dlat(self) -> float: ...
    @property
    def dlon(self) -> float: ...
    def heights(
        self, lat: NDArray[np.float64], lon: NDArray[np.float64], method: str = "cubic"
    ) -> NDArray[np.float64]: ...
    def ellipsoidal_to_orthometric(
        self, lat: NDArray[np.float64], lon: NDArray[np.float64], h: NDArray[np.float64], method: str = "cubic"
    ) -> NDArray[np.float64]: ...
    def orthometric_to_ellipsoidal(
        self,
        lat: NDArray[np.float64],
        lon: NDArray[np.float64],
        height_msl: NDArray[np.float64],
        method: str = "cubic",
    ) -> NDArray[np.float64]: ...
