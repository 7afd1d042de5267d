"""Integrators: fixed-step RK4 (the paper's method) and scipy's DOP853 as the accurate reference.

``rk4`` runs ``tethersat.dynamics.derivatives`` on six separate components, floats for one
trajectory (no array overhead) or arrays of shape (N,) for a batch: the same arithmetic either way.
Time inside a run is ``t0 + j*h`` from the step counter, never accumulated.
"""

from __future__ import annotations

import math

import numpy as np

from . import kernel
from .dynamics import derivatives, rhs
from .errors import SimulationError
from .frame import per_distinct
from .kernel import GROWTH, LAM, LAM_MAX, LAM_MIN, RATE


def reel_length(reel, tau: float) -> float:
    """kernel.reel_length run as Python on whichever backend loaded: the pure path's own."""
    f = kernel.reel_length
    return float(getattr(f, "py_func", f)(reel, tau))  # a float, not numpy's: the FMU's outputs


def reel_lengths(reel: np.ndarray, tau: float) -> np.ndarray:
    """reel_length of each row of a batch's reels (N, 5), each as its own run's to the bit
    (math.exp per distinct value, the same operations)."""
    lam = reel[:, LAM].copy()
    c = reel[:, GROWTH]
    grow = c != 0.0
    if grow.any():
        lam[grow] = lam[grow] * per_distinct(math.exp, c[grow] * tau)
    r = reel[:, RATE]
    lam = np.where(r != 0.0, lam + r * tau, lam)
    return np.minimum(np.maximum(lam, reel[:, LAM_MIN]), reel[:, LAM_MAX])


def rk4(t0: float, state, h: float, n: int, k, delta, f=derivatives, reel=None):
    """n classical RK4 steps of size h [-] from t0 [-]; returns the new 6 components. ``reel``
    (tethersat.kernel's reel array, or None for a fixed length) gives the unstretched length
    at each stage in closed form, its LAM set to the value at the end."""
    x, y, z, u, v, w = state
    h2 = 0.5 * h
    h6 = h / 6.0
    batch = reel is not None and np.ndim(reel) == 2  # (N, 5): a reel per point
    length = reel_lengths if batch else reel_length
    moving = reel is not None and (batch or reel[RATE] != 0.0 or reel[GROWTH] != 0.0)
    la = lm = lb = 1.0 if reel is None else (reel[:, LAM] if batch else float(reel[LAM]))
    for j in range(n):
        t = t0 + j * h
        if moving:
            la = length(reel, j * h)
            lm = length(reel, j * h + h2)
            lb = length(reel, (j + 1) * h)
        a1, a2, a3, a4, a5, a6 = f(t, x, y, z, u, v, w, k, delta, la)
        tm = t + h2
        b1, b2, b3, b4, b5, b6 = f(
            tm,
            x + h2 * a1,
            y + h2 * a2,
            z + h2 * a3,
            u + h2 * a4,
            v + h2 * a5,
            w + h2 * a6,
            k,
            delta,
            lm,
        )
        c1, c2, c3, c4, c5, c6 = f(
            tm,
            x + h2 * b1,
            y + h2 * b2,
            z + h2 * b3,
            u + h2 * b4,
            v + h2 * b5,
            w + h2 * b6,
            k,
            delta,
            lm,
        )
        d1, d2, d3, d4, d5, d6 = f(
            t + h,
            x + h * c1,
            y + h * c2,
            z + h * c3,
            u + h * c4,
            v + h * c5,
            w + h * c6,
            k,
            delta,
            lb,
        )
        x = x + h6 * (a1 + 2.0 * (b1 + c1) + d1)
        y = y + h6 * (a2 + 2.0 * (b2 + c2) + d2)
        z = z + h6 * (a3 + 2.0 * (b3 + c3) + d3)
        u = u + h6 * (a4 + 2.0 * (b4 + c4) + d4)
        v = v + h6 * (a5 + 2.0 * (b5 + c5) + d5)
        w = w + h6 * (a6 + 2.0 * (b6 + c6) + d6)
    if moving:
        if batch:
            reel[:, LAM] = reel_lengths(reel, n * h)
        else:
            reel[LAM] = reel_length(reel, n * h)
    return x, y, z, u, v, w


def dop853(t_span, state0, k, delta, t_eval=None, rtol=1e-10, atol=1e-13):
    """The reference path: scipy solve_ivp DOP853 on the same right-hand side (one trajectory)."""
    from scipy.integrate import solve_ivp  # deferred: 0.6 s, the reference path only

    sol = solve_ivp(
        lambda t, s: rhs(t, s, k, delta),
        t_span,
        np.asarray(state0, dtype=float),
        method="DOP853",
        t_eval=t_eval,
        rtol=rtol,
        atol=atol,
    )
    if not sol.success:
        raise SimulationError(f"DOP853 failed: {sol.message}")
    return sol
