"""The FMUs: build, validate, match the core, state, errors, independence (FMI 2.0 CS)."""

import math
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import docs_page
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from lxml import etree

from tethersat.cosim.master import Component, Connection, Master, System
from tethersat.files.record import read_results
from tethersat.fmu.build import private_package
from tethersat.fmu.tables import DEFAULT_EXPERIMENTS, FMU_NAMES, SPECS

W = math.sqrt(3.986004418e14 / 6.5779e6**3)
ELEVEN_ORBITS_S = 2 * math.pi * 11 / W


class Slave:
    """A TetherSat (or other) instance driven directly, with its log collected."""

    def __init__(self, fmu, name="a"):
        from tethersat.cosim.master import _Instance

        self.log = []
        self.inst = _Instance(Component(name, fmu), extract(str(fmu)), self.log)
        self.s = self.inst.slave
        self.s.instantiate(callbacks=self.inst.callbacks, loggingOn=True)
        self.md = self.inst.md

    def vr(self, name):
        return self.inst.vars[name].valueReference

    def init(self, **values):
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        for k, v in values.items():
            self.inst.set(k, v, 0.0)
        self.s.exitInitializationMode()

    def real(self, *names):
        return self.s.getReal([self.vr(n) for n in names])

    def messages(self):
        return " | ".join(m for _, _, m in self.log)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmu_validates_with_no_problem_and_is_self_describing(fmus, name):
    assert validate_fmu(str(fmus[name])) == []
    md = read_model_description(str(fmus[name]))
    assert md.description and md.coSimulation.canGetAndSetFMUstate
    assert md.coSimulation.canSerializeFMUstate
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit, v.name
    with zipfile.ZipFile(fmus[name]) as z:
        doc = z.read("documentation/index.html").decode()
        xml = etree.fromstring(z.read("modelDescription.xml"))
        names = z.namelist()
        requirements = z.read("resources/requirements.txt").decode()
        icon = z.read("model.png")
    pkg = private_package(name, md.guid)
    assert (
        f"resources/{pkg}/model/kernel.py" in names
        and f"resources/{pkg}/integrate/backend.py" in names
        and f"resources/{pkg}/fmu/models/tethersat.py" in names
    )
    # only what it runs: no command line, master, report or sweeps, no stray copy of tethersat
    assert not any(
        n.startswith(("resources/tethersat/", f"resources/{pkg}/cosim/"))
        or n.endswith(("/cli.py", "/reproduce.py", "/fmu/build.py"))
        for n in names
    )
    assert "CPython 3.10+" in requirements  # pyproject's requires-python: the binary links none
    assert re.search(r"^numpy(?=.*>=\d)(?=.*<\d)", requirements, re.M), requirements  # a range
    assert "scipy" not in requirements  # no FMU imports it at run time
    assert icon.startswith(b"\x89PNG\r\n") and 'src="../model.png"' in doc
    assert md.author and md.license == "MIT" and "Copyright" in xml.get("copyright")
    assert md.generationTool.startswith("tethersat ") and "pythonfmu 0.7.0" in md.generationTool
    assert md.guid in doc and pkg in doc
    for var in SPECS[name]:
        assert f"<code>{var.name}</code>" in doc
    # the host setup that tests/test_cross_tool.py uses
    assert "TETHERSAT_PYTHON" in doc and "requirements.txt" in doc
    assert len(xml.findall("ModelStructure/InitialUnknowns/Unknown")) == len(md.outputs)


def test_tethersat_declares_true_output_dependencies(fmus):
    md = read_model_description(str(fmus["TetherSat"]))
    deps = {u.variable.name: sorted(d.name for d in u.dependencies) for u in md.outputs}
    assert deps["x"] == [] and deps["u"] == []
    assert deps["pitch"] == ["e", "x_B", "y_B"] and deps["altitude"] == ["arg_latitude", "i"]
    assert float(md.defaultExperiment.stopTime) == pytest.approx(ELEVEN_ORBITS_S, rel=1e-12)
    assert float(md.defaultExperiment.stepSize) == 10.0
    m = {v.name: v for v in md.modelVariables}
    assert m["m"].unit == "kg" and m["tension"].unit == "N" and m["drho_dh"].unit == "kg/m4"
    assert float(m["i"].max) == pytest.approx(math.pi)


@pytest.mark.parametrize("length_km, e, inc_deg", [(60, 0.0, 0.0), (100, 1.5e-4, 90.0)])
def test_tethersat_alone_matches_tethersat_simulate(fmus, tmp_path, length_km, e, inc_deg):
    out = tmp_path / "cli"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "tethersat",
            "simulate",
            "--length-km",
            str(length_km),
            "--mass-kg",
            "500",
            "--eccentricity",
            str(e),
            "--inclination-deg",
            str(inc_deg),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    cli = read_results(out / "results.csv").data
    dy0 = 100.0 if inc_deg == 0 else 0.0  # the CLI's docs/model.md default
    res = simulate_fmu(
        str(fmus["TetherSat"]),
        stop_time=cli["time"][-1],
        output_interval=10.0,
        start_values={"l_u": length_km * 1e3, "e": e, "i": math.radians(inc_deg), "dy0": dy0},
        output=["pitch", "roll", "tension"],
    )
    np.testing.assert_allclose(res["time"], cli["time"], rtol=0, atol=1e-9)
    for fmu_name, col in [("pitch", "pitch"), ("roll", "roll"), ("tension", "tension")]:
        scale = max(np.abs(cli[col]).max(), 1e-300)
        assert np.abs(res[fmu_name] - cli[col]).max() <= 1e-9 * scale, fmu_name
    if inc_deg:
        assert np.abs(cli["roll"]).max() > 1e-4  # the comparison covered a real roll


