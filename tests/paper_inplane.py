"""Eqs. (1)-(8) of Sec. II, transcribed from the paper on their own: the in-plane model on
xi = (x, y, u, v), a reference for the linear analysis (tests/test_stability.py) and for the
kernel's 3-D right-hand side at i = 0 (tests/test_dynamics.py). It shares no arithmetic with
tethersat.model.kernel; only the orbiter's Eq. (4) and the density come from the package."""

import numpy as np

from tethersat.model.frame import orbiter_offset


def rhs_inplane(t: float, xi, p, atmosphere, *, x_B=None, y_B=None):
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
