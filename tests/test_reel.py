"""A reeled tether against results that do not come from the paper: the variable-length
libration equation of a tether along the orbit plane (drag off, circular equatorial orbit),

    theta'' + 2 (l'/l) (theta' + omega) + 3 omega^2 sin(theta) cos(theta) = 0,

its steady angle under exponential deployment l = l0 exp(c t), sin(2 theta_s) = -4 c / (3 omega),
and the libration's growth in retrieval (c < 0: the linearised equation has the damping 2 c,
so a deviation grows as exp(-c t)). Our tether is elastic, the equation's rigid: the stretch
eps = T / EA (~1e-3 here) bounds the difference. Then the paths against each other: a fixed
length bit for bit as before, compiled = pure, the FMU = simulate, a batch = its runs.
"""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from tethersat.errors import ParameterError
from tethersat.integrate.batch import simulate_batch
from tethersat.integrate.simulation import simulate
from tethersat.model.params import SystemParams
from tethersat.model.reel import MIN_LENGTH, SATURATED, ReelProfile, TensionLaw

P = SystemParams(mass_kg=500.0, length_m=2e3, aero=False)  # circular, equatorial, no drag
W = P.omega


def steady_deployment_state(p: SystemParams, c: float, dtheta: float = 0.0):
    """The state [-] of steady exponential deployment at rate c [1/s] (theta_s, l' = c l, the
    stretch that balances gravity gradient and centripetal terms), pitch offset by dtheta."""
    g = c / p.omega
    th = 0.5 * math.asin(-4.0 * g / 3.0) + dtheta
    f = 3.0 * math.cos(th) ** 2 - g * g  # T / (m omega^2 l)
    eps = f / (p.Pi_s - f)  # Pi_s eps = l f, l = 1 + eps
    l = 1.0 + eps
    return (
        l * math.cos(th),
        l * math.sin(th),
        0.0,
        g * l * math.cos(th),
        g * l * math.sin(th),
        0.0,
    )


def libration(c: float, theta0: float, dtheta0: float, t_s):
    """theta(t) [rad] of the variable-length libration equation, l = l0 exp(c t)."""

    def f(t, s):
        th, dth = s
        return [dth, -2.0 * c * (dth + W) - 3.0 * W * W * math.sin(th) * math.cos(th)]

    sol = solve_ivp(f, (0.0, t_s[-1]), [theta0, dtheta0], t_eval=t_s, rtol=1e-11, atol=1e-13)
    return sol.y[0]


@pytest.mark.parametrize("c", [1e-4, 2e-4])
def test_exponential_deployment_holds_the_steady_angle(c):
    reel = ReelProfile(growth_1_s=c, max_rate_m_s=100.0)
    run = simulate(P, orbits=3, reel=reel, state0=steady_deployment_state(P, c), perturbation_m=0)
    theta_s = 0.5 * math.asin(-4.0 * c / (3.0 * W))
    pitch = run.out["pitch_rad"]
    assert abs(theta_s) > 0.05  # a test of the steady angle, not of zero
    eps = (run.out["tension_N"] / P.ea_N).max()  # the stretch the rigid result leaves out
    assert 1e-4 < eps < 1e-2
    assert np.abs(pitch - theta_s).max() < eps
    # the length follows l0 exp(c t), the closed form, to rounding
    want = P.length_m * np.exp(c * run.time_s)
    np.testing.assert_allclose(run.out["unstretched_length_m"], want, rtol=1e-12)
    assert not any(e.kind == SATURATED for e in run.events)


