"""tethersat: dynamics of a tethered subsatellite in elliptical, non-equatorial orbits
(de Matteis & de Socio), as a Python library and FMI 2.0 co-simulation FMUs."""

# first, before any import: modules that record the version import it from here
__version__ = "0.1.0"  # the one place of the version (pyproject.toml reads it)

from .errors import ParameterError, SimulationError, TetherSatError
from .model.params import SystemParams

__author__ = "the tethersat developers"
__license__ = "MIT"
__copyright__ = f"Copyright (c) 2026 {__author__}; {__license__} license"
__all__ = ["SystemParams", "TetherSatError", "ParameterError", "SimulationError", "__version__"]
