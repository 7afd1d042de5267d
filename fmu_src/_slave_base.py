"""Generic pythonfmu glue shared by every slave (one per FMU); it never knows the equations.

Variables are registered from the tables in ``tethersat.fmu.tables``; every FMI call is forwarded
to the model object (``tethersat.fmu.models``). No Python exception ever leaves this class: in
pythonfmu 0.7.0 an exception becomes fmi2Fatal and frees the instance's Python objects while
keeping pointers to them (a later call crashes the host, docs/fmi-notes.md). A failure is instead
reported to the FMU's C front (``tethersat/fmu/front/``) through ``report``, and the call
returns normally; the front logs the message and returns fmi2Error or fmi2Discard. The front also
refuses, before they reach Python, the calls and values that the FMI state machine and the
variable tables forbid.

The FMU state is the model's whole state (integrator state, clocks, held inputs, parameters),
not only the registered variables that pythonfmu saves by default.
"""

import ctypes
import json
import math
import sys
from array import array
from collections.abc import Callable

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String

from tethersat.errors import ParameterError, PhysicalEvent, TetherSatError
from tethersat.fmu.models.base import FMUModel

_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
}
_VARIABILITY = {"fixed": Fmi2Variability.fixed, "continuous": Fmi2Variability.continuous}
_TYPES = {"Real": Real, "Boolean": Boolean, "Integer": Integer, "String": String}
_CAST = {"Real": float, "Boolean": bool, "Integer": int, "String": str}

# FMI 2.0 statuses as the front reads them
ERROR, DISCARD = 3, 2
# The key of the per-thread dict (PyThreadState_GetDict) through which a failure reaches the
# front: the front holds the GIL across the whole call, so the entry it reads after the call is
# the one this call wrote. (A C entry point called through ctypes would reach the wrong copy of
# the front when one FMU is loaded from two folders in one process.)
REPORT_KEY = "tethersat.fmu.report"
# PyThreadState_GetDict returns a borrowed reference: read as an address and cast, since a
# py_object restype would be taken as a new reference and released once per call.
_get_dict = ctypes.pythonapi.PyThreadState_GetDict
_get_dict.restype = ctypes.c_void_p
_get_dict.argtypes = []


def _thread_dict() -> dict:
    return ctypes.cast(_get_dict(), ctypes.py_object).value


STATE_FORMAT = "tethersat-fmu-state/1"


# The key under which the slave hands the front (mirror, do_step, set_real) at instantiation:
# the mirror is an array of doubles, [0] non-zero when current, [1 + vr] the Real output with
# value reference vr (see SlaveBase._publish); the front answers fmi2GetReal of outputs from it
# and calls do_step and set_real itself, skipping pythonfmu's ~3.5 us per call
# (docs/fmi-notes.md). set_real is pythonfmu's own (Fmi2Slave.set_real).
FAST_KEY = "tethersat.fmu.fast"
EXPERIMENT_KEY = "tethersat.fmu.experiment"  # (start, stop or None) of fmi2SetupExperiment
# (stepping, time) of the front's header of a state being restored: the payload must agree
STATE_HEADER_KEY = "tethersat.fmu.state_header"


def report(status: int, message: str, terminal: bool = False) -> None:
    """Tell the C front that the current FMI call failed (fmi2Error or fmi2Discard) and why;
    ``terminal``: a Discard after which the run cannot go on (fmi2Terminated true)."""
    _thread_dict()[REPORT_KEY] = (int(status), str(message), bool(terminal))


def _internal(where: str, exc: BaseException) -> None:
    report(ERROR, f"{where}: internal error {type(exc).__name__}: {exc} (please report it)")


