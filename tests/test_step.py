"""A step that resolves the tether: the internal RK4 step is bounded by the case's elastic mode
(omega_el h <= 0.5) in simulate, the batch, Floquet and the FMU, so a short tether's result
does not depend on the step the user asked for."""

import math

import numpy as np
import pytest
from conftest import case
from test_fmu import Slave

from tethersat.integrate.batch import simulate_batch
from tethersat.integrate.propagator import Propagator, resolved_step_s
from tethersat.integrate.simulation import default_perturbation_m, simulate
from tethersat.limits import MAX_ELASTIC_PHASE_PER_STEP


def test_the_bound_follows_the_elastic_mode_and_leaves_the_papers_tethers_at_5_s():
    short, paper = case(0.1), case(20)
    assert short.elastic_rate_rad_s == pytest.approx(math.sqrt(2e4 / (500.0 * 100.0)))
    assert resolved_step_s(short, 5.0) == pytest.approx(0.5 / short.elastic_rate_rad_s)
    assert resolved_step_s(short, 5.0) * short.elastic_rate_rad_s == MAX_ELASTIC_PHASE_PER_STEP
    assert resolved_step_s(paper, 5.0) == 5.0  # 11.2 s allowed at 20 km
    assert resolved_step_s(short, 0.2) == 0.2  # a finer step asked for is kept
    assert Propagator(short, (0,) * 6).internal_step_s == resolved_step_s(short, 5.0)


def test_a_100_m_tether_at_the_default_step_agrees_with_a_fine_step():
    p = case(0.1)
    coarse = simulate(p, orbits=2)
    fine = simulate(p, orbits=2, internal_step_s=0.2)
    assert coarse.error is None and fine.error is None
    t_c, t_f = coarse.out["tension_N"], fine.out["tension_N"]
    assert t_c.max() == pytest.approx(t_f.max(), rel=0.02)
    assert t_c.max() < 300.0  # 25,600 N at the unresolved 5 s step
    # the motion agrees until it tumbles (slack, over the top: chaotic from there on)
    first = min(e.time_s for e in fine.events if e.kind == "rotation")
    before = fine.time_s < first
    assert before.sum() > 10
    np.testing.assert_allclose(
        coarse.out["pitch_rad"][before], fine.out["pitch_rad"][before], atol=2e-2
    )


def test_the_default_perturbation_of_a_short_tether_is_a_tenth_of_it():
    assert default_perturbation_m(case(0.1)) == pytest.approx(10.0)
    assert default_perturbation_m(case(60)) == 100.0  # the paper's
    assert default_perturbation_m(case(0.1, i_rad=1.0)) == 0.0


def test_the_batch_steps_each_point_at_its_own_resolved_step():
    ps = [case(0.1), case(0.5), case(60)]
    duration = 2000.0
    b = simulate_batch(ps, duration_s=duration, keep_states=True)
    for j, p in enumerate(ps):
        one = simulate(p, duration_s=duration, compiled=True)
        np.testing.assert_allclose(b.states[:, j, :], one.states, rtol=0, atol=1e-12)


def test_the_fmu_resolves_a_short_tether_as_simulate_does(fmus):
    sl = Slave(fmus["TetherSat"])
    sl.init(l_u=100.0, dy0=10.0)
    tension = []
    for k in range(60):
        sl.s.doStep(10.0 * k, 10.0)
        tension.append(sl.real("tension")[0])
    run = simulate(case(0.1), duration_s=600.0)  # the same backend: the same bits
    np.testing.assert_array_equal(tension, run.out["tension_N"][1:])
    assert max(tension) < 300.0
