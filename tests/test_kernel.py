"""The compiled kernel (tethersat/model/kernel.py compiled by tethersat/integrate/backend.py)
against the same source run as Python, in this process and in a process of the python
backend; batched against single and Dask chunks against in-process."""

import dataclasses
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tethersat.errors import SimulationError
from tethersat.integrate import backend
from tethersat.integrate.batch import simulate_batch
from tethersat.integrate.simulation import initial_state, simulate
from tethersat.model import kernel
from tethersat.model.atmosphere import Exponential, HeldDensity, default_us76
from tethersat.model.frame import altitude_m
from tethersat.model.kernel import Coefficients
from tethersat.model.params import SystemParams

pytestmark = pytest.mark.skipif(
    not backend.resolve().compiled,
    reason="no compiled kernel here (numba missing, or TETHERSAT_KERNEL=python)",
)

POLAR = SystemParams(length_m=100e3, eccentricity=1.5e-4, inclination_rad=math.pi / 2)
ELEVEN = 2 * math.pi * 11


@pytest.mark.parametrize(
    "name, model, aero",
    [
        ("US76", default_us76(), True),
        ("exponential", Exponential(), True),
        ("held", HeldDensity(2.5e-10, -2.5e-10 / 40e3, 150e3), True),
        ("no air", default_us76(), False),
    ],
)
def test_compiled_rk4_equals_the_source_run_as_python_over_eleven_orbits(name, model, aero):
    p = POLAR.with_(aero=aero)
    s0, _ = initial_state(p, default_us76(), 100.0)
    k = Coefficients.of(p)
    h = p.omega * 5.0
    n = round(ELEVEN / h)
    args = (kernel.coefficients(k), *kernel.atmosphere_form(model, aero))
    pure, s = np.array(s0), np.array(s0)
    status, _ = backend.functions(compiled=False).rk4_point(
        0.0, pure, h, n, *args, kernel.NO_REEL.copy()
    )
    assert status == kernel.OK
    status, _ = backend.functions(model).rk4_point(0.0, s, h, n, *args, kernel.NO_REEL.copy())
    assert status == kernel.OK
    # the same operations in the same order: rounding apart (measured 8e-14 for US76)
    assert np.abs(s - pure).max() <= 1e-11 * np.abs(pure).max()


def _in_a_pure_process(code: str):
    """What ``code`` prints as JSON, run in a process without the compiled kernel."""
    r = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={**os.environ, "TETHERSAT_KERNEL": "python"},
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def _grid():
    return [
        SystemParams(length_m=L, mass_kg=m, inclination_rad=i, eccentricity=e)
        for L in (60e3, 90e3)
        for m in (500.0, 1000.0)
        for i in (0.3, 1.4)
        for e in (0.0, 1.5e-4)
    ]


def test_batched_equals_single_and_the_numpy_batch():
    ps = _grid()
    kw = dict(duration_s=3 * 2 * math.pi / ps[0].omega, output_step_s=10.0, perturbation_m=0.0)
    b = simulate_batch(ps, keep_states=True, **kw)
    for j in (0, 5, 15):
        one = simulate(ps[j], **kw)
        assert np.abs(b.states[:, j] - one.states).max() <= 1e-12 * np.abs(one.states).max()
    # the numpy batched pass (the python backend) in a process without the compiled kernel
    code = (
        "import json, math\nfrom tethersat.integrate.batch import simulate_batch\n"
        "from tethersat.model.params import SystemParams\n"
        f"ps = [SystemParams(**d) for d in {[dataclasses.asdict(p) for p in ps]!r}]\n"
        f"b = simulate_batch(ps, duration_s={kw['duration_s']!r}, output_step_s=10.0, "
        "perturbation_m=0.0)\nprint(json.dumps([b.delta_z.tolist(), b.delta_y_e.tolist()]))"
    )
    dz, dye = (np.array(v) for v in _in_a_pure_process(code))
    assert np.allclose(b.delta_z, dz, rtol=1e-9, atol=1e-15)
    assert np.allclose(b.delta_y_e, dye, rtol=1e-9, atol=1e-15)


