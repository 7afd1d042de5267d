"""The first-order solution in e (Eqs. 9-16) against the full nonlinear model."""

import numpy as np
from conftest import case

from tethersat.analysis.perturbation import first_order_solution, zero_order
from tethersat.analysis.stability import equilibrium
from tethersat.integrate.simulation import simulate


def nonlinear_on_grid(p, h):
    return simulate(
        p, duration_s=70.0 / p.omega, output_step_s=h / p.omega, internal_step_s=h / p.omega / 2
    )


def test_first_order_solution_tracks_the_nonlinear_model_at_60_km(us76):
    p = case(60, e=1.5e-4)
    sol = first_order_solution(p, us76, 70.0, h=0.005)
    run = nonlinear_on_grid(p, 0.005)
    n = min(len(sol.t), len(run.t))
    np.testing.assert_allclose(sol.t[:n], run.t[:n], atol=1e-9)
    nonlin = run.states[:n][:, [0, 1, 3, 4]]
    err = np.abs(nonlin - sol.xi[:n]).max(axis=0)
    first = np.abs(p.eccentricity * sol.xi1[:n]).max(axis=0)
    # the e-term is O(e Pi_l) ~ 1.6e-2; what is left is O(e^2 Pi_l^2) and linearisation, < 0.2 %
    assert np.all(err < 2e-3 * first)
    # without the first-order term the error would be the whole e xi_1
    assert np.all(np.abs(nonlin - sol.xi0[:n]).max(axis=0) > 0.5 * first)


def test_zero_order_solution_is_the_linear_motion_about_equilibrium(us76):
    p = case(60)
    eq = np.array(equilibrium(p, us76).state)[[0, 1, 3, 4]]
    dxi = (0.0, 1.0 / p.length_m, 0.0, 0.0)  # 1 m: second-order terms ~1e-10
    xi0 = zero_order(np.array([0.0, 5.0]), p, us76, dxi)
    np.testing.assert_allclose(xi0[0] - eq, dxi, atol=1e-15)
    run = simulate(
        p,
        duration_s=5.0 / p.omega,
        output_step_s=5.0 / p.omega / 100,
        internal_step_s=1.0,
        perturbation_m=1.0,
    )
    np.testing.assert_allclose(
        run.states[-1][[0, 1, 3, 4]] - eq, xi0[1] - eq, rtol=1e-3, atol=1e-3 * dxi[1]
    )
