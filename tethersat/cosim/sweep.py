"""Sweeps: a scenario plus a grid over any of its parameters.

A sweep file is a scenario file with one more table:

    [sweep]
    mode = "batched"          # batched: the core, every grid point in one array pass
                              # fmu: one co-simulation per point, spread over a Dask cluster
    metrics = ["delta_y_ratio"]
    [sweep.grid]
    "tether.l_u" = { start = 55e3, stop = 105e3, num = 11 }    # or a list of values
    "tether.m" = [500.0, 1000.0]

The grid is the product of its axes, in file order. Figures of merit: ``delta_z_m`` (max
|z - z(0)| over the run [m], Fig. 9), ``delta_y_ratio`` (Delta y_e with the point's e over
Delta y with e = 0, Fig. 5), ``routh_discriminant`` and ``growth_rate_1_s`` (the linear
analysis of the circular equatorial case, Eq. 12), and for deployment and retrieval (fmu mode,
where a Reel FMU's law closes the loop) ``final_pitch_dev_rad`` (max |pitch| over the last
orbit), ``peak_tension_N`` and ``min_tension_N``.

In batched mode the scenario's TetherSat component (with the e and i it receives from an Orbit
component) defines the physics, integrated by the core with the embedded atmosphere; in fmu mode
the scenario runs as it is, FMUs and couplings included.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
import json
import math
import re
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.figures import delta_y_e
from ..analysis.stability import critical_length_m, linear_analyses
from ..errors import ParameterError, ScenarioError, SimulationError, TetherSatError
from ..files.provenance import header_lines, provenance, scenario_file
from ..files.record import column_header, split_key, unit_key
from ..files.scratch import scratch
from ..fmu.tables import check_declared
from ..integrate import backend
from ..integrate.batch import simulate_batch
from ..limits import MAX_FMU_GRID_POINTS, MAX_GRID_POINTS
from ..model.atmosphere import default_us76
from ..model.params import ParamBatch
from ..model.reel import ReelProfile
from ..model.schema import BY_NAME, SYSTEM_FIELDS, for_fmu
from .master import System, check_system, variables
from .plots import sweep_plots
from .report import write_sweep_report
from .run import column_units, run_provenance, scenario_atmosphere, simulate_scenario, tether_run
from .scenario import Scenario, check_physics, ensure_built, from_data, read_toml, tether_params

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
    it runs (``run_fmu``), batched mode never needs them."""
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


# --- batched: the core -----------------------------------------------------------------------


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


def _params_of(sweep: Sweep, points):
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


DASK_CHUNK_POINTS = 250  # points per Dask task in batched mode (one compiled pass each)


def batch_chunk(ps, kw) -> tuple:
    """On a worker: one compiled batched pass over ps; (delta_z_m, delta_y_e, steps)."""

    run = simulate_batch(ps, **kw)
    return run.delta_z_m, run.delta_y_e, run.trajectory_steps


def _batched_runs(ps, kw, progress, scheduler, workers, client, reels=None):
    """(delta_z_m, delta_y_e, trajectory steps) of every point: one in-process pass on all
    cores, or chunks of DASK_CHUNK_POINTS on a Dask cluster when one is asked for. ``reels``:
    each point's tethersat.model.reel.ReelProfile (or None)."""

    if scheduler is None and workers is None and client is None:
        run = simulate_batch(ps, progress=progress, reels=reels, **kw)
        return run.delta_z_m, run.delta_y_e, run.trajectory_steps
    from dask.distributed import as_completed  # deferred: 0.4 s, Dask runs only

    starts = list(range(0, len(ps), DASK_CHUNK_POINTS))
    parts: dict[int, tuple] = {}
    with dask_client(scheduler, workers, client) as cl:
        futures = {
            cl.submit(
                batch_chunk,
                ps[a : a + DASK_CHUNK_POINTS],
                {**kw, "reels": None if reels is None else reels[a : a + DASK_CHUNK_POINTS]},
                pure=False,
            ): a
            for a in starts
        }
        for done, fut in enumerate(as_completed(futures), start=1):
            a = futures[fut]
            try:
                parts[a] = fut.result()
            except SimulationError as exc:  # the index within the chunk -> within the grid
                raise SimulationError(
                    str(exc), index=None if exc.index is None else a + exc.index
                ) from exc
            if progress is not None:
                progress(done, len(starts))
    ordered = [parts[a] for a in starts]
    return (
        np.concatenate([p[0] for p in ordered]),
        np.concatenate([p[1] for p in ordered]),
        sum(p[2] for p in ordered),
    )


