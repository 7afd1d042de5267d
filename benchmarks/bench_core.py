"""One 11-orbit 3-D run in-process: fixed-step RK4 against scipy DOP853 on the same RHS.

    python benchmarks/bench_core.py

Prints wall time, right-hand-side evaluations and the error of each against a tight DOP853
reference (rtol 1e-12). Case: l_u = 100 km, m = 500 kg, e = 1.5e-4, i = 90 deg (3-D, orbiter
offset, oblate Earth, US76).
"""

import math
import time

import numpy as np

from tethersat.integrate.reference import dop853
from tethersat.integrate.simulation import DEFAULT_INTERNAL_STEP_S, initial_state, simulate
from tethersat.model.atmosphere import default_us76
from tethersat.model.dynamics import Coefficients
from tethersat.model.params import SystemParams


def best_of(n, f):
    times, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    atm = default_us76()
    p = SystemParams(length_m=100e3, eccentricity=1.5e-4, inclination_rad=math.pi / 2)
    k = Coefficients.of(p)
    s0, _ = initial_state(p, atm, 0.0)
    T = 2 * math.pi * 11
    ref = dop853((0.0, T), s0, k, atm.delta, rtol=1e-12, atol=1e-14).y[:, -1]
    scale = np.abs(ref[:3]).max()
    print(f"case: l_u = 100 km, m = 500 kg, e = 1.5e-4, i = 90 deg, 11 orbits (t = {T:.3f})")
    print(f"{'method':34s} {'wall [s]':>9s} {'RHS evals':>10s} {'max pos err / |r|':>18s}")
    for h_s in (10.0, DEFAULT_INTERNAL_STEP_S, 2.5):
        wall, run = best_of(
            5,
            lambda h_s=h_s: simulate(
                p, orbits=11, output_step_s=600.0, internal_step_s=h_s, perturbation_m=0.0
            ),
        )
        err = np.abs(run.states[-1][:3] - ref[:3]).max() / scale
        tag = " (default)" if h_s == DEFAULT_INTERNAL_STEP_S else ""
        print(f"{f'RK4 h = {h_s:g} s{tag}':34s} {wall:9.3f} {run.rhs_evaluations:10d} {err:18.2e}")
    for rtol in (1e-8, 1e-10):
        wall, sol = best_of(
            3, lambda rtol=rtol: dop853((0.0, T), s0, k, atm.delta, rtol=rtol, atol=rtol * 1e-3)
        )
        err = np.abs(sol.y[:3, -1] - ref[:3]).max() / scale
        print(f"{f'DOP853 rtol = {rtol:g}':34s} {wall:9.3f} {sol.nfev:10d} {err:18.2e}")


if __name__ == "__main__":
    main()