def coupled(fmus, e0=1.5e-4, l_u=100e3):
    return System(
        [
            Component("orbit", fmus["Orbit"], {"e0": e0}),
            Component("tether", fmus["TetherSat"], {"l_u": l_u, "external_atmosphere": True}),
            Component("atm", fmus["Atmosphere"], {}),
        ],
        [
            Connection("orbit", "e", "tether", "e"),
            Connection("orbit", "i", "tether", "i"),
            Connection("tether", "altitude", "atm", "altitude"),
            Connection("atm", "rho", "tether", "rho"),
            Connection("atm", "drho_dh", "tether", "drho_dh"),
        ],
    )


def test_three_coupled_fmus_match_tethersat_alone(fmus):
    alone = System([Component("tether", fmus["TetherSat"], {"l_u": 100e3, "e": 1.5e-4})], [])
    ra = Master(alone, 10.0, record=["tether.pitch"]).run(ELEVEN_ORBITS_S)
    rc = Master(coupled(fmus), 10.0, record=["tether.pitch", "atm.rho"]).run(ELEVEN_ORBITS_S)
    assert ra.error is None and rc.error is None
    amp_a, amp_c = np.ptp(ra["tether.pitch"]), np.ptp(rc["tether.pitch"])
    assert abs(amp_c / amp_a - 1.0) < 1e-4
    # the whole history, not only its range: the held density and its gradient, extrapolated
    # inside each 10 s step, follow the embedded US76 to 3.2e-5 of the swing over 11 orbits
    diff = np.abs(ra["tether.pitch"] - rc["tether.pitch"]).max()
    assert 1e-9 * amp_a < diff < 1e-4 * amp_a
    assert amp_a > 0.1  # the unstable 100 km case: a real swing
    assert not np.array_equal(ra["tether.pitch"], rc["tether.pitch"])  # two distinct paths
    assert 1e-7 < rc["atm.rho"].min() < rc["atm.rho"].max() < 1e-6


def run_steps(sl, t0, n, h=10.0):
    out = []
    for k in range(n):
        sl.s.doStep(t0 + k * h, h)
        out.append(sl.real("pitch", "roll", "tension", "x", "y", "altitude"))
    return out


@pytest.mark.parametrize("serialize", [False, True])
def test_restored_state_replays_bit_for_bit(fmus, serialize):
    sl = Slave(fmus["TetherSat"])
    sl.init(l_u=90e3, e=1e-3, i=1.0, internal_step=3.0)
    run_steps(sl, 0.0, 50)
    state = sl.s.getFMUstate()
    if serialize:
        state = sl.s.deSerializeFMUstate(sl.s.serializeFMUstate(state))
    first = run_steps(sl, 500.0, 40)
    sl.s.setFMUstate(state)
    again = run_steps(sl, 500.0, 40)
    assert first == again
    # and into a second, fresh instance: the state holds everything
    other = Slave(fmus["TetherSat"], "b")
    other.init(l_u=90e3)
    blob = sl.s.serializeFMUstate(sl.s.getFMUstate())
    sl2 = run_steps(sl, 900.0, 5)
    other.s.setFMUstate(other.s.deSerializeFMUstate(blob))
    assert run_steps(other, 900.0, 5) == sl2


def test_bad_parameter_is_refused_when_set_with_its_name_value_and_range(fmus):
    sl = Slave(fmus["TetherSat"])
    sl.s.setupExperiment(startTime=0.0)
    sl.s.enterInitializationMode()
    with pytest.raises(FMICallException, match="error"):
        sl.s.setReal([sl.vr("m")], [-1.0])
    assert "m must be in [1, 1e6] kg, got -1.0" in sl.messages()
    sl.s.exitInitializationMode()  # the default m stays: still usable
    assert sl.s.getReal([sl.vr("m")]) == [500.0]


def test_too_long_tether_fails_initialization(fmus):
    sl = Slave(fmus["TetherSat"])
    sl.s.setupExperiment(startTime=0.0)
    sl.s.enterInitializationMode()
    sl.inst.set("l_u", 200e3, 0.0)
    with pytest.raises(FMICallException):
        sl.s.exitInitializationMode()
    assert "l_u must be in [100, 118275.2] m for this orbit and tether" in sl.messages()


@pytest.mark.parametrize(
    "name, value, needle",
    [
        ("rho", math.nan, "rho must be in [0, inf) kg/m3, got nan"),
        ("i", 4.0, "i must be in [0, 3.141593] rad, got 4.0"),
        ("e", math.nan, "e must be in [0, 0.01], got nan"),
        ("drho_dh", math.inf, "drho_dh must be a finite number, got inf"),
    ],
)
def test_an_input_out_of_its_range_is_refused_and_nothing_changes(fmus, name, value, needle):
    sl = Slave(fmus["TetherSat"])
    sl.init(l_u=60e3, external_atmosphere=True, rho=3.26e-9 * 1.225, drho_dh=-5e-14)
    run_steps(sl, 0.0, 3)
    before = sl.real("x", "y", name)
    with pytest.raises(FMICallException, match="error"):
        sl.s.setReal([sl.vr(name)], [value])
    assert needle in sl.messages()
    assert sl.real("x", "y", name) == before  # nothing computed is lost
    ref = Slave(fmus["TetherSat"], "ref")
    ref.init(l_u=60e3, external_atmosphere=True, rho=3.26e-9 * 1.225, drho_dh=-5e-14)
    assert run_steps(sl, 30.0, 2) == run_steps(ref, 0.0, 5)[3:]  # and it runs on as if never
    sl.s.terminate()