def run_batched(
    sweep: Sweep, progress=None, scheduler=None, workers=None, client=None
) -> list[dict]:
    """Every grid point by the compiled batched core (see the module docstring): in-process on
    all cores, or in chunks over a Dask cluster (``client``, ``scheduler`` or a LocalCluster
    of ``workers``)."""
    points = sweep.points()
    ps, dy0s = _params_of(sweep, points)
    if len(dy0s) != 1:
        raise ScenarioError([f"{sweep.path}: batched mode needs one dy0 for all points"])
    dy0 = dy0s.pop()
    sc = sweep.scenario
    step = BY_NAME["internal_step_s"]
    internal = float(sc.component(sc.tether).parameters.get(step.fmu["TetherSat"][0], step.default))
    out: dict[str, Any] = {}
    if {"delta_z_m", "delta_y_ratio"} & set(sweep.metrics):
        ps = list(ps)  # the simulations take SystemParams
        if scenario_atmosphere(sc, ps[0]) is not default_us76():
            raise ScenarioError(
                [
                    f"{sweep.path}: batched mode simulates in US76 only; run delta_z_m and "
                    f"delta_y_ratio in another atmosphere with --mode fmu"
                ]
            )
        kw = dict(
            duration_s=sc.stop_s,
            output_step_s=sc.step_s,
            internal_step_s=internal,
            perturbation_m=dy0,
        )
        where_ = (scheduler, workers, client)
        reels = _reels_of(sweep, points)
        try:
            dz, dye, steps = _batched_runs(ps, kw, progress, *where_, reels=reels)
            if "delta_y_ratio" in sweep.metrics:
                circ = [p.with_(eccentricity=0.0) for p in ps]
                out["delta_y_ratio"] = dye / _batched_runs(circ, kw, None, *where_, reels)[1]
        except SimulationError as exc:  # name the grid point, not only its index
            j = exc.index
            where = f"grid point {points[j]}" if j is not None else "a grid point"
            raise ScenarioError([f"{sweep.path}: {where}: {exc}"]) from exc
        out["delta_z_m"] = dz
        out["_trajectory_steps"] = steps
    if set(LINEAR_METRICS) & set(sweep.metrics):
        out.update(_linear_metrics(sweep, points, ps))
    columns = [np.asarray(out[m], dtype=float).tolist() for m in sweep.metrics]
    for pt, row in zip(points, zip(*columns)):  # the records: each point with its metrics
        pt.update(zip(sweep.metrics, row))
    return points


def _reels_of(sweep: Sweep, points) -> list | None:
    """Each point's reel, held over the run (the tether's reel_rate with its max_reel_rate and
    min_length), or None when no point moves its tether."""

    tether = sweep.scenario.tether
    out = []
    for pt in points:
        v = sweep.scenario_at(pt).component(tether).parameters
        rate = float(v.get("reel_rate", 0.0))
        top = float(v.get("max_reel_rate", BY_NAME["max_reel_rate_m_s"].default))
        low = float(v.get("min_length", BY_NAME["min_length_m"].default))
        out.append(ReelProfile(rate_m_s=rate, max_rate_m_s=top, min_length_m=low) if rate else None)
    return out if any(out) else None


def _subset(ps, idx: list[int]):
    """These points of a ParamBatch (as a batch) or of a list."""

    if isinstance(ps, ParamBatch):
        if len(idx) == len(ps):
            return ps
        return ps.with_(**{f: getattr(ps, f)[idx] for f in SYSTEM_FIELDS})
    return [ps[j] for j in idx]


def _linear_metrics(sweep: Sweep, points, ps) -> dict:
    """The linear metrics of every point, each in its own atmosphere (the scenario's, or its
    case's: tethersat.cosim.run.scenario_atmosphere), all points of one atmosphere at once."""

    groups: dict[str, list[int]] = {}
    if sweep.cases:
        for j, pt in enumerate(points):
            groups.setdefault(str(pt["case"]), []).append(j)
    else:
        groups[""] = list(range(len(points)))
    n = len(points)
    out = {m: np.full(n, np.nan) for m in LINEAR_METRICS}
    for idx in groups.values():
        pt = points[idx[0]]
        atm = scenario_atmosphere(sweep.scenario_at(pt), ps[idx[0]])
        if {"routh_discriminant", "growth_rate_1_s"} & set(sweep.metrics):
            la = linear_analyses(_subset(ps, idx), atm)
            out["routh_discriminant"][idx] = la.routh
            out["growth_rate_1_s"][idx] = la.growth_rate_1_s
        if "critical_length_m" in sweep.metrics:
            for j in idx:
                try:
                    out["critical_length_m"][j] = critical_length_m(ps[j], atm)
                except SimulationError:  # R keeps one sign: no critical length (NaN)
                    pass
    return out


# --- fmu: co-simulations on Dask --------------------------------------------------------------


