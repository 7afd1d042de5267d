"""The Atmosphere FMU's model: a density model (US76, exponential, NRLMSIS along the orbit)
from its parameters, its outputs at the subsatellite."""

from __future__ import annotations

import math

from ...errors import ParameterError, TetherSatError
from ...model.atmosphere import DensityModel, Exponential, default_us76

# imported here, not where model 3 is built: a host that frees the FMU (and removes its unzip
# folder) and loads it again from another folder would find no late submodule of the private
# package (its __path__ names the first folder). pymsis itself loads when model 3 is built.
from ...model.nrlmsis import NRLMSIS
from ..tables import ATMOSPHERE_VARS
from .base import (
    ModelBase,
    typed,
    validate_values,
)


def density_model(values: dict):
    """The Atmosphere FMU's density model from its values: US76 (model 1), the exponential
    model (2) or NRLMSIS 2.1 (3, a function of place and time too)."""
    v = values
    if v["model"] not in (1, 2, 3):
        raise ParameterError(
            f"model must be 1 (US76), 2 (exponential) or 3 (NRLMSIS 2.1), got {v['model']!r}"
        )
    if v["model"] == 1:
        return default_us76()
    if v["model"] == 2:
        return Exponential(float(v["rho0"]), float(v["h0"]), float(v["H"]))
    return NRLMSIS(v["epoch"], float(v["f107"]), float(v["f107a"]), float(v["ap"]))


class AtmosphereModel(ModelBase):
    """The Atmosphere FMU: rho(h) and drho/dh(h), direct feedthrough from the altitude input."""

    spec = ATMOSPHERE_VARS

    def __init__(self):
        super().__init__()
        self.atm: DensityModel | None = None
        self.msis = None  # model 3: a tethersat.model.nrlmsis.NRLMSIS
        self.error: str | None = None
        self.time_s = 0.0  # the time the outputs belong to [s after the epoch]
        self._at: tuple[float, ...] | None = None  # (altitude, latitude, longitude, time)

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        """Build the density model from the parameters and publish the outputs at the start."""
        validate_values("Atmosphere", self.values)
        self._build()
        self.time_s = float(start_time_s)
        self.ready = True
        self.evaluate()

    def _build(self) -> None:
        model = density_model(self.values)
        self.atm, self.msis = (None, model) if isinstance(model, NRLMSIS) else (model, None)
        self._at = None

    def evaluate(self) -> None:
        """Outputs from the current inputs (and, for NRLMSIS, the time); on a bad altitude
        they become NaN and ``error`` says why (do_step then reports it)."""
        if self.atm is None and self.msis is None:
            return
        v = self.values
        h = float(v["altitude"])
        key: tuple[float, ...] = (h, float(v["latitude"]), float(v["longitude"]), self.time_s)
        if self.msis is None:
            key = key[:1]  # US76 and the exponential model depend on altitude alone
        if key == self._at:
            return
        self._at = key
        try:
            if self.msis is not None:
                v["rho"], v["drho_dh"] = self.msis.density_and_gradient_at(
                    h, key[1], key[2], key[3]
                )
            else:
                assert self.atm is not None
                v["rho"], v["drho_dh"] = self.atm.density_and_gradient(h)
            self.error = None
        except TetherSatError as exc:
            v["rho"] = v["drho_dh"] = math.nan
            self.error = str(exc)

    def step(self, t_s: float, dt_s: float) -> None:
        """The outputs at the end of the step (the density at the subsatellite's altitude input)."""
        before = self.time_s
        self.time_s = t_s + dt_s
        self.evaluate()
        if self.error:
            self.time_s = before  # a refused step changes nothing
            raise TetherSatError(self.error)

    def get_state(self) -> dict:
        """Everything that determines the future, for the FMU state."""
        return {**super().get_state(), "time_s": self.time_s}

    def set_state(self, d: dict) -> None:
        """Restore a state from get_state (checked field by field)."""
        super().set_state(d)
        self.atm, self.msis, self.error, self._at = None, None, None, None
        self.time_s = typed(d, "time_s", float) if "time_s" in d else 0.0
        if self.ready:  # the model and its parameters as they were, then the outputs
            self._build()  # for the restored inputs and time
            self.evaluate()
