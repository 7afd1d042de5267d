"""A fixed-step co-simulation master on fmpy's low-level FMU2Slave.

Why not ``fmpy.ssp.simulate_ssp``: it starts every connector at 0.0, ignores SSD parameter
bindings and accumulates time (docs/fmi-notes.md). This master:
  * instantiates the components, applies parameters in initialization mode;
  * propagates connected outputs before the first step, in an order that follows the FMUs'
    declared output dependencies (direct feedthrough), so every input holds its source's
    initial output;
  * steps at a fixed communication step, time t_k = t0 + k h from an integer counter, in
    dependency order, each component's inputs set just before it steps (Gauss-Seidel, the
    default), or all inputs from the outputs as they stand at t_k, read before any is written
    (Jacobi, the ordering of libcosim's fixed-step algorithm);
  * records chosen variables every ``output_every`` steps;
  * on an FMU error stops, names the instance, the FMI call and the time, and keeps the results.
"""

from __future__ import annotations

import difflib
import itertools
import math
import os
import shutil
from ctypes import byref, c_double, c_int, c_size_t, c_uint, c_void_p
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

from .. import errors
from ..errors import FMUError, ScenarioError, number_text
from ..files.record import Recorder
from ..files.scratch import process_scratch
from ..fmu.tables import SPECS
from ..limits import KEEP_SAMPLES
from ..model.schema import for_fmu
from .archive import archive_problem

ALGORITHMS = ("gauss-seidel", "jacobi")


@dataclass(frozen=True)
class Component:
    """One FMU of a system: its instance name, the FMU file, its start values and, for ours, which
    of our FMUs it is."""

    name: str
    """The instance name."""
    fmu: Path
    """The FMU file."""
    parameters: dict = field(default_factory=dict)
    """Start values by variable name."""
    ours: str | None = None
    """One of tethersat's FMUs (FMU_NAMES): its tables describe it."""


@dataclass(frozen=True)
class Connection:
    """A coupling: the output ``src_var`` of component ``src`` feeds the input ``dst_var`` of
    component ``dst``."""

    src: str
    """The component whose output is read."""
    src_var: str
    """That output's name."""
    dst: str
    """The component whose input is set."""
    dst_var: str
    """That input's name."""

    def __str__(self):
        return f"{self.src}.{self.src_var} -> {self.dst}.{self.dst_var}"


@dataclass
class System:
    """The components and connections of a co-simulation."""

    components: list
    """The components (Component)."""
    connections: list
    """The connections (Connection)."""

    def component(self, name: str) -> Component:
        """The component named ``name`` (StopIteration if there is none)."""
        return next(c for c in self.components if c.name == name)


@dataclass
class Result:
    """A co-simulation's result: the time [s], the recorded variables by name, and the error that
    ended it early, if any."""

    time_s: np.ndarray
    """The communication points recorded [s]."""
    data: dict
    """"instance.variable" -> array."""
    error: str | None = None
    """Why the run stopped early, None when it ran to the end."""
    log: list = field(default_factory=list)
    """(instance, status, message)."""
    samples: int | None = None
    """Rows the run made; more than len(time_s) when decimated."""
    ended: RunEnded | None = None
    """An FMU ended the run on its physics at ended.time_s."""

    def __getitem__(self, key):
        return self.data[key]


def describe(fmu: Path):
    """The FMU's model description (fmpy), cached per file and modification time.

    Args:
        fmu: the FMU file.

    Returns:
        fmpy's ModelDescription.
    """

    key = (str(fmu), Path(fmu).stat().st_mtime_ns)
    if key not in _MD_CACHE:
        _MD_CACHE[key] = read_model_description(str(fmu))
    return _MD_CACHE[key]


_MD_CACHE: dict = {}


def variables(c: Component) -> dict:
    """The component's variables by name, each with name, type, causality, unit, min and max:
    of one of our FMUs from its tables (no build needed to check a scenario), of any other
    from its model description.

    Args:
        c: the component.

    Returns:
        dict: variable name to its description (a dict).
    """
    if c.ours is not None:
        return {v.name: v for v in SPECS[c.ours]}
    return {v.name: v for v in describe(c.fmu).modelVariables}


