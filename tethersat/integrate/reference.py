"""The accurate reference integrator: scipy's DOP853 on the kernel's right-hand side.

The product's integrator is the kernel's fixed-step RK4 (the paper's method,
tethersat.model.kernel, run by tethersat.integrate.backend); this one checks it
(tests/test_dynamics.py).
"""

from __future__ import annotations

import numpy as np

from ..errors import SimulationError
from ..model.dynamics import rhs


def dop853(t_span, state0, k, delta, t_eval=None, rtol=1e-10, atol=1e-13):
    """One trajectory by scipy's solve_ivp DOP853 on ``dynamics.rhs``.

    Args:
        t_span: (t0, t1) [-].
        state0: six floats [-].
        k: the coefficients of one point (tethersat.model.kernel.Coefficients).
        delta: rho/rho_L [-] of the altitude [m].
        t_eval: the times [-] of the solution's samples (None: the integrator's own).
        rtol: the relative tolerance.
        atol: the absolute tolerance.

    Returns:
        scipy's OdeResult.

    Raises:
        SimulationError: the integrator failed.
    """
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