@pytest.mark.parametrize("c", [2e-4, -2e-4])
def test_the_pitch_follows_the_variable_length_libration_equation(c):
    """A libration about the steady angle (0.05 rad), deployed and retrieved: the elastic
    tether's pitch is the rigid equation's to the stretch's order."""
    p = P.with_(length_m=20e3) if c < 0 else P
    s0 = steady_deployment_state(p, c, dtheta=0.05)
    orbits = 2.0
    run = simulate(p, orbits=orbits, reel=ReelProfile(growth_1_s=c, max_rate_m_s=100.0),
                   state0=s0, perturbation_m=0)  # fmt: skip
    theta0 = math.atan2(s0[1], s0[0])
    # theta' of the rigid pendulum from the state: the velocity across the tether over l
    dtheta0 = (s0[0] * s0[4] - s0[1] * s0[3]) / (s0[0] ** 2 + s0[1] ** 2) * p.omega
    rigid = libration(c, theta0, dtheta0, run.time_s)
    pitch = run.out["pitch_rad"]
    swing = np.ptp(rigid)
    assert swing > 0.08  # it librates
    eps = (run.out["tension_N"] / p.ea_N).max()
    assert np.abs(pitch - rigid).max() < max(10.0 * eps, 0.02 * swing), eps


def _swing_ratio(theta, half: int) -> float:
    return float(np.ptp(theta[half:]) / np.ptp(theta[:half]))


