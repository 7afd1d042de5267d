"""A long run to the end: the default scenario at 50 km for 1000 orbits, report included.

    python benchmarks/bench_long_run.py [ORBITS]

The three coupled FMUs (scenarios/default.toml with l_u = 50 km, stop_orbits = ORBITS, 1000
by default: 531,000 communication steps) through ``tethersat run`` in a fresh process, as a
user runs it: its wall time, its peak memory (the process's maximum resident set, from
wait4), whether the report and every plot were written, and the kept rows against the rows
the run made (results.csv holds every row; plots and summaries use at most KEEP_SAMPLES).
The bound asked for is 200 MB peak. Run on the default backend (the kernel compiled ahead of
time, which `tethersat build` makes), then on numba's just-in-time kernel beside it.
"""

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIMIT_MB = 200.0


def main() -> None:
    orbits = float(sys.argv[1]) if len(sys.argv) > 1 else 1000.0
    text = (ROOT / "scenarios" / "default.toml").read_text()
    text = text.replace('name = "default"', 'name = "long50"', 1)
    text = text.replace("stop_orbits = 11", f"stop_orbits = {orbits:g}", 1)
    text = text.replace("l_u = 100e3", "l_u = 50e3", 1)
    with tempfile.TemporaryDirectory() as d:
        scen = Path(d) / "long50.toml"
        scen.write_text(text)
        build = Path(d) / "build"
        tether = [sys.executable, "-m", "tethersat"]
        # the FMUs, and the kernel compiled ahead of time when it is not yet
        subprocess.run(tether + ["build", "--out", str(build)], check=True, capture_output=True)
        print(f"default scenario at 50 km, {orbits:g} orbits, 10 s communication step")
        # the default, then numba's just-in-time kernel: what a machine without the
        # ahead-of-time module (a receiver of the FMUs) meets
        for backend in ("auto", "jit"):
            one_run(tether, scen, build, Path(d) / f"out-{backend}", backend)


def one_run(tether, scen: Path, build: Path, out: Path, backend: str) -> None:
    t0 = time.perf_counter()
    p = subprocess.Popen(
        tether + ["run", str(scen), "--out", str(out), "--build-dir", str(build)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "TETHERSAT_KERNEL": backend},
    )
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    err = p.stderr.read() if p.stderr else ""
    summ = json.loads((out / "summary.json").read_text()) if (out / "summary.json").exists() else {}
    plots = sorted(x.name for x in out.glob("plot*.png"))
    peak = usage.ru_maxrss / 1024.0
    print(f"TETHERSAT_KERNEL={backend}")
    tail = f"  {err[-300:]}" if err.strip() else ""
    print(f"  exit status        {os.waitstatus_to_exitcode(status)}{tail}")
    print(f"  wall time          {wall:8.1f} s")
    print(
        f"  peak memory        {peak:8.0f} MB  (bound {LIMIT_MB:.0f} MB: "
        f"{'met' if peak <= LIMIT_MB else 'NOT met'})"
    )
    print(f"  report written     {(out / 'report.html').exists()}  plots {plots}")
    kept = summ.get("summary_from_samples", summ.get("samples"))
    print(f"  rows made / kept   {summ.get('samples')} / {kept}")
    print(f"  ended by           {summ.get('ended_by', {}).get('detail', 'the stop time')}")


if __name__ == "__main__":
    main()