def test_the_batchs_figures_are_those_of_its_kept_states():
    """Delta z and Delta y_e (Figs. 9 and 5), which run_batch keeps as it goes, against the
    same maxima taken afterwards from the states on the output grid, with Eq. (4)'s y_B from
    tethersat.model.frame: an eccentric orbit, so that the orbiter's offset counts."""
    from tethersat.model.frame import orbiter_offset

    ps = [p.with_(eccentricity=1e-3) for p in _grid()[:6]]
    kw = dict(duration_s=2 * 2 * math.pi / ps[0].omega, output_step_s=10.0, perturbation_m=100.0)
    b = simulate_batch(ps, keep_states=True, **kw)
    for j, p in enumerate(ps):
        s = b.states[:, j]
        _, y_B = orbiter_offset(p.eccentricity, p.Pi_l, p.omega * b.time_s)
        dye = np.abs(s[1:, 1] - s[0, 1] - y_B[1:]).max()
        assert b.delta_y_e[j] == pytest.approx(dye, rel=1e-12)
        assert b.delta_z[j] == pytest.approx(np.abs(s[:, 2] - s[0, 2]).max(), rel=1e-12)
        assert np.abs(y_B).max() > 10 * dye  # the offset dominates: a sign off would show


def test_a_failing_point_of_a_batch_is_named_by_its_index():
    ps = [SystemParams(length_m=60e3), SystemParams(length_m=110e3)]  # the 110 km one leaves
    with pytest.raises(SimulationError) as exc:
        simulate_batch(ps, duration_s=40 * 2 * math.pi / ps[0].omega, perturbation_m=100.0)
    assert exc.value.index == 1 and "left the atmosphere's range" in str(exc.value)


def test_dask_chunks_equal_the_in_process_batch():
    from tethersat.cosim.sweep import batched as sw

    ps = _grid() * 40  # 640 points: three chunks
    kw = dict(
        duration_s=2 * 2 * math.pi / ps[0].omega,
        output_step_s=10.0,
        internal_step_s=5.0,
        perturbation_m=0.0,
    )
    here = sw.batched_runs(ps, kw, None, None, None, None)
    seen = []
    there = sw.batched_runs(ps, kw, lambda k, n: seen.append((k, n)), None, 2, None)
    assert np.array_equal(here[0], there[0]) and np.array_equal(here[1], there[1])
    assert here[2] == there[2] and seen[-1] == (3, 3)


def test_a_propagator_on_the_compiled_kernel_follows_the_pure_one_step_by_step():
    # the FMU's sequence: held external density changing every communication step
    from tethersat.integrate.propagator import Propagator

    p = POLAR
    s0, _ = initial_state(p, default_us76(), 0.0)
    props = [Propagator(p, s0, 0.0, default_us76(), 5.0, compiled=c) for c in (False, True)]
    assert [q.compiled for q in props] == [False, True]
    for j in range(600):
        for q in props:
            h = q.outputs()["altitude_m"]
            rho, drho = default_us76().density_and_gradient(h)
            q.hold_density(rho, drho, h)
            q.advance(10.0 * j, 10.0)
    a, b = (np.array(q.state) for q in props)
    assert np.abs(a - b).max() <= 1e-11 * np.abs(a).max()
    assert props[0].rhs_evaluations == props[1].rhs_evaluations == 600 * 2 * 4


def test_simulate_takes_the_compiled_kernel_by_the_rule_and_agrees_with_the_pure_path():
    assert backend.functions(default_us76()).compiled  # numba works here: the rule says compiled
    mine = simulate(POLAR, orbits=11)
    assert np.array_equal(mine.states, simulate(POLAR, orbits=11, compiled=True).states)
    pure = np.array(_in_a_pure_process(_SIM_PURE))
    assert np.abs(mine.states[-1] - pure).max() <= 1e-11 * np.abs(pure).max()


def test_the_same_call_gives_the_same_bits_in_a_fresh_process_as_after_a_batch():
    """The rule never depends on what the process did before: a first call in a fresh process
    (numba not yet imported) equals the same call in this process, after batches and Floquet."""
    simulate_batch(_grid()[:2], duration_s=600.0)
    here = simulate(POLAR, orbits=3).states[-1].tolist()
    fresh = subprocess.run(
        [sys.executable, "-c", _SIM_FRESH], capture_output=True, text=True, check=True
    )
    assert json.loads(fresh.stdout) == here