def fmu_point_metrics(sc: Scenario, metrics, blobs) -> dict:
    """One grid point as co-simulations (with a circular twin for delta_y_ratio). ``blobs``
    (file name -> bytes) are the FMU files when they travel with the task: written into a
    scratch folder of this task, removed when it ends."""
    if blobs is None:
        return _point_metrics(sc, metrics)
    with scratch("worker") as d:
        for name, data in blobs.items():
            (d / name).write_bytes(data)
        comps = [replace(c, fmu=d / Path(c.fmu).name) for c in sc.system.components]
        return _point_metrics(replace(sc, system=System(comps, sc.system.connections)), metrics)


def _point_metrics(sc: Scenario, metrics) -> dict:
    res = simulate_scenario(sc)
    if res.error:
        return {"error": res.error}
    run = tether_run(sc, res)
    if run is None:
        return {"error": "the scenario records no TetherSat trajectory"}
    out = {}
    if set(DEPLOY_METRICS) & set(metrics):
        t = np.asarray(res.time_s)
        pitch = np.asarray(res[f"{sc.tether}.pitch"])
        tension = np.asarray(res[f"{sc.tether}.tension"])
        last = t >= t[-1] - 2.0 * math.pi / run.params.omega
        out["final_pitch_dev_rad"] = float(np.abs(pitch[last]).max())
        out["peak_tension_N"] = float(tension.max())
        out["min_tension_N"] = float(tension.min())
    if "delta_z_m" in metrics:
        out["delta_z_m"] = float(
            np.abs(run.states[:, 2] - run.states[0, 2]).max() * run.params.length_m
        )
    if "delta_y_ratio" in metrics:
        twin = _circular(sc)
        res0 = simulate_scenario(twin)
        if res0.error:
            return {"error": res0.error}
        run0 = tether_run(twin, res0)
        if run0 is None:
            return {"error": "the circular twin records no TetherSat trajectory"}
        out["delta_y_ratio"] = delta_y_e(run) / delta_y_e(run0)
    return out


def _circular(sc: Scenario) -> Scenario:
    comps = []
    for c in sc.system.components:
        params = dict(c.parameters)
        if sc.fmu_names.get(c.name) == "Orbit":
            params["e0"] = 0.0
        if sc.fmu_names.get(c.name) == "TetherSat":
            params["e"] = 0.0
        comps.append(replace(c, parameters=params))
    return replace(sc, system=System(comps, sc.system.connections))


def scheduler_problem(address: str) -> str | None:
    """Why ``address`` is not a Dask scheduler address (tcp://host:port, tls://host:port,
    inproc://..., or host:port), or None."""

    m = re.fullmatch(
        r"(?:(tcp|tls|ucx|ws|wss)://)?([A-Za-z0-9.\-]+|\[[0-9A-Fa-f:]+\]):(\d+)", address
    )
    if address.startswith("inproc://") and len(address) > 9:
        return None
    if m is None:
        return "not a scheduler address: expected tcp://HOST:PORT (or HOST:PORT)"
    if not 1 <= int(m.group(3)) <= 65535:
        return f"port {m.group(3)} is not in [1, 65535]"
    return None


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = 2, client=None):
    """``client`` if given, else a Client of the scheduler at ``scheduler``, else of a
    LocalCluster of ``workers`` single-threaded processes whose scratch space is removed
    afterwards; closed on exit when made here."""
    from dask.distributed import Client, LocalCluster  # deferred: 0.4 s, Dask only

    if client is not None:
        yield client
        return
    if scheduler:
        with Client(scheduler) as cl:
            yield cl
        return
    with scratch("dask") as tmp:
        # one compiled-kernel thread per worker process: the processes are the parallelism
        cluster = LocalCluster(
            n_workers=workers or 2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            local_directory=str(tmp),
            env={"NUMBA_NUM_THREADS": "1"},
        )
        try:
            with Client(cluster) as cl:
                yield cl
        finally:
            cluster.close()


