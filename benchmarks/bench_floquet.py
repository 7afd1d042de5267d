"""What the Floquet analysis of the orbit flown costs, beside the least it could cost.

    python benchmarks/bench_floquet.py

For each case: the first analysis in a fresh process (numba's kernel loaded from its cache,
pymsis imported where NRLMSIS is used), then the best of 3 warm, the Newton iterations, and
the limit measured in the same run: one batch of the 13 trajectories that one Newton iteration
integrates over one orbit on the compiled kernel (an analysis is at least iterations x that).
Then the report's whole verdict (the analysis and the critical length on this orbit) and a
stability map over the inclination (19 inclinations, 0-90 deg).
"""

import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tethersat.atmosphere import default_us76  # noqa: E402
from tethersat.floquet import NoPeriodicSolution, _Flow, floquet  # noqa: E402
from tethersat.nrlmsis import NRLMSIS  # noqa: E402
from tethersat.params import SystemParams  # noqa: E402
from tethersat.schema import DEFAULT_INTERNAL_STEP_S  # noqa: E402
from tethersat.verdict import verdict  # noqa: E402

CASES = {
    "circular equatorial 100 km": dict(),
    "eccentric e = 1.5e-4": dict(eccentricity=1.5e-4),
    "i = 30 deg": dict(inclination_rad=math.radians(30.0)),
    "polar (the default)": dict(inclination_rad=math.pi / 2),
    "polar, 90 km (Fig. 8)": dict(length_m=90e3, inclination_rad=math.pi / 2),
}

COLD = """
import math, sys, time
sys.path.insert(0, {root!r})
t0 = time.perf_counter()
from tethersat.floquet import floquet
from tethersat.params import SystemParams
floquet(SystemParams(inclination_rad=math.pi / 2))
print(time.perf_counter() - t0)
"""


def best(fn, n=3):
    t = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        t = min(t, time.perf_counter() - t0)
    return t, out


def main() -> None:
    us76 = default_us76()
    cold = float(
        subprocess.run(
            [sys.executable, "-c", COLD.format(root=str(ROOT))],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    )
    print(f"first analysis in a fresh process (polar default, imports included): {cold:.2f} s")
    print(f"{'case':30s} {'warm':>9s} {'iter':>5s} {'limit/iter':>11s} {'ratio':>6s}  growth")
    for name, kw in CASES.items():
        p = SystemParams(**kw)
        flow = _Flow(p, us76, DEFAULT_INTERNAL_STEP_S)
        probes = np.repeat(np.array(floquet(p, us76).state0)[None, :], 13, axis=0)
        limit, _ = best(lambda flow=flow, probes=probes: flow(probes), 5)
        warm, fl = best(lambda p=p: floquet(p, us76))
        ratio = warm / (fl.iterations * limit)
        print(
            f"{name:30s} {1e3 * warm:7.1f} ms {fl.iterations:5d} {1e3 * limit:8.2f} ms "
            f"{ratio:6.2f}  {fl.growth_rate_1_s:.4g} 1/s ({fl.mode})"
        )
    p = SystemParams(inclination_rad=math.pi / 2)
    for level, f107, ap in (("min", 70.0, 4.0), ("max", 250.0, 50.0)):
        col = NRLMSIS(f107=f107, f107a=f107, ap=ap).column(0.0, 0.0, 0.0)
        t0 = time.perf_counter()
        try:
            fl = floquet(p, col)
            what = f"{fl.iterations:5d}  {fl.growth_rate_1_s:.4g} 1/s ({fl.mode})"
        except NoPeriodicSolution as exc:
            what = f"  no periodic motion: {str(exc)[:110]}..."
        t = time.perf_counter() - t0
        print(f"{'polar, NRLMSIS solar ' + level:30s} {1e3 * t:7.1f} ms {what}")
    t, v = best(lambda: verdict(p, us76), 1)
    print(
        f"the report's verdict, polar default (analysis + critical length on this orbit): "
        f"{t:.2f} s; critical length {v.critical_length_m / 1e3:.2f} km"
    )
    incl = np.radians(np.linspace(0.0, 90.0, 19))
    t0 = time.perf_counter()
    rates = [floquet(p.with_(inclination_rad=float(i)), us76).growth_rate_1_s for i in incl]
    t = time.perf_counter() - t0
    print(
        f"a map over the inclination, 19 points 0-90 deg: {t:.2f} s "
        f"({1e3 * t / len(incl):.0f} ms a point); growth {min(rates):.3g} to {max(rates):.3g} 1/s"
    )


if __name__ == "__main__":
    main()