def test_retrieval_pumps_the_libration_at_the_rate_of_the_reel():
    """c < 0: a deviation grows as exp(|c| t) (the linearised equation's damping 2c is
    negative); c > 0 damps it as exp(-c t). Measured by the swing of each half of the run
    (two librations each, so to ~20 %), and against the rigid equation's swings to 3 %."""
    c = 2e-4
    for sign in (-1.0, 1.0):
        p = P.with_(length_m=20e3) if sign < 0 else P
        reel = ReelProfile(growth_1_s=sign * c, max_rate_m_s=100.0)
        s0 = steady_deployment_state(p, sign * c, dtheta=0.05)
        run = simulate(p, orbits=2.0, reel=reel, state0=s0, perturbation_m=0)
        theta0 = math.atan2(s0[1], s0[0])
        dtheta0 = (s0[0] * s0[4] - s0[1] * s0[3]) / (s0[0] ** 2 + s0[1] ** 2) * p.omega
        rigid = libration(sign * c, theta0, dtheta0, run.time_s)
        half = len(rigid) // 2
        dt = run.time_s[half + half // 2] - run.time_s[half // 2]  # the halves' centres

        mine = _swing_ratio(run.out["pitch_rad"], half)
        assert mine == pytest.approx(_swing_ratio(rigid, half), rel=0.03)
        assert -sign * math.log(mine) / dt == pytest.approx(c, rel=0.2)
        assert (mine > 1.0) == (sign < 0)


def test_a_tether_at_rest_is_the_same_run_to_the_bit():
    p = SystemParams(mass_kg=500.0, length_m=60e3, inclination_rad=1.2, eccentricity=1e-4)
    fixed = simulate(p, orbits=1)
    zero = simulate(p, orbits=1, reel=ReelProfile(rate_m_s=0.0))
    assert fixed.states.tobytes() == zero.states.tobytes()
    assert np.all(fixed.out["unstretched_length_m"] == p.length_m)


@pytest.mark.needs_compiled
@pytest.mark.parametrize("reel", [ReelProfile(rate_m_s=2.0), ReelProfile(growth_1_s=-1e-4)])
def test_compiled_and_pure_paths_agree_with_a_reel(reel):
    p = SystemParams(mass_kg=500.0, length_m=20e3, inclination_rad=0.5)
    a = simulate(p, orbits=1, reel=reel, compiled=True)
    b = simulate(p, orbits=1, reel=reel, compiled=False)
    np.testing.assert_allclose(a.states, b.states, rtol=0, atol=1e-10)
    np.testing.assert_allclose(a.lam, b.lam, rtol=1e-14)


def test_the_fmu_with_a_held_reel_rate_equals_simulate(fmus):
    rate = 2.0
    res = simulate_fmu(
        str(fmus["TetherSat"]), stop_time=3000.0, output_interval=10.0,
        start_values={"l_u": 20e3, "reel_rate": rate, "i": 0.3, "dy0": 0.0},
        output=["pitch", "tension", "unstretched_length", "length_rate", "reel_rate_applied"],
    )  # fmt: skip
    p = SystemParams(mass_kg=500.0, length_m=20e3, inclination_rad=0.3)
    run = simulate(p, duration_s=3000.0, reel=ReelProfile(rate_m_s=rate), perturbation_m=0)
    np.testing.assert_allclose(res["unstretched_length"], run.out["unstretched_length_m"],
                               rtol=1e-13)  # fmt: skip
    np.testing.assert_allclose(res["pitch"], run.out["pitch_rad"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(res["tension"], run.out["tension_N"], rtol=1e-7, atol=1e-7)
    assert res["unstretched_length"][-1] == pytest.approx(20e3 + rate * 3000.0, rel=1e-12)
    assert np.all(res["reel_rate_applied"][1:] == rate)
    # the stretched length's rate: on average the reel's, once the transient has passed
    assert np.mean(res["length_rate"][-100:]) == pytest.approx(rate, rel=0.05)


def test_the_fmu_saturates_the_command_and_stops_at_min_length(fmus):
    res = simulate_fmu(
        str(fmus["TetherSat"]), stop_time=600.0, output_interval=10.0,
        start_values={"l_u": 2000.0, "reel_rate": -8.0, "max_reel_rate": 5.0,
                      "min_length": 500.0, "aero": False},
        output=["unstretched_length", "reel_rate_applied"],
    )  # fmt: skip
    assert res["unstretched_length"][30] == pytest.approx(2000.0 - 5.0 * 300.0)
    assert res["unstretched_length"][-1] == 500.0  # held at min_length
    assert res["reel_rate_applied"][10] == -5.0 and res["reel_rate_applied"][-1] == 0.0


def test_simulate_reports_saturation_and_the_shortest_length_as_events():
    reel = ReelProfile(rate_m_s=-8.0, max_rate_m_s=5.0, min_length_m=500.0)
    run = simulate(P.with_(aero=False), duration_s=600.0, reel=reel)
    kinds = [e.kind for e in run.events]
    assert SATURATED in kinds and MIN_LENGTH in kinds
    hit = next(e for e in run.events if e.kind == MIN_LENGTH)
    assert hit.time_s == pytest.approx((2000.0 - 500.0) / 5.0, abs=10.0)
    assert run.out["unstretched_length_m"][-1] == 500.0


def test_a_batch_with_reels_equals_each_point_run_alone():
    ps = [P.with_(length_m=L) for L in (2e3, 5e3, 10e3)]
    reels = [ReelProfile(rate_m_s=1.0), None, ReelProfile(growth_1_s=-1e-4)]
    batch = simulate_batch(ps, duration_s=2000.0, reels=reels, keep_states=True)
    for j, (p, r) in enumerate(zip(ps, reels)):
        alone = simulate(p, duration_s=2000.0, reel=r)
        np.testing.assert_allclose(batch.states[-1, j], alone.states[-1], rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "kw, said",
    [
        ({"rate_m_s": 1.0, "growth_1_s": 1e-4}, "one of a constant rate, an exponential law"),
        ({"rate_m_s": math.inf}, "reel_rate_m_s must be in (-inf, inf) m/s, got inf"),
        ({"max_rate_m_s": 0.0}, "max_reel_rate_m_s must be in (0, 100] m/s, got 0.0"),
        ({"table": ((10.0, 1.0), (5.0, 1.0))}, "reel table row 2: times must be"),
    ],
)
def test_bad_reel_profiles_are_refused_by_name(kw, said):
    with pytest.raises(ParameterError, match=None) as exc:
        ReelProfile(**kw)
    assert said in str(exc.value)


def test_a_reel_csv_is_held_from_each_time_on(tmp_path):
    f = tmp_path / "reel.csv"
    f.write_text("time_s,rate_m_s\n0,1.0\n200,-1.0\n")
    reel = ReelProfile.from_csv(f)
    run = simulate(P.with_(aero=False), duration_s=400.0, reel=reel)
    L = run.out["unstretched_length_m"]
    assert L[20] == pytest.approx(2000.0 + 200.0)  # t = 200 s
    assert L[-1] == pytest.approx(2000.0, abs=1e-9)


def test_the_reel_and_tethersat_fmus_coupled_equal_simulate_under_the_same_law(fmus, tmp_path):
    """The Reel FMU's law driving TetherSat through the master (Gauss-Seidel, the tether
    first) is simulate(controller=...) of the same law, step for step."""
    from tethersat.cosim.master import Component, Connection, Master, System

    law = TensionLaw(target_length_m=5e3, phase_rate_1_s=-1e-4)
    tether = {"l_u": 20e3, "m": 500.0, "dy0": 0.0, "max_reel_rate": 5.0, "min_length": 1e3}
    reel = {"target_length": 5e3, "phase_rate": -1e-4, "m": 500.0}
    names = ("tension", "unstretched_length", "length_rate", "pitch")
    system = System(
        [Component("tether", fmus["TetherSat"], tether), Component("reel", fmus["Reel"], reel)],
        [Connection("tether", n, "reel", n) for n in names]
        + [Connection("reel", "reel_rate", "tether", "reel_rate")],
    )
    record = ["tether.pitch", "tether.unstretched_length", "reel.phase", "reel.reel_rate"]
    m = Master(system, 10.0, algorithm="gauss-seidel", record=record, order=["tether", "reel"])
    res = m.run(6000.0)
    assert res.error is None, res.error
    p = SystemParams(mass_kg=500.0, length_m=20e3)
    run = simulate(p, duration_s=6000.0, controller=law, perturbation_m=0.0)
    np.testing.assert_allclose(res["tether.unstretched_length"], run.out["unstretched_length_m"],
                               rtol=1e-11)  # fmt: skip
    np.testing.assert_allclose(res["tether.pitch"], run.out["pitch_rad"], rtol=0, atol=1e-9)
    assert res["tether.unstretched_length"][-1] < 12e3  # it retrieved


def test_the_controller_holds_the_libration_that_open_loop_retrieval_pumps():
    """Retrieval 20 km -> 2 km at c = -1e-4 1/s with drag (US76): open loop the libration
    grows and the tether goes slack again and again; under Rupp's law the swing stays under a
    quarter of it and the tether taut (the scenarios retrieval*.toml)."""
    p = SystemParams(mass_kg=500.0, length_m=20e3)
    out = {}
    for control in (False, True):
        law = TensionLaw(target_length_m=2e3, phase_rate_1_s=-1e-4, control=control,
                         max_rate_m_s=5.0, min_length_m=1e3)  # fmt: skip
        run = simulate(p, orbits=5, controller=law, perturbation_m=0.0)
        assert run.error is None
        out[control] = (np.abs(run.out["pitch_rad"]).max(), run.event_counts.get("slack", 0))
        assert run.out["unstretched_length_m"][-1] < 3e3
    (open_pitch, open_slack), (ctl_pitch, ctl_slack) = out[False], out[True]
    assert open_pitch > 4.0 * ctl_pitch
    assert open_slack > 20 and ctl_slack == 0


def test_rupps_length_mode_is_damped_with_the_documented_gains():
    """Station-keeping at 10.5 km from a tether of 10 km, drag off: with k_l = 4, k_v = 2 the
    length error decays (dl'' + k_v omega dl' + (k_l - 3) omega^2 dl = 0, critically damped
    alone; the libration coupled in gives a 13 % overshoot); with k_l = 2 < 3 the length mode
    is unstable and runs away."""
    p = SystemParams(mass_kg=500.0, length_m=10e3, aero=False)
    errors = {}
    for k_l in (4.0, 2.0):
        law = TensionLaw(target_length_m=10.5e3, phase_rate_1_s=0.0, k_length=k_l,
                         max_rate_m_s=20.0, min_length_m=1e3)  # fmt: skip
        run = simulate(p, orbits=2, controller=law, perturbation_m=0.0)
        l = run.out["unstretched_length_m"] * (1.0 + run.out["tension_N"] / p.ea_N)
        errors[k_l] = l - 10.5e3
    e = errors[4.0]
    assert abs(e[0]) > 400.0  # it starts 500 m short
    assert abs(e[-1]) < 0.05 * abs(e[0])  # ~13 time constants later
    assert e.max() < 0.2 * abs(e[0])  # about critically damped
    assert abs(errors[2.0][-1]) > abs(errors[2.0][0])  # k_l < 3: it runs away


def test_the_reels_work_accounts_for_the_change_of_the_jacobi_integral():
    """Drag off, circular equatorial orbit: with the tether's elastic energy Pi_s lam eps^2/2
    (EA l_u eps^2 / 2 in SI) the Jacobi integral J = |v|^2/2 - 3x^2/2 + z^2/2 + Pi_s lam eps^2/2
    changes only by the reel's work, dJ/dtau = -Pi_s (eps + eps^2/2) lam' (the tension pulling
    against the tether paid out). A flipped sign anywhere in the tension law breaks it."""
    c = 1e-4
    s0 = steady_deployment_state(P, c)
    run = simulate(P, orbits=1.5, reel=ReelProfile(growth_1_s=c, max_rate_m_s=100.0),
                   state0=s0, perturbation_m=0.0, output_step_s=5.0)  # fmt: skip
    x, y, z, u, v, w = run.states.T
    lam = run.lam
    l = np.sqrt(x * x + y * y + z * z)
    eps = np.maximum(l / lam - 1.0, 0.0)
    J = 0.5 * (u * u + v * v + w * w) - 1.5 * x * x + 0.5 * z * z + 0.5 * P.Pi_s * lam * eps**2
    tau = P.omega * run.time_s
    dlam = (c / P.omega) * lam  # lam' of the exponential law
    power = -P.Pi_s * (eps + 0.5 * eps**2) * dlam
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(tau))])
    change = J - J[0]
    assert np.abs(change).max() > 1e-2  # the reel does work: a test of the balance, not of 0
    assert np.abs(change - work).max() < 1e-4 * np.abs(change).max()


