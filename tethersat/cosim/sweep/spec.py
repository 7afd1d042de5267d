"""A sweep file: its grid, cases and metrics, checked, and the parameter points it names."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from ...errors import ParameterError, ScenarioError, TetherSatError
from ...fmu.tables import check_declared
from ...limits import MAX_FMU_GRID_POINTS, MAX_GRID_POINTS
from ...model.params import ParamBatch
from ...model.schema import SYSTEM_FIELDS, for_fmu
from ..master import System, check_system, variables
from ..scenario import Scenario, check_physics, from_data, read_toml, tether_params

METRICS = (
    "delta_z_m",
    "delta_y_ratio",
    "routh_discriminant",
    "growth_rate_1_s",
    "critical_length_m",
    "final_pitch_dev_rad",
    "peak_tension_N",
    "min_tension_N",
)


# of a deployment or retrieval (fmu mode: a Reel FMU's law is in the loop): the libration left
# (max |pitch| over the run's last orbit), the peak tension, the least (0: it went slack)
DEPLOY_METRICS = ("final_pitch_dev_rad", "peak_tension_N", "min_tension_N")


LINEAR_METRICS = ("routh_discriminant", "growth_rate_1_s", "critical_length_m")


MODES = ("batched", "fmu")


SWEEP_KEYS = {"mode": str, "metrics": list, "grid": dict, "plot": str, "cases": list}


class Sweep:
    """A sweep file as loaded (``load_sweep``): the scenario, the grid (``component.parameter``
    -> its values, SI), the figures of merit (``metrics``), the mode (``batched`` or ``fmu``),
    the file's path, the plot kind and the named cases. ``points()`` is the grid's product,
    each point a dict; ``scenario_at(point)`` the scenario with that point's values."""

    def __init__(
        self,
        scenario: Scenario,
        grid: dict,
        metrics: list,
        mode: str,
        path: Path,
        plot: str | None = None,
        cases: list[dict] | None = None,
    ):
        self.scenario, self.grid, self.metrics, self.mode = scenario, grid, metrics, mode
        self.path, self.plot = path, plot
        # named parameter sets, one more axis: each {"case": label, "component.parameter": v}
        self.cases = cases or []

    def points(self) -> list[dict]:
        """Every grid point, the first axis slowest (then each case)."""
        keys = list(self.grid)
        grid = [dict(zip(keys, vals)) for vals in itertools.product(*self.grid.values())]
        if not self.cases:
            return grid
        return [{**pt, **case} for pt in grid for case in self.cases]

    @property
    def columns(self) -> list[str]:
        """The keys of a record before the metrics: the grid axes, then the case's label."""
        return list(self.grid) + (["case"] if self.cases else [])

    def scenario_at(self, point: dict) -> Scenario:
        """The scenario at one grid point: its values set on the components they name."""
        comps = []
        for c in self.scenario.system.components:
            params = dict(c.parameters)
            params.update(
                {k.partition(".")[2]: v for k, v in point.items() if k.partition(".")[0] == c.name}
            )
            comps.append(replace(c, parameters=params))
        return replace(self.scenario, system=System(comps, self.scenario.system.connections))


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _axis(where, spec):
    """The axis values, or an error naming the key: a list of finite numbers, or
    {start, stop, num} with finite ends and 1 <= num <= MAX_GRID_POINTS."""
    if isinstance(spec, list) and spec and all(_number(v) for v in spec):
        if len(spec) > MAX_GRID_POINTS:
            return None, f"{where}: {len(spec)} values, at most {MAX_GRID_POINTS} allowed"
        return [float(v) for v in spec], None
    if isinstance(spec, dict) and set(spec) == {"start", "stop", "num"}:
        for k in ("start", "stop"):
            if not _number(spec[k]):
                return None, f"{where}.{k}: must be a finite number, got {spec[k]!r}"
        n = spec["num"]
        if not (isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= MAX_GRID_POINTS):
            return None, f"{where}.num: must be an integer in [1, {MAX_GRID_POINTS}], got {n!r}"
        return [float(v) for v in np.linspace(spec["start"], spec["stop"], n)], None
    return None, (
        f"{where}: expected a list of finite numbers or {{start, stop, num}}, got {spec!r}"
    )