def test_a_step_the_physics_cannot_take_is_a_logged_discard_and_the_state_is_kept(fmus):
    sl = Slave(fmus["TetherSat"])
    sl.init(l_u=60e3, external_atmosphere=True, rho=3.26e-9 * 1.225, drho_dh=-5e-14)
    run_steps(sl, 0.0, 3)
    before = sl.real("x", "y")
    saved = sl.s.getFMUstate()
    discarded = False
    for sign in (1.0, -1.0):  # rho + drho_dh (h - h_k) < 0 on one side of h_k
        sl.inst.set("drho_dh", sign, 30.0)
        try:
            sl.s.doStep(30.0, 10.0)
        except FMICallException as exc:
            assert "discard" in str(exc)
            discarded = True
            break
        sl.s.setFMUstate(saved)
    assert discarded
    assert "must be >= 0; the state stays at t = 30.0 s" in sl.messages()
    assert sl.real("x", "y") == before
    assert sl.s.getRealStatus(2) == 30.0  # fmi2LastSuccessfulTime


def test_atmosphere_refuses_an_altitude_outside_its_range(fmus):
    sl = Slave(fmus["Atmosphere"])
    sl.init(altitude=120e3)
    assert sl.real("rho")[0] == pytest.approx(2.222e-8, rel=1e-3)
    with pytest.raises(FMICallException, match="error"):
        sl.s.setReal([sl.vr("altitude")], [50e3])
    assert "altitude must be in [80000, 1e6] m, got 50000.0" in sl.messages()
    assert sl.real("rho")[0] == pytest.approx(2.222e-8, rel=1e-3)
    sl.s.doStep(0.0, 1.0)


def test_two_instances_in_one_process_are_independent(fmus):
    a, b = Slave(fmus["TetherSat"], "a"), Slave(fmus["TetherSat"], "b")
    a.init(l_u=60e3)
    b.init(l_u=100e3, e=1.5e-4)
    ra, rb = [], []
    for k in range(30):
        ra += run_steps(a, k * 10.0, 1)
        rb += run_steps(b, k * 10.0, 1)
    solo = Slave(fmus["TetherSat"], "c")
    solo.init(l_u=60e3)
    assert run_steps(solo, 0.0, 30) == ra
    assert ra != rb


def test_reset_returns_to_a_fresh_instance(fmus):
    sl = Slave(fmus["TetherSat"])
    sl.init(l_u=80e3)
    first = run_steps(sl, 0.0, 20)
    sl.s.reset()
    sl.init(l_u=80e3)
    assert run_steps(sl, 0.0, 20) == first


def test_orbit_fmu_gives_the_relative_ellipse_and_the_oblate_earth(fmus):
    R0, T = 6.5779e6, 5309.35642064867
    res = simulate_fmu(
        str(fmus["Orbit"]), stop_time=T, output_interval=10.0, start_values={"e0": 1e-3}
    )
    assert res["x_B"][0] == pytest.approx(1e-3 * R0, rel=1e-12)  # perigee at t = 0
    assert res["y_B"].min() == pytest.approx(-2e-3 * R0, rel=1e-4)  # Eq. (4)
    assert np.ptp(res["altitude"]) == pytest.approx(2e-3 * R0, rel=1e-4)  # 2 e R0, equatorial
    assert res["arg_latitude"][-1] == pytest.approx(0.0, abs=1e-9)  # mod 2 pi
    assert res["arg_latitude"][-2] == pytest.approx(W * 5300.0, rel=1e-12)  # last grid point
    polar = simulate_fmu(
        str(fmus["Orbit"]), stop_time=T, output_interval=10.0, start_values={"i0": math.pi / 2}
    )
    assert np.ptp(polar["altitude"]) == pytest.approx(6378137.0 - 6356752.3, rel=1e-4)  # a - b


def test_a_message_is_filed_under_the_instance_that_logged_it(fmus):
    """fmpy's logger proxy calls the last-registered logger for every FMU: the master files
    each message under the instance name the FMU passes, so the reason reaches the right one."""
    system = System(
        [
            Component("atm", fmus["Atmosphere"], {}),
            Component("orbit", fmus["Orbit"], {}),
        ],  # orbit created last
        [Connection("orbit", "arg_latitude", "atm", "altitude")],
    )
    res = Master(system, 10.0, record=["atm.rho"]).run(100.0)
    assert res.error.startswith("atm: fmi2SetReal(altitude) failed at t = 0.0 s")
    assert "FMU log: fmi2SetReal: altitude must be in [80000, 1e6] m, got 0.0" in res.error
    # the orbit's own: only its notice of the Python it runs in (fmi2OK, logging on)
    orbit = [(st, m) for inst, st, m in res.log if inst == "orbit"]
    assert orbit == [(0, "fmi2Instantiate: Orbit runs in " + orbit[0][1].split(" runs in ")[1])]
    assert "the host's own CPython" in orbit[0][1]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_angles_show_in_degrees_lengths_in_km_with_a_default_experiment_of_its_own(fmus, name):
    md = read_model_description(str(fmus[name]))
    disp = {u.name: {d.name: float(d.factor) for d in u.displayUnits} for u in md.unitDefinitions}
    if "rad" in disp:
        assert disp["rad"]["deg"] == pytest.approx(180.0 / math.pi, rel=1e-15)
    assert disp["m"]["km"] == 1e-3
    for v in md.modelVariables:
        if v.unit == "rad":
            assert v.displayUnit == "deg", v.name
        if v.name in ("altitude", "l_u", "R0"):
            assert v.displayUnit == "km", v.name
    start, stop, step = DEFAULT_EXPERIMENTS[name]
    orbit = 2 * math.pi / W  # one orbit at 200 km, independently
    assert float(md.defaultExperiment.stopTime) == pytest.approx(
        (11 if name == "TetherSat" else 1) * orbit, rel=1e-12
    )
    assert float(md.defaultExperiment.stepSize) == step == 10.0


