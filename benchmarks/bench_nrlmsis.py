"""What NRLMSIS 2.1 costs against US76, and the error of evaluating it once per step.

    python benchmarks/bench_nrlmsis.py

The default case (100 km, 500 kg, polar, 11 orbits at 10 s steps):
  * in-process (`tethersat.integrate.simulation.simulate`): US76 evaluated inside every RK4
    stage, against NRLMSIS evaluated once per 10 s output step under the orbit and held linear
    in altitude (as TetherSat holds an Atmosphere FMU's outputs), and the cost of one pymsis
    evaluation;
  * through the three FMUs (`scenarios/default.toml` against `default_solar_max.toml`);
  * the error of the hold: the pitch amplitude after 11 orbits with NRLMSIS evaluated every
    10 s against every 1 s and 0.5 s (RK4 at 0.5 s in all three).
Best of 3 for times.
"""

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tethersat.cosim.run import simulate_scenario  # noqa: E402
from tethersat.cosim.scenario import load  # noqa: E402
from tethersat.integrate.simulation import simulate  # noqa: E402
from tethersat.model.nrlmsis import NRLMSIS  # noqa: E402
from tethersat.model.params import SystemParams  # noqa: E402

P = SystemParams(length_m=100e3, mass_kg=500.0, inclination_rad=math.pi / 2)
MAX = dict(f107=250.0, f107a=250.0, ap=50.0)


def best(fn, n=3):
    t = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        t = min(t, time.perf_counter() - t0)
    return t


def amplitude(run) -> float:
    T = 2.0 * math.pi / run.params.omega
    last = run.time_s >= 10.0 * T
    return float(np.abs(run.out["pitch_rad"][last] - run.eq.pitch_rad).max())


def main() -> None:
    msis = NRLMSIS(**MAX)
    simulate(P, orbits=11, output_step_s=10.0)  # the kernel compiled and loaded
    t_us = best(lambda: simulate(P, orbits=11, output_step_s=10.0))
    t_us_pure = best(lambda: simulate(P, orbits=11, output_step_s=10.0, compiled=False))
    t_ms = best(lambda: simulate(P, orbits=11, output_step_s=10.0, atmosphere=msis))
    n = 2000
    t0 = time.perf_counter()
    for k in range(n):
        msis.density_and_gradient_at(120e3, 0.5, 1.0, 10.0 * k)
    per_call = (time.perf_counter() - t0) / n
    print("in-process, 11 orbits, output every 10 s:")
    print(f"  US76 (compiled kernel)        {1e3 * t_us:8.1f} ms")
    print(f"  US76 (pure Python RK4)        {1e3 * t_us_pure:8.1f} ms")
    print(f"  NRLMSIS held per 10 s         {1e3 * t_ms:8.1f} ms  ({t_ms / t_us:.1f}x US76)")
    print(
        f"  one NRLMSIS rho and gradient  {1e6 * per_call:8.1f} us  "
        f"(5,841 of them: {5841 * per_call:.2f} s)"
    )
    with tempfile.TemporaryDirectory() as d:
        build = Path(d) / "build"
        runs = {}
        for name in ("default", "default_solar_max"):
            sc = load(ROOT / "scenarios" / f"{name}.toml", build)
            simulate_scenario(sc)  # built, loaded
            runs[name] = best(lambda sc=sc: simulate_scenario(sc))
    print("through the three FMUs (master only, FMUs built):")
    print(f"  default (US76)                {runs['default']:8.2f} s")
    print(
        f"  default_solar_max (NRLMSIS)   {runs['default_solar_max']:8.2f} s  "
        f"({runs['default_solar_max'] / runs['default']:.1f}x)"
    )
    amps = {}
    for h in (10.0, 1.0, 0.5):
        run = simulate(P, orbits=11, output_step_s=h, internal_step_s=0.5, atmosphere=msis)
        amps[h] = amplitude(run)
    ref = amps[0.5] + (amps[0.5] - amps[1.0])  # first order in the hold step
    print("the hold's error, pitch amplitude after 11 orbits (RK4 at 0.5 s):")
    for h, a in amps.items():
        print(f"  NRLMSIS every {h:4.1f} s: {a:.9f} rad, {100 * (a / ref - 1):+.4f} %")


if __name__ == "__main__":
    main()
