"""The WGS84 earth model: ellipsoid geometry and frames (:mod:`.geodesy`), normal gravity and
gravitation (:mod:`.gravity`) and the EGM96 geoid (:mod:`.geoid`). Angles in radians, heights
in metres above the ellipsoid, NED vectors down-positive."""

from schuler.earth.geodesy import *  # noqa: F403
from schuler.earth.geodesy import __all__ as _geodesy_all
from schuler.earth.geoid import *  # noqa: F403
from schuler.earth.geoid import __all__ as _geoid_all
from schuler.earth.gravity import *  # noqa: F403
from schuler.earth.gravity import __all__ as _gravity_all

from schuler.earth.validity import *  # noqa: F403
from schuler.earth.validity import __all__ as _validity_all

__all__ = [*_geodesy_all, *_gravity_all, *_geoid_all, *_validity_all]
