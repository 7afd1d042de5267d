"""The `tethersat` command line: parses, validates, dispatches. Exit 2 on bad input."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import re
import shlex
import signal
import sys
from pathlib import Path

import numpy as np

from . import __version__, errors
from .analysis import paper_figures
from .analysis.figures import summary
from .analysis.floquet import floquet
from .analysis.reproduce import atmosphere_study, claims, density_study, fmt, markdown, ratio
from .analysis.shape import basis_modes, modal_basis, static_shape
from .analysis.shooting import NoPeriodicSolution, WorkBound
from .analysis.stability import linear_analysis
from .cosim.archive import file_problem
from .errors import ParameterError, ScenarioError, TetherSatError, interval_text, number_text
from .files.outdir import claim, fresh
from .files.provenance import header_lines, provenance
from .files.record import CSVSink, key_header
from .files.scratch import scratch
from .fmu.build import BuildError, build_fmus
from .fmu.tables import FMU_NAMES
from .integrate import aot
from .integrate.backend import check as check_backend
from .integrate.outputs import ROW_KEYS, node_positions_m, outputs
from .integrate.propagator import check_reel
from .integrate.simulation import initial_state, orbit_duration_s, simulate
from .limits import MAX_ORBITS, MAX_POINTS_PER_RUN, MAX_SCENARIO_BYTES, MAX_WORKERS
from .model.atmosphere import Exponential, default_us76
from .model.nrlmsis import NRLMSIS
from .model.params import SystemParams
from .model.reel import ReelProfile
from .model.schema import BY_NAME, DISPLAY_UNITS, SYSTEM_FIELDS, check_range


def _range(name: str, value: float, low: float, high: float, unit: str = "", *, low_open=False):
    """Validate an option by the same rule and message as the parameters themselves."""

    check_range(name, value, low, high, low_open=low_open, unit=unit)


# the system's options (tethersat/model/schema.py); --length-km and --mass-kg have no default
_REQUIRED = ("length_m", "mass_kg")
_ORBIT = ("eccentricity", "inclination_rad")


def _whole(text: str) -> int | float:
    """An Integer option's value: an int where it is a whole number, else the float, which
    the schema's check refuses with the option's name and range."""
    value = float(text)
    return int(value) if value.is_integer() else value


def _option(ap: argparse.ArgumentParser | argparse._ArgumentGroup, p, required=False) -> None:
    unit = p.cli_unit or p.unit
    unit_s = f" [{unit}]" if unit and unit != "1" else ""
    default = p.default
    if p.cli_unit:
        default = default * DISPLAY_UNITS[p.cli_unit][1]
    lo, hi = p.cli_bounds
    rng = interval_text(lo, hi, p.min_open)
    ap.add_argument(
        p.cli,
        type=_whole if p.type == "Integer" else float,
        required=required,
        default=None if required else default,
        help=f"{p.description}{unit_s}, in {rng}"
        + ("" if required else f" ({number_text(default)})"),
    )


def _system_args(ap: argparse.ArgumentParser, orbit: bool) -> None:
    for name in SYSTEM_FIELDS:
        p = BY_NAME[name]
        if p.cli and (orbit or name not in _ORBIT):
            _option(ap, p, required=name in _REQUIRED)
    if orbit:
        ap.add_argument("--no-aero", action="store_true", help="switch aerodynamic drag off")


def _dest(p) -> str:
    return p.cli.lstrip("-").replace("-", "_")


ATMOSPHERES = ("us76", "exponential", "nrlmsis")
# NRLMSIS's options (tethersat/model/schema.py): the indices and the epoch; linear also the place
_MSIS = ("f107", "f107a", "ap", "epoch")
_PLACE = ("latitude_rad", "longitude_rad")


def _atmosphere_args(ap: argparse.ArgumentParser, place: bool) -> None:
    ap.add_argument(
        "--atmosphere",
        choices=ATMOSPHERES,
        default="us76",
        help="density model: us76 (the default), exponential (its defaults: 5.604e-7 kg/m3 at "
        "100 km, scale height 6 km) or nrlmsis (NRLMSIS 2.1 at the F10.7, 81-day F10.7 and Ap "
        + (
            "given, at --latitude-deg, --longitude-deg and --epoch)"
            if place
            else "given, along the orbit from --epoch)"
        ),
    )
    for name in _MSIS + (_PLACE if place else ()):
        p = BY_NAME[name]
        if p.type == "String":
            ap.add_argument(
                str(p.cli), default=None, help=f"nrlmsis: {p.description} ({p.default})"
            )
        else:
            _option(ap, p)
            ap.set_defaults(**{_dest(p): None})  # given or not: only nrlmsis takes them


def _atmosphere(a, p=None):
    """The density model the options name; with ``p`` (simulate) NRLMSIS varies along p's
    orbit, without (linear) it is the column at --latitude-deg, --longitude-deg."""

    names = _MSIS + (() if p is not None else _PLACE)
    given = {n: getattr(a, _dest(BY_NAME[n])) for n in names}
    if a.atmosphere != "nrlmsis":
        extra = [str(BY_NAME[n].cli) for n, v in given.items() if v is not None]
        if extra:
            raise ParameterError(f"{', '.join(extra)}: only with --atmosphere nrlmsis")
        return default_us76() if a.atmosphere == "us76" else Exponential()

    vals: dict = {}
    for n, v in given.items():
        q = BY_NAME[n]
        if v is None:
            vals[n] = q.default
        elif q.type == "String":
            q.check(v, name=q.cli)
            vals[n] = v
        else:
            q.check(v, name=q.cli, scale=q.cli_scale, unit=q.cli_unit)
            vals[n] = v * q.cli_scale
    msis = NRLMSIS(vals["epoch"], vals["f107"], vals["f107a"], vals["ap"])
    if p is not None:
        return msis
    return msis.column(vals["latitude_rad"], vals["longitude_rad"])


def _atmosphere_json(atm, eq) -> dict:
    """What the JSON says of the atmosphere: the model and, at the equilibrium's altitude, the
    density and lambda = d ln(rho)/dh."""
    h = eq.altitude_m
    d = atm.describe() if hasattr(atm, "describe") else {"model": atm.name}
    return {
        **d,
        "altitude_m": h,
        "rho_kg_m3": float(atm.density(h)),
        "lambda_1_m": float(atm.log_gradient(h)),
    }


def _params(a):
    """SystemParams from the options; an error names the option as typed, in its unit."""

    kw: dict = {"aero": not getattr(a, "no_aero", False)}
    given = {}
    for name in SYSTEM_FIELDS:
        p = BY_NAME[name]
        if p.cli is None:
            continue
        value = getattr(a, _dest(p), None)
        if value is None:  # an orbit option of `linear`: the circular equatorial case
            continue
        p.check(value, name=p.cli, scale=p.cli_scale, unit=p.cli_unit)
        kw[name], given[name] = (value if p.type == "Integer" else value * p.cli_scale), value
    try:
        return SystemParams(**kw)
    except ParameterError as exc:
        q = BY_NAME.get(exc.name or "")
        if q is not None and q.cli and q.name in given:  # a rule across options: in their terms
            raise exc.renamed(q.cli, q.cli_scale, q.cli_unit, value=given[q.name]) from None
        raise


MODES_SHOWN = 8  # the pairs `tethersat linear` prints (all of them in --json)
AT_REST = (
    "the orbit is circular and equatorial: there the modes about the static shape are "
    "Floquet's answer (the same growth rates to 1e-6; give --inclination-deg or "
    "--eccentricity for the orbit flown)"
)


def _check_plot_file(name: str, p: SystemParams) -> None:
    """--plot FILE: a PNG file name in an existing folder, of a massive tether."""
    path = Path(name)
    if p.segments < 2:
        raise ParameterError(
            f"--plot {name}: draws a massive tether's nodes and string modes; give --segments "
            f"in [2, {BY_NAME['segments'].max:g}] with --tether-density-kg-m > 0, got --segments "
            f"{p.segments}",
            name="--plot",
        )
    if path.suffix.lower() != ".png":
        raise ParameterError(f"--plot {name}: expected a .png file name", name="--plot")
    if path.is_dir():
        raise ParameterError(f"--plot {name}: is a folder, not a file", name="--plot")
    if not path.parent.is_dir():
        raise ParameterError(f"--plot {name}: no folder {path.parent} to write it in",
                             name="--plot")  # fmt: skip


def _plot_shape(name: str | None, shape, basis, say) -> None:
    """--plot FILE: the shape and the modes drawn into FILE, after the analysis is printed (a
    file that cannot be written loses nothing of it)."""
    if name is None:
        return
    # deferred: matplotlib only where a figure is drawn
    from .cosim.plots import STYLE, matplotlib_api, shape_modes_figure

    fig, _ = shape_modes_figure(shape, basis)
    try:
        with matplotlib_api().style.context(STYLE):
            fig.savefig(name)
    except OSError as exc:
        raise ParameterError(f"--plot {name}: cannot write it: {exc.strerror or exc}",
                             name="--plot") from exc  # fmt: skip
    print(f"wrote {name}", file=say)


def cmd_linear(a) -> int:
    """`tethersat linear`: the equilibrium, the modes and the stability of one case; exit status."""
    atm = _atmosphere(a)
    p = _params(a)
    if a.plot is not None:  # refused before anything is computed
        _check_plot_file(a.plot, p)
    shape = static_shape(p, atm)
    basis = modal_basis(shape, atm)
    modes = basis_modes(shape.params, basis)
    rc = 0
    if p.paper_tether:
        la = linear_analysis(p, atm)
        res = {**la.as_dict(), "atmosphere": _atmosphere_json(atm, la.equilibrium)}
    else:  # the massive tether: its shape and every pair, no Routh discriminant
        growth = max(m.growth_rate_1_s for m in modes)
        res = {"equilibrium": shape.as_dict(), "stable": growth < 0.0, "growth_rate_1_s": growth}
        res["atmosphere"] = _atmosphere_json(atm, shape)
    res["modes"] = [m.as_dict() for m in modes]
    try:  # the orbit flown (at e = 0, i = 0 the same answer as the eigenvalues)
        if not (p.paper_tether or p.inclination_rad or p.eccentricity):
            res["floquet"] = {"error": AT_REST, "not_computed": True}
        else:
            res["floquet"] = floquet(p, atm).as_dict()
    except NoPeriodicSolution as exc:
        res["floquet"] = {"error": str(exc)}
    except WorkBound as exc:  # the eigenvalues stand; the run asked for did not finish
        res["floquet"] = {"error": str(exc), "not_computed": True}
        rc = 1
    if a.json:
        print(json.dumps(res, indent=2), flush=True)
        _plot_shape(a.plot, shape, basis, sys.stderr)  # stdout is the JSON's
        return rc
    eq = res["equilibrium"]
    print(
        f"equilibrium: x = {eq['x_m']:.3f} m, y = {eq['y_m']:.3f} m, pitch = {eq['pitch_rad']:.6g}"
        f" rad, tension = {eq['tension_N']:.4g} N, altitude = {eq['altitude_m'] / 1e3:.3f} km"
    )
    if "tension_orbiter_N" in eq:
        print(
            f"  at the orbiter: tension = {eq['tension_orbiter_N']:.4g} N, pitch "
            f"{eq['pitch_top_rad']:.6g} rad (at the subsatellite {eq['pitch_bottom_rad']:.6g}"
            f" rad), largest deflection from the chord {eq['max_deflection_m']:.4g} m"
        )
    for name, m in res.get("in_plane", {}).items():
        re, im = m["eigenvalue_omega"]
        print(
            f"{name:9s}: sigma = {re:.4g} {im:+.4g}i (omega), {m['frequency_rad_s']:.4g} rad/s, "
            f"zeta = {m['damping_ratio']:.4g}"
        )
    for m in res["modes"][:MODES_SHOWN]:
        print(
            f"  {m['kind']:22s} {m['frequency_omega']:10.5g} omega, growth "
            f"{m['growth_rate_1_s']:.4g} 1/s"
        )
    if len(res["modes"]) > MODES_SHOWN:
        print(f"  ... {len(res['modes']) - MODES_SHOWN} more pairs in --json")
    verdict = "stable" if res["stable"] else "UNSTABLE"
    if "routh_discriminant" in res:
        print(
            f"Routh discriminant R = {res['routh_discriminant']:.4g}: {verdict} (circular "
            "equatorial orbit)"
        )
    else:
        print(f"largest growth rate {res['growth_rate_1_s']:.4g} 1/s: {verdict} (circular "
              "equatorial orbit)")  # fmt: skip
    fl = res["floquet"]
    if fl.get("not_computed"):
        print(f"Floquet, orbit flown: not computed: {fl['error']}")
    elif "error" in fl:
        print(f"Floquet, orbit flown: no periodic motion: {fl['error']}")
    else:
        print(
            f"Floquet, orbit flown (i = {math.degrees(p.inclination_rad):.4g} deg, "
            f"e = {p.eccentricity:g}): |mu| = {fl['multiplier_abs']:.6f} per orbit, growth "
            f"rate {fl['growth_rate_1_s']:.4g} 1/s ({fl['mode']}): {fl['classification']}; "
            f"periodic pitch +-{math.degrees(fl['periodic_pitch_amplitude_rad']):.3g} deg, "
            f"roll +-{math.degrees(fl['periodic_roll_amplitude_rad']):.3g} deg"
        )
    air = res["atmosphere"]
    print(
        f"atmosphere {air['model']}: rho = {air['rho_kg_m3']:.4g} kg/m3, lambda = "
        f"{air['lambda_1_m']:.4g} 1/m at {air['altitude_m'] / 1e3:.3f} km"
    )
    _plot_shape(a.plot, shape, basis, sys.stdout)
    return rc


REEL_OPTIONS = ("reel_rate_m_s", "reel_growth_1_s", "max_reel_rate_m_s", "min_length_m")
# the columns of `tethersat simulate`'s results.csv (SI, unit in the name): the kernel's
# outputs but the latitude
RESULT_COLUMNS = tuple(k for k in ROW_KEYS if k != "latitude_rad")


def _reel(a, p):
    """The reel profile of the options (None when none moves the tether); an error names the
    option as typed."""

    kw = {}
    for name in REEL_OPTIONS:
        q = BY_NAME[name]
        value = getattr(a, _dest(q))
        q.check(value, name=q.cli, scale=q.cli_scale, unit=q.cli_unit)
        kw[name] = value * q.cli_scale
    if kw["min_length_m"] > p.length_m:
        raise ParameterError.out_of_range(
            "--min-length-km", kw["min_length_m"] / 1e3, 0.1, p.length_m / 1e3, unit="km",
            note="(at most --length-km)",
        )  # fmt: skip
    given = [o for o, v in (("--reel-rate-m-s", kw["reel_rate_m_s"]),
                            ("--reel-growth-1-s", kw["reel_growth_1_s"]),
                            ("--reel-csv", a.reel_csv)) if v]  # fmt: skip
    if len(given) > 1:
        raise ParameterError(f"give one of --reel-rate-m-s, --reel-growth-1-s, --reel-csv, got "
                             f"{' and '.join(given)}")  # fmt: skip
    limits = {"max_rate_m_s": kw["max_reel_rate_m_s"], "min_length_m": kw["min_length_m"]}
    if a.reel_csv:
        bad = file_problem(Path(a.reel_csv), MAX_SCENARIO_BYTES)
        if bad:
            raise ParameterError(f"--reel-csv: {bad}")
        return ReelProfile.from_csv(a.reel_csv, **limits)
    if not given:
        return None
    return ReelProfile(rate_m_s=kw["reel_rate_m_s"], growth_1_s=kw["reel_growth_1_s"], **limits)


def _results_writer(csv, p, nodes=None):
    """A simulate() sink: each chunk of (time, states, length) as rows of results.csv, and
    with ``nodes`` (a CSVSink) the positions of the orbiter's, the interior and the
    subsatellite's nodes as rows of nodes.csv."""

    def write(rows):
        states = rows[:, 1:-1]
        out = outputs(p, p.omega * rows[:, 0], states, lam=rows[:, -1])
        csv(np.column_stack([rows[:, 0]] + [out[c] for c in RESULT_COLUMNS]))
        if nodes is not None:
            nodes(np.column_stack([rows[:, 0], node_positions_m(p, rows[:, 0], states)]))

    return write