_SIM_FRESH = """
import json, math
from tethersat.model.params import SystemParams
from tethersat.integrate.simulation import simulate
p = SystemParams(length_m=100e3, eccentricity=1.5e-4, inclination_rad=math.pi / 2)
print(json.dumps(simulate(p, orbits=3).states[-1].tolist()))
"""


def test_the_compiled_rows_are_the_output_steps_one_at_a_time_to_the_bit():
    """simulate's compiled path makes its rows in blocks (kernel.run_point): the same as the
    Propagator stepping one output step at a time, the shortened last step included."""
    from tethersat.integrate.propagator import Propagator
    from tethersat.integrate.simulation import initial_state

    run = simulate(POLAR, duration_s=12_345.0, output_step_s=10.0)
    s0, _ = initial_state(POLAR, default_us76(), 0.0)
    prop = Propagator(POLAR, s0, 0.0, default_us76(), 5.0, compiled=True)
    for k in range(len(run.time_s) - 1):
        prop.advance(10.0 * k, min(10.0, 12_345.0 - 10.0 * k))
        assert prop.time_s == run.time_s[k + 1]
        assert np.array_equal(np.array(prop.state), run.states[k + 1]), k
    assert run.rhs_evaluations == prop.rhs_evaluations


def test_an_unknown_backend_is_refused_by_name(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "tethersat", "simulate", "--length-km", "60", "--mass-kg", "500",
         "--orbits", "0.1", "--json"],
        capture_output=True, text=True, env={**os.environ, "TETHERSAT_KERNEL": "fast"},
        cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 2 and list(tmp_path.iterdir()) == []  # nothing written
    assert "TETHERSAT_KERNEL must be one of auto, compiled, jit, python, got 'fast'" in r.stderr


_SIM_PURE = """
import json, math
from tethersat.integrate import backend
from tethersat.model.params import SystemParams
from tethersat.integrate.simulation import simulate
assert not backend.resolve().compiled
p = SystemParams(length_m=100e3, eccentricity=1.5e-4, inclination_rad=math.pi / 2)
print(json.dumps(simulate(p, orbits=11).states[-1].tolist()))
"""


def test_an_atmosphere_the_kernel_does_not_know_runs_on_the_pure_paths():
    class Scaled:  # a user's own density model: US76 times 1.3, the DensityModel interface
        name = "scaled US76"

        def __init__(self):
            self.base = default_us76()
            self.h_min_m, self.h_max_m = self.base.h_min_m, self.base.h_max_m

        def delta(self, h):
            return 1.3 * self.base.delta(h)

        def delta_array(self, h):
            return 1.3 * self.base.delta_array(h)

        def density(self, h):
            return 1.3 * self.base.density(h)

        def log_gradient(self, h):
            return self.base.log_gradient(h)

    assert not kernel.supports(Scaled()) and not backend.functions(Scaled()).compiled
    ps = _grid()[:3]
    kw = dict(duration_s=2 * 2 * math.pi / ps[0].omega, output_step_s=10.0, perturbation_m=0.0)
    b = simulate_batch(ps, atmosphere=Scaled(), keep_states=True, **kw)
    one = simulate(ps[1], atmosphere=Scaled(), **kw)
    assert np.abs(b.states[:, 1] - one.states).max() <= 1e-12 * np.abs(one.states).max()
    # denser air, other answer: the model was used, not silently replaced by US76
    us76 = simulate(ps[1], **kw)
    assert np.abs(us76.states[-1] - one.states[-1]).max() > 1e-9