def test_the_fmu_guide_states_the_host_rules_of_the_fmu_documentation(fmus):
    from tethersat.fmu.docs import HOST_RULES, host_rules_markdown

    assert host_rules_markdown() in docs_page("fmus.md")
    with zipfile.ZipFile(fmus["TetherSat"]) as z:
        doc = z.read("documentation/index.html").decode()
    assert len(HOST_RULES) >= 12 and all(r[1] in doc for r in HOST_RULES)


def test_the_guides_and_the_fmu_documentation_say_how_to_receive_them(fmus):
    from tethersat.fmu.build import min_python
    from tethersat.fmu.docs import receiving_html, receiving_markdown, variables_markdown

    minor = min_python()[1]
    assert receiving_markdown(minor) in docs_page("receiving.md")
    fmu_guide = docs_page("fmus.md")
    for name in FMU_NAMES:
        table = variables_markdown(name).replace("<details>", '<details markdown="1">', 1)
        assert table in fmu_guide
        with zipfile.ZipFile(fmus[name]) as z:
            assert receiving_html(minor) in z.read("documentation/index.html").decode()


@pytest.mark.parametrize("name", FMU_NAMES)
def test_every_documented_range_is_the_one_the_fmu_states_when_it_refuses_a_value(fmus, name):
    """The range of each bounded Real, as the documentation and the guides write it, is the
    text of the FMU's own message for a value beyond it: one source, the schema."""
    from tethersat.fmu.docs import _range, _unit

    sl = Slave(fmus[name])
    sl.s.setupExperiment(startTime=0.0)
    sl.s.enterInitializationMode()
    checked = 0
    for v in SPECS[name]:
        if v.type != "Real" or v.causality == "output" or (v.min is None and v.max is None):
            continue
        bad = v.max * 2.0 + 1.0 if v.max is not None else v.min - 1.0
        with pytest.raises(FMICallException, match="error"):
            sl.s.setReal([sl.vr(v.name)], [bad])
        unit = _unit(v).split(" (")[0]
        assert f"{v.name} must be in {_range(v)}{' ' + unit if unit else ''}, got" in (
            sl.messages()
        ), v.name
        checked += 1
    assert checked >= 4


@pytest.mark.parametrize(
    "name, mode",
    [("TetherSat", False), ("TetherSat", True), ("Atmosphere", None)],
    ids=["TetherSat", "TetherSat-orbit_from_inputs", "Atmosphere"],
)
def test_declared_output_dependencies_are_the_ones_a_perturbed_input_moves(fmus, name, mode):
    """Direct feedthrough measured, not restated: after a step, set one input to another valid
    value and read the outputs without stepping; exactly the declared dependents change (the
    TetherSat's with three segments, where the deflection from the chord is not 0). The
    TetherSat's orbiter inputs move its outputs only with orbit_from_inputs, its e only
    without: in each mode the inputs it reads move exactly the declared outputs."""
    sl = Slave(fmus[name])
    # the Atmosphere as NRLMSIS (model 3): there the place moves the density too; the
    # TetherSat as a massive tether of three segments: there the chord moves the deflection
    massive = {"segments": 3, "tether_density": 1.4e-3}
    start = {
        "TetherSat": {
            "l_u": 80e3,
            "i": 1.0,
            "e": 1e-4,
            "orbit_from_inputs": bool(mode),
            **massive,
        },  # fmt: skip
        "Atmosphere": {"altitude": 120e3, "model": 3},
    }
    sl.init(**start[name])
    sl.s.doStep(0.0, 700.0)  # t != 0: sin t, z and the roll are not zero
    md = sl.md
    outs = [u.variable.name for u in md.outputs]
    declared = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    other = {"e": 5e-4, "i": 1.3, "rho": 1e-9, "drho_dh": -1e-13, "altitude": 150e3}
    other.update(latitude=0.7, longitude=1.2)
    # a reel command beyond max_reel_rate (5 m/s): the applied rate and reel_status move
    other.update(x_B=50.0, y_B=-80.0, u_B=0.1, v_B=-0.2, arg_latitude=0.4, reel_rate=7.5)
    unread = {True: {"e"}, False: {"x_B", "y_B", "u_B", "v_B", "arg_latitude"}}.get(mode, set())
    for v in md.modelVariables:
        if v.causality != "input":
            continue
        before = dict(zip(outs, sl.real(*outs)))
        was = sl.real(v.name)[0]
        sl.s.setReal([sl.vr(v.name)], [other[v.name]])
        after = dict(zip(outs, sl.real(*outs)))
        moved = {o for o in outs if after[o] != before[o]}
        expect = set() if v.name in unread else {o for o in outs if v.name in declared[o]}
        # declared for any number of segments: the deflection is 0 on one, and on three the
        # subsatellite's tension is the lowest segment's, which the orbiter does not move
        free = {"tension"} if name == "TetherSat" else set()
        assert moved == expect - free, v.name
        sl.s.setReal([sl.vr(v.name)], [was])
    assert any(declared.values())


