"""Scenario files (TOML): FMUs, parameters, connections, experiment, records, plots.

    name = "default"
    description = "..."
    [experiment]
    stop_orbits = 11          # or stop_s; orbits of the reference orbit R0
    step_s = 10.0             # communication step
    algorithm = "gauss-seidel"   # or "jacobi"
    output_every = 1          # record every n-th communication point
    [components.tether]
    fmu = "TetherSat"         # one of ours (built into the build folder) or a path to a .fmu
    parameters = { l_u = 100e3, m = 500.0 }
    connections = [["orbit.e", "tether.e"]]     # top level, before the tables
    record = ["tether.pitch"]                   # top level too
    [[plots]]
    kind = "time"             # time | phase | spectrum
    variables = ["tether.pitch"]

``load`` reports every problem at once, each with the file and the key.
"""

from __future__ import annotations

import difflib
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

from ..analysis.paper_figures import VERDICTS
from ..constants import PAPER_R0_M
from ..errors import FMUError, ParameterError, ScenarioError, TetherSatError, number_text
from ..fmu.build import build_fmu, carries_runtime, source_files
from ..fmu.models.base import check_values, default_values, params_from_values
from ..fmu.models.reel import reel_law as law_of
from ..fmu.tables import FMU_NAMES, SPECS
from ..integrate import aot
from ..integrate.propagator import steps_per_advance
from ..limits import MAX_ORBITS, MAX_POINTS_PER_RUN, MAX_SCENARIO_BYTES
from ..model.epoch import parse_epoch
from ..model.frame import orbit_rate_rad_s
from ..model.schema import BY_NAME, DISPLAY_UNITS, PARAMS, check_range, for_fmu
from .archive import archive_problem, file_problem
from .master import ALGORITHMS, Component, Connection, System, check_system, variables

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

TOP_KEYS = {
    "name": str,
    "description": str,
    "experiment": dict,
    "components": dict,
    "connections": list,
    "record": list,
    "plots": list,
    "paper_figure": str,  # the paper's figure the scenario's case is (its report compares)
}
EXPERIMENT_KEYS = {
    "stop_orbits": (int, float),
    "stop_s": (int, float),
    "step_s": (int, float),
    "algorithm": str,
    "output_every": int,
    "orbit_radius_m": (int, float),
    "order": list,  # Gauss-Seidel's stepping order (default: sources before receivers)
}
COMPONENT_KEYS = {"fmu": str, "parameters": dict}
PLOT_KEYS = {
    "kind": str,
    "variables": list,
    "title": str,
    "units": str,  # "display" (deg, km: the default) or "si"
    "relative_to": str,  # time plots: "equilibrium" or "start"
    "max_frequency_omega": (int, float),  # spectra: the x axis's end [omega]
    "phases": str,  # time plots: a variable whose values mark phases (the Reel's phase)
}
MAX_FREQUENCY_OMEGA = 4.0  # spectra's default x range: the paper's peaks lie in 0-4 omega
PLOT_CHOICES = {"units": ("display", "si"), "relative_to": ("equilibrium", "start")}
PLOT_KINDS = ("time", "phase", "spectrum", "shape")  # shape: a massive tether's nodes


@dataclass
class Scenario:
    """A checked scenario: its file and name, the system, the stop time and output step [s], the
    master's algorithm, the variables recorded, the plots and which of our FMUs each component
    is."""

    path: Path
    """The scenario file."""
    name: str
    """Its name (the file's stem): the results folder's."""
    description: str
    """What the scenario is, in words."""
    system: System
    """The components and connections."""
    stop_s: float
    """The stop time [s]."""
    step_s: float
    """The communication step [s]."""
    algorithm: str
    """The master's algorithm (gauss-seidel or jacobi)."""
    output_every: int
    """Rows recorded every this many communication steps."""
    record: list
    """The variables recorded (component.variable)."""
    plots: list
    """The report's plots."""
    fmu_names: dict = field(default_factory=dict)
    """Component -> our FMU name (or None)."""
    text: str = ""
    """The file's text, for the provenance."""
    order: list | None = None
    """Gauss-Seidel's stepping order, when not sources first."""
    paper_figure: str | None = None
    """The paper's figure whose case this is (tethersat.analysis.paper_figures.VERDICTS): the
    report quotes it and says whether the run agrees."""

    def component(self, name):
        """The component named ``name`` of the scenario's system."""
        return self.system.component(name)

    @property
    def tether(self) -> str | None:
        """The TetherSat component analysed in the summary (the first one)."""
        return next((n for n, f in self.fmu_names.items() if f == "TetherSat"), None)

    @property
    def reel(self) -> str | None:
        """The Reel component (the first one), whose phases the plots mark."""
        return next((n for n, f in self.fmu_names.items() if f == "Reel"), None)


