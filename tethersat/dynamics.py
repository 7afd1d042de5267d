"""Equations of motion, dimensionless (time in 1/omega, lengths in l_u), Secs. II and III.

Frame (docs/model.md): rotating on the circular reference orbit of radius R0; x toward the Earth's
centre, y opposite to the orbital velocity, z = x cross y. The orbiter moves on its relative
ellipse (x_B, y_B) of Eq. (4), z_B = 0.

``derivatives`` is the one kernel of the 3-D model (Eqs. 17-24) with the orbiter offset of
Eq. (4): with e = 0 it is the paper's Sec. III model, with i = 0 its Sec. II model (Eqs. 1-8;
z and w then stay zero). Both at once (e > 0, i > 0) is our extension of the paper. It takes
the six state components as separate floats or as equally shaped arrays, so the scalar
integrator and the batched one run the same arithmetic. ``rhs_inplane`` is the separate,
literal transcription of Eqs. (1)-(8) on a 4-state, the reference for the first-order
perturbation analysis.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from .frame import altitude_m, orbiter_offset, orbiter_velocity, per_distinct
from .params import ParamBatch, SystemParams

__all__ = [
    "Coefficients",
    "derivatives",
    "driven",
    "rhs",
    "rhs_inplane",
    "jacobi_integral",
    "no_air",
    "orbiter_offset",
    "orbiter_velocity",
]

# The kernel's one float-or-array scheme: every argument is a float (one trajectory, the
# scalar integrator's fast path) or an array of one shape (a batch); the arithmetic is the same.
Num = float | np.ndarray


class Coefficients(NamedTuple):
    """The groups the kernel needs, as floats or as arrays over a batch [-] (l_u, R0 in m),
    with the combinations the kernel would otherwise recompute at every call."""

    Pi_l: Num
    Pi_s: Num
    Pi_A: Num
    Pi_Omega: Num
    e: Num
    l_u: Num  # [m], turns x into an altitude
    R0: Num  # [m]
    e_Pi_l: Num  # e Pi_l: the orbiter's offset amplitude, Eq. (4)
    wind_y: Num  # 1 - Pi_Omega cos i, Eq. (21)
    wind_z: Num  # Pi_Omega sin i, Eq. (22)
    sin2_i: Num  # sin^2 i, for the latitude under the orbit

    @classmethod
    def of(cls, p: SystemParams | ParamBatch) -> Coefficients:
        """Of one point (floats) or of a batch (arrays of shape (N,), each equal to its point's
        to the bit)."""
        i = p.inclination_rad
        si: Num
        ci: Num
        if isinstance(i, np.ndarray):
            si, ci = per_distinct(math.sin, i), per_distinct(math.cos, i)
        else:
            si, ci = math.sin(i), math.cos(i)
        return cls(
            p.Pi_l,
            p.Pi_s,
            p.Pi_A,
            p.Pi_Omega,
            p.eccentricity,
            p.length_m,
            p.orbit_radius_m,
            p.eccentricity * p.Pi_l,
            1.0 - p.Pi_Omega * ci,
            p.Pi_Omega * si,
            si * si,
        )

    @classmethod
    def stack(cls, params) -> Coefficients:
        """Coefficients of a batch (a ParamBatch or SystemParams): each field an array (N,)."""
        return cls.of(params if isinstance(params, ParamBatch) else ParamBatch.of(params))


def no_air(h):
    """delta = 0: the density function used when aerodynamics is off (no range to check)."""
    return 0.0 * h


def derivatives(
    t: float,
    x: Num,
    y: Num,
    z: Num,
    u: Num,
    v: Num,
    w: Num,
    k: Coefficients,
    delta: Callable,
    lam: Num = 1.0,
) -> tuple[Num, Num, Num, Num, Num, Num]:
    """Time derivatives (u, v, w, du, dv, dw) of the 3-D model at dimensionless time t.

    ``delta(h)`` maps the subsatellite's geometric altitude h [m] to rho/rho_L (Eqs. 8, 24).
    ``lam`` is the unstretched length in units of the reference length l_u(0) (a reeled
    tether, tethersat.reel; 1 for a fixed one).
    """
    cos_t = math.cos(t)
    sin_t = math.sin(t)
    dx = x - k.e_Pi_l * cos_t  # Eq. (4): x_B = e Pi_l cos t
    dy = y + k.e_Pi_l * (2.0 * sin_t)  # Eq. (4): y_B = -2 e Pi_l sin t
    return _accelerations(cos_t, sin_t, dx, dy, x, z, u, v, w, k, delta, lam)


def _accelerations(cos_t, sin_t, dx, dy, x, z, u, v, w, k, delta, lam=1.0):
    """Eqs. (17)-(24) from the subsatellite's offset (dx, dy, z) from the orbiter and the
    argument of latitude's cosine and sine: the arithmetic both orbiter paths share. The
    tether of unstretched length lam [-] pulls with Pi_s max(l/lam - 1, 0) (a fixed one:
    lam = 1, l/1 = l to the bit)."""
    l = (dx * dx + dy * dy + z * z) ** 0.5  # Eqs. (3), (20)
    stretch = l / lam - 1.0
    # eps = max(l - 1, 0): a slack tether pulls, it never pushes.
    eps: Num
    if isinstance(stretch, float):
        eps = stretch if stretch > 0.0 else 0.0
    else:
        eps = stretch.clip(0.0)
    t_l = k.Pi_s * eps / l  # Pi_s eps / l
    r = k.Pi_l - x
    h = altitude_m(k.R0, x, k.l_u, k.sin2_i * (sin_t * sin_t))  # Eq. (24)
    d = delta(h)
    wy = v - r * k.wind_y  # Eq. (21) (Eq. 6 at i = 0)
    wz = w + r * k.wind_z * cos_t  # Eq. (22)
    drag = (d * k.Pi_A) * (u * u + wy * wy + wz * wz) ** 0.5  # delta Pi_A V, Eq. (23)
    du = 2.0 * v + 3.0 * x - t_l * dx - drag * u  # Eqs. (17), (5)
    dv = -2.0 * u - t_l * dy - drag * wy  # Eq. (18)
    dw = -z - t_l * z - drag * wz  # Eq. (19)
    return u, v, w, du, dv, dw


def driven(orbit: Callable[[float], tuple[float, float, float]]) -> Callable:
    """``derivatives`` with the orbiter's offset from the reference circle and the argument
    of latitude given by ``orbit(t) -> (x_B, y_B, u)`` ([-], [-], [rad]) instead of Eq. (4):
    another team's orbiter (a propagator with manoeuvres, a recorded ephemeris) drives the
    tether. ``orbit`` of Eq. (4) itself gives ``derivatives`` to rounding."""

    def f(t, x, y, z, u, v, w, k, delta, lam=1.0):
        x_B, y_B, arg = orbit(t)
        return _accelerations(
            math.cos(arg), math.sin(arg), x - x_B, y - y_B, x, z, u, v, w, k, delta, lam
        )

    return f


def rhs(t: float, state: np.ndarray, k: Coefficients, delta: Callable) -> np.ndarray:
    """The 3-D right-hand side on a state of shape (..., 6) = (x, y, z, u, v, w)."""
    s = np.asarray(state, dtype=float)
    x, y, z, u, v, w = (s[..., j] for j in range(6))
    return np.stack(derivatives(t, x, y, z, u, v, w, k, delta), axis=-1)


def rhs_inplane(t: float, xi: np.ndarray, p: SystemParams, atmosphere, *, x_B=None, y_B=None):
    """Eqs. (1)-(8) on xi = (x, y, u, v) of shape (..., 4); x_B, y_B default to Eq. (4)."""
    x, y, u, v = (np.asarray(xi, dtype=float)[..., j] for j in range(4))
    if x_B is None:
        x_B, y_B = orbiter_offset(p.eccentricity, p.Pi_l, t)
    Pi_l, Pi_s, Pi_A, Pi_omega = p.Pi_l, p.Pi_s, p.Pi_A, p.Pi_omega
    l = np.hypot(x - x_B, y - y_B)  # Eq. (3)
    eps = np.maximum(l - 1.0, 0.0)
    delta = atmosphere.delta_array(np.asarray((Pi_l - p.Pi_R - x) * p.length_m))  # Eq. (8)
    V = np.sqrt(u**2 + (v - Pi_omega * (Pi_l - x)) ** 2)  # Eq. (7)
    X = -delta * Pi_A * V * u  # Eq. (5)
    Y = -delta * Pi_A * V * (v - Pi_omega * (Pi_l - x))  # Eq. (6)
    du = 2.0 * v + 3.0 * x - Pi_s * eps * (x - x_B) / l + X  # Eq. (1)
    dv = -2.0 * u - Pi_s * eps * (y - y_B) / l + Y  # Eq. (2)
    return np.stack([u, v, du, dv], axis=-1)


def jacobi_integral(state, Pi_s):
    """Jacobi integral of the drag-free circular case [-], conserved with aero off and e = 0:
    J = (u^2 + v^2 + w^2)/2 - 3 x^2/2 + z^2/2 + Pi_s eps^2/2 (from Eqs. 17-19)."""
    s = np.asarray(state, dtype=float)
    x, y, z, u, v, w = (s[..., j] for j in range(6))
    eps = np.maximum(np.sqrt(x * x + y * y + z * z) - 1.0, 0.0)
    return 0.5 * (u * u + v * v + w * w) - 1.5 * x * x + 0.5 * z * z + 0.5 * Pi_s * eps * eps
