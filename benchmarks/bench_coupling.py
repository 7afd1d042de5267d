"""The coupling error of the default scenario: its three FMUs at communication steps from 20 s
down to 0.5 s, Gauss-Seidel and Jacobi.

    python benchmarks/bench_coupling.py [--quick]

The RK4 step inside TetherSat is 0.5 s in every run, so only the coupling changes: how often
the orbit, the tether and the atmosphere exchange values, and what TetherSat does with the
density between exchanges (it holds rho and d rho/dh from the last one, extrapolated in
altitude). The figure compared is the pitch amplitude after 11 orbits: the largest
|theta - theta_s| in the eleventh orbit. The converged value is Richardson's extrapolation of
the two finest Gauss-Seidel runs at the order they show. Printed: each run's amplitude, its
error against the converged value, and the order between successive steps.
"""

import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tethersat.cosim.run import simulate_scenario, tether_run  # noqa: E402
from tethersat.cosim.scenario import load  # noqa: E402

STEPS_S = (20.0, 10.0, 5.0, 2.0, 1.0, 0.5)
INTERNAL_STEP_S = 0.5


def amplitude(sc, step_s: float, algorithm: str) -> float:
    sc.step_s, sc.algorithm = step_s, algorithm
    sc.component("tether").parameters["internal_step"] = INTERNAL_STEP_S
    res = simulate_scenario(sc)
    if res.error:
        raise SystemExit(res.error)
    run = tether_run(sc, res)
    T = 2.0 * math.pi / run.params.omega
    last = run.time_s >= 10.0 * T
    return float(np.abs(run.out["pitch_rad"][last] - run.eq.pitch_rad).max())


def main(quick: bool = False) -> None:
    steps = STEPS_S[:4] if quick else STEPS_S
    with tempfile.TemporaryDirectory() as d:
        sc = load(ROOT / "scenarios" / "default.toml", Path(d) / "build")
        results: dict = {}
        for alg in ("gauss-seidel", "jacobi"):
            for h in steps:
                t0 = time.perf_counter()
                results[alg, h] = amplitude(sc, h, alg)
                print(
                    f"  {alg:12s} step {h:5.1f} s: amplitude {results[alg, h]:.9f} rad "
                    f"({time.perf_counter() - t0:.1f} s)",
                    flush=True,
                )
    gs = [results["gauss-seidel", h] for h in steps]
    h1, h2 = steps[-2], steps[-1]
    d1, d2 = gs[-3] - gs[-2], gs[-2] - gs[-1]
    order = math.log(abs(d1 / d2)) / math.log(h1 / h2) if d2 else float("nan")
    p = order if math.isfinite(order) and order > 0.5 else 1.0
    converged = gs[-1] + (gs[-1] - gs[-2]) / ((h1 / h2) ** p - 1.0)
    print(f"\nconverged pitch amplitude after 11 orbits: {converged:.9f} rad (order {p:.2f})")
    print(f"{'step [s]':>9s} {'Gauss-Seidel error':>20s} {'Jacobi error':>14s}")
    for h in steps:
        e_gs = results["gauss-seidel", h] / converged - 1.0
        e_j = results["jacobi", h] / converged - 1.0
        print(f"{h:9.1f} {100 * e_gs:19.4f}% {100 * e_j:13.4f}%")
    for alg in ("gauss-seidel", "jacobi"):
        errs = [abs(results[alg, h] - converged) for h in steps]
        orders = [
            math.log(errs[j] / errs[j + 1]) / math.log(steps[j] / steps[j + 1])
            for j in range(len(steps) - 1)
            if errs[j + 1] > 0.0
        ]
        print(
            f"{alg}: observed order between successive steps "
            + ", ".join(f"{o:.2f}" for o in orders)
        )


if __name__ == "__main__":
    main("--quick" in sys.argv)
