"""Stationary equilibrium and linear stability of the circular orbit (Sec. II, Eqs. 10-13).

The equilibrium is the static solution u = v = w = 0 of the 3-D model with the winds frozen at
t = 0 (ascending node); at i = 0 it is the paper's (x_s, y_s) of Eq. (10) and z_s = 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .constants import WGS84_A_M
from .dynamics import Coefficients, derivatives
from .errors import ParameterError, SimulationError
from .params import SystemParams


@dataclass(frozen=True)
class Equilibrium:
    """Stationary equilibrium [-] (lengths in l_u) and its SI face."""

    x: float
    y: float
    z: float
    l: float              # stretched length l_s [-]
    delta: float          # rho/rho_L at the subsatellite [-]
    lambda_l: float       # (1/delta) d delta/dx = -l_u d ln(rho)/dh [-], Eq. (13c)
    params: SystemParams

    @property
    def pitch_rad(self) -> float:
        return math.atan2(self.y, self.x)

    @property
    def tension_N(self) -> float:
        return self.params.ea_N * (self.l - 1.0)

    @property
    def altitude_m(self) -> float:
        return self.params.orbit_radius_m - WGS84_A_M - self.x * self.params.length_m

    @property
    def state(self) -> tuple[float, ...]:
        return (self.x, self.y, self.z, 0.0, 0.0, 0.0)


def equilibrium(p: SystemParams, atmosphere) -> Equilibrium:
    """Solve the static equilibrium by a root finder on x (Eq. 1 gives Pi_s eps/l = 3)."""
    k = Coefficients.of(p.with_(eccentricity=0.0))
    l_s = p.stretched_length
    delta = atmosphere.delta if p.aero else (lambda h: 0.0)

    def lateral(x):
        # y and z from Eqs. (18)-(19) at rest with Pi_s eps/l = 3: -3y + Y = 0, -4z + Z = 0.
        _, _, _, _, dv, dw = derivatives(0.0, x, 0.0, 0.0, 0.0, 0.0, 0.0, k, delta)
        return dv / 3.0, dw / 4.0

    def residual(x):
        y, z = lateral(x)
        return x * x + y * y + z * z - l_s * l_s

    lo = 0.5 * l_s
    try:
        if residual(lo) > 0.0:
            raise SimulationError(f"no stationary equilibrium: drag exceeds the gravity gradient "
                                  f"for length_m={p.length_m!r}, mass_kg={p.mass_kg!r}")
        x = brentq(residual, lo, l_s, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
    except ValueError as exc:   # an altitude out of the atmosphere's range during the search
        raise ParameterError(str(exc)) from exc
    y, z = lateral(x)
    h = p.orbit_radius_m - WGS84_A_M - x * p.length_m
    lam = -p.length_m * atmosphere.log_gradient(h) if p.aero else 0.0
    return Equilibrium(x, y, z, l_s, delta(h), lam, p)


def state_matrix(eq: Equilibrium) -> np.ndarray:
    """J with xi' = J xi about the equilibrium: A(s) = s I - J, Eq. (12) with Eqs. (13a-c)."""
    p = eq.params
    Pi_s, Pi_A, Pi_omega, Pi_l = p.Pi_s, p.Pi_A, p.Pi_omega, p.Pi_l
    x, y, l, d = eq.x, eq.y, eq.l, eq.delta
    eps = l - 1.0
    X_u = -d * Pi_A * Pi_omega * (Pi_l - x)                                    # Eq. (13a)
    Y_v = -2.0 * d * Pi_A * Pi_omega * (Pi_l - x)                              # Eq. (13b)
    Y_x = d * Pi_A * Pi_omega ** 2 * (Pi_l - x) * (-2.0 + eq.lambda_l * (Pi_l - x))  # Eq. (13c)
    return np.array([
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [-Pi_s * x * x / l ** 3, -Pi_s * x * y / l ** 3, X_u, 2.0],
        [-Pi_s * x * y / l ** 3 + Y_x, -Pi_s * (y * y / l ** 3 + eps / l), -2.0, Y_v],
    ])


