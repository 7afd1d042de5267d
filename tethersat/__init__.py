"""tethersat: dynamics of a tethered subsatellite in elliptical, non-equatorial orbits
(de Matteis & de Socio), as a Python library and FMI 2.0 co-simulation FMUs."""

from .errors import ParameterError, SimulationError, TetherSatError
from .params import SystemParams

__version__ = "0.1.0"
__all__ = ["SystemParams", "TetherSatError", "ParameterError", "SimulationError", "__version__"]
