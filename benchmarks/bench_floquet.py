"""What the Floquet analysis of the orbit flown costs, beside the least it could cost.

    python benchmarks/bench_floquet.py

For each case: the first analysis in a fresh process (the kernel loaded, pymsis imported where
NRLMSIS is used), then the best of 3 warm, the shooting's iterations, the orbits of
integration the analysis spent (trajectories times their span, a half-period map's counting
one half), and the limit measured in the same run: one trajectory over one orbit on the
compiled kernel (a batch of 13, divided by 13). The ratio is warm / (orbits x limit): what the
analysis spends beyond integrating. The least any finite-difference analysis could spend is
its monodromy, 13 trajectories over one orbit (6.5 orbits on a circular one, over half).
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

from tethersat.analysis import floquet as F  # noqa: E402
from tethersat.analysis import shooting as S  # noqa: E402
from tethersat.analysis.verdict import verdict  # noqa: E402
from tethersat.model.atmosphere import default_us76  # noqa: E402
from tethersat.model.nrlmsis import NRLMSIS  # noqa: E402
from tethersat.model.params import SystemParams  # noqa: E402
from tethersat.model.schema import DEFAULT_INTERNAL_STEP_S  # noqa: E402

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
from tethersat.analysis.floquet import floquet
from tethersat.model.params import SystemParams
floquet(SystemParams(inclination_rad=math.pi / 2))
print(time.perf_counter() - t0)
"""

ORBITS = [0.0]  # orbits of integration since the last reset
_call = S.Flow.__call__


def _counted(self, states, samples=False):
    ORBITS[0] += states.shape[0] * self.span_s / self.T
    return _call(self, states, samples)


def best(fn, n=3):
    t = float("inf")
    for _ in range(n):
        ORBITS[0] = 0.0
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
    S.Flow.__call__ = _counted
    print(
        f"{'case':30s} {'warm':>9s} {'iter':>5s} {'orbits':>7s} {'limit/orbit':>12s} "
        f"{'ratio':>6s}  growth"
    )
    for name, kw in CASES.items():
        p = SystemParams(**kw)
        flow = S.Flow(p, us76, DEFAULT_INTERNAL_STEP_S)
        probes = np.repeat(np.array(F.floquet(p, us76).state0)[None, :], 13, axis=0)
        limit = best(lambda flow=flow, probes=probes: flow(probes), 5)[0] / 13
        warm, fl = best(lambda p=p: F.floquet(p, us76))
        orbits = ORBITS[0]
        print(
            f"{name:30s} {1e3 * warm:7.1f} ms {fl.iterations:5d} {orbits:7.1f} "
            f"{1e3 * limit:9.3f} ms {warm / (orbits * limit):6.2f}  "
            f"{fl.growth_rate_1_s:.4g} 1/s ({fl.mode})"
        )
    p = SystemParams(inclination_rad=math.pi / 2)
    for level, f107, ap in (("min", 70.0, 4.0), ("max", 250.0, 50.0)):
        col = NRLMSIS(f107=f107, f107a=f107, ap=ap).column(0.0, 0.0, 0.0).tabulated()
        t0 = time.perf_counter()
        try:
            fl = F.floquet(p, col)
            what = f"{fl.iterations:5d}  {fl.growth_rate_1_s:.4g} 1/s ({fl.mode})"
        except S.NoPeriodicSolution as exc:
            what = f"  no periodic motion: {str(exc)[:110]}..."
        t = time.perf_counter() - t0
        print(f"{'polar, NRLMSIS solar ' + level:30s} {1e3 * t:7.1f} ms {what}")
    t, v = best(lambda: verdict(p, us76), 1)
    print(
        f"the report's verdict, polar default (analysis + critical length on this orbit): "
        f"{t:.2f} s, {ORBITS[0]:.0f} orbits of integration; critical length "
        f"{v.critical_length_m / 1e3:.2f} km"
    )
    incl = np.radians(np.linspace(0.0, 90.0, 19))
    t0 = time.perf_counter()
    rates = [F.floquet(p.with_(inclination_rad=float(i)), us76).growth_rate_1_s for i in incl]
    t = time.perf_counter() - t0
    print(
        f"a map over the inclination, 19 points 0-90 deg: {t:.2f} s "
        f"({1e3 * t / len(incl):.0f} ms a point); growth {min(rates):.3g} to {max(rates):.3g} 1/s"
    )
    stiff()


STIFF = """
import math, subprocess, sys, time
t0 = time.perf_counter()
r = subprocess.run([sys.executable, "-m", "tethersat", "linear", "--length-km", "100",
                    "--mass-kg", "500", "--ea-n", "{ea}", "--inclination-deg", "{i}"],
                   capture_output=True, text=True)
print(time.perf_counter() - t0, r.returncode)
"""


def stiff() -> None:
    """`tethersat linear` on a stiff tether as a user meets it (a fresh process, imports and
    the kernel's load included), beside the same analysis's RK4 steps at the rate of the
    kernel measured here: the bound of 5e7 steps must keep every call under a minute."""
    p = SystemParams(ea_N=1e12)
    flow = S.Flow(p, default_us76(), DEFAULT_INTERNAL_STEP_S, half=True)
    probes = np.repeat(np.array(F.floquet(SystemParams()).state0)[None, :], 13, axis=0)
    t = best(lambda: flow(probes), 1)[0]
    rate = t / (13 * flow.n_span)
    print(
        f"the kernel at EA = 1e12 N: {1e9 * rate:.0f} ns a trajectory-step (13 in a batch); "
        f"the bound of {S.MAX_WORK_STEPS:.0e} steps is {S.MAX_WORK_STEPS * rate:.1f} s of it"
    )
    for ea, i in ((1e10, 0), (1e12, 0), (1e10, 90), (1e12, 90)):
        code = STIFF.format(ea=ea, i=i)
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        secs, rc = out.stdout.split()
        print(
            f"tethersat linear --ea-n {ea:g} --inclination-deg {i}: {float(secs):.1f} s, exit {rc}"
        )


if __name__ == "__main__":
    main()
