"""Drives one FMU misuse case through fmpy's FMU2Slave in a process of its own.

    python fmu_probe.py CASE FMU_DIR

FMU_DIR holds TetherSat.fmu, Orbit.fmu and Atmosphere.fmu. Prints one JSON object: the status of
every call the case made (0 OK ... 4 fatal), the log messages and the values read. A crash shows
as a negative return code to the test (tests/test_fmu_misuse.py), a hang as its timeout.
"""

import ctypes
import json
import math
import sys
from ctypes import byref, c_double, c_uint
from pathlib import Path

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

OUT = {"status": {}, "log": [], "values": {}}


def _logger(component, instance_name, status, category, message):
    OUT["log"].append([instance_name.decode(), int(status), message.decode("utf-8", "replace")])


CALLBACKS = fmi2CallbackFunctions()
_LOGGER = fmi2CallbackLoggerTYPE(_logger)
CALLBACKS.logger = _LOGGER
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(byref(CALLBACKS))


class FMU:
    """One FMU file, extracted once; instances of it by name."""

    def __init__(self, path):
        self.path = str(path)
        self.md = read_model_description(self.path)
        self.dir = extract(self.path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}

    def slave(self, name="a", guid=None, instantiate=True):
        s = FMU2Slave(
            guid=guid or self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        if instantiate:
            s.instantiate(callbacks=CALLBACKS, loggingOn=True)
        return s


def call(label, fn, *args):
    """Run one FMI call, record its status under label, return its result (None on failure)."""
    try:
        result = fn(*args)
        OUT["status"][label] = 0
        return result
    except FMICallException as exc:
        OUT["status"][label] = int(exc.status)
        return None


def init(fmu, s, **values):
    call("setup", s.setupExperiment, None, 0.0)
    call("enter", s.enterInitializationMode)
    for k, v in values.items():
        typ = next(x.type for x in fmu.md.modelVariables if x.name == k)
        call(f"set {k}", getattr(s, f"set{typ}"), [fmu.vr[k]], [v])
    call("exit", s.exitInitializationMode)


def steps(fmu, s, t0, n, h=10.0, names=("pitch", "roll", "tension", "x", "y")):
    rows = []
    for k in range(n):
        call("step", s.doStep, t0 + k * h, h)
        rows.append(s.getReal([fmu.vr[x] for x in names]))
    return rows


def good_run(fmus, n=30):
    t = fmus["TetherSat"]
    s = t.slave("good")
    init(t, s, l_u=90e3, e=1e-3, i=1.0)
    rows = steps(t, s, 0.0, n)
    s.terminate()
    s.freeInstance()
    return rows


# --- the cases ----------------------------------------------------------------------------


def case_invalid_value_reference(f):
    t = f["TetherSat"]
    s = t.slave()
    init(t, s)
    call("getReal 999", s.getReal, [999])
    call("setReal 999", s.setReal, [999], [1.0])
    call("getBoolean of a Real", s.getBoolean, [t.vr["m"]])
    OUT["values"]["x"] = call("getReal x", s.getReal, [t.vr["x"]])
    call("reset", s.reset)
    init(t, s)
    call("step after reset", s.doStep, 0.0, 10.0)


def case_set_output(f):
    t = f["TetherSat"]
    s = t.slave()
    call("setup", s.setupExperiment, None, 0.0)
    call("enter", s.enterInitializationMode)
    call("setReal pitch", s.setReal, [t.vr["pitch"]], [1.0])
    call("exit", s.exitInitializationMode)
    OUT["values"]["pitch"] = s.getReal([t.vr["pitch"]])


def case_step_not_finite_or_negative(f):
    t = f["TetherSat"]
    s = t.slave()
    init(t, s)
    call("doStep h=inf", s.doStep, 0.0, math.inf)
    call("doStep h=nan", s.doStep, 0.0, math.nan)
    call("doStep h=-1", s.doStep, 0.0, -1.0)
    call("doStep h=0", s.doStep, 0.0, 0.0)
    call("doStep t=5 (FMU at 0)", s.doStep, 5.0, 10.0)
    call("doStep h=1e300", s.doStep, 0.0, 1e300)
    call("doStep good", s.doStep, 0.0, 10.0)
    call("doStep from 10 ulps off", s.doStep, 10.0 * (1 + 2e-16), 10.0)


def case_internal_step_bounds(f):
    t = f["TetherSat"]
    s = t.slave()
    call("setup", s.setupExperiment, None, 0.0)
    call("enter", s.enterInitializationMode)
    call("set internal_step 1e-300", s.setReal, [t.vr["internal_step"]], [1e-300])
    call("set internal_step 0.01", s.setReal, [t.vr["internal_step"]], [0.01])
    call("exit", s.exitInitializationMode)
    call("doStep 1e5 s at 0.01 s", s.doStep, 0.0, 1e5)
    call("doStep 10 s", s.doStep, 0.0, 10.0)


def case_garbage_state_bytes(f):
    t = f["TetherSat"]
    s = t.slave()
    init(t, s)
    steps(t, s, 0.0, 3)
    good = s.serializeFMUstate(s.getFMUstate())
    call("garbage", s.deSerializeFMUstate, b"garbage" * 20)
    call("empty", s.deSerializeFMUstate, b"")
    flipped = bytearray(good)
    flipped[len(flipped) // 2] ^= 0x20
    call("one bit flipped", s.deSerializeFMUstate, bytes(flipped))
    call("truncated", s.deSerializeFMUstate, good[:-5])
    o = f["Orbit"]
    so = o.slave("orbit")
    init(o, so)
    call("Orbit's bytes", s.deSerializeFMUstate, so.serializeFMUstate(so.getFMUstate()))
    call("Orbit's state", s.setFMUstate, so.getFMUstate())
    state = call("own bytes", s.deSerializeFMUstate, good)
    call("set own", s.setFMUstate, state)
    OUT["values"]["after"] = steps(t, s, 30.0, 2)


def case_fixed_parameter_after_initialization(f):
    t = f["TetherSat"]
    s = t.slave()
    init(t, s, l_u=60e3)
    before = steps(t, s, 0.0, 2)
    call("set l_u after init", s.setReal, [t.vr["l_u"]], [80e3])
    call("set aero after init", s.setBoolean, [t.vr["aero"]], [False])
    call("set input e after init", s.setReal, [t.vr["e"]], [1e-4])
    # a host that re-sends every start value at every step (the Compliance Checker's -i)
    call("re-send l_u after init", s.setReal, [t.vr["l_u"]], [60e3])
    call("re-send aero after init", s.setBoolean, [t.vr["aero"]], [True])
    call("re-send l_u and e after init", s.setReal, [t.vr["l_u"], t.vr["e"]], [60e3, 2e-4])
    call("re-send l_u, change m after init", s.setReal, [t.vr["l_u"], t.vr["m"]], [60e3, 400.0])
    OUT["values"]["l_u"] = s.getReal([t.vr["l_u"]])
    OUT["values"]["m"] = s.getReal([t.vr["m"]])
    OUT["values"]["e"] = s.getReal([t.vr["e"]])
    call("step after re-sends", s.doStep, 20.0, 10.0)
    a = f["Atmosphere"]
    sa = a.slave("atmosphere")
    init(a, sa)
    model = sa.getInteger([a.vr["model"]])[0]
    call("re-send Atmosphere model after init", sa.setInteger, [a.vr["model"]], [model])
    call("change Atmosphere model after init", sa.setInteger, [a.vr["model"]], [model % 3 + 1])
    OUT["values"]["model"] = [model] + sa.getInteger([a.vr["model"]])
    o = f["Orbit"]
    so = o.slave("orbit")
    init(o, so)
    call("set Orbit e0 = nan after init", so.setReal, [o.vr["e0"]], [math.nan])
    call("Orbit step", so.doStep, 0.0, 10.0)
    OUT["values"]["orbit"] = so.getReal([o.vr["e"], o.vr["x_B"], o.vr["altitude"]])
    OUT["values"]["before"] = before


def case_out_of_range_values(f):
    t = f["TetherSat"]
    s = t.slave()
    call("setup", s.setupExperiment, None, 0.0)
    call("enter", s.enterInitializationMode)
    call("set m -1", s.setReal, [t.vr["m"]], [-1.0])
    call("set m 0", s.setReal, [t.vr["m"]], [0.0])
    call("set i 4", s.setReal, [t.vr["i"]], [4.0])
    call("set rho nan", s.setReal, [t.vr["rho"]], [math.nan])
    call("set drho_dh inf", s.setReal, [t.vr["drho_dh"]], [math.inf])
    call("set aero 5", s.setBoolean, [t.vr["aero"]], [5])
    call("set l_u 200 km", s.setReal, [t.vr["l_u"]], [200e3])
    call("exit with l_u 200 km", s.exitInitializationMode)
    call("set l_u 60 km", s.setReal, [t.vr["l_u"]], [60e3])
    call("exit with l_u 60 km", s.exitInitializationMode)
    OUT["values"]["m"] = s.getReal([t.vr["m"]])
    a = f["Atmosphere"]
    sa = a.slave("atm")
    call("atm setup", sa.setupExperiment, None, 0.0)
    call("atm enter", sa.enterInitializationMode)
    call("atm set model 7", sa.setInteger, [a.vr["model"]], [7])
    call("atm set altitude 50 km", sa.setReal, [a.vr["altitude"]], [50e3])
    call("atm exit", sa.exitInitializationMode)


def case_wrong_call_sequence(f):
    t = f["TetherSat"]
    s = t.slave()
    call("getReal before enter", s.getReal, [t.vr["x"]])
    call("doStep before init", s.doStep, 0.0, 10.0)
    call("exit before enter", s.exitInitializationMode)
    call("terminate before init", s.terminate)
    call("setup", s.setupExperiment, None, 0.0)
    call("enter", s.enterInitializationMode)
    call("enter again", s.enterInitializationMode)
    call("setup in init mode", s.setupExperiment, None, 0.0)
    call("doStep in init mode", s.doStep, 0.0, 10.0)
    call("exit", s.exitInitializationMode)
    call("exit again", s.exitInitializationMode)
    call("step", s.doStep, 0.0, 10.0)
    call("terminate", s.terminate)
    call("doStep after terminate", s.doStep, 10.0, 10.0)
    call("terminate again", s.terminate)
    OUT["values"]["x after terminate"] = call("getReal after terminate", s.getReal, [t.vr["x"]])
    call("reset", s.reset)
    init(t, s)
    call("step after reset", s.doStep, 0.0, 10.0)
    call("cancelStep", s.cancelStep)
    call("free", s.freeInstance)


def case_wrong_guid(f):
    t = f["TetherSat"]
    s = t.slave(guid="{00000000-1111-2222-3333-444444444444}", instantiate=False)
    try:
        s.instantiate(callbacks=CALLBACKS, loggingOn=False)
        OUT["status"]["instantiate"] = 0
    except Exception:
        OUT["status"]["instantiate"] = -1  # fmpy: "Failed to instantiate FMU" (NULL)
    good = t.slave("right guid")
    init(t, good)
    call("step", good.doStep, 0.0, 10.0)


def case_freed_instance_pointer(f):
    t = f["TetherSat"]
    s = t.slave()
    init(t, s)
    comp = s.component
    # a handle of our own keeps the binary loaded after fmpy's freeInstance unloads its one
    dll = ctypes.CDLL(str(Path(t.dir) / "binaries" / "linux64" / "TetherSat.so"))
    dll.fmi2GetReal.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
    dll.fmi2DoStep.argtypes = [ctypes.c_void_p, c_double, c_double, ctypes.c_int]
    dll.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    call("free", s.freeInstance)
    vr, val = (c_uint * 1)(t.vr["x"]), (c_double * 1)()
    OUT["status"]["getReal on freed"] = dll.fmi2GetReal(comp, vr, 1, val)
    OUT["status"]["doStep on freed"] = dll.fmi2DoStep(comp, c_double(0.0), c_double(10.0), 1)
    OUT["status"]["getReal on a foreign pointer"] = dll.fmi2GetReal(
        ctypes.c_void_p(12345), vr, 1, val
    )
    dll.fmi2FreeInstance(comp)  # freeing twice: the host's bug, no harm
    OUT["status"]["free twice"] = 0
    call("a new instance after", good_run, f)


def case_fifty_failed_initializations(f):
    t = f["TetherSat"]
    for k in range(50):
        s = t.slave(f"bad{k}")
        init(t, s, l_u=200e3)
        OUT["status"][f"exit {k}"] = OUT["status"].pop("exit")
        s.freeInstance()
    import gc

    gc.collect()
    OUT["values"]["good"] = good_run(f)


def case_clean_good_run(f):
    OUT["values"]["good"] = good_run(f)


def case_host_imported_a_broken_tethersat(f):
    import tethersat.integrate.backend
    import tethersat.integrate.simulation
    import tethersat.model.kernel

    def broken(*args, **kwargs):
        raise RuntimeError("the host's tethersat, not the FMU's")

    tethersat.model.kernel._rhs = broken
    tethersat.integrate.backend.functions = broken
    tethersat.integrate.simulation.Propagator.advance = broken
    OUT["values"]["good"] = good_run(f)


def case_atmosphere_state_into_fresh_instance(f):
    a = f["Atmosphere"]
    s = a.slave("saved")
    init(a, s, altitude=100e3)
    call("step", s.doStep, 0.0, 10.0)
    blob = s.serializeFMUstate(s.getFMUstate())
    st = s.getFMUstate()
    fresh = a.slave("fresh")
    state = call("deserialize", fresh.deSerializeFMUstate, blob)
    call("set state", fresh.setFMUstate, state)
    OUT["values"]["rho restored"] = fresh.getReal([a.vr["rho"]])
    call("set altitude 300 km", fresh.setReal, [a.vr["altitude"]], [300e3])
    call("step fresh", fresh.doStep, 10.0, 10.0)
    OUT["values"]["rho at 300 km"] = fresh.getReal([a.vr["rho"]])
    other = a.slave("other")
    call("set state (pointer) into another", other.setFMUstate, st)
    call("set altitude 120 km", other.setReal, [a.vr["altitude"]], [120e3])
    OUT["values"]["rho at 120 km"] = other.getReal([a.vr["rho"]])


def case_discard_keeps_the_state(f):
    t = f["TetherSat"]
    s = t.slave()
    init(t, s, l_u=60e3, external_atmosphere=True, rho=3.26e-9 * 1.225, drho_dh=-5e-14)
    steps(t, s, 0.0, 3)
    before = s.getReal([t.vr["x"], t.vr["y"]])
    saved = s.getFMUstate()
    # rho + drho_dh (h - h_k) < 0 on one side of h_k: one of the two signs must be refused
    for sign in (1.0, -1.0):
        call("set drho_dh steep", s.setReal, [t.vr["drho_dh"]], [sign * 1.0])
        call("doStep", s.doStep, 30.0, 10.0)
        if OUT["status"]["doStep"]:
            break
        call("restore", s.setFMUstate, saved)
    OUT["values"]["same"] = s.getReal([t.vr["x"], t.vr["y"]]) == before
    OUT["values"]["time"] = s.getRealStatus(2)  # fmi2LastSuccessfulTime
    call("restore", s.setFMUstate, saved)
    call("doStep after restore", s.doStep, 30.0, 10.0)


CASES = {k[len("case_") :]: v for k, v in globals().items() if k.startswith("case_")}

if __name__ == "__main__":
    name, fmu_dir = sys.argv[1], Path(sys.argv[2])
    fmus = {n: FMU(fmu_dir / f"{n}.fmu") for n in ("TetherSat", "Orbit", "Atmosphere")}
    CASES[name](fmus)
    print(json.dumps(OUT))
