"""The models behind the FMUs, free of any FMI library.

Each model holds the values of its table (``tethersat.fmu.tables``), calls the core, and keeps
everything that determines its future in ``get_state`` (FMU get/set/serialize state): a
state restored into a fresh instance replays bit for bit. The contract the pythonfmu glue relies
on is ``FMUModel``.

Errors: ``ParameterError`` means "refused" (a parameter or a request out
of its rule; the FMU answers fmi2Error and changes nothing); any other
``TetherSatError`` while stepping means "the physics cannot go on from
here" (fmi2Discard, the state stays at the start of the step).
"""

from __future__ import annotations

from .atmosphere import AtmosphereModel, density_model
from .base import FMUModel, check_values, default_values, params_from_values, validate_values
from .orbit import OrbitModel, orbit_outputs
from .reel import ReelModel, reel_law
from .tethersat import ORBITER_INPUTS, TetherSatModel

# every model's module imported when the package loads: a host that frees the FMU (and removes
# its unzip folder) and loads it again from another would find no late submodule
__all__ = [
    "AtmosphereModel",
    "FMUModel",
    "ORBITER_INPUTS",
    "OrbitModel",
    "ReelModel",
    "TetherSatModel",
    "check_values",
    "default_values",
    "density_model",
    "orbit_outputs",
    "params_from_values",
    "reel_law",
    "validate_values",
]
