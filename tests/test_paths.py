"""One behaviour suite run against the three paths to a trajectory: the scalar integrator
(`simulate`), the batched one (`simulate_batch`) and the TetherSat FMU through fmpy. Each test
asks a physical property, not agreement with a stored number; the last asks the paths to agree.
"""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from tethersat.analysis.stability import equilibrium
from tethersat.integrate.batch import simulate_batch
from tethersat.integrate.simulation import orbit_duration_s, simulate
from tethersat.model.dynamics import jacobi_integral
from tethersat.model.frame import state_scales_si
from tethersat.model.params import SystemParams
from tethersat.model.schema import SYSTEM_FIELDS, fmu_name

STEP_S = 10.0


def scalar(p, orbits, dy0):
    run = simulate(p, orbits=orbits, output_step_s=STEP_S, perturbation_m=dy0)
    return run.time_s, run.states


def batched(p, orbits, dy0):
    b = simulate_batch(
        [p],
        duration_s=orbit_duration_s(p, orbits),
        output_step_s=STEP_S,
        perturbation_m=dy0,
        keep_states=True,
    )
    assert b.states is not None
    return b.time_s, b.states[:, 0, :]


def fmu_path(fmus):
    def run(p, orbits, dy0):
        start = {fmu_name("TetherSat", f): getattr(p, f) for f in SYSTEM_FIELDS}
        start[fmu_name("TetherSat", "perturbation_m")] = dy0
        res = simulate_fmu(
            str(fmus["TetherSat"]),
            stop_time=orbit_duration_s(p, orbits),
            output_interval=STEP_S,
            start_values=start,
            output=["x", "y", "z", "u", "v", "w"],
        )
        scales = state_scales_si(p.length_m, p.omega)
        states = np.column_stack([res[c] / s for c, s in zip("xyzuvw", scales)])
        return res["time"], states

    return run


@pytest.fixture(params=["scalar", "batched", "fmu"])
def path(request, fmus):
    return {"scalar": scalar, "batched": batched, "fmu": fmu_path(fmus)}[request.param]


def test_without_drag_the_jacobi_integral_is_conserved(path):
    p = SystemParams(length_m=100e3, aero=False)
    _, s = path(p, 3, 100.0)
    J = jacobi_integral(s, p.Pi_s)
    assert np.abs(J - J[0]).max() <= 1e-9 * abs(J[0])
    assert np.ptp(s[:, 1]) > 1e-4  # it librated: a real motion


def test_the_static_equilibrium_stays_put(path, us76):
    p = SystemParams(length_m=60e3)
    _, s = path(p, 1, 0.0)
    eq = equilibrium(p, us76)
    assert np.abs(s[:, 0] - eq.x).max() < 1e-9 and np.abs(s[:, 1] - eq.y).max() < 1e-9
    assert np.abs(s[:, 2]).max() == 0.0  # equatorial: nothing leaves the plane


def test_a_long_tether_librates_away_and_a_short_one_is_damped(path):
    """Sec. II: above R = 0 (~63 km for 500 kg) the density gradient feeds the libration."""
    amplitude = {}
    for km in (60, 100):
        p = SystemParams(length_m=km * 1e3)
        _, s = path(p, 6, 100.0)
        half = len(s) // 2
        y = s[:, 1] - s[-1, 1]
        amplitude[km] = np.ptp(y[half:]) / np.ptp(y[:half])
    assert amplitude[100] > 1.2 > 1.0 > amplitude[60]


def test_a_polar_orbit_swings_the_subsatellite_out_of_the_plane(path):
    p = SystemParams(length_m=80e3, inclination_rad=math.pi / 2)
    _, s = path(p, 2, 0.0)
    assert np.abs(s[:, 2] - s[0, 2]).max() > 1e-5  # the cross-wind of Eq. (22)
    e0 = SystemParams(length_m=80e3)
    _, s0 = path(e0, 2, 0.0)
    assert np.abs(s0[:, 2]).max() == 0.0


def test_the_three_paths_agree(fmus):
    p = SystemParams(length_m=90e3, eccentricity=1.5e-4, inclination_rad=1.0)
    runs = [f(p, 2, 0.0) for f in (scalar, batched, fmu_path(fmus))]
    t0, s0 = runs[0]
    for t, s in runs[1:]:
        np.testing.assert_allclose(t, t0, rtol=0, atol=1e-9)
        assert np.abs(s - s0).max() <= 1e-9 * np.abs(s0).max()
