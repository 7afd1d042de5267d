"""System parameters: one frozen dataclass, validated once, the paper's groups as properties.

SI at the edges (the fields), the paper's dimensionless groups inside (the properties, Sec. II
and the Nomenclature).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .constants import RHO_SEA_LEVEL_KG_M3, WGS84_A_M, WGS84_B_M
from .errors import ParameterError
from .frame import orbit_rate_rad_s
from .schema import BY_NAME, MAX_ALTITUDE_M, MIN_ALTITUDE_M, SYSTEM_FIELDS


def _default(name: str) -> float:
    return float(BY_NAME[name].default)


@dataclass(frozen=True, slots=True)
class SystemParams:
    """The tethered system and its orbit [SI]; defaults are the paper's (Sec. II)."""

    # defaults and bounds from the schema (tethersat/schema.py)
    mass_kg: float = _default("mass_kg")  # subsatellite mass m [kg]
    length_m: float = _default("length_m")  # unstretched tether length l_u [m]
    ea_N: float = _default("ea_N")  # tether axial stiffness EA [N]
    cds_m2: float = _default("cds_m2")  # C_D S of the subsatellite [m^2]
    orbit_radius_m: float = _default("orbit_radius_m")  # reference orbit radius R0 [m]
    earth_rate_rad_s: float = _default("earth_rate_rad_s")  # Earth rotation Omega [rad/s]
    eccentricity: float = _default("eccentricity")  # orbit eccentricity e [-]
    inclination_rad: float = _default("inclination_rad")  # orbit inclination i [rad]
    aero: bool = bool(_default("aero"))  # aerodynamic drag on the subsatellite

    def __post_init__(self):
        # numpy scalars pass the checks but make every later operation on them slow: keep floats
        for name in SYSTEM_FIELDS[:-1]:  # the Real ones
            value = getattr(self, name)
            if isinstance(value, np.floating) or (isinstance(value, np.integer)):
                object.__setattr__(self, name, float(value))
        if isinstance(self.aero, np.bool_):
            object.__setattr__(self, "aero", bool(self.aero))
        for name in SYSTEM_FIELDS:  # the schema's bounds, by the schema's rule
            BY_NAME[name].check(getattr(self, name))
        if self.Pi_s <= 3.0:
            # Pi_s eps / l = 3 at equilibrium (Eq. 1): a tether this soft stretches without bound.
            ea_min = 3.0 * self.mass_kg * self.omega**2 * self.length_m
            raise ParameterError.out_of_range(
                "ea_N",
                self.ea_N,
                ea_min,
                BY_NAME["ea_N"].max or math.inf,
                low_open=True,
                unit="N",
                note="for this mass and tether length (Pi_s > 3)",
            )
        low, high = self.subsatellite_altitude_range_m
        if low < MIN_ALTITUDE_M or high > MAX_ALTITUDE_M:
            raise ParameterError.out_of_range(
                "length_m",
                self.length_m,
                BY_NAME["length_m"].min or 0.0,
                self.max_length_m,
                low_open=BY_NAME["length_m"].min_open,
                unit="m",
                note=f"for this orbit and tether (the subsatellite would sit at {low / 1e3:.1f} "
                f"to {high / 1e3:.1f} km; the atmosphere model holds in "
                f"[{MIN_ALTITUDE_M / 1e3:g}, {MAX_ALTITUDE_M / 1e3:g}] km)",
            )

    # --- the paper's groups (Sec. II, Nomenclature) -------------------------------------------
    @property
    def omega(self) -> float:
        """Reference angular velocity omega = sqrt(mu/R0^3) [rad/s]; the paper's (1-e^2)^3
        factor is dropped (docs/model.md)."""
        return orbit_rate_rad_s(self.orbit_radius_m)

    @property
    def Pi_l(self) -> float:
        return self.orbit_radius_m / self.length_m

    @property
    def Pi_s(self) -> float:
        return self.ea_N / (self.mass_kg * self.omega**2 * self.length_m)

    @property
    def Pi_A(self) -> float:
        """rho_L C_D S l_u / (2 m) [-]; zero when aerodynamics is switched off."""
        if not self.aero:
            return 0.0
        return RHO_SEA_LEVEL_KG_M3 * self.cds_m2 * self.length_m / (2.0 * self.mass_kg)

    @property
    def Pi_Omega(self) -> float:
        return self.earth_rate_rad_s / self.omega

    @property
    def Pi_omega(self) -> float:
        return 1.0 - self.Pi_Omega

    @property
    def Pi_R(self) -> float:
        """Equatorial Earth radius over l_u [-] (spherical case, docs/model.md)."""
        return WGS84_A_M / self.length_m

    @property
    def stretched_length(self) -> float:
        """Tether length at the stationary equilibrium l_s = Pi_s/(Pi_s - 3) [-] (Eq. 1, u=v=0)."""
        return self.Pi_s / (self.Pi_s - 3.0)

    @property
    def subsatellite_altitude_range_m(self) -> tuple[float, float]:
        """Bounds on the subsatellite altitude [m]: hanging vertically at l_s, lowest at perigee
        over the equator, highest at apogee over a pole."""
        drop = self.length_m * self.stretched_length
        r0, e = self.orbit_radius_m, self.eccentricity
        return r0 * (1 - e) - WGS84_A_M - drop, r0 * (1 + e) - WGS84_B_M - drop

    @property
    def max_length_m(self) -> float:
        """Longest tether whose subsatellite stays above MIN_ALTITUDE_M [m] (Pi_s > 3 assumed)."""
        # l_u l_s = l_u + 3 m omega^2 l_u^2 / (EA - 3 m omega^2 l_u) ~ solve l_u l_s = drop_max.
        drop_max = self.orbit_radius_m * (1 - self.eccentricity) - WGS84_A_M - MIN_ALTITUDE_M
        k = 3.0 * self.mass_kg * self.omega**2 / self.ea_N
        # l_u / (1 - k l_u) = drop_max  ->  l_u = drop_max / (1 + k drop_max)
        return drop_max / (1.0 + k * drop_max)

    def with_(self, **changes) -> SystemParams:
        """A validated copy with some fields changed."""
        return replace(self, **changes)