def run_fmu(
    sweep: Sweep, scheduler: str | None = None, workers: int = 2, progress=None, client=None
) -> list[dict]:
    """Every grid point as FMU co-simulations on a Dask cluster: ``client`` if given, else a
    scheduler at ``scheduler``, else a LocalCluster of ``workers`` processes."""
    from dask.distributed import as_completed  # deferred: 0.4 s, Dask runs only

    points = sweep.points()
    sim_metrics = [m for m in sweep.metrics if m in ("delta_z_m", "delta_y_ratio", *DEPLOY_METRICS)]
    ours = [c for c in sweep.scenario.system.components if c.ours is not None]
    if ours:  # into the build folder the scenario names them in
        ensure_built(Path(ours[0].fmu).parent, sorted({c.ours for c in ours}))
    fmus = {Path(c.fmu).name: Path(c.fmu).read_bytes() for c in sweep.scenario.system.components}
    results: list[dict] = [{} for _ in points]
    if sim_metrics:
        with dask_client(scheduler, workers, client) as cl:
            # the FMU files travel with the tasks (a worker writes them once): no shared disk
            # needed. (Scattered data was lost between two sweeps on one client, seen with
            # distributed 2026.11.)
            futures = {
                cl.submit(
                    fmu_point_metrics, sweep.scenario_at(pt), sim_metrics, fmus, pure=False
                ): j
                for j, pt in enumerate(points)
            }
            for done, fut in enumerate(as_completed(futures), start=1):
                results[futures[fut]] = fut.result()
                if progress is not None:
                    progress(done, len(points))
    errors = [f"grid point {pt}: {r['error']}" for pt, r in zip(points, results) if "error" in r]
    if errors:
        raise ScenarioError(errors)
    lin = [m for m in sweep.metrics if m in LINEAR_METRICS]
    if lin:
        vals = _linear_metrics(sweep, points, _params_of(sweep, points)[0])
        for j, r in enumerate(results):
            r.update({m: float(vals[m][j]) for m in lin})
    return [dict(pt, **{m: r[m] for m in sweep.metrics}) for pt, r in zip(points, results)]


# --- output -----------------------------------------------------------------------------------


def sweep_provenance(
    sweep: Sweep, command: str | None = None, workers=None, scheduler=None
) -> dict:
    """Where a sweep came from, as a run's provenance (tethersat.files.provenance): the version,
    date, command and Python, the sweep file and its hash, the mode and the grid's size, then
    what computed it: the kernel backend (batched) or each component's FMU with its GUID and
    hash (fmu mode), and the Dask cluster when there was one."""
    if sweep.mode == "fmu":
        prov = run_provenance(sweep.scenario, command)
    else:
        prov = provenance(command, scenario=scenario_file(sweep.path))
        prov["kernel"] = "compiled" if backend.functions(default_us76()).compiled else "python"
    prov["mode"] = sweep.mode
    prov["points"] = len(sweep.points())
    if scheduler is not None:
        prov["dask"] = f"scheduler {scheduler}"
    elif workers is not None or sweep.mode == "fmu":
        prov["dask"] = f"LocalCluster of {workers or 2} workers"
    return prov


def _columns(sweep: Sweep) -> list[tuple[str, str | None]]:
    """(record key, unit) of every column: the grid axes (their FMU variable's unit), the
    case's label, the metrics (the unit their key ends in)."""
    units = column_units(sweep.scenario, list(sweep.grid))
    cols: list[tuple[str, str | None]] = list(zip(sweep.grid, units))
    cols += [("case", None)] if sweep.cases else []
    return cols + [(m, split_key(m)[1]) for m in sweep.metrics]


def sweep_document(sweep: Sweep, records: list[dict], prov: dict) -> dict:
    """sweep.json: the provenance, each key's unit, and one record per grid point whose keys
    carry their units as runs' summary.json keys do (``tether.l_u_m``, ``delta_z_m``)."""
    cols = _columns(sweep)
    keys = {k: unit_key(split_key(k)[0] if k in sweep.metrics else k, u) for k, u in cols}
    return {
        "provenance": prov,
        "units": {keys[k]: u for k, u in cols if u is not None},
        "points": [{keys[k]: r[k] for k, _ in cols} for r in records],
    }


def write_outputs(
    sweep: Sweep, records: list[dict], out: Path, prov: dict | None = None
) -> tuple[list[Path], dict]:
    """sweep.csv (the provenance as ``# key: value`` lines, then every column's header with
    its unit in brackets, as results.csv), sweep.json (``sweep_document``), a plot per metric
    and report.html; the files written, and sweep.json's content."""

    out.mkdir(parents=True, exist_ok=True)
    prov = prov if prov is not None else sweep_provenance(sweep)
    cols = _columns(sweep)
    with open(out / "sweep.csv", "w", newline="") as fh:
        fh.writelines(f"# {line}\n" for line in header_lines(prov))
        w = csv.writer(fh)
        w.writerow(
            [column_header(split_key(k)[0] if k in sweep.metrics else k, u) for k, u in cols]
        )
        for r in records:
            w.writerow([r[k] if isinstance(r[k], str) else repr(r[k]) for k, _ in cols])
    doc = sweep_document(sweep, records, prov)
    (out / "sweep.json").write_text(json.dumps(doc, indent=1) + "\n")
    images = sweep_plots(sweep, records, out)
    axis_units = [u for _, u in cols[: len(sweep.grid)]]
    report = write_sweep_report(sweep, doc, axis_units, [p.name for p in images], out)
    return [out / "sweep.csv", out / "sweep.json", *images, report], doc