def _in_range(where, v, values) -> str | None:
    """The first grid value outside the variable's declared bounds, as a problem."""
    for x in values:
        try:
            check_declared(v, x, where)
        except ParameterError as exc:
            return str(exc)
    return None


def load_sweep(path, build_dir="build", mode: str | None = None) -> Sweep:
    """Read a sweep file (``mode`` overrides its sweep.mode); ScenarioError lists every
    problem with file and key. Nothing is built: fmu mode builds our FMUs into build_dir when
    it runs (``run_fmu``), batched mode never needs them.

    Args:
        path: the sweep file (.toml).
        build_dir: where our FMUs are built (fmu mode).
        mode: "batched" or "fmu" instead of the file's, or None.

    Returns:
        Sweep: the checked sweep.
    """
    path = Path(path)
    data, text = read_toml(path)
    f = str(path)
    if not isinstance(data.get("sweep"), dict):
        raise ScenarioError([f"{f}: a sweep file needs a [sweep] table"])
    sw = data.pop("sweep")
    problems = []
    for k, v in sw.items():
        if k not in SWEEP_KEYS:
            problems.append(
                f"{f}: sweep: unknown key {k!r} (allowed: {', '.join(sorted(SWEEP_KEYS))})"
            )
        elif not isinstance(v, SWEEP_KEYS[k]):
            problems.append(f"{f}: sweep.{k}: expected {SWEEP_KEYS[k].__name__}, got {v!r}")
    mode = mode or sw.get("mode", "batched")
    if mode not in MODES:
        problems.append(f"{f}: sweep.mode: must be one of {', '.join(MODES)}, got {mode!r}")
    metrics = sw.get("metrics", list(METRICS)) if isinstance(sw.get("metrics", []), list) else []
    for m in metrics:
        if m not in METRICS:
            problems.append(f"{f}: sweep.metrics: unknown {m!r} (known: {', '.join(METRICS)})")
    grid = {}
    raw = sw.get("grid", {}) if isinstance(sw.get("grid", {}), dict) else {}
    if not raw:
        problems.append(f"{f}: sweep.grid: at least one axis is needed")
    try:
        sc = from_data(data, text, path, build_dir, build=False)
    except ScenarioError as exc:
        raise ScenarioError(problems + exc.problems) from None
    names = {c.name: c for c in sc.system.components}
    for key, spec in raw.items():
        where = f"{f}: sweep.grid.{key}"
        inst, _, var = key.partition(".")
        if inst not in names or not var:
            problems.append(f'{where}: expected "component.parameter" of this scenario')
            continue
        v = variables(names[inst]).get(var)
        if v is None or v.causality not in ("parameter", "input"):
            problems.append(f"{where}: {inst} has no parameter {var!r}")
            continue
        values, err = _axis(where, spec)
        if err is None and v.type == "Real":
            err = _in_range(where, v, values)
        if err:
            problems.append(err)
        else:
            grid[key] = values
    n_points = math.prod(len(v) for v in grid.values())
    limit = MAX_GRID_POINTS if mode == "batched" else MAX_FMU_GRID_POINTS
    if n_points > limit:
        problems.append(
            f"{f}: sweep.grid: {n_points:.4g} points "
            f"({' x '.join(str(len(v)) for v in grid.values())}), at most {limit} in {mode} mode"
        )
    if mode == "batched" and sc.tether is None:
        problems.append(f"{f}: sweep.mode: batched needs a TetherSat component")
    cases = _cases(
        problems, f, sc, sw.get("cases", []) if isinstance(sw.get("cases"), list) else []
    )
    if cases and mode == "fmu":
        problems.append(f"{f}: sweep.cases: batched mode only (its linear metrics)")
    if mode == "batched" and set(metrics) & set(DEPLOY_METRICS):
        problems.append(
            f"{f}: sweep.metrics: {', '.join(m for m in metrics if m in DEPLOY_METRICS)} "
            'need the Reel FMU\'s law in the loop: mode = "fmu"'
        )
    if cases and set(metrics) - set(LINEAR_METRICS):
        problems.append(
            f"{f}: sweep.cases: only with the linear metrics ({', '.join(LINEAR_METRICS)})"
        )
    if problems:
        raise ScenarioError(problems)
    return Sweep(sc, grid, metrics, mode, path, sw.get("plot"), cases)