def _driven_error(fmus, step_s, algorithm):
    """max |pitch|, |roll| difference over 3 orbits between TetherSat driven by the Orbit FMU
    (orbit_from_inputs) and TetherSat's built-in Eq. (4), the same steps otherwise."""
    T = 2 * math.pi / math.sqrt(3.986004418e14 / 6.5779e6**3)
    runs = []
    for driven in (False, True):
        tether = {"l_u": 80e3, "internal_step": 2.5, "dy0": 100.0, "orbit_from_inputs": driven}
        comps = [
            Component("orbit", fmus["Orbit"], {"e0": 1.5e-4, "i0": 1.2}),
            Component("tether", fmus["TetherSat"], tether),
        ]
        cons = [Connection("orbit", v, "tether", v) for v in ("e", "i")]
        if driven:
            names = ("x_B", "y_B", "u_B", "v_B", "arg_latitude")
            cons += [Connection("orbit", v, "tether", v) for v in names]
        m = Master(
            System(comps, cons), step_s, algorithm=algorithm, record=["tether.pitch", "tether.roll"]
        )
        res = m.run(3 * T)
        assert res.error is None, res.error
        runs.append(res)
    a, b = runs
    return max(np.abs(b[f"tether.{v}"] - a[f"tether.{v}"]).max() for v in ("pitch", "roll"))


def test_an_orbit_fmu_drives_the_tether_at_third_order_in_the_communication_step(fmus):
    """orbit_from_inputs: the orbiter's offset and the argument of latitude from the Orbit FMU,
    extrapolated inside each step (cubic through the last four points), against the built-in
    Eq. (4). Under Jacobi the inputs are the values at each step's start, as FMI defines them:
    halving the step divides the difference by ~8 (measured 7.7, 6.7, 6.2 from 40 to 5 s; the
    first steps' lower-order start sets the order at 3)."""
    e40, e20, e10 = (_driven_error(fmus, h, "jacobi") for h in (40.0, 20.0, 10.0))
    assert e40 / e20 > 6.0 and e20 / e10 > 5.5
    assert e10 < 1e-7  # rad, over three orbits of a 80 km tether in an eccentric inclined orbit


def test_under_gauss_seidel_the_orbit_leads_by_a_step_and_the_drive_is_first_order(fmus):
    """Gauss-Seidel steps the Orbit first and hands the tether its values at the step's end,
    which TetherSat takes for the start: the difference halves with the step (first order,
    6e-4 rad at 10 s). The README says to drive orbit_from_inputs with Jacobi."""
    e20, e10 = (_driven_error(fmus, h, "gauss-seidel") for h in (20.0, 10.0))
    assert e20 / e10 == pytest.approx(2.0, rel=0.1)
    assert 1e-4 < e10 < 2e-3


def test_the_atmosphere_fmu_reloaded_from_another_folder_still_finds_its_us76_table(fmus):
    """fmpy's simulate_fmu unzips and removes the FMU each call; the modules of the first load
    stay in the process. A first run as NRLMSIS (model 3) never touched the US76 table; a
    second instance at model 1 must still have it (it read a removed folder before)."""
    simulate_fmu(
        str(fmus["Atmosphere"]),
        stop_time=20.0,
        output_interval=10.0,
        start_values={"model": 3, "altitude": 150e3},
    )
    sl = Slave(fmus["Atmosphere"])
    sl.init(altitude=120e3)
    assert sl.real("rho")[0] == pytest.approx(2.222e-8, rel=0.01)


def _the_slave(instance_name: str):
    """The Python slave object behind the instance of this name (fmpy loads it into this
    process)."""
    import gc

    (slave,) = [
        o
        for o in gc.get_objects()
        if type(o).__name__ in SPECS and getattr(o, "instance_name", None) == instance_name
    ]
    return slave


def test_outputs_come_from_the_mirror_and_it_is_never_stale(fmus):
    sl = Slave(fmus["TetherSat"], "mirror")
    slave = _the_slave("mirror")
    reads = []
    refresh = slave.refresh
    slave.refresh = lambda: (reads.append(1), refresh())[1]
    sl.s.setupExperiment(startTime=0.0)
    sl.s.enterInitializationMode()
    sl.inst.set("l_u", 80e3, 0.0)
    a = sl.real("x")
    sl.inst.set("l_u", 90e3, 0.0)  # initialization mode: the outputs follow the parameters
    b = sl.real("x")
    assert b[0] == pytest.approx(a[0] * 9 / 8, rel=1e-3)
    sl.s.exitInitializationMode()
    run_steps(sl, 0.0, 3)
    state, saved = sl.s.getFMUstate(), sl.real("pitch", "tension")
    n = len(reads)
    after = run_steps(sl, 30.0, 2)
    assert len(reads) == n  # after a step the front answers from the mirror, Python untouched
    sl.inst.set("e", 1e-3, 50.0)  # a direct-feedthrough input: the outputs move at once
    moved = sl.real("pitch", "tension")
    assert len(reads) > n and moved[0] != after[-1][0]
    sl.s.setFMUstate(state)  # the restored outputs, not the mirror's last ones
    assert sl.real("pitch", "tension") == saved
    sl.s.reset()  # pythonfmu makes the slave anew: the front takes the new one's mirror
    sl.init(l_u=80e3)
    fresh = Slave(fmus["TetherSat"], "fresh")
    fresh.init(l_u=80e3)
    assert run_steps(sl, 0.0, 5) == run_steps(fresh, 0.0, 5)