class SlaveBase(Fmi2Slave):
    """Registers the variables of ``model_class.spec`` and forwards the FMI calls."""

    model_class: Callable[[], FMUModel]  # each slave's model
    fmu_name = ""  # (the build writes description, author, license and DefaultExperiment
    # into modelDescription.xml from tethersat.fmu.tables)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.model = self.model_class()
        self.initialized = False  # fmi2ExitInitializationMode has succeeded
        self._dirty = True
        self.start_time = 0.0
        self.stop_time: float | None = None  # fmi2SetupExperiment's, when the host gave one
        for var in self.model.spec:
            self.register_variable(
                _TYPES[var.type](
                    var.name,
                    causality=_CAUSALITY[var.causality],
                    variability=_VARIABILITY[var.variability],
                    description=var.description,
                    getter=self._getter(var),
                    setter=self._setter(var),
                )
            )
        # The Real outputs by value reference (pythonfmu numbers the variables as registered),
        # mirrored for the front, which answers fmi2GetReal from here without entering Python.
        refs = {v.name: v.value_reference for v in self.vars.values()}
        self._mirrored = [
            (1 + refs[v.name], v.name)
            for v in self.model.spec
            if v.causality == "output" and v.type == "Real"
        ]
        self._mirror = array("d", bytes(8 * (1 + max(refs.values(), default=0) + 1)))
        _thread_dict()[FAST_KEY] = (self._mirror, self.do_step, self.set_real)
        _one_resources_entry(self.resources)

    def _getter(self, var):
        name = var.name
        if var.causality != "output":
            return lambda: self.model.values[name]

        def get():
            # In initialization mode the host may ask for outputs (to propagate them to connected
            # inputs): compute them from the values set so far; errors surface at exit.
            if not self.initialized and self._dirty:
                self._dirty = False
                try:
                    self.model.initialize(self.start_time, self.stop_time)
                except Exception:  # not reported here: exit reports the reason
                    self.model.ready = False
            try:
                self.refresh()
            except Exception as exc:  # never into pythonfmu
                _internal(f"fmi2GetReal({name})", exc)
            if not self._mirror[0]:
                self._publish()
            value = self.model.values[name]
            return value if isinstance(value, float) else math.nan

        return get

    def _setter(self, var):
        if var.causality == "output":
            return None
        cast = _CAST[var.type]

        def set_(value):
            # The front has checked type, causality, state and range; a value the model still
            # refuses is put back, so that a refused call changes nothing.
            values = self.model.values
            old = values[var.name]
            values[var.name] = cast(value)
            self._dirty = True
            try:
                self.on_set(var.name)
            except Exception as exc:  # never into pythonfmu
                values[var.name] = old
                try:
                    self.on_set(var.name)  # the outputs of the value put back
                except Exception:
                    pass
                where = f"fmi2Set{var.type}({var.name} = {value!r})"
                if isinstance(exc, TetherSatError):
                    report(ERROR, f"{where}: {exc}; {var.name} keeps {old!r}")
                else:
                    _internal(where, exc)

        return set_

    def _publish(self):
        """The outputs into the mirror, marked current (the front marks it stale before it
        forwards any call)."""
        m, values = self._mirror, self.model.values
        for j, name in self._mirrored:
            x = values[name]
            m[j] = x if isinstance(x, float) else math.nan  # numpy's float64 is one too
        m[0] = 1.0

    def on_set(self, name):
        """Hook: a variable was set by the host."""

    def refresh(self):
        """Hook: an output is about to be read (a model that computes its outputs lazily from
        its inputs does it here)."""

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.start_time = float(start_time)
        # pythonfmu passes the start time alone; the front leaves (start, stop or None) beside
        exp = _thread_dict().pop(EXPERIMENT_KEY, None)
        self.stop_time = float(exp[1]) if exp and exp[1] is not None else None

    def exit_initialization_mode(self):
        try:
            self.model.initialize(self.start_time, self.stop_time)
            self.initialized = True
            self._publish()
        except TetherSatError as exc:
            self.model.ready = False
            report(ERROR, f"fmi2ExitInitializationMode: {exc}")
        except Exception as exc:
            self.model.ready = False
            _internal("fmi2ExitInitializationMode", exc)

    def do_step(self, current_time, step_size):
        # pythonfmu maps False to fmi2Discard and a "terminated" flag: always True, the front
        # returns the status reported
        try:
            self.model.step(float(current_time), float(step_size))
            self._publish()
        except ParameterError as exc:  # a request the model refuses
            report(ERROR, f"fmi2DoStep from t = {current_time!r} s: {exc}")
        except PhysicalEvent as exc:  # a result: the run ends here, no host may retry it
            report(
                DISCARD,
                f"fmi2DoStep from t = {current_time!r} s: {exc}; the run has ended (the state "
                f"stays at t = {current_time!r} s)",
                terminal=True,
            )
        except TetherSatError as exc:  # the physics cannot go on from here
            report(
                DISCARD,
                f"fmi2DoStep from t = {current_time!r} s: {exc}; the state stays "
                f"at t = {current_time!r} s",
            )
        except Exception as exc:
            _internal(f"fmi2DoStep from t = {current_time!r} s", exc)
        return True

    def _get_fmu_state(self):
        try:
            return {
                "format": STATE_FORMAT,
                "model": self.model.get_state(),
                "start_time": self.start_time,
                "initialized": self.initialized,
            }
        except Exception as exc:
            _internal("fmi2GetFMUstate", exc)
            return None

    def _set_fmu_state(self, state):
        # Restore into a fresh model first: a state that is not one of ours changes nothing.
        try:
            if not (isinstance(state, dict) and state.get("format") == STATE_FORMAT):
                raise ParameterError(f"not a {self.fmu_name} FMU state")
            model = self.model_class()
            model.set_state(state["model"])
            start_time, initialized = state["start_time"], state["initialized"]
            if not (type(start_time) in (int, float) and math.isfinite(start_time)):
                raise ParameterError(f"start_time must be a finite number, got {start_time!r}")
            if not isinstance(initialized, bool) or (initialized and not model.ready):
                raise ParameterError(
                    f"initialized must be true or false (and true only for a ready model), "
                    f"got {initialized!r}"
                )
            start_time = float(start_time)
            header = _thread_dict().pop(STATE_HEADER_KEY, None)
            if header is not None:  # the front's part of the state: the payload must agree
                stepping, time_s = bool(header[0]), float(header[1])
                if stepping != initialized:
                    raise ParameterError(
                        f"the header says {'stepping' if stepping else 'not initialized'}, "
                        f"the payload {'initialized' if initialized else 'not initialized'}"
                    )
                t_model = getattr(model, "time_now", lambda: None)()
                if stepping and t_model is not None and t_model != time_s:
                    raise ParameterError(
                        f"the header's time {time_s!r} s is not the payload's {t_model!r} s"
                    )
        except (KeyError, TypeError, ValueError, TetherSatError) as exc:
            report(ERROR, f"fmi2SetFMUstate: not a state of this FMU ({exc})")
            return
        except Exception as exc:
            _internal("fmi2SetFMUstate", exc)
            return
        self.model, self.start_time, self.initialized = model, start_time, initialized
        self._dirty = True

    @staticmethod
    def _fmu_state_to_bytes(state):
        return json.dumps(state, allow_nan=True).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data):
        try:
            return json.loads(bytes(data).decode("utf-8"))
        except Exception as exc:  # the front checked the checksum: this is not our format
            report(ERROR, f"fmi2DeSerializeFMUstate: not a serialized state of this FMU ({exc})")
            return None


def _one_resources_entry(resources) -> None:
    """pythonfmu 0.7.0 puts the resources folder first on sys.path at every instantiation: a
    host that instantiates one extraction many times (our master's runs and sweeps) would grow
    sys.path by one entry each time. Keep the first."""
    if resources in sys.path:
        first = sys.path.index(resources)
        sys.path[first + 1 :] = [p for p in sys.path[first + 1 :] if p != resources]


# pythonfmu 0.7.0's fmi2Instantiate re-executes the slave script to find its class and then
# Py_DECREFs the module's __dict__, a borrowed reference: every instantiation takes away one
# reference that nobody gave, so the second instance in a process finds a freed namespace
# ("module has no attribute ...", or a segfault), and interpreter shutdown double-frees it.
# Each slave script calls this at module level, which runs on every one of those
# re-executions: one owner-less reference, never released, for each one taken away.
# Upstream fix: remove the Py_DECREF(pGlobals) in findClass (PySlaveInstance.cpp).
def pin_namespace(namespace: dict) -> None:
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))