def characteristic_matrix(eq: Equilibrium, s: complex) -> np.ndarray:
    """A(s) of Eq. (12)."""
    return s * np.eye(4) - state_matrix(eq)


def routh_discriminant(coeffs) -> float:
    """R = (a1 a2 a3 - a1^2 a4 - a3^2) / (a2^2 - 4 a4) for s^4 + a1 s^3 + a2 s^2 + a3 s + a4
    (the normalisation fixed in MODEL.md)."""
    _, a1, a2, a3, a4 = coeffs
    return (a1 * a2 * a3 - a1 ** 2 * a4 - a3 ** 2) / (a2 ** 2 - 4.0 * a4)


@dataclass(frozen=True)
class Mode:
    eigenvalue: complex       # dimensionless, units of omega
    frequency_rad_s: float    # |Im sigma| omega [rad/s]
    damping_ratio: float      # -Re sigma / |sigma| [-]

    def as_dict(self) -> dict:
        return {"eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
                "frequency_rad_s": self.frequency_rad_s, "damping_ratio": self.damping_ratio}


@dataclass(frozen=True)
class LinearAnalysis:
    equilibrium: Equilibrium
    J: np.ndarray
    coefficients: np.ndarray     # [1, a1, a2, a3, a4] of det A(s)
    eigenvalues: np.ndarray
    libration: Mode
    elastic: Mode
    routh: float

    @property
    def stable(self) -> bool:
        return bool(np.all(self.coefficients[1:] > 0.0) and self.routh > 0.0)

    @property
    def growth_rate_1_s(self) -> float:
        """Largest real part of the eigenvalues, times omega [1/s] (> 0: divergent)."""
        return float(self.eigenvalues.real.max() * self.equilibrium.params.omega)

    def as_dict(self) -> dict:
        eq = self.equilibrium
        return {
            "equilibrium": {"x_m": eq.x * eq.params.length_m, "y_m": eq.y * eq.params.length_m,
                            "pitch_rad": eq.pitch_rad, "tension_N": eq.tension_N,
                            "altitude_m": eq.altitude_m},
            "modes": {"libration": self.libration.as_dict(), "elastic": self.elastic.as_dict()},
            "routh_discriminant": self.routh,
            "stable": self.stable,
            "growth_rate_1_s": self.growth_rate_1_s,
        }


def _mode(sigma: complex, omega: float) -> Mode:
    return Mode(complex(sigma), abs(sigma.imag) * omega, -sigma.real / abs(sigma))


def linear_analysis(p: SystemParams, atmosphere) -> LinearAnalysis:
    """Equilibrium, eigenvalues, modes and Routh discriminant of the circular equatorial case."""
    p0 = p.with_(eccentricity=0.0, inclination_rad=0.0)
    eq = equilibrium(p0, atmosphere)
    J = state_matrix(eq)
    coeffs = np.real(np.poly(J))
    sig = np.linalg.eigvals(J)
    upper = sorted((s for s in sig if s.imag >= 0.0), key=lambda s: abs(s.imag))
    if len(upper) != 2:
        raise SimulationError(f"expected two oscillatory modes, got eigenvalues {sig}")
    return LinearAnalysis(eq, J, coeffs, sig, _mode(upper[0], p.omega), _mode(upper[1], p.omega),
                          float(routh_discriminant(coeffs)))


def critical_length_m(p: SystemParams, atmosphere, lo_m: float = 20e3, hi_m: float | None = None,
                      n_scan: int = 60) -> float:
    """The shortest tether length [m] with R = 0 for p's mass (the stability limit of Fig. 3)."""
    hi_m = min(hi_m or p.max_length_m * 0.999, p.max_length_m * 0.999)
    grid = np.linspace(lo_m, hi_m, n_scan)

    def R(L):
        return linear_analysis(p.with_(length_m=float(L)), atmosphere).routh

    vals = [R(L) for L in grid]
    for a, b, ra, rb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if ra > 0.0 >= rb:
            return float(brentq(R, a, b, xtol=1e-3))
    raise SimulationError(f"R does not change sign in length_m [{lo_m:g}, {hi_m:g}] m "
                          f"for mass_kg={p.mass_kg!r}")
