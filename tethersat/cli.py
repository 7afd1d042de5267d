"""The `tethersat` command line: parses, validates, dispatches. Exit 2 on bad input."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import tempfile
from pathlib import Path


def _range(name: str, value: float, low: float, high: float, unit: str = "", *, low_open=False):
    """Validate an option by the same rule and message as the parameters themselves."""
    from .params import check_range

    check_range(name, value, low, high, low_open=low_open, unit=unit)


def _system_args(ap: argparse.ArgumentParser, orbit: bool) -> None:
    ap.add_argument(
        "--length-km", type=float, required=True, help="unstretched tether length l_u [km]"
    )
    ap.add_argument("--mass-kg", type=float, required=True, help="subsatellite mass m [kg]")
    ap.add_argument("--ea-n", type=float, default=2e4, help="tether stiffness EA [N] (2e4)")
    ap.add_argument("--cds-m2", type=float, default=2.0, help="C_D S [m^2] (2)")
    ap.add_argument("--orbit-radius-m", type=float, default=6.5779e6, help="R0 [m] (6.5779e6)")
    ap.add_argument("--earth-rate-rad-s", type=float, default=7.3e-5, help="Omega [rad/s] (7.3e-5)")
    ap.add_argument("--json", action="store_true", help="print JSON")
    if orbit:
        ap.add_argument("--eccentricity", type=float, default=0.0, help="e in [0, 0.01] (0)")
        ap.add_argument("--inclination-deg", type=float, default=0.0, help="i in [0, 180] deg (0)")
        ap.add_argument("--no-aero", action="store_true", help="switch aerodynamic drag off")


def _params(a):
    from .params import SystemParams

    _range("--length-km", a.length_km, 0.0, 1000.0, "km", low_open=True)
    _range("--mass-kg", a.mass_kg, 0.0, 1e6, "kg", low_open=True)
    _range("--ea-n", a.ea_n, 0.0, 1e12, "N", low_open=True)
    _range("--cds-m2", a.cds_m2, 0.0, 1e4, "m^2")
    inc = getattr(a, "inclination_deg", 0.0)
    _range("--inclination-deg", inc, 0.0, 180.0, "deg")
    _range("--eccentricity", getattr(a, "eccentricity", 0.0), 0.0, 0.01)
    return SystemParams(
        mass_kg=a.mass_kg,
        length_m=a.length_km * 1e3,
        ea_N=a.ea_n,
        cds_m2=a.cds_m2,
        orbit_radius_m=a.orbit_radius_m,
        earth_rate_rad_s=a.earth_rate_rad_s,
        eccentricity=getattr(a, "eccentricity", 0.0),
        inclination_rad=math.radians(inc),
        aero=not getattr(a, "no_aero", False),
    )


def cmd_linear(a) -> int:
    from .atmosphere import default_us76
    from .stability import linear_analysis

    res = linear_analysis(_params(a), default_us76()).as_dict()
    if a.json:
        print(json.dumps(res, indent=2))
        return 0
    eq = res["equilibrium"]
    print(
        f"equilibrium: x = {eq['x_m']:.3f} m, y = {eq['y_m']:.3f} m, pitch = {eq['pitch_rad']:.6g}"
        f" rad, tension = {eq['tension_N']:.4g} N, altitude = {eq['altitude_m'] / 1e3:.3f} km"
    )
    for name, m in res["modes"].items():
        re, im = m["eigenvalue"]
        print(
            f"{name:9s}: sigma = {re:.4g} {im:+.4g}i (omega), {m['frequency_rad_s']:.4g} rad/s, "
            f"zeta = {m['damping_ratio']:.4g}"
        )
    print(
        f"Routh discriminant R = {res['routh_discriminant']:.4g}: "
        f"{'stable' if res['stable'] else 'UNSTABLE'}"
    )
    return 0


def write_results_csv(path: Path, run) -> None:
    """results.csv with the columns of `tethersat simulate` (SI)."""
    import numpy as np

    cols = [
        "pitch_rad",
        "roll_rad",
        "tension_N",
        "x_m",
        "y_m",
        "z_m",
        "u_m_s",
        "v_m_s",
        "w_m_s",
        "altitude_m",
    ]
    data = np.column_stack([run.time_s] + [run.out[c] for c in cols])
    np.savetxt(
        path, data, delimiter=",", header="time_s," + ",".join(cols), comments="", fmt="%.17g"
    )


def cmd_simulate(a) -> int:
    from .analysis import summary
    from .limits import MAX_INTERNAL_STEP_S, MAX_POINTS_PER_RUN, MIN_INTERNAL_STEP_S
    from .simulation import orbit_duration_s, simulate

    p = _params(a)
    _range("--orbits", a.orbits, 0.0, 1000.0, low_open=True)
    _range("--step-s", a.step_s, MIN_INTERNAL_STEP_S, MAX_INTERNAL_STEP_S, "s")
    duration = orbit_duration_s(p, a.orbits)
    # bounded work: at most MAX_POINTS_PER_RUN output points
    _range("--output-step-s", a.output_step_s, duration / MAX_POINTS_PER_RUN, duration, "s")
    run = simulate(
        p,
        orbits=a.orbits,
        output_step_s=a.output_step_s,
        internal_step_s=a.step_s,
        perturbation_m=a.perturbation_m,
    )
    s = summary(run)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    write_results_csv(out / "results.csv", run)
    (out / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
    if a.json:
        print(json.dumps(s, indent=2))
    else:
        print(f"{len(run.time_s)} samples to t = {run.time_s[-1]:.1f} s -> {out}/results.csv")
        for k, v in s.items():
            print(f"  {k}: {v}")
    if run.error:
        print(f"tethersat: error: run stopped early: {run.error}", file=sys.stderr)
        return 1
    return 0


def cmd_reproduce(a) -> int:
    from .reproduce import _fmt, claims, markdown, ratio

    cs = claims()
    md = Path(a.markdown)
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text(markdown(cs))
    if a.json:
        print(json.dumps(cs, indent=2))
        return 0
    for c in cs:
        print(
            f"{c['claim']}\n    paper {_fmt(c['paper'])}  tethersat {_fmt(c['tethersat'])}  "
            f"ratio {_fmt(ratio(c))}  [{c['unit']}]  {c['note']}"
        )
    print(f"wrote {md}")
    return 0


def cmd_build(a) -> int:
    from .fmu.build import build_fmus
    from .fmu.tables import FMU_NAMES

    names = a.names or list(FMU_NAMES)
    for path in build_fmus(Path(a.out), names):
        print(f"built {path}")
    return 0


@contextlib.contextmanager
def _scenario(path: str, build_dir: str):
    """A scenario from a .toml file, or from a .ssp unpacked into a folder removed afterwards."""
    if path.endswith(".ssp"):
        from .cosim.ssp import load_ssp

        with tempfile.TemporaryDirectory(prefix="tethersat_ssp_") as tmp:
            yield load_ssp(Path(path), Path(tmp))
        return
    from .cosim.scenario import load

    yield load(path, build_dir)


def cmd_check(a) -> int:
    from .errors import ScenarioError

    try:
        with _scenario(a.file, a.build_dir) as sc:
            print(
                f"{a.file}: ok ({len(sc.system.components)} components, "
                f"{len(sc.system.connections)} connections, stop {sc.stop_s:.6g} s, "
                f"step {sc.step_s:g} s)"
            )
    except ScenarioError as exc:
        for p in exc.problems:
            print(p, file=sys.stderr)
        print(f"{a.file}: {len(exc.problems)} problem(s)", file=sys.stderr)
        return 2
    return 0


def cmd_run(a) -> int:
    from .cosim.run import run_scenario
    from .errors import ScenarioError

    try:
        with _scenario(a.file, a.build_dir) as sc:
            out = Path(a.out or Path("results") / sc.name)
            summ = run_scenario(sc, out, progress=not a.json)
    except ScenarioError as exc:
        for p in exc.problems:
            print(p, file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps(summ, indent=2))
    else:
        print(f"wrote {out}/results.csv, summary.json, report.html")
    if "error" in summ:
        print(f"tethersat: error: {summ['error']} (results so far in {out})", file=sys.stderr)
        return 1
    return 0


def cmd_export_ssp(a) -> int:
    from .cosim.scenario import load
    from .cosim.ssp import export_ssp, validate_ssp

    target = export_ssp(load(a.file, a.build_dir), Path(a.output))
    validate_ssp(target)
    print(f"wrote {target} (validated against the SSP 1.0 schema)")
    return 0


def cmd_sweep(a) -> int:
    from .cosim.run import _Progress
    from .cosim.sweep import load_sweep, run_batched, run_fmu, write_outputs
    from .errors import ScenarioError

    try:
        sw = load_sweep(a.file, a.build_dir)
        if a.mode:
            sw.mode = a.mode
        if (a.scheduler or a.workers) and sw.mode != "fmu":
            raise ScenarioError(
                [f"{a.file}: --scheduler and --workers need mode fmu (sweep.mode or --mode fmu)"]
            )
        if a.workers is not None and a.workers < 1:
            raise ScenarioError([f"--workers must be >= 1, got {a.workers}"])
        bar = _Progress(not a.json)
        if sw.mode == "batched":
            records = run_batched(sw, progress=bar)
        else:
            records = run_fmu(sw, a.scheduler, a.workers or 2, progress=bar)
    except ScenarioError as exc:
        for p in exc.problems:
            print(p, file=sys.stderr)
        return 2
    out = Path(a.out or Path("results") / f"sweep_{sw.scenario.name}")
    files = write_outputs(sw, records, out)
    if a.json:
        print(json.dumps(records, indent=1))
    else:
        print(f"{len(records)} grid points ({sw.mode}) -> " + ", ".join(str(f) for f in files))
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="tethersat",
        description="Tethered subsatellite dynamics (de Matteis & de Socio) and its FMUs.",
    )
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("linear", help="equilibrium, modes and Routh stability (e = 0, i = 0)")
    _system_args(p, orbit=False)
    p.set_defaults(func=cmd_linear)
    p = sub.add_parser("simulate", help="one nonlinear run in-process")
    _system_args(p, orbit=True)
    p.add_argument("--orbits", type=float, default=11.0, help="duration in orbits, 2 pi each (11)")
    p.add_argument(
        "--perturbation-m",
        type=float,
        default=None,
        help="lateral offset from equilibrium at t = 0 [m] (100 if i = 0, else 0)",
    )
    p.add_argument("--step-s", type=float, default=5.0, help="RK4 step [s] (5)")
    p.add_argument("--output-step-s", type=float, default=10.0, help="output interval [s] (10)")
    p.add_argument("--out", default="results/simulate", help="output folder (results/simulate)")
    p.set_defaults(func=cmd_simulate)
    p = sub.add_parser("reproduce", help="the paper's claims next to tethersat's values")
    p.add_argument("--json", action="store_true")
    p.add_argument("--markdown", default="docs/reproduction.md", help="markdown report path")
    p.set_defaults(func=cmd_reproduce)
    p = sub.add_parser("build", help="build the FMUs")
    p.add_argument("names", nargs="*", metavar="NAME", help="TetherSat, Orbit, Atmosphere (all)")
    p.add_argument("--out", default="build", help="output folder (build)")
    p.set_defaults(func=cmd_build)
    p = sub.add_parser("check", help="check a scenario (.toml) or SSP (.ssp) file")
    p.add_argument("file")
    p.add_argument("--build-dir", default="build", help="where our FMUs are built (build)")
    p.set_defaults(func=cmd_check)
    p = sub.add_parser("run", help="run a scenario (.toml) or SSP (.ssp) with the FMUs")
    p.add_argument("file")
    p.add_argument("--out", default=None, help="output folder (results/<name>)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--build-dir", default="build", help="where our FMUs are built (build)")
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("export-ssp", help="write a scenario as an SSP 1.0 package")
    p.add_argument("file")
    p.add_argument("-o", "--output", required=True, help="target .ssp file")
    p.add_argument("--build-dir", default="build", help="where our FMUs are built (build)")
    p.set_defaults(func=cmd_export_ssp)
    p = sub.add_parser("sweep", help="a scenario over a parameter grid (batched or FMU on Dask)")
    p.add_argument("file")
    p.add_argument(
        "--mode", choices=("batched", "fmu"), default=None, help="override the file's sweep.mode"
    )
    p.add_argument("--scheduler", default=None, help="Dask scheduler address (fmu mode)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="workers of the LocalCluster (fmu mode, default 2)",
    )
    p.add_argument("--out", default=None, help="output folder (results/sweep_<name>)")
    p.add_argument("--json", action="store_true", help="print one record per grid point")
    p.add_argument("--build-dir", default="build", help="where our FMUs are built (build)")
    p.set_defaults(func=cmd_sweep)
    return ap


def main(argv=None) -> int:
    from .errors import TetherSatError

    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except TetherSatError as exc:
        print(f"tethersat: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
