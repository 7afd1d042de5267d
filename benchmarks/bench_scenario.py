"""The default scenario end to end against the same case by `tethersat simulate`.

    python benchmarks/bench_scenario.py

Both as a user runs them (a fresh process each, FMUs already built), best of 3:
  tethersat run scenarios/default.toml     (three FMUs, plots, report)
  tethersat simulate --length-km 100 --mass-kg 500 --inclination-deg 90   (one process)
and the master's share of the first (the co-simulation alone, in-process).
"""

import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def wall(cmd, n=3):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        best = min(best, time.perf_counter() - t0)
        if r.returncode != 0:
            raise SystemExit(r.stderr)
    return best


def main():
    with tempfile.TemporaryDirectory() as d:
        tether = [sys.executable, "-m", "tethersat"]
        subprocess.run(tether + ["build", "--out", f"{d}/build"], check=True, capture_output=True)
        t_run = wall(
            tether
            + ["run", "scenarios/default.toml", "--out", f"{d}/run", "--build-dir", f"{d}/build"]
            + ["--force"]  # the same folder each time
        )
        t_sim = wall(
            tether
            + [
                "simulate",
                "--length-km",
                "100",
                "--mass-kg",
                "500",
                "--inclination-deg",
                "90",
                "--out",
                f"{d}/sim",
                "--force",
            ]
        )
        from tethersat.cosim.run import simulate_scenario
        from tethersat.cosim.scenario import load

        sc = load(ROOT / "scenarios" / "default.toml", f"{d}/build")
        simulate_scenario(sc)
        t0 = time.perf_counter()
        simulate_scenario(sc)
        t_master = time.perf_counter() - t0
    print("default scenario: TSS-2, 100 km, polar, 11 orbits, 10 s communication step")
    print(f"  tethersat run (3 FMUs, plots, report): {t_run:6.2f} s")
    print(f"    of which the co-simulation itself:   {t_master:6.2f} s")
    print(f"  tethersat simulate (in-process):       {t_sim:6.2f} s")
    print(f"  ratio run / simulate:                  {t_run / t_sim:6.2f}")


if __name__ == "__main__":
    main()
