"""The default scenario end to end against the same case by `tethersat simulate`.

    python benchmarks/bench_scenario.py

Both as a user runs them (a fresh process each, FMUs already built), best of 3:
  tethersat run scenarios/default.toml     (three FMUs, plots, report)
  tethersat simulate --length-km 100 --mass-kg 500 --inclination-deg 90   (one process)
and the master's share of the first (the co-simulation alone, in-process), then the phases of
``run_scenario`` in a fresh process, as `tethersat run` meets them (the first co-simulation
loads the FMUs and their kernel; the first plots import matplotlib), and warm, beside the
co-simulation in each, in five fresh processes (their median printed): issue #24 asks for the
verdict and the report's plots within 1.5 times the co-simulation.
"""

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FRESH = 5  # fresh processes timing run_scenario's phases


def wall(cmd, n=3):
    best = float("inf")
    for _ in range(n):
        t0 = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        best = min(best, time.perf_counter() - t0)
        if r.returncode != 0:
            raise SystemExit(r.stderr)
    return best


# run_scenario's phases, timed in the process that runs this (fresh, or after a first run)
PHASES = """
import sys, tempfile, time
from pathlib import Path
from tethersat.cosim import plots
from tethersat.cosim.run import run_provenance, scenario_atmosphere, simulate_scenario, tether_run
from tethersat.cosim.scenario import load
from tethersat.files.provenance import header_lines
from tethersat.analysis.verdict import verdict

sc = load(sys.argv[1] + "/../scenarios/default.toml", sys.argv[2])
for label in ("fresh", "warm"):
    d = Path(tempfile.mkdtemp())
    t0 = time.perf_counter()
    res = simulate_scenario(sc, False, d / "results.csv", header_lines(run_provenance(sc)))
    t1 = time.perf_counter()
    run = tether_run(sc, res)
    ver = verdict(run.params, scenario_atmosphere(sc, run.params))
    t2 = time.perf_counter()
    plots.scenario_plots(sc, res, run, ver, d)
    t3 = time.perf_counter()
    print(label, t1 - t0, t2 - t1, t3 - t2)
"""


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
        lines = []
        for _ in range(FRESH):  # a fresh process each: the first run's costs vary most
            r = subprocess.run(
                [sys.executable, "-c", PHASES, str(ROOT / "benchmarks"), f"{d}/build"],
                capture_output=True,
                text=True,
                cwd=ROOT,
                check=True,
            )
            lines += [line for line in r.stdout.split("\n") if line]
    print("default scenario: TSS-2, 100 km, polar, 11 orbits, 10 s communication step")
    print(f"  tethersat run (3 FMUs, plots, report): {t_run:6.2f} s")
    print(f"    of which the co-simulation itself:   {t_master:6.2f} s")
    print(f"  tethersat simulate (in-process):       {t_sim:6.2f} s")
    print(f"  ratio run / simulate:                  {t_run / t_sim:6.2f}")
    print("run_scenario's phases [s]: co-simulation | verdict | plots | (verdict + plots) / co-sim")
    ratios: dict[str, list[float]] = {}
    for line in sorted(lines, key=lambda ln: ln.split()[0]):
        label, cosim, ver, figs = line.split()
        c, v, f = float(cosim), float(ver), float(figs)
        ratios.setdefault(label, []).append((v + f) / c)
        print(f"  {label:6s} {c:6.2f} | {v:6.2f} | {f:6.2f} | {(v + f) / c:5.2f} (target 1.5)")
    for label, rs in ratios.items():
        print(f"  {label:6s} median of {len(rs)} processes: {statistics.median(rs):.2f}")


if __name__ == "__main__":
    main()