def _cases(problems, f, sc, raw) -> list[dict]:
    """[[sweep.cases]]: each a label and parameters ("component.parameter" = value), checked
    as the scenario's own parameters are."""

    cases, labels = [], set()
    for j, case in enumerate(raw):
        where = f"{f}: sweep.cases[{j}]"
        if not isinstance(case, dict) or not isinstance(case.get("label"), str):
            problems.append(f"{where}: expected a table with a label, got {case!r}")
            continue
        if case["label"] in labels:
            problems.append(f"{where}.label: {case['label']!r} is used twice")
        labels.add(case["label"])
        names = {c.name for c in sc.system.components}
        params = {k: v for k, v in case.items() if k != "label"}
        bad = [k for k in params if k.partition(".")[0] not in names or not k.partition(".")[2]]
        if bad:
            problems.append(f'{where}: {bad[0]!r}: expected "component.parameter" of this scenario')
            continue
        comps = []
        for c in sc.system.components:
            mine = {
                k.partition(".")[2]: v for k, v in params.items() if k.partition(".")[0] == c.name
            }
            comps.append(replace(c, parameters={**c.parameters, **mine}))
        system = System(comps, sc.system.connections)
        found = check_system(system, where, own=set(sc.fmu_names) - {None})
        found += check_physics(where, system, sc.fmu_names)
        if found:
            problems += found
            continue
        cases.append({"case": case["label"], **params})
    return cases


def _direct_fields(sweep: Sweep) -> dict[str, str] | None:
    """grid key -> SystemParams field when every axis is a TetherSat parameter that is one
    (and no connection overrides it): then a point is the base parameters with those fields
    changed, validated by SystemParams alone; None when the general path is needed."""

    tether = sweep.scenario.tether
    if any(k.partition(".")[0] == tether for case in sweep.cases for k in case):
        return None  # a case sets the tether's parameters too
    fed = {c.dst_var for c in sweep.scenario.system.connections if c.dst == tether}
    fields = {name: p.name for p, name, _ in for_fmu("TetherSat") if p.name in SYSTEM_FIELDS}
    out = {}
    for key in sweep.grid:
        inst, _, var = key.partition(".")
        if inst != tether or var not in fields or var in fed:
            return None
        out[key] = fields[var]
    return out


def params_of(sweep: Sweep, points):
    """(the parameters of every grid point, a ParamBatch or a list of SystemParams; the set of
    their dy0 [m])."""

    direct = _direct_fields(sweep)
    if direct is not None:  # the fast path: one validated batch, 40,000 points in ~10 ms
        base, dy0 = tether_params(sweep.scenario)
        by_field = {f: k.partition(".")[2] for k, f in direct.items()}
        fields_ = {f: getattr(base, f) for f in SYSTEM_FIELDS}
        for key, f in direct.items():
            fields_[f] = np.array([pt[key] for pt in points], dtype=float)
        try:
            return ParamBatch(**fields_), {dy0}
        except ParameterError as exc:  # in the FMU variable's terms, as the general path
            named = exc.renamed(by_field[exc.name]) if exc.name in by_field else exc
            pt = points[exc.index] if exc.index is not None else "?"
            raise ScenarioError([f"{sweep.path}: grid point {pt}: {named}"]) from exc
    out = []
    for pt in points:
        try:
            out.append(tether_params(sweep.scenario_at(pt)))
        except TetherSatError as exc:
            raise ScenarioError([f"{sweep.path}: grid point {pt}: {exc}"]) from exc
    return [p for p, _ in out], {d for _, d in out}