def test_a_set_that_changes_nothing_does_not_reach_the_slave(fmus):
    sl = Slave(fmus["TetherSat"], "sets")
    slave = _the_slave("sets")
    seen = []
    on_set = slave.on_set
    slave.on_set = lambda name: (seen.append(name), on_set(name))[1]
    sl.init(l_u=80e3, external_atmosphere=True)
    state = sl.s.getFMUstate()
    seen.clear()
    sl.inst.set_many(["e", "rho"], [1e-4, 1e-10], 0.0)
    sl.inst.set_many(["e", "rho"], [1e-4, 2e-10], 0.0)  # e as it is: only rho goes on
    sl.inst.set_many(["e", "rho"], [1e-4, 2e-10], 0.0)  # nothing changes: nothing goes on
    assert seen == ["e", "rho", "rho"]
    sl.s.setFMUstate(state)  # the state's values: what was set last is not known any more
    sl.inst.set("e", 1e-4, 0.0)
    assert seen[-1] == "e"
    # one variable twice in a call: every value goes on, in order, the last one holds
    sl.s.setReal([sl.vr("rho"), sl.vr("rho")], [3e-10, 2e-10])
    assert seen[-2:] == ["rho", "rho"] and slave.model.values["rho"] == 2e-10


def test_the_fmu_takes_the_backend_rule_and_equals_simulate_to_the_bit(fmus):
    """TetherSat steps on the compiled kernel wherever numba works, whatever the stop time (the
    one rule of tethersat.integrate.backend): its run equals the core's compiled run to the bit,
    and so not the Python backend's (they part by ~1e-13 over a long run). orbit_from_inputs too."""
    from tethersat.integrate import backend
    from tethersat.integrate.simulation import simulate
    from tethersat.model.params import SystemParams

    if not backend.resolve().compiled:
        pytest.skip("no compiled kernel here (numba missing, or TETHERSAT_KERNEL=python)")
    stop = 2 * 5309.36  # two orbits, no stop time given to the FMU
    tether = Component("tether", fmus["TetherSat"], {"l_u": 100e3, "e": 1.5e-4})
    r = Master(System([tether], []), 10.0, record=["tether.x", "tether.y"]).run(stop)
    p = SystemParams(length_m=100e3, eccentricity=1.5e-4)
    core = simulate(p, duration_s=stop, output_step_s=10.0).out
    assert r.error is None and len(r.time_s) == len(core["x_m"])
    # the state to the bit (the angles differ by an ulp: math.atan2 against numpy's)
    np.testing.assert_array_equal(r["tether.x"], core["x_m"])
    np.testing.assert_array_equal(r["tether.y"], core["y_m"])
    driven = Slave(fmus["TetherSat"], "driven")
    driven.init(orbit_from_inputs=True)
    assert _the_slave("driven").model.prop.compiled is True
    plain = Slave(fmus["TetherSat"], "plain")
    plain.s.setupExperiment(startTime=0.0, stopTime=600.0)  # a short run: the same rule
    plain.s.enterInitializationMode()
    plain.s.exitInitializationMode()
    assert _the_slave("plain").model.prop.compiled is True


def test_instances_of_one_extraction_leave_one_entry_on_sys_path(fmus):
    """pythonfmu puts the resources folder on sys.path at every instantiation; the master
    instantiates one extraction per run (and a sweep thousands of times)."""
    folder = extract(str(fmus["Orbit"]))
    for k in range(5):
        from tethersat.cosim.master import _Instance

        inst = _Instance(Component(f"path{k}", fmus["Orbit"]), folder, [])
        inst.slave.instantiate(callbacks=inst.callbacks)
        inst.slave.freeInstance()
    resources = str(Path(folder) / "resources")
    assert sys.path.count(resources) == 1


def test_a_forged_state_payload_is_refused_field_by_field():
    """A state's payload is checked, not trusted: types, finite numbers, the ready flag against
    the propagator (issue #22); each forgery leaves the model as it was."""
    import copy

    from tethersat.errors import ParameterError
    from tethersat.fmu.models.tethersat import TetherSatModel

    m = TetherSatModel()
    m.initialize()
    m.step(0.0, 10.0)
    good = m.get_state()
    TetherSatModel().set_state(copy.deepcopy(good))  # the genuine one restores

    def forged(edit):
        d = copy.deepcopy(good)
        edit(d)
        return d

    for edit, needle in [
        (lambda d: d.update(ready="no"), "'ready' must be bool"),
        (lambda d: d["prop"].update(time_s=float("nan")), "'time_s' must be float"),
        (lambda d: d["prop"].update(state=[0.0] * 5), "the state vector must be a list of 6"),
        (lambda d: d["prop"].update(state=[1e400] * 6), "finite numbers"),
        (lambda d: d.update(prop=None), "says ready but holds no propagator"),
        (lambda d: d["values"].update(l_u="far"), "l_u must be a Real"),
        (lambda d: d["values"].update(aero=1), "aero must be a Boolean"),
        # in type but out of the range the front lets a host set: as forged
        (lambda d: d["values"].update(rho=-5.0), "the state's rho must be in [0, inf) kg/m3, got"),
        (lambda d: d["values"].update(m=1e300), "the state's m must be in [1, 1e6] kg, got 1e+300"),
        (lambda d: d["values"].update(drho_dh=math.inf), "drho_dh must be in (-inf, inf) kg/m4"),
        (lambda d: d.update(samples=[[0.0, 1.0]]), "an orbiter sample must be a list of 4"),
        (lambda d: d.update(compiled="yes"), "'compiled' must be bool"),
    ]:
        target = TetherSatModel()
        with pytest.raises(ParameterError, match=None) as exc:
            target.set_state(forged(edit))
        assert needle in str(exc.value), (needle, str(exc.value))