def check_system(system: System, where: str = "system", own=()) -> list[str]:
    """Every structural problem of a system, each naming its place: unknown variables,
    causality and type mismatches, inputs connected twice, unknown parameters. Parameter values
    are checked against the model description's min/max, except for the components in ``own``
    (ours: their exact rules, open bounds included, are checked by the caller, once)."""
    problems = []
    mds: dict[str, dict] = {}
    for c in system.components:
        try:
            mds[c.name] = vars_ = variables(c)
        except Exception as exc:  # missing or broken FMU file
            problems.append(f"{where}: component {c.name!r}: cannot read FMU {c.fmu}: {exc}")
            continue
        for pname in c.parameters:
            v = vars_.get(pname)
            if v is None:
                problems.append(
                    f"{where}: {c.name}.{pname}: no such variable in {c.fmu.name}"
                    f"{_suggest(c, pname, vars_)}"
                )
            elif v.causality not in ("parameter", "input"):
                problems.append(f"{where}: {c.name}.{pname}: is an {v.causality}, not a parameter")
            else:
                problems += _check_value(
                    where, c.name, v, c.parameters[pname], ranges=c.name not in own
                )
    seen: dict[tuple[str, str], Connection] = {}
    for con in system.connections:
        ends: list = []
        for inst, var, want in ((con.src, con.src_var, "output"), (con.dst, con.dst_var, "input")):
            if inst not in mds:
                if not any(c.name == inst for c in system.components):
                    problems.append(f"{where}: connection {con}: no component {inst!r}")
                ends.append(None)
                continue
            v = mds[inst].get(var)
            if v is None:
                problems.append(f"{where}: connection {con}: {inst} has no variable {var!r}")
            elif v.causality != want:
                problems.append(
                    f"{where}: connection {con}: {inst}.{var} is an {v.causality}, "
                    f"the connection needs an {want} there"
                )
            ends.append(v)
        if all(ends) and ends[0].type != ends[1].type:
            problems.append(f"{where}: connection {con}: type {ends[0].type} to {ends[1].type}")
        key = (con.dst, con.dst_var)
        if key in seen:
            problems.append(
                f"{where}: input {con.dst}.{con.dst_var} is connected twice ({seen[key]} and {con})"
            )
        seen[key] = con
    return problems


def _suggest(c: Component, name: str, vars_: dict) -> str:
    """' (did you mean 'm'?)': the closest parameter by its FMU name, or for our FMUs by the
    core name it stands for (mass -> mass_kg -> m)."""

    params = [n for n, v in vars_.items() if v.causality in ("parameter", "input")]
    close = difflib.get_close_matches(name, params, n=1, cutoff=0.6)
    if not close and c.ours is not None:
        core = {p.name: var for p, var, _ in for_fmu(c.ours)}
        hit = difflib.get_close_matches(name, list(core), n=1, cutoff=0.5)
        close = [core[hit[0]]] if hit else []
    return f" (did you mean {close[0]!r}?)" if close else ""


def _check_value(where, inst, v, value, ranges: bool = True) -> list[str]:
    kind = {"Real": (int, float), "Integer": (int,), "Boolean": (bool,), "String": (str,)}.get(
        v.type, ()
    )
    if isinstance(value, bool) and v.type != "Boolean" or not isinstance(value, kind):
        return [f"{where}: {inst}.{v.name}: expected {v.type}, got {value!r}"]
    if ranges and v.type in ("Real", "Integer") and not isinstance(value, str):
        lo = None if v.min is None else float(v.min)
        hi = None if v.max is None else float(v.max)
        if (
            (lo is not None and value < lo)
            or (hi is not None and value > hi)
            or (isinstance(value, float) and not math.isfinite(value))
        ):
            return [
                f"{where}: {inst}.{v.name} = {value!r} is out of range "
                f"{'(-inf' if lo is None else '[' + number_text(lo)}, "
                f"{'inf)' if hi is None else number_text(hi) + ']'}"
                f"{' ' + v.unit if v.unit else ''}"
            ]
    return []


FMI2_TERMINATED = 3  # fmi2StatusKind fmi2Terminated


class RunEnded(FMUError):
    """An FMU ended the run on its physics (fmi2Discard with fmi2Terminated true): not a
    failure; the results up to ``time_s`` [s] stand. ``outputs``: that FMU's Real outputs
    as it ended (what it says of why, TetherSat's ended_by), by name."""

    def __init__(self, instance: str, time_s: float, message: str, outputs=None):
        super().__init__(f"{instance}: {message}")
        self.instance, self.time_s, self.message = instance, float(time_s), message
        self.outputs: dict[str, float] = dict(outputs or {})


