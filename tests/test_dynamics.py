"""Analytic limits, conservation laws and cross-checks of the equations of motion."""

import math

import numpy as np
import pytest
from conftest import case
from paper_inplane import rhs_inplane

from tethersat.analysis.figures import spectrum_peaks
from tethersat.analysis.stability import equilibrium, linear_analysis
from tethersat.integrate import backend
from tethersat.integrate.reference import dop853
from tethersat.integrate.simulation import DEFAULT_INTERNAL_STEP_S, initial_state, simulate
from tethersat.model import kernel
from tethersat.model.dynamics import Coefficients, derivatives, jacobi_integral, no_air, rhs


def test_jacobi_integral_is_conserved_without_drag_at_e_zero():
    # Default RK4 step, 11 orbits, drag off, e = 0, 100 m lateral offset (docs/model.md).
    p = case(100, aero=False)
    run = simulate(p, orbits=11)
    J = jacobi_integral(run.states, p.Pi_s)
    drift = np.abs(J - J[0]).max() / abs(J[0])
    assert drift < 1e-9
    assert drift > 0.0  # a real integration, not a frozen state


def test_no_drag_libration_is_the_linear_mode_and_out_of_plane_mode_at_2(us76):
    p = case(60, aero=False)
    s0 = list(equilibrium(p, None).state)
    s0[1] += 100.0 / p.length_m  # in-plane offset: libration
    s0[2] += 100.0 / p.length_m  # out-of-plane offset: roll
    run = simulate(p, orbits=40, output_step_s=20.0, state0=s0)
    ((fy, _),) = spectrum_peaks(run.t, run.states[:, 1], n_peaks=1, min_freq=0.5)
    ((fz, _),) = spectrum_peaks(run.t, run.states[:, 2], n_peaks=1, min_freq=0.5)
    # sqrt(3) (Sec. II) lowered by the Coriolis coupling to the stretch mode, ~ 1 - 2/Pi_s
    lib = linear_analysis(p, us76).libration.eigenvalue.imag
    assert lib == pytest.approx(math.sqrt(3) * (1 - 2 / p.Pi_s), rel=5e-4)
    assert fy == pytest.approx(lib, rel=2e-3)
    assert fz == pytest.approx(2.0, rel=2e-3)  # Sec. I: 2 omega


def test_elastic_frequency_is_sqrt_of_pi_s_plus_3_without_drag():
    # Radial stretch oscillation about a vertical tether: x'' = 3x - Pi_s (x - 1), eps > 0.
    p = case(60, aero=False)
    eq = equilibrium(p, None)
    s0 = (eq.x * 1.0001, eq.y, 0.0, 0.0, 0.0, 0.0)
    run = simulate(p, duration_s=3.0 / p.omega, output_step_s=0.5, internal_step_s=0.25, state0=s0)
    ((f, _),) = spectrum_peaks(run.t, run.states[:, 0], n_peaks=1, min_freq=5.0, pad=32)
    assert f == pytest.approx(math.sqrt(p.Pi_s + 3.0), rel=3e-3)


def test_3d_model_at_zero_inclination_equals_the_inplane_model(us76):
    p = case(80, e=1.5e-4)
    k = Coefficients.of(p)
    rng = np.random.default_rng(1)
    eq = equilibrium(p, us76)
    for t in rng.uniform(0, 70, 20):
        xi = np.array([eq.x, eq.y, 0.0, 0.0]) + rng.normal(0, 1e-3, 4)
        s6 = np.array([xi[0], xi[1], 0.0, xi[2], xi[3], 0.0])
        d6 = rhs(t, s6, k, us76.delta)
        d4 = rhs_inplane(t, xi, p, us76)
        np.testing.assert_allclose(d6[[0, 1, 3, 4]], d4, rtol=1e-12, atol=1e-13)
        assert d6[2] == 0.0 and d6[5] == 0.0


def test_rk4_converges_at_fourth_order(us76):
    p = case(90, e=1.5e-4, i_rad=1.2)
    k = Coefficients.of(p)
    s0, _ = initial_state(p, us76, 100.0)  # on the orbiter's ellipse: the tether stays taut
    ref = dop853((0.0, 2.0), s0, k, us76.delta, rtol=1e-13, atol=1e-15).y[:, -1]
    errs = []
    K, form = kernel.coefficients(k), kernel.atmosphere_form(us76)
    for n in (40, 80, 160):
        out = np.array(s0)
        status, _ = backend.functions(us76).rk4_point(0.0, out, 2.0 / n, n, K, *form,
                                                      kernel.NO_REEL.copy())  # fmt: skip
        assert status == kernel.OK
        errs.append(np.abs(out - ref).max())
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.8) and np.all(orders < 4.6)  # 4, pre-asymptotic at these h


def test_default_step_matches_dop853_over_eleven_orbits(us76):
    p = case(100, e=1.5e-4, i_rad=math.pi / 2)
    run = simulate(p, orbits=11, output_step_s=600.0)
    ref = dop853(
        (0.0, run.t[-1]),
        run.states[0],
        Coefficients.of(p),
        us76.delta,
        t_eval=run.t,
        rtol=1e-11,
        atol=1e-13,
    )
    err = np.abs(run.states[:, :3] - ref.y.T[:, :3]).max()
    assert err < 1e-6 * np.abs(run.states[:, :3]).max()
    # and it ran at the default step: ceil(dt / h) RK4 steps of four evaluations per interval
    dts = np.diff(run.time_s)
    steps = sum(math.ceil(dt / DEFAULT_INTERNAL_STEP_S - 1e-9) for dt in dts)
    assert run.rhs_evaluations == 4 * steps and steps > 11_000


def test_slack_tether_pulls_never_pushes():
    p = case(60, aero=False)
    k = Coefficients.of(p)
    # Subsatellite at 0.9 l_u straight below: slack, only gravity gradient and Coriolis act.
    _, _, _, du, dv, dw = derivatives(0.0, 0.9, 0.0, 0.0, 0.0, 0.0, 0.0, k, no_air)
    assert du == pytest.approx(3 * 0.9) and dv == 0.0 and dw == 0.0
    # Taut at 1.01: the tether pulls back toward the orbiter (du < 3x).
    _, _, _, du, _, _ = derivatives(0.0, 1.01, 0.0, 0.0, 0.0, 0.0, 0.0, k, no_air)
    assert du == pytest.approx(3 * 1.01 - p.Pi_s * 0.01)
