"""First-order perturbation solution in the eccentricity, Eqs. (9)-(16).

xi(t) = xi_0(t) + e xi_1(t) (Eq. 9). xi_0 is the linear e = 0 motion about the equilibrium,
xi_0s + Phi(t) xi_0'(0) (Eqs. 10-11), with Phi the state transition matrix of Eq. (12). xi_1 solves
xi_1' = B(t) xi_1 + C(t) eta(t) (Eq. 14), eta = (Pi_l cos t, -2 Pi_l sin t), from
xi_1(0) = (Pi_l, 0, 0, -2 Pi_l). The OCR of Eqs. (15)-(16) is unusable (docs/model.md): B and C
below are derived from Eqs. (1)-(8), B = d f/d xi and C = d f/d(x_B, y_B) along xi_0(t), and the
tests check them against finite differences of Eqs. (1)-(8) as printed (tests/paper_inplane.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..constants import RHO_SEA_LEVEL_KG_M3
from ..model.frame import altitude_m
from ..model.params import SystemParams
from .stability import equilibrium, state_matrix


def jacobians(t, xi, p: SystemParams, atmosphere, x_B=0.0, y_B=0.0):
    """B = d f/d xi (..., 4, 4) and C = d f/d(x_B, y_B) (..., 4, 2) of Eqs. (1)-(8) at
    xi (..., 4)."""
    xi = np.asarray(xi, dtype=float)
    x, y, u, v = (xi[..., j] for j in range(4))
    Pi_s, Pi_A, Pi_omega, Pi_l = p.Pi_s, p.Pi_A, p.Pi_omega, p.Pi_l
    dx, dy = x - x_B, y - y_B
    l = np.hypot(dx, dy)
    taut = l > 1.0
    T = np.where(taut, Pi_s * (1.0 - 1.0 / l), 0.0)  # Pi_s eps / l
    k3 = np.where(taut, Pi_s / l**3, 0.0)
    Txx, Txy, Tyy = T + k3 * dx * dx, k3 * dx * dy, T + k3 * dy * dy
    h = altitude_m(p.orbit_radius_m, x, p.length_m)  # Eq. (8), i = 0
    if p.aero:
        d = atmosphere.density(h) / RHO_SEA_LEVEL_KG_M3
        d_x = -p.length_m * atmosphere.log_gradient(h) * d  # d delta / dx
    else:
        d = d_x = np.zeros_like(x)
    g = v - Pi_omega * (Pi_l - x)  # gamma of Eq. (15)
    V = np.sqrt(u * u + g * g)
    X_x = -Pi_A * u * (d_x * V + d * g * Pi_omega / V)
    X_u = -d * Pi_A * (V + u * u / V)
    X_v = -d * Pi_A * u * g / V
    Y_x = -Pi_A * (d_x * V * g + d * Pi_omega * (g * g / V + V))
    Y_v = -d * Pi_A * (V + g * g / V)
    zero, one = np.zeros_like(x), np.ones_like(x)
    B = np.stack(
        [
            np.stack([zero, zero, one, zero], -1),
            np.stack([zero, zero, zero, one], -1),
            np.stack([3.0 - Txx + X_x, -Txy, X_u, 2.0 + X_v], -1),
            np.stack([-Txy + Y_x, -Tyy, -2.0 + X_v, Y_v], -1),  # dY/du = dX/dv
        ],
        -2,
    )
    C = np.stack(
        [
            np.stack([zero, zero], -1),
            np.stack([zero, zero], -1),
            np.stack([Txx, Txy], -1),
            np.stack([Txy, Tyy], -1),
        ],
        -2,
    )
    return B, C


@dataclass(frozen=True)
class PerturbationSolution:
    """The first-order solution xi = xi_0 + e xi_1 (Eq. 9) on its time grid t [-]: xi_0, xi_1 (n, 4)
    [-] and the parameter point."""

    t: np.ndarray
    """Dimensionless time [-]."""
    xi0: np.ndarray
    """(n, 4) zero-order solution [-]."""
    xi1: np.ndarray
    """(n, 4) first-order correction [-]."""
    e: float
    """The eccentricity [-] the first-order term is scaled by."""

    @property
    def xi(self) -> np.ndarray:
        """xi_0 + e xi_1, Eq. (9)."""
        return self.xi0 + self.e * self.xi1


def zero_order(t, p: SystemParams, atmosphere, dxi0):
    """xi_0(t) = xi_0s + Phi(t) xi_0'(0) (Eqs. 10-11), Phi = exp(J t) by eigen-decomposition."""
    eq = equilibrium(p.with_(eccentricity=0.0), atmosphere)
    sig, V = np.linalg.eig(state_matrix(eq))
    coef = np.linalg.solve(V, np.asarray(dxi0, dtype=complex))
    t = np.asarray(t, dtype=float)
    xi = np.real(np.einsum("ij,...j->...i", V, np.exp(np.multiply.outer(t, sig)) * coef))
    return xi + np.array([eq.x, eq.y, 0.0, 0.0])


def first_order_solution(
    p: SystemParams, atmosphere, t_end: float, h: float = 0.005, perturbation_m: float = 100.0
) -> PerturbationSolution:
    """Integrate Eq. (14) by RK4 (the paper's method) at step h [-] to t_end [-]; xi_0'(0) is the
    lateral offset (0, perturbation_m/l_u, 0, 0) of docs/model.md.

    Args:
        p: the parameter point.
        atmosphere: the density model.
        t_end: the duration [-].
        h: the RK4 step [-].
        perturbation_m: the lateral offset at t = 0 [m].

    Returns:
        PerturbationSolution: xi_0 and xi_1 on the time grid.
    """
    n = int(round(t_end / h))
    tt = np.arange(2 * n + 1) * (0.5 * h)  # every RK4 stage time, t_k = k h / 2
    dxi0 = (0.0, perturbation_m / p.length_m, 0.0, 0.0)
    xi0 = zero_order(tt, p, atmosphere, dxi0)
    B, C = jacobians(tt, xi0, p, atmosphere)
    eta = np.stack([p.Pi_l * np.cos(tt), -2.0 * p.Pi_l * np.sin(tt)], -1)
    forcing = np.einsum("kij,kj->ki", C, eta)

    def f(j, x1):  # Eq. (14) at stage index j
        return B[j] @ x1 + forcing[j]

    xi1 = np.empty((n + 1, 4))
    xi1[0] = (p.Pi_l, 0.0, 0.0, -2.0 * p.Pi_l)
    for k in range(n):
        j, x1 = 2 * k, xi1[k]
        a = f(j, x1)
        b = f(j + 1, x1 + 0.5 * h * a)
        c = f(j + 1, x1 + 0.5 * h * b)
        d = f(j + 2, x1 + h * c)
        xi1[k + 1] = x1 + h / 6.0 * (a + 2.0 * (b + c) + d)
    return PerturbationSolution(tt[::2], xi0[::2], xi1, p.eccentricity)
