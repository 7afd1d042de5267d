"""System parameters: one frozen dataclass, validated once, the paper's groups as properties.

SI at the edges (the fields), the paper's dimensionless groups inside (the properties, Sec. II
and the Nomenclature).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .constants import (
    PAPER_CDS_M2,
    PAPER_EA_N,
    PAPER_EARTH_RATE_RAD_S,
    PAPER_R0_M,
    RHO_SEA_LEVEL_KG_M3,
    WGS84_A_M,
    WGS84_B_M,
)
from .errors import ParameterError
from .frame import orbit_rate_rad_s

MIN_ALTITUDE_M = 80e3  # lower end of the atmosphere model (US76 table starts here)
MAX_ALTITUDE_M = 1000e3  # upper end of the atmosphere model
MAX_ECCENTRICITY = 0.01  # the orbiter motion of Eq. (4) is first order in e


def check_range(name: str, value, low: float, high: float, *, low_open=False, unit="") -> None:
    """Raise ParameterError unless low (<|<=) value <= high; the message names all three."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok:
        ok = (value > low if low_open else value >= low) and value <= high
    if not ok:
        left = "(" if low_open else "["
        unit_s = f" {unit}" if unit and unit != "1" else ""  # "1": dimensionless
        raise ParameterError(f"{name} must be in {left}{low:g}, {high:g}]{unit_s}, got {value!r}")


@dataclass(frozen=True, slots=True)
class SystemParams:
    """The tethered system and its orbit [SI]; defaults are the paper's (Sec. II)."""

    mass_kg: float = 500.0  # subsatellite mass m [kg]
    length_m: float = 100e3  # unstretched tether length l_u [m]
    ea_N: float = PAPER_EA_N  # tether axial stiffness EA [N]
    cds_m2: float = PAPER_CDS_M2  # C_D S of the subsatellite [m^2]
    orbit_radius_m: float = PAPER_R0_M  # reference orbit radius R0 [m]
    earth_rate_rad_s: float = PAPER_EARTH_RATE_RAD_S  # Earth (atmosphere) rotation Omega [rad/s]
    eccentricity: float = 0.0  # orbit eccentricity e [-]
    inclination_rad: float = 0.0  # orbit inclination i [rad]
    aero: bool = True  # aerodynamic drag on the subsatellite

    def __post_init__(self):
        # numpy scalars pass the checks but make every later operation on them slow: keep floats
        for name in (
            "mass_kg",
            "length_m",
            "ea_N",
            "cds_m2",
            "orbit_radius_m",
            "earth_rate_rad_s",
            "eccentricity",
            "inclination_rad",
        ):
            value = getattr(self, name)
            if isinstance(value, np.floating) or (isinstance(value, np.integer)):
                object.__setattr__(self, name, float(value))
        if isinstance(self.aero, np.bool_):
            object.__setattr__(self, "aero", bool(self.aero))
        check_range("mass_kg", self.mass_kg, 0.0, 1e6, low_open=True, unit="kg")
        check_range("length_m", self.length_m, 0.0, 1e6, low_open=True, unit="m")
        check_range("ea_N", self.ea_N, 0.0, 1e12, low_open=True, unit="N")
        check_range("cds_m2", self.cds_m2, 0.0, 1e4, unit="m^2")
        check_range(
            "orbit_radius_m",
            self.orbit_radius_m,
            WGS84_A_M + MIN_ALTITUDE_M,
            WGS84_A_M + MAX_ALTITUDE_M + 1e6,
            unit="m",
        )
        check_range("earth_rate_rad_s", self.earth_rate_rad_s, 0.0, 1e-3, unit="rad/s")
        check_range("eccentricity", self.eccentricity, 0.0, MAX_ECCENTRICITY)
        check_range("inclination_rad", self.inclination_rad, 0.0, math.pi, unit="rad")
        if not isinstance(self.aero, bool):
            raise ParameterError(f"aero must be a bool, got {self.aero!r}")
        if self.Pi_s <= 3.0:
            # Pi_s eps / l = 3 at equilibrium (Eq. 1): a tether this soft stretches without bound.
            ea_min = 3.0 * self.mass_kg * self.omega**2 * self.length_m
            raise ParameterError(
                f"ea_N must be > {ea_min:g} N for mass_kg={self.mass_kg!r} and "
                f"length_m={self.length_m!r} (Pi_s > 3), got {self.ea_N!r}"
            )
        low, high = self.subsatellite_altitude_range_m
        if low < MIN_ALTITUDE_M or high > MAX_ALTITUDE_M:
            raise ParameterError(
                f"length_m={self.length_m!r} puts the subsatellite at {low / 1e3:.1f}-"
                f"{high / 1e3:.1f} km altitude; the atmosphere model holds in "
                f"[{MIN_ALTITUDE_M / 1e3:g}, {MAX_ALTITUDE_M / 1e3:g}] km, so length_m must be in "
                f"(0, {self.max_length_m:.0f}] m for this orbit and tether"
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
