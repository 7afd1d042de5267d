"""TetherSat through fmpy against the same run in-process; the three coupled FMUs too.

    python benchmarks/bench_fmu.py

Builds the FMUs into a temporary folder, then times (best of 5, after one warm-up run so that
one-off imports and the FMU's extraction, once per process, are not counted) an 11-orbit run
of the 100 km, e = 1.5e-4 case at a 10 s communication step, for several internal RK4 steps:
  * in-process: tethersat.integrate.simulation.simulate, output every 10 s;
  * TetherSat alone through fmpy (our master on FMU2Slave, recording pitch and tension);
  * Orbit + TetherSat (external atmosphere) + Atmosphere coupled (Gauss-Seidel).
"""

import math
import tempfile
import time
from pathlib import Path

from tethersat.cosim.master import Component, Connection, Master, System
from tethersat.fmu.build import build_fmus
from tethersat.integrate.simulation import simulate
from tethersat.model.params import SystemParams

W = math.sqrt(3.986004418e14 / 6.5779e6**3)
STOP = 2 * math.pi * 11 / W


def best(n, f):
    f()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def call_limit(fmu: Path) -> float:
    """us per ctypes call into the FMU that its C front answers alone (fmi2GetReal of two
    outputs from the mirror): a communication step takes at least two calls (doStep, getReal)."""
    import ctypes

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(fmu)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="limit",
    )
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 10.0)
    get = s.dll["fmi2GetReal"]
    get.restype = ctypes.c_int
    c, n = ctypes.c_void_p(s.component), ctypes.c_size_t(2)
    refs = (ctypes.c_uint * 2)(vr["pitch"], vr["tension"])
    vals = (ctypes.c_double * 2)()
    calls = 20_000
    t = best(5, lambda: [get(c, refs, n, vals) for _ in range(calls)])
    s.terminate()
    s.freeInstance()
    return t / calls * 1e6


def main():
    with tempfile.TemporaryDirectory() as d:
        fmus = {p.stem: p for p in build_fmus(Path(d))}
        rec = ["tether.pitch", "tether.tension"]
        print("11 orbits, communication step 10 s; times in s (best of 5)")
        print(
            f"{'internal step':>13s} {'in-process':>10s} {'TetherSat':>10s} {'ratio':>6s} "
            f"{'coupled':>8s} {'ratio':>6s}"
        )
        for h in (5.0, 2.0, 1.0):
            p = SystemParams(length_m=100e3, eccentricity=1.5e-4)
            t_in = best(
                3,
                # the FMU takes the same backend as simulate (tethersat.model.kernel's one rule)
                lambda p=p, h=h: simulate(p, orbits=11, output_step_s=10.0, internal_step_s=h),
            )
            alone = System(
                [
                    Component(
                        "tether", fmus["TetherSat"], {"l_u": 100e3, "e": 1.5e-4, "internal_step": h}
                    )
                ],
                [],
            )
            t_fmu = best(5, lambda alone=alone: Master(alone, 10.0, record=rec).run(STOP))

            coupled = System(
                [
                    Component("orbit", fmus["Orbit"], {"e0": 1.5e-4}),
                    Component(
                        "tether",
                        fmus["TetherSat"],
                        {"l_u": 100e3, "internal_step": h, "external_atmosphere": True},
                    ),
                    Component("atm", fmus["Atmosphere"], {}),
                ],
                [
                    Connection("orbit", "e", "tether", "e"),
                    Connection("orbit", "i", "tether", "i"),
                    Connection("tether", "altitude", "atm", "altitude"),
                    Connection("atm", "rho", "tether", "rho"),
                    Connection("atm", "drho_dh", "tether", "drho_dh"),
                ],
            )
            t_cpl = best(5, lambda coupled=coupled: Master(coupled, 10.0, record=rec).run(STOP))
            steps = math.ceil(STOP / 10.0)
            if h == 5.0:
                per_call = call_limit(fmus["TetherSat"])
                print(
                    f"{'':13s} limit: a ctypes call the C front answers alone {per_call:.2f} us; "
                    f"a step takes two or more (doStep, getReal): {2 * per_call:.1f} us"
                )
            print(
                f"{h:11.1f} s {t_in:10.3f} {t_fmu:10.3f} {t_fmu / t_in:6.2f} {t_cpl:8.3f} "
                f"{t_cpl / t_in:6.2f}   overhead per communication step: alone "
                f"{(t_fmu - t_in) / steps * 1e6:5.1f} us (target 8), coupled "
                f"{(t_cpl - t_in) / steps * 1e6:5.1f} us (target 25)"
            )


if __name__ == "__main__":
    main()