def test_a_reel_tables_rate_is_held_from_its_own_time_between_output_steps():
    """Pulses of 2 m/s lasting 1 s at t = 3, 13, 23, ... s, shorter than the 10 s output step:
    each pays out 2 m (the rates were once sampled at output-step starts only, and the length
    never moved); a rate from t = 5 s starts at 5 s, not at the next output step (10 s)."""
    p = P.with_(length_m=2e3)
    pulses = tuple(r for k in range(106) for r in ((10.0 * k + 3.0, 2.0), (10.0 * k + 4.0, 0.0)))
    run = simulate(p, duration_s=1060.0, reel=ReelProfile(table=pulses), perturbation_m=0.0)
    l_u = run.out["unstretched_length_m"]
    assert l_u[-1] - l_u[0] == pytest.approx(212.0, rel=1e-12)  # 106 pulses of 2 m
    # between outputs: after step k the pulse of that step is paid out, 2 (k + 1) m
    np.testing.assert_allclose(l_u[1:] - l_u[0], 2.0 * np.arange(1, len(l_u)), rtol=1e-12)
    late = simulate(p, duration_s=60.0, reel=ReelProfile(table=((0.0, 0.0), (5.0, 2.0))))
    np.testing.assert_allclose(
        late.out["unstretched_length_m"] - 2e3, 2.0 * np.maximum(late.time_s - 5.0, 0.0),
        rtol=1e-12, atol=1e-9,
    )  # fmt: skip


@given(
    tension=st.floats(0.0, 1e9),
    length=st.floats(100.0, 1e6),
    rate=st.floats(-1.2e4, 1.2e4),
    pitch=st.floats(-math.pi, math.pi),
    k_length=st.floats(3.0, 100.0, exclude_min=True),
)
@settings(max_examples=200, deadline=None)
def test_every_declared_reel_input_gives_a_finite_command(tension, length, rate, pitch, k_length):
    """The Reel FMU's model over its declared inputs and gains: a command, never an error
    (a 200 km length once reached TetherSat's rule across parameters inside the Reel)."""
    from tethersat.fmu.models.reel import ReelModel

    m = ReelModel()
    m.values.update(k_length=k_length, unstretched_length=length)
    m.initialize()
    m.values.update(tension=tension, length_rate=rate, pitch=pitch)
    m.evaluate()
    assert math.isfinite(m.values["reel_rate"])
    m.step(0.0, 10.0)
    assert math.isfinite(m.values["reel_rate"]) and m.values["phase"] in (1.0, 2.0, 3.0)