def _raise(exc):
    raise exc


_SINK: list = []  # the log of the instance registered last (fmpy's proxy calls one logger)
_LOGGER = None  # the process's one logger callback, made on first use and never freed


def _file_message(component, instance_name, status, category, message) -> None:
    if _SINK:
        _SINK[0].append(
            (
                instance_name.decode("utf-8", "replace"),
                int(status),
                message.decode("utf-8", "replace"),
            )
        )


class _Instance:
    """One FMU instance with its logger and typed access by variable name."""

    def __init__(self, comp: Component, unzip_dir: str, log: list):
        self.name = comp.name
        self.md = describe(comp.fmu)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log = log

        # fmpy's logger proxy keeps one Python logger, the last one registered, for every
        # FMU of the process, fmpy's own default callbacks included (docs/fmi-notes.md). So
        # the logger is one for the process and never freed (a freed one is called later by
        # any FMU that logs: a segfault); it files each message in the log of the instance
        # registered last, under the instance name the message carries.
        global _LOGGER
        if _LOGGER is None:
            _LOGGER = fmi2CallbackLoggerTYPE(_file_message)
        _SINK[:] = [log]
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = _LOGGER
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        here = os.getcwd()
        try:
            self.slave = FMU2Slave(
                guid=self.md.guid,
                unzipDirectory=unzip_dir,
                modelIdentifier=self.md.coSimulation.modelIdentifier,
                instanceName=comp.name,
            )
        finally:
            # fmpy changes into the FMU's binaries folder to load its library and back after,
            # not in a finally: a signal while the library loads left the process there, and
            # every relative path of the run (the output folder, its lock) pointed elsewhere
            if os.getcwd() != here:
                os.chdir(here)
        self.alive = False
        self.stepping = False  # fmi2ExitInitializationMode succeeded

    def call(self, what: str, t: float, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:
            msgs = [m for inst, st, m in self.log if inst == self.name and st >= 2]
            reason = f"; FMU log: {msgs[-1]}" if msgs else ""
            raise FMUError(f"{self.name}: {what} failed at t = {t!r} s ({exc}){reason}") from exc

    _CONV = {"Real": float, "Integer": int, "Boolean": bool, "String": str}

    def set_many(self, names, values, t):
        """One fmi2Set<Type> call per type for these variables."""
        for typ in self._CONV:
            sel = [
                (self.vars[n].valueReference, self._CONV[typ](x))
                for n, x in zip(names, values)
                if self.vars[n].type == typ
            ]
            if sel:
                fn = getattr(self.slave, f"set{typ}")
                self.call(
                    f"fmi2Set{typ}({', '.join(names)})",
                    t,
                    fn,
                    [r for r, _ in sel],
                    [x for _, x in sel],
                )

    def get_many(self, names, t):
        """Values of these variables, one fmi2Get<Type> call per type."""
        out: dict[str, float] = {}
        for typ in self._CONV:
            sel = [n for n in names if self.vars[n].type == typ]
            if sel:
                fn = getattr(self.slave, f"get{typ}")
                vals = self.call(
                    f"fmi2Get{typ}({', '.join(sel)})",
                    t,
                    fn,
                    [self.vars[n].valueReference for n in sel],
                )
                out.update(zip(sel, vals))
        return [out[n] for n in names]

    def set(self, name, value, t):
        self.set_many([name], [value], t)

    # The hot path: the FMU's own C functions (fmpy's wrappers cost ~10 us a call in Python),
    # called with arguments that are ctypes objects already, made once (ctypes converting a
    # buffer through a POINTER argtype costs ~1 us a call), the status checked as fmpy does.
    def bind(self):
        """The hot path's functions and arguments; after fmi2Instantiate (the component)."""

        self._c_uint, self._c_double, self._c_size_t = c_uint, c_double, c_size_t
        dll = self.slave.dll
        # private function objects (dll[name] makes a new one): fmpy's keep their argtypes
        self._get, self._set, self._step = dll["fmi2GetReal"], dll["fmi2SetReal"], dll["fmi2DoStep"]
        for fn in (self._get, self._set, self._step):
            fn.restype = c_int
        self._component = c_void_p(self.slave.component)
        self._true = c_int(1)

    def real_port(self, names):
        n = len(names)
        return (
            names,
            (self._c_uint * n)(*[self.vars[x].valueReference for x in names]),
            (self._c_double * n)(),
            self._c_size_t(n),
        )

    def _status(self, what, t, status):
        if status > 1:
            self.call(what, t, _raise, FMICallException(what, status))

    def read(self, port, t):
        _, vr, val, n = port
        status = self._get(self._component, vr, n, val)
        if status > 1:
            self._status("fmi2GetReal", t, status)
        return val[:]

    def write(self, port, values, t):
        _, vr, val, n = port
        val[:] = values
        status = self._set(self._component, vr, n, val)
        if status > 1:
            self._status("fmi2SetReal", t, status)

    def do_step(self, t, h):
        c_double = self._c_double
        status = self._step(self._component, c_double(t), c_double(h), self._true)
        if status == 2 and self.slave.getBooleanStatus(FMI2_TERMINATED):
            msgs = [m for inst, st, m in self.log if inst == self.name and st == 2]
            names = [
                v.name for v in self.vars.values() if v.causality == "output" and v.type == "Real"
            ]
            raise RunEnded(
                self.name,
                t,
                msgs[-1] if msgs else "fmi2DoStep returned fmi2Discard",
                zip(names, self.get_many(names, t)),
            )
        if status > 1:
            self._status("fmi2DoStep", t, status)

    def feedthrough(self, output: str, input_: str) -> bool:
        """Does ``output`` depend directly on ``input_``? (no information: assume yes)"""
        for u in self.md.outputs:
            if u.variable.name == output:
                if u.dependencies is None:
                    return True
                return any(d.name == input_ for d in u.dependencies)
        return True


_UNZIPPED: dict[tuple, str] = {}  # (file, mtime, size) -> its extraction, for this process
MAX_UNZIPPED = 16  # extractions kept (an FMU-mode sweep worker gets a new file per task)
_serial = itertools.count()


def unzipped(fmu: Path) -> str:
    """The folder the FMU file is extracted to, once per process and version of the file
    (extracting costs ~15 ms a run); its archive checked first (tethersat.cosim.archive)."""

    path = Path(fmu).resolve()
    st = path.stat()
    key = (str(path), st.st_mtime_ns, st.st_size)
    folder = _UNZIPPED.get(key)
    if folder is not None and Path(folder).is_dir():
        return folder
    bad = archive_problem(path)
    if bad:
        raise FMUError(bad)
    if len(_UNZIPPED) >= MAX_UNZIPPED:  # the oldest goes
        shutil.rmtree(_UNZIPPED.pop(next(iter(_UNZIPPED))), ignore_errors=True)
    target = process_scratch("fmus") / f"{path.stem}_{next(_serial)}"
    _UNZIPPED[key] = folder = extract(str(path), unzipdir=str(target))
    return folder


def exchange_stages(system: System, instances: dict) -> list[list[Connection]]:
    """Connections in stages: a connection into a direct-feedthrough input sits in an earlier
    stage than the connections out of the outputs it feeds (Kahn by layers); within a stage all
    values can be read first and then written. An algebraic loop is an error."""
    cons = list(system.connections)
    after: dict[int, set[int]] = {i: set() for i in range(len(cons))}
    for i, a in enumerate(cons):
        for j, b in enumerate(cons):
            if i != j and a.dst == b.src and instances[a.dst].feedthrough(b.src_var, a.dst_var):
                after[j].add(i)
    stages: list[list[Connection]] = []
    done: set[int] = set()
    while len(done) < len(cons):
        ready = [j for j in range(len(cons)) if j not in done and after[j] <= done]
        if not ready:
            loop = ", ".join(str(cons[j]) for j in range(len(cons)) if j not in done)
            raise ScenarioError([f"algebraic loop through direct feedthrough: {loop}"])
        done.update(ready)
        stages.append([cons[j] for j in ready])
    return stages


def step_order(system: System) -> list[str]:
    """Components in dependency order: sources before their receivers (Kahn, file order to
    break ties); a cycle is broken at the first remaining component in file order."""
    names = [c.name for c in system.components]
    preds = {n: {c.src for c in system.connections if c.dst == n and c.src != n} for n in names}
    order: list[str] = []
    while len(order) < len(names):
        left = [n for n in names if n not in order]
        ready = [n for n in left if preds[n] <= set(order)]
        order.append(ready[0] if ready else left[0])
    return order


class _Plan:
    """A precompiled exchange: read every source once, write every destination once."""

    def __init__(self, cons, insts):
        self.cons = list(cons)
        self.fast = all(insts[c.src].vars[c.src_var].type == "Real" for c in self.cons)
        if not self.fast:
            return
        srcs = list(dict.fromkeys(c.src for c in self.cons))
        dsts = list(dict.fromkeys(c.dst for c in self.cons))
        self.reads = [
            (insts[s], insts[s].real_port([c.src_var for c in self.cons if c.src == s]))
            for s in srcs
        ]
        flat = [(c.src, c.src_var) for s in srcs for c in self.cons if c.src == s]
        self.writes = []
        for d in dsts:
            mine = [c for c in self.cons if c.dst == d]
            self.writes.append(
                (
                    insts[d],
                    insts[d].real_port([c.dst_var for c in mine]),
                    [flat.index((c.src, c.src_var)) for c in mine],
                )
            )

    def run(self, insts, t):
        if not self.fast:
            return Master._exchange(self.cons, insts, t)
        vals = []
        for inst, port in self.reads:
            vals += inst.read(port, t)
        for inst, port, idx in self.writes:
            inst.write(port, [vals[i] for i in idx], t)


class Master:
    """Runs a ``System`` at a fixed communication step."""

    def __init__(
        self,
        system: System,
        step_s: float,
        *,
        algorithm: str = "gauss-seidel",
        record: list[str] | None = None,
        output_every: int = 1,
        order: list[str] | None = None,
    ):
        problems = check_system(system)
        names_ = [c.name for c in system.components]
        if order is not None and sorted(order) != sorted(names_):
            problems.append(
                f"order must name every component once ({', '.join(names_)}), got {order!r}"
            )
        if not (isinstance(step_s, (int, float)) and step_s > 0 and math.isfinite(step_s)):
            problems.append(f"step_s must be > 0 s, got {step_s!r}")
        if algorithm not in ALGORITHMS:
            problems.append(f"algorithm must be one of {', '.join(ALGORITHMS)}, got {algorithm!r}")
        if not (isinstance(output_every, int) and output_every >= 1):
            problems.append(f"output_every must be an integer >= 1, got {output_every!r}")
        names = {c.name for c in system.components}
        for r in record or []:
            inst, _, var = r.partition(".")
            if inst not in names:
                problems.append(f"record {r!r}: no component {inst!r}")
            else:
                v = variables(system.component(inst)).get(var)
                if v is None:
                    problems.append(f"record {r!r}: {inst} has no variable {var!r}")
                elif v.type != "Real":
                    problems.append(
                        f"record {r!r}: only Real variables are recorded, {var} is {v.type}"
                    )
        if problems:
            raise ScenarioError(problems)
        self.system, self.step_s, self.algorithm = system, float(step_s), algorithm
        self.record = list(record or [])
        self.output_every = output_every
        # Gauss-Seidel's order: the given one, or sources before their receivers
        self.order = list(order) if order is not None else step_order(system)

    def run(
        self,
        stop_s: float,
        start_s: float = 0.0,
        progress=None,
        sink=None,
        keep: int = KEEP_SAMPLES,
    ) -> Result:
        """Simulate from start_s to stop_s [s]; ``progress(k, n)`` is called after each step.
        On an FMU failure the result holds what was computed and ``error`` says why. Memory is
        bounded (tethersat.files.record): ``sink`` gets every recorded row (time, then
        ``columns``) in chunks as the run goes; the Result keeps at most ``keep`` rows."""
        log: list = []
        order_rec = self.columns()
        rec = Recorder(1 + len(order_rec), sink, keep)
        error = None
        ended = None
        insts: dict[str, _Instance] = {}
        try:
            self._load(insts, log)
            self._initialize(insts, start_s, stop_s)
            rec.add([start_s, *self._sample(insts, start_s)])
            self._steps(insts, start_s, stop_s, rec, progress)
        except RunEnded as exc:  # a result, not a failure
            ended = exc
        except FMUError as exc:
            if errors.received:  # a signal inside an FMU's Python became its failure
                raise errors.Interrupted(errors.received[-1]) from exc
            error = str(exc)
        finally:
            self._release(insts)
            rec.flush()
        table = rec.rows()
        data = {r: table[:, 1 + order_rec.index(r)] for r in self.record}
        return Result(table[:, 0], data, error, log, rec.count, ended)

    def columns(self) -> list[str]:
        """The recorded variables in the order of the rows given to a sink (after time)."""
        return [f"{i}.{v}" for i, vs in self._record_groups() for v in vs]

    def _load(self, insts: dict, log: list) -> None:
        """One instance object per component, of its FMU extracted once per process."""
        for c in self.system.components:
            try:
                folder = unzipped(c.fmu)
            except FMUError as exc:
                raise FMUError(f"{c.name}: {exc}") from None
            insts[c.name] = _Instance(c, folder, log)

    def _initialize(self, insts: dict, start_s: float, stop_s: float) -> None:
        """Instantiate, set the parameters in initialization mode, propagate the connected
        outputs in feedthrough order before and after fmi2ExitInitializationMode."""
        stages = exchange_stages(self.system, insts)
        t = start_s
        for c in self.system.components:
            inst = insts[c.name]
            inst.call("fmi2Instantiate", t, inst.slave.instantiate, False, inst.callbacks, True)
            inst.alive = True
            inst.bind()
            inst.call("fmi2SetupExperiment", t, inst.slave.setupExperiment, None, start_s, stop_s)
            inst.call("fmi2EnterInitializationMode", t, inst.slave.enterInitializationMode)
            for name, value in c.parameters.items():
                inst.set(name, value, t)
        for stage in stages:
            self._exchange(stage, insts, t)
        for c in self.system.components:
            inst = insts[c.name]
            inst.call("fmi2ExitInitializationMode", t, inst.slave.exitInitializationMode)
            inst.stepping = True
        for stage in stages:
            self._exchange(stage, insts, t)

    def _steps(self, insts, start_s, stop_s, rec: Recorder, progress) -> None:
        """t_k = t0 + k h from the step counter; Gauss-Seidel in dependency order, or Jacobi:
        every input from the outputs as they stand at t_k, all read before any is written
        (a direct-feedthrough output reflects the input it was last given)."""
        n = max(1, math.ceil((stop_s - start_s) / self.step_s - 1e-9))
        order = self.order
        jacobi_plan = _Plan(self.system.connections, insts)
        into = {
            name: _Plan([c for c in self.system.connections if c.dst == name], insts)
            for name in order
        }
        sample = [(insts[i], insts[i].real_port(v)) for i, v in self._record_groups()]
        jacobi = self.algorithm == "jacobi"
        # (the exchange into it just before it steps, or None; the instance), in stepping order
        steppers = [(None if jacobi or not into[x].cons else into[x], insts[x]) for x in order]
        step_s = self.step_s
        for k in range(n):
            t = start_s + k * step_s
            h = min(step_s, stop_s - t)
            if jacobi:
                jacobi_plan.run(insts, t)
            for plan, inst in steppers:
                if plan is not None:
                    plan.run(insts, t)
                inst.do_step(t, h)
            t_next = t + h
            if (k + 1) % self.output_every == 0 or k == n - 1:
                row = [t_next]
                for inst, port in sample:
                    row += inst.read(port, t_next)
                rec.add(row)
            if progress is not None:
                progress(k + 1, n)

    @staticmethod
    def _release(insts: dict) -> None:
        for inst in insts.values():
            if inst.alive:
                if inst.stepping:  # fmi2Terminate is for an initialized instance
                    try:
                        inst.slave.terminate()
                    except Exception:  # an FMU that failed may refuse; free it anyway
                        pass
                try:
                    inst.slave.freeInstance()
                except Exception:
                    pass

    @staticmethod
    def _exchange(cons, insts, t):
        """Read every source of ``cons`` (one call per source), then write every destination."""
        values: dict[tuple[str, str], float] = {}
        for src in dict.fromkeys(c.src for c in cons):
            names = [c.src_var for c in cons if c.src == src]
            values.update(zip(((src, n) for n in names), insts[src].get_many(names, t)))
        for dst in dict.fromkeys(c.dst for c in cons):
            mine = [c for c in cons if c.dst == dst]
            insts[dst].set_many(
                [c.dst_var for c in mine], [values[(c.src, c.src_var)] for c in mine], t
            )

    def _record_groups(self):
        """The recorded variables grouped by instance, in first-seen order."""
        groups: dict[str, list[str]] = {}
        for r in self.record:
            inst, _, var = r.partition(".")
            groups.setdefault(inst, []).append(var)
        return list(groups.items())

    def _sample(self, insts, t):
        return [x for i, vs in self._record_groups() for x in insts[i].get_many(vs, t)]