def test_the_kernels_outputs_are_simulations_outputs_to_the_bit():
    """kernel.outputs_row (what the compiled step publishes) against simulation.outputs, the
    one reference, on random states: slack and taut tethers, a reeled length, a roll clipped
    at +-90 deg, every orbit; as Python to the bit, compiled (advance_point without a step,
    and a Propagator's steps) to the bit but the Earth radius's last one (``_same``)."""
    from tethersat.integrate.outputs import ROW_KEYS, output_terms, outputs
    from tethersat.integrate.propagator import Propagator

    rng = np.random.default_rng(7)
    for p in (POLAR, SystemParams(length_m=60e3, mass_kg=1e3, eccentricity=0.008)):
        op, K = output_terms(p), kernel.coefficients(Coefficients.of(p))
        for j in range(300):
            t = float(rng.uniform(-50.0, 50.0))
            s = rng.normal(0.0, 0.5, 6) + (1.0, 0, 0, 0, 0, 0)
            if j % 10 == 0:
                s[:2] = 1e-9  # a roll of 90 deg: z / l rounds past 1
            lam = float(rng.uniform(0.5, 1.5))
            row, made = np.zeros(len(ROW_KEYS)), np.zeros(len(ROW_KEYS))
            kernel.outputs_row(t, s.tolist(), lam, op, row)  # the module is Python
            reel = kernel.NO_REEL.copy()
            reel[kernel.LAM] = lam
            st, _ = backend.functions().advance_point(  # compiled: no step, the outputs at t
                t, s.copy(), 0.0, 0, K, kernel.NO_AIR, np.zeros(1), kernel._EMPTY, reel,
                kernel.EQ4_ORBIT, t, -math.inf, math.inf, np.array(op), made,
            )  # fmt: skip
            want = [outputs(p, t, tuple(s.tolist()), lam=lam)[k] for k in ROW_KEYS]
            assert st == kernel.OK and row.tolist() == want and _same(made.tolist(), want), j
    s0, _ = initial_state(POLAR, default_us76(), 100.0)
    prop = Propagator(POLAR, s0, 0.0, default_us76(), 5.0, compiled=True)
    for k in range(200):
        prop.advance(10.0 * k, 10.0)
        made = prop.outputs_row()  # the kernel's row, made in the step
        want = prop.outputs()
        assert _same(made, [want[key] for key in ROW_KEYS]), k
    prop.set_params(POLAR.with_(eccentricity=1e-3))  # another orbit: computed afresh
    assert prop.outputs_row() == [prop.outputs()[key] for key in ROW_KEYS]


def _same(made: list, want: list) -> bool:
    """Compiled outputs against simulation.outputs's: every bit, but the altitude's Earth
    radius's last one. frame.altitude_m's ``** 0.5`` is libm's pow(x, 0.5) as Python runs
    it, a correctly rounded square root compiled (and in numpy): the radius (6.4e6 m) differs
    by one ulp (9.3e-10 m) for some states, and so does the altitude, R0 - radius - x l_u."""
    from tethersat.constants import WGS84_A_M
    from tethersat.integrate.outputs import ROW_KEYS

    j = ROW_KEYS.index("altitude_m")
    rest = made[:j] + made[j + 1 :] == want[:j] + want[j + 1 :]
    return rest and abs(made[j] - want[j]) <= np.spacing(WGS84_A_M)


