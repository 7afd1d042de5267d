"""The one backend rule (tethersat/integrate/backend.py): resolved from the machine and
TETHERSAT_KERNEL alone, never from what the process did before. Each backend runs the kernel's
one source."""

import json
import os
import subprocess
import sys

import pytest

from tethersat.errors import AtmosphereRangeError
from tethersat.integrate import backend
from tethersat.model import kernel

# five first calls, each of which resolves the backend if nothing did before it; every
# result printed as the hex of its bits
_CALLS = r"""
import json, math, sys
import numpy as np
from tethersat.integrate import backend
from tethersat.model.atmosphere import default_us76
from tethersat.integrate.batch import simulate_batch
from tethersat.analysis.floquet import floquet
from tethersat.fmu.models.tethersat import TetherSatModel
from tethersat.model.params import SystemParams
from tethersat.integrate.simulation import simulate
from tethersat.analysis.stability import equilibria

polar = SystemParams(length_m=100e3, eccentricity=1.5e-4, inclination_rad=math.pi / 2)


def fmu_step():
    m = TetherSatModel()
    m.values["l_u"] = 60e3
    m.initialize()
    for k in range(30):
        m.step(10.0 * k, 10.0)
    return np.array(m.prop.state + (m.values["tension"],))


CALLS = {
    "equilibria": lambda: equilibria(
        [SystemParams(length_m=L) for L in (20e3, 60e3, 100e3)], default_us76()
    ).x,
    "simulate": lambda: simulate(polar, orbits=0.5).states[-1],
    "simulate_batch": lambda: simulate_batch(
        [SystemParams(length_m=L, inclination_rad=1.0) for L in (40e3, 80e3)],
        duration_s=1500.0,
        keep_states=True,
    ).states[-1],
    "floquet": lambda: np.array(floquet(SystemParams(length_m=20e3)).multipliers),
    "fmu_step": fmu_step,
}
out = {name: np.asarray(CALLS[name]()).tobytes().hex() for name in sys.argv[1].split(",")}
out["backend"] = backend.resolve().name
print(json.dumps(out))
"""
NAMES = ("equilibria", "simulate", "simulate_batch", "floquet", "fmu_step")
# each call first once, and each last once
ORDERS = [NAMES[j:] + NAMES[:j] for j in range(len(NAMES))] + [NAMES[::-1]]


def _run(choice: str, order) -> dict:
    r = subprocess.run(
        [sys.executable, "-c", _CALLS, ",".join(order)],
        capture_output=True,
        text=True,
        env={**os.environ, "TETHERSAT_KERNEL": choice},
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize("choice", backend.CHOICES)
def test_every_order_of_first_calls_gives_the_same_bits(choice):
    if choice in ("compiled", "jit") and not backend.resolve().compiled:
        pytest.skip("no compiled kernel here")
    runs = [_run(choice, order) for order in ORDERS]
    assert all(r == runs[0] for r in runs[1:]), [r["backend"] for r in runs]
    want = {"python": "python", "jit": "jit"}.get(choice, backend.resolve().name)
    assert runs[0]["backend"] == want


def test_the_python_backend_runs_the_kernels_own_functions():
    """Not a second transcription: the Python backend calls the kernel module's functions
    themselves (on lists of floats); the compiled one is numba's compile of their code."""
    python = backend.functions(compiled=False)
    for name in kernel.PUBLIC:
        assert getattr(python, name).__wrapped__ is getattr(kernel, name), name
    if backend.resolve().name == "jit":
        jitted = backend._jit()
        assert jitted["rk4_point"].py_func.__code__ is kernel.rk4_point.__code__


def test_a_model_without_a_compiled_form_runs_as_python_by_its_own_delta():
    class Scaled:  # a density model of the user's own
        name = "scaled"
        h_min_m, h_max_m = 80e3, 1000e3

        def delta(self, h):
            if not self.h_min_m <= h <= self.h_max_m:
                raise AtmosphereRangeError(f"altitude {h} m")
            return 2.0

    assert backend.functions(Scaled()).compiled is False
    kind, air, coef = kernel.atmosphere_form(Scaled())
    assert kind == kernel.PYTHON_MODEL and coef.__class__ is Scaled
    assert kernel._delta(100e3, kind, air, coef) == (2.0, True)
    assert kernel._delta(50e3, kind, air, coef) == (0.0, False)  # outside: the step stops
    # clipped into its range for the equilibrium search, as the kernel's own kinds
    assert kernel._delta(50e3, kind + kernel.CLIPPED, air, coef) == (2.0, True)
    resolved = backend.resolve()
    assert resolved.compiled == (resolved.name != "python") and isinstance(resolved.reason, str)


def test_an_unknown_backend_is_refused_by_name():
    r = subprocess.run(
        [sys.executable, "-c", "from tethersat.integrate import backend; backend.resolve()"],
        capture_output=True,
        text=True,
        env={**os.environ, "TETHERSAT_KERNEL": "fast"},
    )
    assert r.returncode != 0
    assert "TETHERSAT_KERNEL must be one of auto, compiled, jit, python, got 'fast'" in r.stderr