def _is(value, types) -> bool:
    """isinstance, except that a bool is not a number here."""
    types = types if isinstance(types, tuple) else (types,)
    return isinstance(value, types) and not (isinstance(value, bool) and bool not in types)


def did_you_mean(name: str, known) -> str:
    """' (did you mean 'x'?)' for the closest known name, or ''."""
    close = difflib.get_close_matches(str(name), list(known), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _typed(problems, where, table, spec, required=()):
    for k, v in table.items():
        if k not in spec:
            problems.append(
                f"{where}: unknown key {k!r}{did_you_mean(k, spec)} (allowed: "
                f"{', '.join(sorted(spec))})"
            )
        elif not _is(v, spec[k]):
            t = spec[k] if isinstance(spec[k], tuple) else (spec[k],)
            problems.append(f"{where}.{k}: expected {'/'.join(x.__name__ for x in t)}, got {v!r}")
    for k in required:
        if k not in table:
            problems.append(f"{where}: missing key {k!r}")


def name_problem(name) -> str | None:
    """Why a scenario's name (TOML ``name``, an SSD's ``name``) cannot name its output folder
    results/<name>, or None: a plain name of printable characters, not a path, not hidden."""
    if not isinstance(name, str):
        return None  # reported as a wrong type
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        return f"must not contain control characters (it names results/<name>), got {name!r}"
    if Path(name).name != name or name in ("", ".", "..") or name.startswith(".") or "\\" in name:
        return (
            f"must be a plain name (it names the output folder results/<name>), not a path, "
            f"got {name!r}"
        )
    if len(name) > 100:
        return f"must be at most 100 characters (it names results/<name>), got {len(name)}"
    return None


def ensure_built(build_dir: Path, names, self_contained: bool | None = None) -> dict:
    """Our FMUs in build_dir, built when missing or older than their sources; says so on
    stderr, since it writes into the build folder (``--build-dir``, default ./build).

    ``self_contained``: True or False, FMUs of that kind (carrying their runtime or not),
    rebuilt when they are of the other; None (a run), either kind, rebuilt as it was."""

    build_dir = Path(build_dir)
    if build_dir.exists() and not build_dir.is_dir():
        raise FMUError(f"--build-dir {build_dir}: is a file, not a folder")
    newest = max(p.stat().st_mtime for p in source_files())
    aot.ensure()  # the compiled kernel without numba in the process (TetherSat, the verdict)
    out = {}
    for n in names:
        p = build_dir / f"{n}.fmu"
        broken = p.exists() and archive_problem(p)
        has = bool(p.exists() and not broken and carries_runtime(p))
        want = has if self_contained is None else self_contained
        if not p.exists():
            why = "not built yet"
        elif broken:
            why = f"unreadable: {broken}"
        elif has != want:
            why = "not self-contained" if want else "self-contained"
        elif p.stat().st_mtime < newest:
            why = "older than its sources"
        else:
            why = ""
        if why:
            print(f"tethersat: building {p} ({why})", file=sys.stderr)
            build_fmu(n, build_dir, want)
        out[n] = p
    return out


def _var_ref(problems, where, ref):
    if not isinstance(ref, str) or ref.count(".") < 1:
        problems.append(f'{where}: expected "component.variable", got {ref!r}')
        return None
    inst, _, var = ref.partition(".")
    return inst, var


def read_toml(path) -> tuple[dict, str]:
    """The parsed TOML file and its text; ScenarioError naming the file when it cannot be."""
    path = Path(path)
    bad = file_problem(path, MAX_SCENARIO_BYTES)  # never a FIFO, a device or a huge file
    if bad:
        raise ScenarioError([bad])
    try:
        text = path.read_text()
        return tomllib.loads(text), text
    except FileNotFoundError:
        raise ScenarioError([f"{path}: no such file"]) from None
    except IsADirectoryError:
        raise ScenarioError([f"{path}: is a folder, not a scenario file"]) from None
    except UnicodeDecodeError as exc:
        raise ScenarioError([f"{path}: not a text file (not UTF-8 at byte {exc.start})"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError([f"{path}: not valid TOML: {exc}"]) from None


def load(path, build_dir="build", build=True, self_contained=None) -> Scenario:
    """Read and check a scenario; raises ScenarioError listing every problem.

    Args:
        path: the scenario file (.toml).
        build_dir: where our FMUs are, or are built.
        build: build our FMUs the scenario uses when they are missing or out of date.
        self_contained: those FMUs carry their runtime (``tethersat build --self-contained``)
            or not; None: either (``ensure_built``).

    Returns:
        Scenario: the checked scenario.
    """
    data, text = read_toml(path)
    return from_data(data, text, path, build_dir, build, self_contained)


def from_data(
    data: dict, text: str, path, build_dir="build", build=True, self_contained=None
) -> Scenario:
    """Check a parsed scenario (see ``load``): every problem at once, each with its key."""
    path = Path(path)
    f = str(path)
    problems: list[str] = []
    _typed(problems, f, data, TOP_KEYS, required=("experiment", "components"))
    exp = data.get("experiment", {}) if isinstance(data.get("experiment"), dict) else {}
    _typed(problems, f"{f}: experiment", exp, EXPERIMENT_KEYS, required=("step_s",))
    name = data.get("name", path.stem)
    bad_name = name_problem(name)
    if bad_name:
        problems.append(f"{f}: name: {bad_name}")
    components, fmu_names = _components(problems, f, path, data, build_dir, build, self_contained)
    system = System(components, _connections(problems, f, data))
    # every problem at once: the system's own checks run whatever else is wrong in the file
    # (they see only the components and connections that could be read)
    if components:
        ours = {n for n, fmu in fmu_names.items() if fmu is not None}
        problems += [
            p.replace("system: ", f"{f}: ") for p in check_system(system, "system", own=ours)
        ]
        problems += check_physics(f, system, fmu_names)
    record = [
        ref
        for j, ref in enumerate(_list(data, "record"))
        if _var_ref(problems, f"{f}: record[{j}]", ref)
    ]
    plots = _plots(problems, f, data)
    stop_s, step_s, algorithm, output_every = _experiment(problems, f, exp, system, fmu_names)
    by_name = {c.name: c for c in components}
    order = exp.get("order")
    if isinstance(order, list) and sorted(map(str, order)) != sorted(by_name):
        problems.append(
            f"{f}: experiment.order: must name every component once "
            f"({', '.join(by_name)}), got {order!r}"
        )
    for ref in record:
        if ref.partition(".")[0] not in by_name:
            problems.append(f"{f}: record: no component {ref.partition('.')[0]!r} in {ref!r}")
    for j, pl in enumerate(plots):  # a plotted variable is recorded: it must exist and be Real
        for ref in pl.get("variables", []) if isinstance(pl.get("variables"), list) else []:
            inst, _, var = str(ref).partition(".")
            try:
                v = variables(by_name[inst]).get(var) if inst in by_name else None
            except Exception:  # an unreadable FMU: reported with its component already
                continue
            if v is None or v.type != "Real":
                problems.append(
                    f"{f}: plots[{j}].variables: {ref!r} is no Real variable of this scenario"
                )
    figure = data.get("paper_figure")
    if isinstance(figure, str) and figure not in VERDICTS:
        problems.append(
            f"{f}: paper_figure must be one of {', '.join(VERDICTS)} (the paper's figures one "
            f"run of one case reproduces), got {figure!r}"
        )
    elif isinstance(figure, str) and "TetherSat" not in fmu_names.values():
        problems.append(f"{f}: paper_figure: the scenario has no TetherSat component to compare")
    if problems:
        raise ScenarioError(problems)
    return Scenario(
        path,
        name,
        data.get("description", ""),
        system,
        stop_s,
        step_s,
        algorithm,
        output_every,
        record,
        plots,
        fmu_names,
        text,
        list(order) if isinstance(order, list) else None,
        figure if isinstance(figure, str) else None,
    )


def _list(data: dict, key: str) -> list:
    return data.get(key, []) if isinstance(data.get(key), list) else []


def _components(problems, f, path: Path, data, build_dir, build, self_contained=None):
    """The components (our FMUs built when needed, or .fmu files beside the scenario)."""
    comps = data.get("components", {}) if isinstance(data.get("components"), dict) else {}
    if not comps:
        problems.append(f"{f}: components: at least one component is needed")
    fmu_names: dict[str, str | None] = {}
    components: list[Component] = []
    ours = sorted(
        {str(c["fmu"]) for c in comps.values() if isinstance(c, dict) and c.get("fmu") in FMU_NAMES}
    )
    built = {}
    if ours and build:
        try:
            built = ensure_built(Path(build_dir), ours, self_contained)
        except TetherSatError as exc:
            problems.append(f"{f}: building {', '.join(ours)}: {exc}")
    for cname, c in comps.items():
        where = f"{f}: components.{cname}"
        if not isinstance(c, dict):
            problems.append(f"{where}: expected a table, got {c!r}")
            continue
        _typed(problems, where, c, COMPONENT_KEYS, required=("fmu",))
        fmu = c.get("fmu")
        if not isinstance(fmu, str):
            continue
        if fmu in FMU_NAMES:
            fpath = built.get(fmu, Path(build_dir) / f"{fmu}.fmu")
            fmu_names[cname] = fmu
        else:
            fpath = (path.parent / fmu).resolve()
            fmu_names[cname] = None
            if fpath.suffix != ".fmu" or not fpath.is_file():
                problems.append(
                    f"{where}.fmu: {fmu!r} is neither one of {', '.join(FMU_NAMES)} "
                    f"nor an existing .fmu file"
                )
                continue
            bad = archive_problem(fpath)
            if bad:
                problems.append(f"{where}.fmu: {bad}")
                continue
        params = c.get("parameters", {}) if isinstance(c.get("parameters"), dict) else {}
        components.append(Component(cname, fpath, dict(params), fmu_names[cname]))
    return components, fmu_names


def _connections(problems, f, data) -> list[Connection]:
    connections = []
    for j, pair in enumerate(_list(data, "connections")):
        where = f"{f}: connections[{j}]"
        if not (isinstance(pair, list) and len(pair) == 2):
            problems.append(f'{where}: expected ["src.output", "dst.input"], got {pair!r}')
            continue
        a, b = _var_ref(problems, where, pair[0]), _var_ref(problems, where, pair[1])
        if a and b:
            connections.append(Connection(a[0], a[1], b[0], b[1]))
    return connections


def _plots(problems, f, data) -> list[dict]:
    plots = []
    for j, pl in enumerate(_list(data, "plots")):
        where = f"{f}: plots[{j}]"
        if not isinstance(pl, dict):
            problems.append(f"{where}: expected a table, got {pl!r}")
            continue
        _typed(problems, where, pl, PLOT_KEYS, required=("kind",))
        if pl.get("kind") not in PLOT_KINDS:
            problems.append(
                f"{where}.kind: must be one of {', '.join(PLOT_KINDS)}, got {pl.get('kind')!r}"
            )
        for key, allowed in PLOT_CHOICES.items():
            if key in pl and pl[key] not in allowed:
                problems.append(
                    f"{where}.{key}: must be one of {', '.join(allowed)}, got {pl[key]!r}"
                )
        fmax = pl.get("max_frequency_omega", MAX_FREQUENCY_OMEGA)
        if _is(fmax, (int, float)) and not 0.0 < fmax <= 100.0:
            problems.append(f"{where}.max_frequency_omega: must be in (0, 100], got {fmax!r}")
        plots.append(pl)
    return plots


def _experiment(problems, f, exp, system, fmu_names) -> tuple[float, float, str, int]:
    """The stop time, the communication step (bounded work), the algorithm, output_every."""
    stop_s = stop_time(problems, f, exp, system.components)
    step_s = exp.get("step_s", 10.0)
    if isinstance(step_s, (int, float)) and not (0 < step_s and math.isfinite(step_s)):
        problems.append(f"{f}: experiment.step_s: must be > 0 s, got {step_s!r}")
    elif isinstance(step_s, (int, float)) and stop_s > 0 and stop_s / step_s > MAX_POINTS_PER_RUN:
        problems.append(
            f"{f}: experiment.step_s: {step_s!r} s gives {stop_s / step_s:.3g} "
            f"communication steps to {stop_s:g} s, more than {MAX_POINTS_PER_RUN}: "
            f"must be >= {stop_s / MAX_POINTS_PER_RUN:g} s"
        )
    elif isinstance(step_s, (int, float)) and not problems:
        problems += check_step_bounds(f, system, fmu_names, float(step_s))
    algorithm = exp.get("algorithm", "gauss-seidel")
    if algorithm not in ALGORITHMS:
        problems.append(
            f"{f}: experiment.algorithm: must be one of {', '.join(ALGORITHMS)}, got {algorithm!r}"
        )
    output_every = exp.get("output_every", 1)
    if isinstance(output_every, int) and output_every < 1:
        problems.append(f"{f}: experiment.output_every: must be >= 1, got {output_every!r}")
    step = float(step_s) if isinstance(step_s, (int, float)) else 0.0
    return float(stop_s), step, algorithm, output_every


def stop_time(problems, f, exp, components) -> float:
    """The stop time [s]: stop_s, or stop_orbits of the reference circle; at most MAX_ORBITS
    orbits either way (bounded work, the same as `tethersat simulate`)."""
    has_o, has_s = "stop_orbits" in exp, "stop_s" in exp
    if has_o == has_s:
        problems.append(f"{f}: experiment: give exactly one of stop_orbits and stop_s")
        return 0.0
    r0s = {
        c.parameters["R0"]
        for c in components
        if isinstance(c.parameters.get("R0"), (int, float))  # others: reported by their check
    }
    r0 = exp.get("orbit_radius_m", r0s.pop() if len(r0s) == 1 else PAPER_R0_M)
    if len(r0s) > 1 and "orbit_radius_m" not in exp:
        problems.append(f"{f}: experiment: components disagree on R0; set orbit_radius_m")
    if not isinstance(r0, (int, float)) or not r0 > 0:
        return 0.0
    period = 2.0 * math.pi / orbit_rate_rad_s(r0)
    key, v = ("stop_s", exp["stop_s"]) if has_s else ("stop_orbits", exp["stop_orbits"])
    if not isinstance(v, (int, float)):
        return 0.0  # its type is reported by the key table
    scale, unit = (1.0, "s") if has_s else (period, "")
    try:
        check_range(
            f"{f}: experiment.{key}", v, 0.0, MAX_ORBITS * period / scale, low_open=True, unit=unit
        )
    except ParameterError as exc:
        problems.append(f"{exc} (at most {MAX_ORBITS:g} orbits)")
        return 0.0
    return float(v) * scale


def check_physics(f, system, fmu_names) -> list[str]:
    """Our FMUs' own checks of their parameters (the same rules as the CLI and the FMU)."""

    problems = []
    for c in system.components:
        name = fmu_names.get(c.name)
        if name is None:
            continue
        where = f"{f}: components.{c.name}.parameters"
        values = {**default_values(SPECS[name]), **c.parameters}
        ranges = []  # each value by its own range first, every one reported
        for p, var, _ in for_fmu(name):
            if var in c.parameters and p.type != "Boolean":
                try:
                    p.check(values[var], name=var)
                except ParameterError as exc:
                    ranges.append(f"{where}: {exc}{unit_hint(p, values[var])}")
        problems += ranges
        if ranges:
            continue
        try:  # then the rules across values (a tether too long for the orbit, ...)
            check_values(name, values)
        except (TetherSatError, ValueError) as exc:
            problems.append(f"{where}: {exc}")
    return problems + _epochs_agree(f, system, fmu_names) + _one_earth(f, system, fmu_names)


def _one_earth(f, system, fmu_names) -> list[str]:
    """The Orbits' ground tracks and the tethers' winds turn with one Earth: every Omega_E of
    the system the same."""

    default = BY_NAME["earth_rate_rad_s"].default
    rates = {
        c.name: c.parameters.get("Omega_E", default)
        for c in system.components
        if fmu_names.get(c.name) in ("Orbit", "TetherSat")
    }
    if len(set(rates.values())) <= 1:
        return []
    each = ", ".join(f"{n}.Omega_E = {r!r}" for n, r in rates.items())
    return [
        f"{f}: one Earth rate for the whole system: the orbit's ground track and the tether's "
        f"wind must use the same Omega_E, got {each} rad/s (the paper's figures use 7.3e-5, "
        "WGS-84's is 7.292115e-5)"
    ]


def _epochs_agree(f, system, fmu_names) -> list[str]:
    """An Orbit that feeds an Atmosphere its ground point must count time from the same epoch:
    otherwise the atmosphere's sun and the orbit's Earth disagree."""

    default = BY_NAME["epoch"].default
    problems = []
    for con in system.connections:
        if (fmu_names.get(con.src), fmu_names.get(con.dst)) != ("Orbit", "Atmosphere"):
            continue
        ea = system.component(con.src).parameters.get("epoch", default)
        eb = system.component(con.dst).parameters.get("epoch", default)
        try:
            same = parse_epoch(ea) == parse_epoch(eb)
        except (TetherSatError, ValueError):
            continue  # reported with the parameter itself
        if not same:
            problems.append(
                f"{f}: {con}: the orbit's epoch {ea!r} and the atmosphere's epoch {eb!r} "
                f"must be the same time"
            )
            break
    return problems


def unit_hint(p, value) -> str:
    """A hint when an out-of-range value would fit in the parameter's display unit (degrees
    for an angle in rad, km for a length in m): ' (90 looks like deg: 90 deg = 1.570796 rad)'."""
    if p.display_unit is None or not isinstance(value, (int, float)) or isinstance(value, bool):
        return ""
    si = value / DISPLAY_UNITS[p.display_unit][1]
    lo = -math.inf if p.min is None else p.min
    hi = math.inf if p.max is None else p.max
    if (si > lo or (si == lo and not p.min_open)) and si <= hi:
        unit = p.display_unit
        return f" ({value!r} looks like {unit}: {value!r} {unit} = {number_text(si)} {p.unit})"
    return ""


def check_step_bounds(f, system, fmu_names, step_s: float) -> list[str]:
    """The communication step against each TetherSat's internal step, by the FMU's own rule
    (at most MAX_STEPS_PER_ADVANCE RK4 steps per doStep)."""

    internal = BY_NAME["internal_step_s"]
    problems = []
    for c in system.components:
        if fmu_names.get(c.name) != "TetherSat":
            continue
        h = c.parameters.get(internal.fmu["TetherSat"][0], internal.default)
        try:
            internal.check(h)
        except TetherSatError:
            continue  # reported with the parameters
        try:
            steps_per_advance(step_s, float(h))
        except TetherSatError as exc:
            problems.append(f"{f}: experiment.step_s with components.{c.name}: {exc}")
    return problems


def reel_law(sc: Scenario):
    """The Reel component's law as tethersat.model.reel.TensionLaw, with the tether's reel limits
    (None without a Reel): the in-process twin of the coupled Reel and TetherSat FMUs."""

    if sc.reel is None:
        return None
    values = {v.name: v.start for v in SPECS["Reel"]} | sc.component(sc.reel).parameters
    tether = {v.name: v.start for v in SPECS["TetherSat"]}
    if sc.tether is not None:
        tether |= sc.component(sc.tether).parameters
    return law_of(values, tether)


def tether_params(sc: Scenario):
    """SystemParams of the scenario's TetherSat component: its parameters (FMU defaults where
    not set) and the e, i it receives from a connected Orbit (that Orbit's e0, i0: the schema
    maps the one to the other), and its dy0 [m]."""

    name = sc.tether
    if name is None:
        return None
    values = {**default_values(SPECS["TetherSat"]), **sc.component(name).parameters}
    for con in sc.system.connections:
        if con.dst != name or sc.fmu_names.get(con.src) != "Orbit":
            continue
        for p in PARAMS:  # an Orbit output that repeats its parameter (e <- e0, i <- i0)
            if (
                p.fmu.get("TetherSat", ("",))[0] == con.dst_var
                and "Orbit" in p.fmu
                and con.src_var == con.dst_var
            ):
                orbit_name = p.fmu["Orbit"][0]
                values[con.dst_var] = sc.component(con.src).parameters.get(orbit_name, p.default)
    return params_from_values(values), float(values["dy0"])