def test_a_compiled_step_that_fails_says_what_the_pure_step_says():
    """advance_point's statuses raise advance's own errors, at the same step as the pure
    path: US76's floor inside the steps (the model's words), a held density extrapolated
    below zero, a non-finite state; the end of a step outside the range is LEFT, at the
    altitude the Python backend computes there."""
    from tethersat.errors import AtmosphereRangeError, PhysicalEvent
    from tethersat.integrate.outputs import output_terms
    from tethersat.integrate.propagator import Propagator

    def fail(compiled, p, dy, held):
        s0, _ = initial_state(p, default_us76(), dy)
        prop = Propagator(p, s0, 0.0, default_us76(), 5.0, compiled=compiled)
        if held is not None:
            prop.hold_density(held[0], held[1], prop.outputs()["altitude_m"])
        with pytest.raises((SimulationError, AtmosphereRangeError)) as exc:
            for k in range(20_000):
                start = prop.get_state()
                prop.advance(10.0 * k, 10.0)
        assert prop.get_state() == start  # a failed step changes nothing
        # the altitude in the message to rounding: the two paths agree to ~1e-13 per orbit
        words, _, got = str(exc.value).rpartition(" got ")
        return type(exc.value), words or got, k, float(got.rstrip(")")) if words else 0.0

    def same(a, b):
        return a[:3] == b[:3] and abs(a[3] - b[3]) <= 1e-9 * abs(a[3])

    floor = [fail(c, SystemParams(length_m=110e3), 100.0, None) for c in (False, True)]
    assert same(*floor) and floor[0][0] is PhysicalEvent and floor[0][2] == 9426
    assert "atmosphere's floor at 80 km" in floor[0][1]
    negative = [fail(c, POLAR, 0.0, (1e-9, -2e-10)) for c in (False, True)]
    assert same(*negative) and negative[0][0] is AtmosphereRangeError
    water = [fail(c, POLAR, 0.0, (1e3, 0.0)) for c in (False, True)]
    assert water[0] == water[1] == (SimulationError, _non_finite_at_zero(), 0, 0.0)

    s0, _ = initial_state(POLAR, default_us76(), 0.0)
    s, row = np.array(s0), np.zeros(13)
    K = kernel.coefficients(Coefficients.of(POLAR))
    h = POLAR.omega * 5.0
    st, alt = backend.functions().advance_point(
        0.0, s, h, 2, K, *kernel.atmosphere_form(default_us76()), kernel.NO_REEL.copy(),
        kernel.EQ4_ORBIT, 2 * h, 150e3, 1e6, np.array(output_terms(POLAR)), row,
    )  # fmt: skip
    k = Coefficients.of(POLAR)
    assert st == kernel.LEFT and alt == altitude_m(
        k.R0, s[0], k.l_u, k.sin2_i * math.sin(2 * h) ** 2
    )


def _non_finite_at_zero() -> str:
    return "state became non-finite in the step from t=0.0 s"


# --- the ahead-of-time module (tethersat.integrate.aot) against numba's just-in-time compile

_EVERY_PATH = """
import json, math, sys
import numpy as np
from tethersat.integrate import backend
from tethersat.model import kernel
from tethersat.model.atmosphere import Exponential, HeldDensity, default_us76
from tethersat.integrate.batch import simulate_batch
from tethersat.model.dynamics import Coefficients
from tethersat.analysis.floquet import floquet
from tethersat.model.params import SystemParams
from tethersat.model.reel import ReelProfile
from tethersat.integrate.simulation import simulate
from tethersat.analysis.stability import equilibria
polar = SystemParams(length_m=100e3, eccentricity=1.5e-4, inclination_rad=math.pi / 2)
out = {"numba": "numba" in sys.modules}
out["polar"] = simulate(polar, orbits=3).states[-1].tolist()  # run_point, US76
out["exponential"] = simulate(polar, orbits=1, atmosphere=Exponential()).states[-1].tolist()
out["no air"] = simulate(polar.with_(aero=False), orbits=1).states[-1].tolist()
reel = ReelProfile(rate_m_s=-2.0)
out["reel"] = simulate(polar, orbits=1, reel=reel).states[-1].tolist()
low = simulate(SystemParams(length_m=110e3), orbits=40, perturbation_m=100.0)  # leaves
out["leaves"] = [low.error or str(low.ended_by), low.time_s[-1].item()]
s = np.array(simulate(polar, orbits=0.1).states[-1])
held = kernel.atmosphere_form(HeldDensity(2.5e-10, -2.5e-10 / 40e3, 150e3))
K = kernel.coefficients(Coefficients.of(polar))
st, alt = backend.functions().rk4_point(0.0, s, 0.01, 50, K, *held, kernel.NO_REEL.copy())
out["held"] = [int(st), s.tolist()]
from tethersat.integrate.simulation import initial_state
from tethersat.integrate.propagator import Propagator
prop = Propagator(polar, initial_state(polar, default_us76(), 50.0)[0], 0.0, default_us76(), 5.0,
                  compiled=True)  # the FMU's step: advance_point
for k in range(500):
    prop.hold_density(2.5e-10, -2.5e-10 / 40e3, 100e3)
    prop.advance(10.0 * k, 10.0)
out["advance_point"] = [list(prop.state), prop.outputs_row()]
grid = [SystemParams(length_m=L, inclination_rad=i) for L in (60e3, 90e3) for i in (0.3, 1.4)]
b = simulate_batch(grid, duration_s=3000.0, keep_states=True)  # run_batch on all cores
out["batch"] = b.states[-1].tolist()
eq = equilibria([SystemParams(length_m=L) for L in np.linspace(20e3, 110e3, 1200)],
                default_us76())  # the parallel equilibrium search
out["equilibria"] = eq.x.tolist()
out["floquet"] = [[m.real, m.imag] for m in floquet(polar).multipliers]  # run_batch, serial
out["numba after"] = "numba" in sys.modules
print(json.dumps(out))
"""


