"""The Orbit FMU's model: the orbiter's offset of Eq. (4), the argument of latitude and the
ground point of the reference orbit."""

from __future__ import annotations

import math

from ...constants import PAPER_EARTH_RATE_RAD_S
from ...model.epoch import gmst_rad, parse_epoch
from ...model.frame import (
    altitude_m,
    ground_point_at,
    orbit_rate_rad_s,
    orbiter_offset,
    orbiter_velocity,
)
from ..tables import ORBIT_VARS
from .base import (
    ModelBase,
    validate_values,
)


def orbit_outputs(
    R0_m: float,
    e: float,
    i_rad: float,
    t_s: float,
    raan_rad: float = 0.0,
    gmst0_rad: float = 0.0,
    earth_rate_rad_s: float = PAPER_EARTH_RATE_RAD_S,
) -> dict:
    """The Orbit FMU's outputs at time t_s [s] after the epoch: Eq. (4) in SI, the orbiter
    altitude, and the ground point of the reference point (the Earth's sidereal angle is
    gmst0_rad at the epoch, turning at earth_rate_rad_s, the parameter Omega_E)."""
    omega = orbit_rate_rad_s(R0_m)
    t = omega * t_s
    x_B, y_B = (float(c) for c in orbiter_offset(e, 1.0, t))
    u_B, v_B = (float(c) for c in orbiter_velocity(e, 1.0, t))
    sin_phi = math.sin(i_rad) * math.sin(t)
    lat, lon = ground_point_at(R0_m, i_rad, raan_rad, t_s, gmst0_rad, earth_rate_rad_s)
    return {
        "e": e,
        "i": i_rad,
        "arg_latitude": math.fmod(t, 2.0 * math.pi),
        "x_B": x_B * R0_m,
        "y_B": y_B * R0_m,
        "u_B": u_B * R0_m * omega,
        "v_B": v_B * R0_m * omega,
        "altitude": altitude_m(R0_m, x_B, R0_m, sin_phi * sin_phi),
        "latitude": lat,
        "longitude": lon,
    }


class OrbitModel(ModelBase):
    """The Orbit FMU: the reference orbit and the orbiter's first-order relative ellipse."""

    spec = ORBIT_VARS

    def __init__(self):
        super().__init__()
        self._gmst: tuple[str, float] | None = None  # (epoch, its sidereal angle [rad])

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        """Publish the orbit's outputs at the start."""
        validate_values("Orbit", self.values)
        self.ready = True
        self._publish(start_time_s)

    def step(self, t_s: float, dt_s: float) -> None:
        """The orbit's outputs at the end of the step."""
        self._publish(t_s + dt_s)

    def _publish(self, t_s: float) -> None:
        v = self.values
        if self._gmst is None or self._gmst[0] != v["epoch"]:  # parsed once per epoch
            self._gmst = (v["epoch"], gmst_rad(parse_epoch(v["epoch"])))
        gmst0 = self._gmst[1]
        v.update(
            orbit_outputs(
                float(v["R0"]),
                float(v["e0"]),
                float(v["i0"]),
                t_s,
                float(v["raan"]),
                gmst0,
                float(v["Omega_E"]),
            )
        )