def test_a_state_whose_header_and_payload_disagree_is_refused(fmus):
    sl = Slave(fmus["TetherSat"], "hdr")
    sl.init()
    sl.s.doStep(0.0, 10.0)
    slave = _the_slave("hdr")
    g = type(slave)._set_fmu_state.__globals__  # the slave module's own helpers
    state = slave._get_fmu_state()
    before = slave.model.prop.state
    for header, needle in [
        ((1, 999.0), "the header's time 999.0 s is not the payload's 10.0 s"),
        ((0, 10.0), "the header says not initialized, the payload initialized"),
    ]:
        g["_thread_dict"]()[g["STATE_HEADER_KEY"]] = header
        slave._set_fmu_state(state)
        status, message, _ = g["_thread_dict"]().pop(g["REPORT_KEY"])
        assert status == g["ERROR"] and "not a state of this FMU" in message and needle in message
        assert slave.model.prop.state == before  # nothing restored
    g["_thread_dict"]()[g["STATE_HEADER_KEY"]] = (1, 10.0)  # agreeing: restored
    slave._set_fmu_state(state)
    assert g["REPORT_KEY"] not in g["_thread_dict"]()


def test_the_reel_fmu_follows_its_law_refuses_bad_values_and_replays_a_state(fmus):
    """The Reel FMU alone: its output is TensionLaw's for the inputs given (direct
    feedthrough), an input beyond its range is refused by name, and a restored state replays
    the phases and the commanded length bit for bit."""
    from tethersat.model.params import SystemParams
    from tethersat.model.reel import TensionLaw

    sl = Slave(fmus["Reel"])
    sl.init(target_length=2e3, phase_rate=-1e-4, unstretched_length=20e3, tension=40.0)
    law = TensionLaw(target_length_m=2e3, phase_rate_1_s=-1e-4)
    p = SystemParams(mass_kg=500.0, length_m=20e3)
    state = law.start(20e3)
    want = law.rate_m_s(state, p, 40.0, 20e3, 0.0, 0.0)
    assert sl.real("reel_rate") == [want] and want < 0.0
    sl.s.setReal([sl.vr("tension")], [30.0])  # feedthrough: the rate follows at once
    assert sl.real("reel_rate") == [law.rate_m_s(state, p, 30.0, 20e3, 0.0, 0.0)]
    with pytest.raises(FMICallException, match="error"):
        sl.s.setReal([sl.vr("pitch")], [4.0])
    assert "pitch must be in [-3.141593, 3.141593] rad, got 4.0" in sl.messages()
    blob = sl.s.serializeFMUstate(sl.s.getFMUstate())
    for k in range(5):
        sl.s.doStep(k * 600.0, 600.0)
    after = sl.real("commanded_length", "phase", "reel_rate")
    assert after[0] == pytest.approx(20e3 * math.exp(-1e-4 * 3000.0), rel=1e-12)  # the ramp
    sl.s.setFMUstate(sl.s.deSerializeFMUstate(blob))
    for k in range(5):
        sl.s.doStep(k * 600.0, 600.0)
    assert sl.real("commanded_length", "phase", "reel_rate") == after


def test_a_step_lost_in_the_rounding_of_the_time_is_refused(fmus):
    """From t = 1e17 s a 5 s step does not change the time (its ulp is 16 s): the front says
    so instead of returning fmi2OK for steps that never advance (issue #22)."""
    sl = Slave(fmus["Orbit"], "late")
    sl.s.setupExperiment(startTime=1e17)
    sl.s.enterInitializationMode()
    sl.s.exitInitializationMode()
    with pytest.raises(FMICallException, match="error"):
        sl.s.doStep(1e17, 5.0)
    assert "communicationStepSize 5.0 s is below the resolution of the time 1e+17 s" in (
        sl.messages()
    )
    sl.s.doStep(1e17, 100.0)  # a step the time resolves goes on


@pytest.mark.parametrize("name", FMU_NAMES)
def test_every_declared_range_is_what_the_fmu_accepts(fmus, name):
    """modelDescription's min and max are inclusive (FMI 2.0): an open lower bound (a mass
    > 0, k_length > 3) is declared as the next double above it. The front accepts each
    declared bound and refuses the double beyond it, by name, value and range."""
    md = read_model_description(str(fmus[name]))
    spec = {v.name: v for v in SPECS[name]}
    sl = Slave(fmus[name], "ranges")
    sl.s.setupExperiment(startTime=0.0)
    sl.s.enterInitializationMode()
    checked = 0
    for mv in md.modelVariables:
        var = spec[mv.name]
        if mv.type != "Real" or var.causality == "output":
            continue
        for attr, inside_toward in (("min", math.inf), ("max", -math.inf)):
            bound = getattr(var, attr)
            if bound is None:
                assert getattr(mv, attr) is None, (mv.name, attr)
                continue
            declared = float(getattr(mv, attr))
            want = math.nextafter(bound, math.inf) if attr == "min" and var.min_open else bound
            assert declared == want, (mv.name, attr)
            sl.s.setReal([mv.valueReference], [declared])  # the declared bound: accepted
            beyond = math.nextafter(declared, -inside_toward)
            with pytest.raises(FMICallException):
                sl.s.setReal([mv.valueReference], [beyond])
            assert f"{mv.name} must be in " in sl.messages()
            checked += 1
        sl.s.setReal([mv.valueReference], [float(var.start)])
    assert checked >= 2


