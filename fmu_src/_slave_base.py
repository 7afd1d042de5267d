"""Generic pythonfmu glue shared by the three slaves; it never knows the equations.

Variables are registered from the tables in ``tethersat.fmu.interface``; every FMI call is
forwarded to the model object. Failures are logged first (with the parameter, value and range
the core reports), then signalled: pythonfmu 0.7.0 maps ``do_step`` returning False to
fmi2Discard and an exception to fmi2Fatal (there is no way to return fmi2Error from Python).
The FMU state is the model's whole state (integrator state, clocks, held inputs), not only the
registered variables that pythonfmu saves by default.
"""
import ctypes

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from tethersat.errors import TetherSatError

_CAUSALITY = {"parameter": Fmi2Causality.parameter, "input": Fmi2Causality.input,
              "output": Fmi2Causality.output}
_VARIABILITY = {"fixed": Fmi2Variability.fixed, "continuous": Fmi2Variability.continuous}
_TYPES = {"Real": Real, "Boolean": Boolean, "Integer": Integer}
_CAST = {"Real": float, "Boolean": bool, "Integer": int}


class SlaveBase(Fmi2Slave):
    """Registers the variables of ``model_class.spec`` and forwards the FMI calls."""

    model_class = None
    author = "tethersat"
    license = "MIT"
    version = "0.1.0"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.model = self.model_class()
        self.initialized = False
        self._dirty = True
        self.start_time = 0.0
        for var in self.model.spec:
            self.register_variable(_TYPES[var.type](
                var.name, causality=_CAUSALITY[var.causality],
                variability=_VARIABILITY[var.variability], description=var.description,
                getter=self._getter(var.name), setter=self._setter(var)))

    def _getter(self, name):
        if not any(v.name == name and v.causality == "output" for v in self.model.spec):
            return lambda: self.model.values[name]

        def get():
            # In initialization mode the host may ask for outputs (to propagate them to connected
            # inputs): compute them from the values set so far; errors surface at exit.
            if not self.initialized and self._dirty:
                self._dirty = False
                try:
                    self.model.initialize(self.start_time)
                except (TetherSatError, ValueError):
                    pass
            return self.model.values[name]
        return get

    def _setter(self, var):
        if var.causality == "output":
            return None
        cast = _CAST[var.type]

        def set_(value):
            self.model.values[var.name] = cast(value)
            self._dirty = True
            self.on_set(var.name)
        return set_

    def on_set(self, name):
        """Hook: a variable was set by the host."""

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.start_time = float(start_time)

    def exit_initialization_mode(self):
        try:
            self.model.initialize(self.start_time)
        except (TetherSatError, ValueError) as exc:
            self.log(f"initialization failed: {exc}", Fmi2Status.error)
            raise
        self.initialized = True

    def do_step(self, current_time, step_size):
        if not self.initialized:
            self.log("do_step before exitInitializationMode", Fmi2Status.error)
            return False
        try:
            self.model.step(float(current_time), float(step_size))
        except (TetherSatError, ValueError) as exc:
            self.log(f"step from t={current_time!r} s failed: {exc}", Fmi2Status.error)
            return False
        return True

    def _get_fmu_state(self):
        return {"model": self.model.get_state(), "initialized": self.initialized,
                "start_time": self.start_time}

    def _set_fmu_state(self, state):
        self.model.set_state(state["model"])
        self.initialized = bool(state["initialized"])
        self.start_time = float(state["start_time"])


# pythonfmu 0.7.0's fmi2Instantiate re-executes the slave script to find its class and then
# Py_DECREFs the module's __dict__, a borrowed reference: every instantiation takes away one
# reference that nobody gave, so the second instance in a process finds a freed namespace
# ("module has no attribute ...", or a segfault), and interpreter shutdown double-frees it.
# Each slave script calls this at module level, which runs on every one of those
# re-executions: one owner-less reference, never released, for each one taken away.
# Upstream fix: remove the Py_DECREF(pGlobals) in findClass (PySlaveInstance.cpp).
def pin_namespace(namespace: dict) -> None:
    ctypes.pythonapi.Py_IncRef(ctypes.py_object(namespace))