def _nodes_header(p) -> list[str]:
    """nodes.csv's columns: time, then x, y, z of each node from the orbiter down [m]."""
    names = [f"{c}{j}_m" for j in range(p.segments + 1) for c in "xyz"]
    return [key_header(c) for c in ("time_s", *names)]


def _claim(a, default: Path):
    """The run's output folder (tethersat.files.outdir): --out as given (refused if it holds another
    run's results, unless --force), or the first free one of default, default-2, ..."""

    if a.out is not None:
        return claim(Path(a.out), a.force)
    folder = fresh(default)
    if folder != default and not getattr(a, "json", False):
        print(f"{default} holds an earlier run: writing to {folder}", file=sys.stderr)
    return claim(folder)


def cmd_simulate(a) -> int:
    """`tethersat simulate`: one nonlinear run in-process, its results folder; exit status."""
    p = _params(a)
    atm = _atmosphere(a, p)
    reel = _reel(a, p)
    if reel is not None and reel.moving:
        check_reel(p)  # before anything is written
    _range("--orbits", a.orbits, 0.0, MAX_ORBITS, low_open=True)
    BY_NAME["internal_step_s"].check(a.step_s, name="--step-s")
    duration = orbit_duration_s(p, a.orbits)
    if duration < a.output_step_s:  # too short for one output step: --orbits, as typed
        raise ParameterError.out_of_range(
            "--orbits", a.orbits, a.output_step_s / orbit_duration_s(p, 1.0), MAX_ORBITS,
            note=f"(at least one output step, --output-step-s {a.output_step_s:g} s)",
        )  # fmt: skip
    # bounded work: at most MAX_POINTS_PER_RUN output points
    _range("--output-step-s", a.output_step_s, duration / MAX_POINTS_PER_RUN, duration, "s")
    try:  # the initial state's own rule (the offset and the tether), before anything is written
        initial_state(p, perturbation_m=a.perturbation_m)
    except ParameterError as exc:
        if exc.name != "perturbation_m":
            raise
        raise exc.renamed("--perturbation-m") from None
    prov = provenance(a.command)
    header = [key_header(c) for c in ("time_s", *RESULT_COLUMNS)]
    with (
        _claim(a, Path("results") / "simulate") as folder,
        CSVSink(folder.path / "results.csv", header, header_lines(prov)) as csv,
        contextlib.ExitStack() as more,
    ):
        out = folder.path
        nodes = None
        if a.nodes:
            path = folder.path / "nodes.csv"
            nodes = more.enter_context(CSVSink(path, _nodes_header(p), header_lines(prov)))
        folder.failed = True  # until the summary is written
        run = simulate(
            p,
            orbits=a.orbits,
            output_step_s=a.output_step_s,
            internal_step_s=a.step_s,
            perturbation_m=a.perturbation_m,
            atmosphere=atm,
            sink=_results_writer(csv, p, nodes),
            reel=reel,
        )
        start = atm.start_column(p) if hasattr(atm, "start_column") else atm
        s = {**summary(run), "atmosphere": _atmosphere_json(start, run.eq), "provenance": prov}
        (out / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
        folder.failed = run.error is not None
    if a.json:
        print(json.dumps(s, indent=2))
    else:
        print(f"{s['samples']} samples to t = {run.time_s[-1]:.1f} s -> {out}/results.csv")
        for k, v in s.items():
            if k not in ("provenance", "atmosphere", "events", "event_counts", "ended_by"):
                print(f"  {k}: {v}")
        _print_events(s)
    if run.error:
        print(f"tethersat: error: run stopped early: {run.error}", file=sys.stderr)
        return 1
    return 0


def cmd_reproduce(a) -> int:
    """`tethersat reproduce`: the paper's claims beside ours; exit status."""
    if a.figures_dpi is not None and not 10 <= a.figures_dpi <= 600:
        raise ParameterError(
            f"--figures-dpi must be in [10, 600], got {a.figures_dpi}", name="--figures-dpi"
        )
    if a.figures is not None and Path(a.figures).exists() and not Path(a.figures).is_dir():
        raise ParameterError(f"--figures {a.figures}: is a file, not a folder", name="--figures")
    cs = claims()
    figs = None
    if a.figures is not None:  # the paper's Figs. 2-9, drawn from our runs
        figs = paper_figures.draw(Path(a.figures), a.figures_dpi or paper_figures.DPI)
    if a.markdown is not None:  # written only when asked for
        md = Path(a.markdown)
        md.parent.mkdir(parents=True, exist_ok=True)
        at = os.path.relpath(a.figures, md.parent) if a.figures is not None else "figures"
        md.write_text(markdown(cs, atmosphere_study(), density_study(), figs, Path(at).as_posix()))
    if a.json:
        print(json.dumps(cs, indent=2))
        return 0
    for c in cs:
        print(
            f"{c['claim']}\n    paper {fmt(c['paper'])}  tethersat {fmt(c['tethersat'])}  "
            f"ratio {fmt(ratio(c))}  [{c['unit']}]  {c['note']}"
        )
    if a.markdown is not None:
        print(f"wrote {a.markdown}")
    if figs is not None:
        print(
            f"wrote {len(figs)} figures (Figs. {figs[0].number}-{figs[-1].number}) to {a.figures}"
        )
    return 0


SELF_CONTAINED_DIR = "build/self-contained"
SELF_CONTAINED_HELP = (
    "FMUs that carry CPython, numpy (pymsis for the Atmosphere) and the compiled kernel: the "
    "receiver needs no Python (docs/receiving.md)"
)


def cmd_build(a) -> int:
    """`tethersat build`: the FMUs into --out; exit status."""
    names = a.names or list(FMU_NAMES)
    out = a.out or (SELF_CONTAINED_DIR if a.self_contained else "build")
    if Path(out).exists() and not Path(out).is_dir():
        raise BuildError(f"--out {out}: is a file, not a folder")
    for path in build_fmus(Path(out), names, a.self_contained):
        print(f"built {path}" + (" (self-contained)" if a.self_contained else ""))
    kernel = aot.ensure()  # in the user's cache folder: every run's, and TetherSat's
    if kernel is not None:
        print(f"kernel {kernel}")
    return 0


@contextlib.contextmanager
def _scenario(path: str, build_dir: str, build: bool = True):
    """A scenario from a .toml file (our FMUs built into build_dir when needed, unless not
    ``build``: checking needs only their tables), or from a .ssp unpacked into a folder removed
    afterwards."""
    # deferred: the core commands run without fmpy (tests/test_layers.py)
    from .cosim.scenario import load
    from .cosim.ssp import load_ssp

    if path.endswith(".ssp"):
        with scratch("ssp") as tmp:
            yield load_ssp(Path(path), tmp)
        return

    yield load(path, build_dir, build)


def cmd_check(a) -> int:
    """`tethersat check`: every problem of a scenario, sweep or SSP file; exit status."""
    from .cosim.scenario import read_toml  # deferred: the core commands run without fmpy
    from .cosim.sweep.spec import load_sweep  # deferred: the same (it imports the master)

    if a.file.endswith(".toml") and "sweep" in read_toml(a.file)[0]:  # a sweep file
        sw = load_sweep(a.file, "build")  # its grid, limits and metrics; nothing is built
        print(
            f"{a.file}: ok (sweep, {sw.mode} mode, {len(sw.points())} points over "
            f"{', '.join(sw.columns)}; metrics {', '.join(sw.metrics)})"
        )
        return 0
    with _scenario(a.file, "build", build=False) as sc:
        print(
            f"{a.file}: ok ({len(sc.system.components)} components, "
            f"{len(sc.system.connections)} connections, stop {sc.stop_s:.6g} s, "
            f"step {sc.step_s:g} s)"
        )
    return 0


def _print_events(summ: dict, first: int = 3) -> None:
    """The run's events in words: the first few, the counts, and what ended the run."""
    events = [e for e in summ.get("events", []) if e["kind"] not in ("floor", "ceiling")]
    counts = summ.get("event_counts", {})
    for e in events[:first]:
        print(f"  event: {e['detail']}")
    more = sum(counts.values()) - len(events[:first]) - ("ended_by" in summ)
    if more > 0:
        listed = ", ".join(f"{n} {k}" for k, n in counts.items())
        print(f"  ... {more} more events ({listed}; summary.json lists them)")
    if "ended_by" in summ:
        print(f"  {summ['ended_by']['detail']}")


def _print_verdict(summ: dict, fmt) -> None:
    """The report's verdict in one line, its numbers as the report writes them (``fmt``, the
    report's formatter): stable or not on the orbit flown, the growing mode, its e-folding
    time and the critical length there."""
    st = summ.get("stability")
    if not st:
        return
    if st.get("no_verdict"):
        print(f"verdict: none: {st['no_verdict']}")
        return
    line = f"verdict ({st['analysis']}, {st['atmosphere']})"
    if st.get("held", "fixed") != "fixed":  # a reeled run: the length it holds at its end
        line += f" for the {fmt(st['held_length_m'] / 1e3, 3)} km it holds ({st['held']})"
    line += f": {st['classification']}"
    if st["classification"] == "unstable":
        line += (
            f" in {st['mode']}, e-folding {fmt(st['e_folding_s'], 3)} s "
            f"({fmt(st['e_folding_orbits'], 3)} orbits)"
        )
    elif st["classification"] == "stable":
        line += f" (least damped: {st['mode']})"
    if st["classification"] != "neutral" and st.get("critical_length_m"):
        line += f"; critical length on this orbit {fmt(st['critical_length_m'] / 1e3, 3)} km"
    if st.get("critical_ea_N"):
        line += f", critical EA {fmt(st['critical_ea_N'], 3)} N"
    print(line + " (report.html says why)")


def cmd_run(a) -> int:
    """`tethersat run`: a scenario or SSP with the FMUs, its results folder; exit status."""
    # deferred: the core commands run without fmpy (tests/test_layers.py)
    from .cosim.report import fmt
    from .cosim.run import run_scenario

    with _scenario(a.file, a.build_dir) as sc, _claim(a, Path("results") / sc.name) as folder:
        out = folder.path
        summ = run_scenario(sc, out, progress=not a.json, command=a.command)
        folder.failed = "error" in summ
    if a.json:
        print(json.dumps(summ, indent=2))
    else:
        print(f"wrote {out}/results.csv, summary.json, report.html")
        _print_verdict(summ, fmt)
        _print_events(summ)
    if "error" in summ:
        print(f"tethersat: error: {summ['error']} (results so far in {out})", file=sys.stderr)
        return 1
    return 0


def cmd_export_ssp(a) -> int:
    """`tethersat export-ssp`: a scenario as an SSP 1.0 package; exit status."""
    # deferred: the core commands run without fmpy (tests/test_layers.py)
    from .cosim.scenario import load
    from .cosim.ssp import export_ssp, validate_ssp

    build_dir = Path(a.build_dir) / "self-contained" if a.self_contained else a.build_dir
    target = export_ssp(load(a.file, build_dir, self_contained=a.self_contained), Path(a.output))
    validate_ssp(target)
    print(f"wrote {target} (validated against the SSP 1.0 schema)")
    return 0


def cmd_sweep(a) -> int:
    """`tethersat sweep`: a scenario over its grid, batched or on Dask; exit status."""
    # deferred: the core commands run without fmpy (tests/test_layers.py)
    from .cosim.run import Progress
    from .cosim.sweep.batched import DASK_CHUNK_POINTS, run_batched
    from .cosim.sweep.cluster import run_fmu, scheduler_problem
    from .cosim.sweep.output import sweep_provenance, write_outputs
    from .cosim.sweep.spec import load_sweep

    sw = load_sweep(a.file, a.build_dir, mode=a.mode)
    if a.workers is not None:
        # at most one worker per task (batched: a chunk of points; fmu mode: a point)
        n = len(sw.points())
        tasks = -(-n // DASK_CHUNK_POINTS) if sw.mode == "batched" else n
        top = max(1, min(MAX_WORKERS, tasks))
        if not 1 <= a.workers <= top:
            raise ScenarioError(
                [
                    f"--workers must be in [1, {top}] for this sweep ({tasks} task(s) of "
                    f"{'points' if sw.mode == 'fmu' else 'chunks'}; at most {MAX_WORKERS}), "
                    f"got {a.workers}"
                ]
            )
    if a.scheduler is not None and scheduler_problem(a.scheduler):
        raise ScenarioError([f"--scheduler {a.scheduler!r}: {scheduler_problem(a.scheduler)}"])
    # points in-process and in fmu mode, chunks of points on a Dask cluster in batched mode
    on_dask = sw.mode == "batched" and (a.scheduler or a.workers)
    bar = Progress(not a.json, "chunk" if on_dask else "point", f"sweep {sw.scenario.name}")
    with _claim(a, Path("results") / f"sweep_{sw.scenario.name}") as folder:
        if sw.mode == "batched":
            records = run_batched(sw, progress=bar, scheduler=a.scheduler, workers=a.workers)
        else:
            records = run_fmu(sw, a.scheduler, a.workers or 2, progress=bar)
        prov = sweep_provenance(sw, a.command, a.workers, a.scheduler)
        files, doc = write_outputs(sw, records, folder.path, prov)
    if a.json:
        print(json.dumps(doc, indent=1))
    else:
        print(f"{len(records)} grid points ({sw.mode}) -> " + ", ".join(str(f) for f in files))
    return 0


EXAMPLES = {
    "linear": "tethersat linear --length-km 100 --mass-kg 500\n"
    "  tethersat linear --length-km 61 --mass-kg 500 --json\n"
    "  tethersat linear --length-km 100 --mass-kg 500 --segments 20 --tether-density-kg-m "
    "1.4e-3 --tether-diameter-m 2e-3 --plot shape.png\n"
    "  tethersat linear --length-km 100 --mass-kg 500 --inclination-deg 90\n"
    "  tethersat linear --length-km 100 --mass-kg 500 --atmosphere nrlmsis --f107 250 "
    "--f107a 250 --ap 50 --latitude-deg 45",
    "simulate": "tethersat simulate --length-km 100 --mass-kg 500 --inclination-deg 90\n"
    "  tethersat simulate --length-km 60 --mass-kg 500 --orbits 1000 --out results/long\n"
    "  tethersat simulate --length-km 100 --mass-kg 500 --inclination-deg 90 "
    "--atmosphere nrlmsis --f107 70 --f107a 70 --ap 4",
    "reproduce": "tethersat reproduce\n  tethersat reproduce --json > claims.json\n"
    "  tethersat reproduce --markdown docs/reproduction.md --figures docs/figures",
    "build": "tethersat build\n  tethersat build TetherSat --out /tmp/fmus\n"
    "  tethersat build --self-contained",
    "check": "tethersat check scenarios/default.toml\n  tethersat check default.ssp\n"
    "  tethersat check sweeps/fig9.toml",
    "run": "tethersat run scenarios/default.toml\n"
    "  tethersat run scenarios/fig8_polar_90km.toml --out results/fig8 --force",
    "export-ssp": "tethersat export-ssp scenarios/default.toml -o default.ssp",
    "sweep": "tethersat sweep sweeps/fig9.toml\n"
    "  tethersat sweep sweeps/fig9.toml --workers 2\n"
    "  tethersat sweep sweeps/fig5.toml --mode fmu --scheduler tcp://10.0.0.5:8786",
}


def _shared() -> dict[str, argparse.ArgumentParser]:
    """The options several commands share, each declared once (argparse parent parsers): the
    results folder (--out, --force), our FMUs' build folder (--build-dir), JSON on stdout."""
    results = argparse.ArgumentParser(add_help=False)
    results.add_argument(
        "--out",
        default=None,
        help="output folder (default: results/<the run's name>, or <name>-2, ... when it "
        "holds an earlier run)",
    )
    results.add_argument(
        "--force",
        action="store_true",
        help="replace the results of another run in --out (refused otherwise)",
    )
    fmus = argparse.ArgumentParser(add_help=False)
    fmus.add_argument("--build-dir", default="build", help="where our FMUs are built (build)")
    json = argparse.ArgumentParser(add_help=False)
    json.add_argument("--json", action="store_true", help="print the result as JSON")
    return {"results": results, "fmus": fmus, "json": json}


def _sub(sub, name: str, help: str, shared: dict, *parents: str) -> argparse.ArgumentParser:
    """A subcommand with the shared options ``parents`` (``_shared``), its help ending with
    its examples."""
    return sub.add_parser(
        name,
        help=help,
        description=help,
        epilog="examples:\n  " + EXAMPLES[name],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        parents=[shared[p] for p in parents],
    )


def parser() -> argparse.ArgumentParser:
    """The command line's parser: every command, its options and examples."""
    ap = argparse.ArgumentParser(
        prog="tethersat",
        description="Tethered subsatellite dynamics (de Matteis & de Socio) and its FMUs.",
    )
    ap.add_argument("--version", action="version", version=f"tethersat {__version__}")
    ap.add_argument(
        "--debug",
        action="store_true",
        help="show the Python traceback of an error (for a bug report)",
    )
    sub = ap.add_subparsers(dest="command", required=True)
    shared = _shared()
    p = _sub(
        sub,
        "linear",
        "equilibrium, modes and Routh stability (e = 0, i = 0); Floquet stability of the "
        "orbit flown (--inclination-deg, --eccentricity)",
        shared,
        "json",
    )
    _system_args(p, orbit=True)
    _atmosphere_args(p, place=True)
    p.add_argument(
        "--plot",
        default=None,
        metavar="FILE",
        help="also draw a massive tether's static shape and its slowest modes (pitch, roll and "
        "the first string modes in and out of the plane) into FILE, a PNG",
    )
    p.set_defaults(func=cmd_linear)
    p = _sub(sub, "simulate", "one nonlinear run in-process", shared, "results", "json")
    _system_args(p, orbit=True)
    _atmosphere_args(p, place=False)
    p.add_argument("--orbits", type=float, default=11.0, help="duration in orbits, 2 pi each (11)")
    p.add_argument(
        "--perturbation-m",
        type=float,
        default=None,
        help="lateral offset from equilibrium at t = 0 [m] (100 if i = 0, else 0)",
    )
    _option(p, BY_NAME["internal_step_s"])
    p.add_argument("--output-step-s", type=float, default=10.0, help="output interval [s] (10)")
    p.add_argument(
        "--nodes",
        action="store_true",
        help="also write nodes.csv: x, y, z of every node of the tether, from the orbiter (0) "
        "to the subsatellite (--segments), at each output time [m]",
    )
    reel = p.add_argument_group(
        "reel (docs/model.md, Deployment and retrieval): one of a constant rate, an exponential "
        "law or a CSV; the tether starts at --length-km"
    )
    for name in REEL_OPTIONS:
        _option(reel, BY_NAME[name])
    reel.add_argument(
        "--reel-csv",
        default=None,
        help="a CSV of time_s, rate_m_s: each rate [m/s] held from its time on",
    )
    p.set_defaults(func=cmd_simulate)
    p = _sub(sub, "reproduce", "the paper's claims next to tethersat's values", shared, "json")
    p.add_argument(
        "--markdown",
        default=None,
        metavar="FILE",
        help="also write the table (and the atmosphere study) as markdown to FILE; nothing is "
        "written without it (the repository's own is docs/reproduction.md)",
    )
    p.add_argument(
        "--figures",
        default=None,
        metavar="DIR",
        help="also draw the paper's Figs. 2-9 from our runs into DIR (figN.png and "
        "figures.json); with --markdown the page shows them (the repository's: docs/figures)",
    )
    p.add_argument(
        "--figures-dpi",
        type=int,
        default=None,
        metavar="N",
        help=f"their resolution, 10-600 dots per inch ({paper_figures.DPI})",
    )
    p.set_defaults(func=cmd_reproduce)
    p = _sub(sub, "build", "build the FMUs", shared)
    p.add_argument("names", nargs="*", metavar="NAME", help=f"{', '.join(FMU_NAMES)} (all)")
    p.add_argument(
        "--out",
        default=None,
        help=f"output folder (build; {SELF_CONTAINED_DIR} with --self-contained)",
    )
    p.add_argument("--self-contained", action="store_true", help=SELF_CONTAINED_HELP)
    p.set_defaults(func=cmd_build)
    p = _sub(sub, "check", "check a scenario (.toml), sweep (.toml) or SSP (.ssp) file", shared)
    p.add_argument("file", help="a scenario (.toml) or SSP (.ssp) file")
    p.set_defaults(func=cmd_check)
    p = _sub(
        sub, "run", "run a scenario (.toml) or SSP (.ssp) with the FMUs", shared, "results",
        "json", "fmus",
    )  # fmt: skip
    p.add_argument("file", help="a scenario (.toml) or SSP (.ssp) file")
    p.set_defaults(func=cmd_run)
    p = _sub(sub, "export-ssp", "write a scenario as an SSP 1.0 package", shared, "fmus")
    p.add_argument("file", help="a scenario (.toml) file")
    p.add_argument("-o", "--output", required=True, help="target .ssp file")
    p.add_argument(
        "--self-contained",
        action="store_true",
        help=SELF_CONTAINED_HELP + " (built into BUILD_DIR/self-contained)",
    )
    p.set_defaults(func=cmd_export_ssp)
    p = _sub(
        sub, "sweep", "a scenario over a parameter grid (batched or FMU on Dask)", shared,
        "results", "json", "fmus",
    )  # fmt: skip
    p.add_argument("file", help="a sweep file: a scenario with a [sweep] table")
    p.add_argument(
        "--mode", choices=("batched", "fmu"), default=None, help="override the file's sweep.mode"
    )
    p.add_argument(
        "--scheduler",
        default=None,
        help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (batched: chunks of the grid; "
        "fmu: one task per point)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="workers of a LocalCluster, at most one per task and at most 64 (fmu mode: "
        "default 2; batched mode: without it or --scheduler the grid runs in-process on every "
        "core)",
    )
    p.set_defaults(func=cmd_sweep)
    return ap


# a negative number as a person writes it: -2, -0.5, -.5, -1e-4, -2.5E+3, -inf
_NEGATIVE = re.compile(r"-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|-inf(inity)?", re.IGNORECASE)


def negatives_joined(argv: list[str]) -> list[str]:
    """``--opt -1e-4`` as ``--opt=-1e-4``: argparse takes a token that starts with "-" for an
    option unless it is a plain decimal (Python 3.10-3.12), so a negative value in scientific
    notation after an option was refused ("expected one argument"). No command takes a
    negative number as a positional argument."""
    out: list[str] = []
    for a in argv:
        prev = out[-1] if out else ""
        if _NEGATIVE.fullmatch(a) and re.fullmatch(r"--[a-z][a-z0-9-]*", prev):
            out[-1] = f"{prev}={a}"
        else:
            out.append(a)
    return out


def main(argv=None) -> int:
    """Run the command line on argv (sys.argv's by default); the exit status: 0, 1 for a run that
    failed, 2 for bad input."""
    typed = list(sys.argv[1:] if argv is None else argv)
    args = parser().parse_args(negatives_joined(typed))
    # the command as typed, for the provenance of what it writes
    args.command = shlex.join(["tethersat", *typed])
    # SIGINT, SIGTERM and SIGHUP (a closed terminal) unwind alike: scratch folders removed,
    # the output folder left INCOMPLETE, its lock released, exit 128 + the signal's number

    def unwind(signum, frame):
        errors.received.append(signum)
        raise errors.Interrupted(signum)

    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, unwind)
    try:
        check_backend()  # TETHERSAT_KERNEL, before anything is computed or written
        return args.func(args)
    except ScenarioError as exc:  # every problem of a file, each with its file and key
        if args.debug:
            raise
        for p in exc.problems:
            print(p, file=sys.stderr)
        print(
            f"{getattr(args, 'file', 'tethersat')}: {len(exc.problems)} problem(s)", file=sys.stderr
        )
        return 2
    except TetherSatError as exc:
        if args.debug:
            raise
        print(f"tethersat: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a path the user gave that cannot be read or written
        if args.debug:
            raise
        where = f": {exc.filename}" if exc.filename else ""
        print(f"tethersat: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"tethersat: interrupted ({signal.Signals(signum).name})", file=sys.stderr)
        return 128 + signum
    except Exception as exc:  # a bug: one line, and the traceback with --debug
        if args.debug:
            raise
        print(
            f"tethersat: internal error: {type(exc).__name__}: {exc} (run again with "
            f"--debug for the traceback, and please report it)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