def _reel_rows(sl, n=6):
    rows = []
    for k in range(n):
        sl.s.doStep(k * 600.0, 600.0)
        rows.append(sl.real("reel_rate", "commanded_length", "phase"))
    return rows


def test_a_refused_reel_input_changes_nothing_and_every_declared_length_runs(fmus):
    """The Reel FMU: a length anywhere in its declared [100, 1e6] m gives a finite command
    (200 km once gave "internal error ParameterError: length_m must be in [100, 118275]"
    and left the instance failing every later call); a value outside the range is refused
    at fmi2SetReal by name, value and range, and the instance then steps bit for bit as one
    that never saw it."""
    values = dict(target_length=2e3, phase_rate=-1e-4, unstretched_length=20e3, tension=40.0)
    clean = Slave(fmus["Reel"], "clean")
    clean.init(**values)
    sl = Slave(fmus["Reel"], "tried")
    sl.init(**values)
    for name, bad in (("unstretched_length", 50.0), ("pitch", 4.0), ("tension", -1.0)):
        with pytest.raises(FMICallException):
            sl.s.setReal([sl.vr(name)], [bad])
        assert f"{name} must be in " in sl.messages() and repr(bad) in sl.messages()
    assert _reel_rows(sl) == _reel_rows(clean)
    for length in (200e3, 1e6, 100.0):
        sl.s.setReal([sl.vr("unstretched_length")], [length])
        assert math.isfinite(sl.real("reel_rate")[0])
    assert "internal error" not in sl.messages()


def test_an_unstable_rupp_gain_is_refused_and_a_reel_command_beyond_the_reel_saturates(fmus):
    """k_length <= 3 makes Rupp's length mode unstable: refused at fmi2SetReal. TetherSat
    takes any finite reel_rate (the Reel once commanded 100.9 m/s, which TetherSat refused)
    and runs the reel at max_reel_rate, as reel_rate_applied says."""
    reel = Slave(fmus["Reel"], "gain")
    reel.s.setupExperiment(startTime=0.0)
    reel.s.enterInitializationMode()
    with pytest.raises(FMICallException):
        reel.s.setReal([reel.vr("k_length")], [3.0])
    assert "k_length must be in (3, 100], got 3.0" in reel.messages()
    tether = Slave(fmus["TetherSat"], "fast")
    tether.init(l_u=20e3, max_reel_rate=3.0)
    for cmd, applied in ((100.9, 3.0), (-1e6, -3.0), (1.5, 1.5)):
        tether.s.setReal([tether.vr("reel_rate")], [cmd])
        assert tether.real("reel_rate_applied") == [applied]
    tether.s.doStep(0.0, 10.0)
    assert tether.real("unstretched_length")[0] == pytest.approx(20e3 + 15.0, rel=1e-12)
    with pytest.raises(FMICallException):
        tether.s.setReal([tether.vr("reel_rate")], [math.inf])


def test_a_ten_segment_tethersat_fmu_equals_simulate(fmus):
    """The TetherSat FMU with a massive tether (10 segments of TiPS's 1.4 kg/km and 2 mm, an
    inclined eccentric orbit) against the core's simulate of the same case over two orbits:
    the subsatellite's state to the bit on the compiled kernel (1e-12 otherwise), and the
    tension at both ends and the deflection from the chord, the massive tether's outputs."""
    from tethersat.integrate import backend
    from tethersat.integrate.simulation import simulate
    from tethersat.model.params import SystemParams

    stop = 2 * 5309.36
    tether = {"segments": 10, "tether_density": 1.4e-3, "tether_diameter": 2e-3}
    start = {"l_u": 100e3, "e": 1.5e-4, "i": 0.5, "dy0": 100.0, **tether}
    comp = Component("tether", fmus["TetherSat"], start)
    names = ("x", "y", "z", "tension", "tension_orbiter", "max_deflection")
    r = Master(System([comp], []), 10.0, record=[f"tether.{n}" for n in names]).run(stop)
    p = SystemParams(
        length_m=100e3, eccentricity=1.5e-4, inclination_rad=0.5, segments=10,
        tether_density_kg_m=1.4e-3, tether_diameter_m=2e-3,
    )  # fmt: skip
    core = simulate(p, duration_s=stop, output_step_s=10.0, perturbation_m=100.0).out
    assert r.error is None and len(r.time_s) == len(core["x_m"])
    exact = backend.resolve().compiled
    for n in names:
        ours, theirs = r[f"tether.{n}"], core[f"{n}_N" if "tension" in n else f"{n}_m"]
        if exact and n in "xyz":
            np.testing.assert_array_equal(ours, theirs)
        else:
            np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-9)
    assert core["max_deflection_m"].max() > 100.0  # the tether bows: a real comparison
    assert (core["tension_orbiter_N"] > core["tension_N"]).all()
