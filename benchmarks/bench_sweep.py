"""Sweeps: batched against one at a time, Dask 2 workers against 1, the stability map.

    python benchmarks/bench_sweep.py

1. Fig. 9 sweep, 1,000 points (l_u 60-100 km x m 500-1000 kg x i 17-90 deg), six orbits,
   US76: the batched core against the same points one at a time in-process, on the Python backend
   (the first 10) and on the compiled kernel (the first 100), the cost per point scaled to
   1,000, and the cost per trajectory-step.
2. FMU runs on a LocalCluster: 16 grid points (TetherSat, 6 orbits each) with 1 and 2
   workers, timed after a warm-up sweep on the same workers.
3. The 200 x 200 stability map (sweeps/stability_map.toml), in-process.
"""

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from tethersat.cosim.sweep.batched import run_batched
from tethersat.cosim.sweep.cluster import run_fmu
from tethersat.cosim.sweep.spec import load_sweep
from tethersat.integrate.batch import simulate_batch
from tethersat.integrate.simulation import simulate
from tethersat.model.params import SystemParams

ROOT = Path(__file__).resolve().parents[1]

FMU_SWEEP = """
name = "bench"
[sweep]
mode = "fmu"
metrics = ["delta_z_m"]
[sweep.grid]
"tether.l_u" = [60e3, 65e3, 70e3, 75e3, 80e3, 85e3, 90e3, 95e3]
"tether.m" = [500.0, 1000.0]
[experiment]
stop_orbits = 6
step_s = 10.0
[components.tether]
fmu = "TetherSat"
parameters = { i = 1.0, dy0 = 0.0 }
"""


def main():
    ps = [
        SystemParams(length_m=L, mass_kg=m, inclination_rad=i)
        for L in np.linspace(60e3, 100e3, 25)
        for m in np.linspace(500, 1000, 8)
        for i in np.linspace(0.3, math.pi / 2, 5)
    ]
    T = 2 * math.pi * 6 / ps[0].omega
    simulate_batch(ps[:10], duration_s=600.0)
    t0 = time.perf_counter()
    b = simulate_batch(ps, duration_s=T)
    t_batch = time.perf_counter() - t0
    singles = {}
    for compiled, n in ((False, 10), (True, 100)):  # the pure loop is slow: fewer points
        t0 = time.perf_counter()
        for p in ps[:n]:
            simulate(p, duration_s=T, compiled=compiled)
        singles[compiled] = (time.perf_counter() - t0) * len(ps) / n, n
    print(f"Fig. 9, {len(ps)} points, six orbits, US76 ({b.trajectory_steps:,} trajectory-steps)")
    print(
        f"  batched:          {t_batch:7.2f} s  {t_batch / b.trajectory_steps * 1e9:6.0f} ns "
        f"per trajectory-step"
    )
    for compiled, what in ((False, "pure Python (issue #14's baseline)"), (True, "compiled")):
        t_single, n = singles[compiled]
        print(
            f"  one at a time, {what}: {t_single:7.2f} s  "
            f"{t_single / b.trajectory_steps * 1e9:6.0f} ns per trajectory-step ({n} points "
            f"measured, scaled to {len(ps)}): batched is {t_single / t_batch:5.1f}x faster"
        )

    with tempfile.TemporaryDirectory() as d:
        from tethersat.fmu.build import build_fmus

        build_fmus(Path(d), ["TetherSat"])
        f = Path(d) / "bench.toml"
        f.write_text(FMU_SWEEP)
        sw = load_sweep(f, d)
        from dask.distributed import Client, LocalCluster

        times = {}
        for w in (1, 2):
            with (
                LocalCluster(
                    n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None
                ) as cluster,
                Client(cluster) as client,
            ):
                run_fmu(sw, client=client)  # warm-up: imports, FMU files
                t0 = time.perf_counter()
                run_fmu(sw, client=client)
                times[w] = time.perf_counter() - t0
        print("FMU sweep on a LocalCluster, 16 points x 6 orbits (warm workers)")
        print(
            f"  1 worker: {times[1]:6.2f} s   2 workers: {times[2]:6.2f} s   "
            f"speed-up {times[1] / times[2]:4.2f} x"
        )

        sw = load_sweep(ROOT / "sweeps" / "stability_map.toml", d)
        run_batched(sw)
        times_map = []
        for _ in range(3):
            t0 = time.perf_counter()
            run_batched(sw)
            times_map.append(time.perf_counter() - t0)
        print(
            f"stability map 200 x 200 (40,000 linear analyses): {min(times_map):6.2f} s "
            f"(target 0.5 s)"
        )


if __name__ == "__main__":
    main()