def _every_path(choice: str, **env) -> dict:
    r = subprocess.run(
        [sys.executable, "-c", _EVERY_PATH],
        capture_output=True,
        text=True,
        env={**os.environ, "TETHERSAT_KERNEL": choice, **env},
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def ahead_of_time():
    from tethersat.integrate import aot

    path = aot.build()
    if path is None:
        pytest.skip("numba.pycc cannot compile here")
    return path


def test_the_ahead_of_time_kernel_gives_the_jit_kernels_bits_without_numba(ahead_of_time):
    aot, jit = _every_path("auto"), _every_path("jit")
    # a single run never imports numba; a batch on all cores (a sweep) does, on demand
    assert aot.pop("numba") is False and jit.pop("numba") is False
    assert aot.pop("numba after") is True and jit.pop("numba after") is True
    assert aot == jit  # every path, the failure's message and time included, to the bit
    assert "reached the atmosphere's floor at 80 km" in aot["leaves"][0]  # a failed step too


def test_a_damaged_ahead_of_time_module_falls_back_to_numbas_compile(tmp_path, ahead_of_time):
    # numba's cache of these sources comes along (35 s of compile otherwise): the fallback is
    # what is tested, and numba takes its cache only for the very same sources
    real = Path(backend.cache_folder())
    if real.is_dir():
        shutil.copytree(
            real,
            tmp_path / "tethersat" / "numba" / real.name,
            ignore=shutil.ignore_patterns("aot-*"),
        )
    env = {"XDG_CACHE_HOME": str(tmp_path)}
    code = (
        "import sys\nfrom tethersat.integrate import backend\nprint(backend.aot_path())\n"
        "assert backend.resolve().compiled\n"
        "print(type(backend.functions().rk4_point).__name__, 'numba' in sys.modules)"
    )
    run = [sys.executable, "-c", code]
    env = {**os.environ, "TETHERSAT_KERNEL": "auto", **env}
    path = subprocess.run(run, capture_output=True, text=True, env=env, check=True).stdout
    damaged = Path(path.splitlines()[0])
    damaged.parent.mkdir(parents=True)
    damaged.write_bytes(b"\x7fELF not a module")
    r = subprocess.run(run, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[1] == "CPUDispatcher True"  # numba's, the same bits (above)
    shutil.copy(ahead_of_time, damaged)
    r = subprocess.run(run, capture_output=True, text=True, env=env, check=True)
    assert r.stdout.splitlines()[1] == "builtin_function_or_method False"


def test_the_ahead_of_time_compile_refuses_a_target_of_other_sources(tmp_path):
    """The module's path names the hash of the sources it is made of: a compile whose own
    kernel would not be found there (another tethersat first on the path) writes nothing."""
    other = tmp_path / "kernel-0000" / "aot-numpy2" / f"{backend.AOT_MODULE}.so"
    r = subprocess.run(
        [sys.executable, "-m", "tethersat.integrate.aot", str(tmp_path), str(other)],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and f"are not those of {other}" in r.stderr
    assert list(tmp_path.iterdir()) == []


def test_asking_for_the_ahead_of_time_build_never_imports_numba():
    """The process that asks for the build (a first `tethersat run`) runs on the module
    afterwards: numba, 63 MB, must not have entered it to see whether pycc is there."""
    code = (
        "import sys\nfrom tethersat.integrate import aot, backend\n"
        "assert aot._pycc_available() and aot.ensure() is not None\n"
        "assert backend.resolve().name == 'aot'\nprint('numba' in sys.modules)"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"
