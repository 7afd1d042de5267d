"""The same FMUs in a plain C host (no Python in the process), in libcosim and in fmpy's CLI."""

import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from tethersat.cosim.run import simulate_scenario
from tethersat.cosim.scenario import load
from tethersat.cosim.ssp import export_ssp, load_ssp

ROOT = Path(__file__).resolve().parents[1]
HOST_SRC = ROOT / "tests" / "c_host" / "host.c"
MISUSE_SRC = ROOT / "tests" / "c_host" / "misuse.c"


def host_env():
    """The documented setup for a non-Python host: the Python that has numpy and scipy (here
    the one running the tests) first on PATH. Nothing else: no LD_PRELOAD, no PYTHONHOME."""
    env = {
        k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONHOME", "PYTHONPATH")
    }
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    return env


def compile_c(src, out):
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.fail("the cross-tool test needs gcc")
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(
        [cc, "-O2", "-Wall", "-Werror", f"-I{headers}", str(src), "-o", str(out), "-ldl", "-lm"],
        check=True,
    )
    return out


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    return compile_c(HOST_SRC, tmp_path_factory.mktemp("host") / "host")


def unzip(fmu, dest):
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
    return dest


def vrs(fmu):
    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}


START = {"l_u": 100e3, "e": 1.5e-4, "i": math.pi / 2, "dy0": 0.0}
OUTS = ["pitch", "roll", "tension", "altitude"]


def test_c_host_runs_tethersat_one_orbit_like_fmpy(fmus, c_host, tmp_path):
    fmu = fmus["TetherSat"]
    vr = vrs(fmu)
    d = unzip(fmu, tmp_path / "TetherSat")
    sets = [a for k, v in START.items() for a in ("--set", f"{vr[k]}={v!r}")]
    guid = read_model_description(str(fmu)).guid
    r = subprocess.run(
        [
            str(c_host),
            str(d),
            "TetherSat",
            "5310",
            "10",
            "--guid",
            guid,
            *sets,
            "--get",
            ",".join(str(vr[o]) for o in OUTS),
        ],
        capture_output=True,
        text=True,
        env=host_env(),
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    host = np.loadtxt(r.stdout.splitlines(), delimiter=",")
    ref = simulate_fmu(
        str(fmu), stop_time=5310.0, output_interval=10.0, start_values=START, output=OUTS
    )
    assert host.shape == (532, 5)
    np.testing.assert_array_equal(host[:, 0], ref["time"])
    for j, o in enumerate(OUTS, start=1):
        scale = np.abs(ref[o]).max()
        assert np.abs(host[:, j] - ref[o]).max() <= 1e-12 * scale, o
    assert np.ptp(host[:, 2]) > 1e-4  # a real roll, not a constant


def test_c_host_runs_a_massive_tether_like_fmpy(fmus, c_host, tmp_path):
    """The TetherSat of 6 segments of TiPS's tether with drag, set by a C host through
    fmi2SetInteger (segments) and fmi2SetReal, one orbit polar and eccentric: its outputs, the
    orbiter's tension and the deflection from the chord included, equal fmpy's to 1e-12."""
    fmu = fmus["TetherSat"]
    vr = vrs(fmu)
    d = unzip(fmu, tmp_path / "TetherSat")
    reals = {**START, "tether_density": 1.4e-3, "tether_diameter": 2e-3}
    sets = [a for k, v in reals.items() for a in ("--set", f"{vr[k]}={v!r}")]
    outs = [*OUTS, "tension_orbiter", "max_deflection"]
    r = subprocess.run(
        [str(c_host), str(d), "TetherSat", "5310", "10", "--guid",
         read_model_description(str(fmu)).guid, *sets, "--set-int", f"{vr['segments']}=6",
         "--get", ",".join(str(vr[o]) for o in outs)],
        capture_output=True, text=True, env=host_env(), timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    host = np.loadtxt(r.stdout.splitlines(), delimiter=",")
    ref = simulate_fmu(
        str(fmu), stop_time=5310.0, output_interval=10.0,
        start_values={**reals, "segments": 6}, output=outs,
    )  # fmt: skip
    np.testing.assert_array_equal(host[:, 0], ref["time"])
    for j, o in enumerate(outs, start=1):
        assert np.abs(host[:, j] - ref[o]).max() <= 1e-12 * np.abs(ref[o]).max(), o
    # bowed by km, and the orbiter carries the tether's weight on average
    assert host[:, 6].min() > 100.0 and host[:, 5].mean() > host[:, 3].mean()


def test_a_c_host_that_retries_discarded_steps_stops_when_the_physics_ends_the_run(
    fmus, c_host, tmp_path
):
    """As the reference importer (fmusim) does: retry from fmi2LastSuccessfulTime until
    fmi2Terminated; a tether stretched below the 80 km floor ends the run at t = 1940 s."""
    fmu = fmus["TetherSat"]
    d = unzip(fmu, tmp_path / "TetherSat")
    v = vrs(fmu)
    r = subprocess.run(
        [
            str(c_host), str(d), "TetherSat", "5000", "10", "--retry",
            "--guid", read_model_description(str(fmu)).guid,
            "--set", f"{v['l_u']}=115e3", "--set", f"{v['dy0']}=40e3",
        ],
        capture_output=True, text=True, env=host_env(), timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert "terminated at t = 1940" in r.stdout
    assert r.stderr.count("the subsatellite reached the atmosphere's floor at 80 km") == 1
    assert "[LOG 2]" in r.stderr  # logged with status fmi2Discard


def test_c_host_sees_the_logged_error_of_a_bad_parameter(fmus, c_host, tmp_path):
    fmu = fmus["TetherSat"]
    d = unzip(fmu, tmp_path / "TetherSat")
    guid = read_model_description(str(fmu)).guid
    r = subprocess.run(
        [
            str(c_host),
            str(d),
            "TetherSat",
            "100",
            "10",
            "--guid",
            guid,
            "--set",
            f"{vrs(fmu)['m']}=-1",
        ],
        capture_output=True,
        text=True,
        env=host_env(),
        timeout=300,
    )
    assert r.returncode == 3  # the host's own clean failure exit
    assert "[LOG 3] fmi2SetReal: m must be in [1, 1e6] kg, got -1.0" in r.stderr
    assert "fmi2SetReal failed with status 3" in r.stderr  # fmi2Error, not fmi2Fatal


def test_c_host_without_the_guid_gets_no_instance_and_the_reason(fmus, c_host, tmp_path):
    d = unzip(fmus["TetherSat"], tmp_path / "TetherSat")
    r = subprocess.run(
        [str(c_host), str(d), "TetherSat", "100", "10"],
        capture_output=True,
        text=True,
        env=host_env(),
        timeout=300,
    )
    assert r.returncode == 3 and "fmi2Instantiate returned NULL" in r.stderr
    assert "GUID  is not this FMU's {" in r.stderr


def assert_honest_misuse(r):
    """What misuse.c must see: every misuse an fmi2Error, every good call fmi2OK, no fatal."""
    assert r.returncode == 0, r.stderr
    got = dict(line.rsplit(" ", 1) for line in r.stdout.splitlines() if line.strip())
    errors = [
        "doStep before initialization",
        "getReal before initialization",
        "enter again",
        "setReal invalid value reference",
        "setReal an output",
        "setReal m = -1",
        "exit with l_u = 200 km",
        "setReal a fixed parameter after initialization",
        "doStep at the wrong time",
        "doStep h = -1",
        "doStep h = inf",
        "doStep h = 1e300",
        "deserialize garbage",
        "setFMUstate with a foreign pointer",
        "doStep after terminate",
        "getReal on the freed instance",
    ]
    oks = [
        "setup",
        "enter",
        "setReal l_u = 200 km",
        "setReal l_u = 60 km",
        "exit",
        "doStep",
        "terminate",
        "reset",
        "setup after reset",
        "enter after reset",
        "exit after reset",
        "ten good steps",
        "terminate at the end",
        "end",
    ]
    assert {k: got[k] for k in errors} == {k: "3" for k in errors}
    assert {k: got[k] for k in oks} == {k: "0" for k in oks}
    assert got["instantiate with a wrong GUID"] == got["instantiate as model exchange"] == "NULL"
    assert 9e4 < float(got["x after them"]) < 1.1e5
    assert "[LOG 4]" not in r.stderr and "fatal" not in r.stderr.lower()
    assert "pitch is an output: outputs cannot be set" in r.stderr


def test_c_host_sees_an_honest_status_for_every_misuse(fmus, tmp_path):
    """The misuse sequence from plain C, as a C tool (Simulink, Dymola, the Compliance Checker)
    sees it: no fmi2Fatal, no crash, and the instance works afterwards."""
    exe = compile_c(MISUSE_SRC, tmp_path / "misuse")
    fmu = fmus["TetherSat"]
    d = unzip(fmu, tmp_path / "TetherSat")
    vr = vrs(fmu)
    r = subprocess.run(
        [
            str(exe),
            str(d),
            read_model_description(str(fmu)).guid,
            str(vr["m"]),
            str(vr["l_u"]),
            str(vr["x"]),
            str(vr["pitch"]),
        ],
        capture_output=True,
        text=True,
        env=host_env(),
        timeout=300,
    )
    assert_honest_misuse(r)


@pytest.mark.parametrize("name", ["default", "default_massive"])
def test_libcosim_runs_the_exported_default_ssp_like_our_master(fmus, tmp_path, name):
    """The default SSP, and default_massive's (40 segments, its Integer parameter in the SSV),
    in libcosim against our master's Jacobi run."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    sc = load(ROOT / "scenarios" / f"{name}.toml", fmus["TetherSat"].parent)
    ssp = export_ssp(sc, tmp_path / f"{name}.ssp")
    n = 1500 if name == "default" else 300  # 40 segments: 3,000 s, before it tumbles
    ex = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=int(sc.step_s * 1e9))
    idx = ex.slave_index_from_instance_name("tether")
    ref = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(obs)
    for o in ("pitch", "tension", "rho"):
        obs.start_time_series(idx, value_reference=ref[o], variable_type=CosimVariableType.REAL)
    assert ex.simulate_until(target_time=int(n * sc.step_s * 1e9))
    theirs = {
        o: np.array(
            obs.time_series_real_samples(
                slave_index=idx, value_reference=ref[o], from_step=0, sample_count=n + 1
            )[2]
        )
        for o in ("pitch", "tension", "rho")
    }
    times = (
        np.array(
            obs.time_series_real_samples(
                slave_index=idx, value_reference=ref["pitch"], from_step=0, sample_count=n + 1
            )[0]
        )
        * 1e-9
    )
    del ex
    mine = load_ssp(ssp, tmp_path / "unpacked")
    mine.stop_s, mine.algorithm, mine.record = n * sc.step_s, "jacobi", ["tether.rho"]
    res = simulate_scenario(mine)
    m = min(len(times), len(res.time_s))
    assert m >= n
    np.testing.assert_allclose(res.time_s[:m], times[:m], rtol=0, atol=1e-6)
    for o in ("pitch", "tension", "rho"):
        a, b = res[f"tether.{o}"][:m], theirs[o][:m]
        assert np.abs(a - b).max() <= 1e-9 * np.abs(b).max(), o
    assert np.ptp(theirs["pitch"]) > 1e-3


def test_ecos_runs_the_exported_default_ssp_with_its_parameters_like_our_master(fmus, tmp_path):
    """ecos (ecospy, with Debian's libtbb12) applies the parameter set named as the system: all
    components' parameters, and then the master's Jacobi result bit for bit."""
    ecospy = pytest.importorskip("ecospy")
    sc = load(ROOT / "scenarios" / "default.toml", fmus["TetherSat"].parent)
    ssp = export_ssp(sc, tmp_path / "default.ssp")
    # the tether's outputs (functions of its state): ecos reads the Atmosphere's direct
    # feed-through outputs after it has passed on new inputs, our master before
    n, outs = 300, ("tether.pitch", "tether.roll", "tether.tension", "tether.altitude")
    theirs = {o: [] for o in outs}
    with ecospy.EcosSimulation(ssp_path=str(ssp), step_size=sc.step_s) as sim:
        assert sim.init(parameter_set=sc.name)
        assert sim.get_real("orbit::i0") == sc.system.components[0].parameters["i0"]
        assert sim.get_bool("tether::external_atmosphere") is True
        for _ in range(n):
            sim.step()
            for o in outs:
                theirs[o].append(sim.get_real(o.replace(".", "::")))
        t_end = sim.get_time()
    assert t_end == n * sc.step_s
    mine = load_ssp(ssp, tmp_path / "unpacked")
    mine.stop_s, mine.algorithm = n * sc.step_s, "jacobi"
    mine.record = ["tether.altitude"]
    res = simulate_scenario(mine)
    for o in outs:
        assert res[o][1 : n + 1].tolist() == theirs[o], o
    assert np.ptp(theirs["tether.pitch"]) > 1e-3


def test_the_exported_ssv_holds_every_parameter_by_component_and_validates(fmus, tmp_path):
    from lxml import etree

    from tethersat.cosim.ssp import PARAMETERS

    sc = load(ROOT / "scenarios" / "default.toml", fmus["TetherSat"].parent)
    ssp = export_ssp(sc, tmp_path / "default.ssp")
    with zipfile.ZipFile(ssp) as z:
        (tmp_path / PARAMETERS).write_bytes(z.read(PARAMETERS))
    schema = Path(fmpy.__file__).parent / "ssp" / "schema" / "SystemStructureParameterValues.xsd"
    xsd = etree.XMLSchema(etree.parse(str(schema)))
    doc = etree.parse(str(tmp_path / PARAMETERS))
    assert xsd.validate(doc), xsd.error_log
    ps = fmpy.ssp.ssd.read_ssv(str(tmp_path / PARAMETERS))
    got = {p.name: p.value for p in ps.parameters}
    want = {f"{c.name}.{k}": v for c in sc.system.components for k, v in c.parameters.items()}
    assert got.keys() == want.keys()
    assert all(float(got[k]) == float(v) for k, v in want.items() if not isinstance(v, bool))


def test_fmpy_simulate_ssp_still_starts_every_input_at_zero(fmus, tmp_path):
    """fmpy 0.3.32's simulate_ssp sets every connector to 0.0 before the first step, and the
    Atmosphere refuses an altitude of 0 m: the upstream fault docs/fmi-notes.md describes. When
    this test fails, fmpy has changed: run our SSP in it and update the notes."""
    from fmpy.fmi1 import FMICallException
    from fmpy.ssp.simulation import simulate_ssp

    sc = load(ROOT / "scenarios" / "default.toml", fmus["TetherSat"].parent)
    ssp = export_ssp(sc, tmp_path / "default.ssp")
    with zipfile.ZipFile(ssp) as z:
        (tmp_path / "p.ssv").write_bytes(z.read("SystemStructure.ssv"))
    params = fmpy.ssp.ssd.read_ssv(str(tmp_path / "p.ssv"))
    with pytest.raises(FMICallException, match="fmi2SetReal failed with status 3"):
        simulate_ssp(str(ssp), stop_time=60.0, step_size=10.0, parameter_set=params)


def test_fmpy_command_line_simulates_tethersat(fmus, tmp_path):
    out = tmp_path / "out.csv"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "fmpy.cli",
            "simulate",
            str(fmus["TetherSat"]),
            "--stop-time",
            "600",
            "--output-interval",
            "10",
            "--start-values",
            "l_u",
            "60000",
            "--output-variables",
            "pitch",
            "tension",
            "--output-file",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    ref = simulate_fmu(
        str(fmus["TetherSat"]),
        stop_time=600.0,
        output_interval=10.0,
        start_values={"l_u": 60e3},
        output=["pitch", "tension"],
    )
    np.testing.assert_allclose(data["pitch"], ref["pitch"], rtol=1e-12)
    assert len(data) == 61


def test_fmu_binary_is_the_front_that_links_no_libpython_and_loads_pythonfmu_beside_it(
    fmus, tmp_path
):
    d = unzip(fmus["TetherSat"], tmp_path / "T")
    readelf = shutil.which("readelf")
    if readelf is None:
        pytest.skip("no readelf")
    dyn = subprocess.run(
        [readelf, "-d", str(d / "binaries/linux64/TetherSat.so")],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "libpython" not in dyn  # it finds the interpreter at run time
    assert (d / "binaries/linux64/TetherSat_pythonfmu.so").exists()
    assert not (d / "binaries/win64").exists()  # no binary without the front's checks


def test_fmpy_logging_after_our_master_is_gone_does_not_crash(fmus):
    """fmpy's logger proxy calls the last Python logger registered, for every FMU of the
    process: our master's used to die with its instances, and the next FMU message (fmpy's
    own simulate_fmu, with a refused value) called freed memory (SIGILL or SIGSEGV)."""
    code = (
        "import gc, sys\n"
        "from fmpy import simulate_fmu\n"
        "from tethersat.cosim.master import Component, Master, System\n"
        f"f = {str(fmus['TetherSat'])!r}\n"
        "m = Master(System([Component('t', f, {})], []), 10.0)\n"
        "m.run(20.0)\n"
        "del m\n"
        "gc.collect()\n"
        "try:\n"
        "    simulate_fmu(f, stop_time=20, output_interval=10, start_values={'m': -1.0})\n"
        "except Exception as e:\n"
        "    print('raised', type(e).__name__)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, (r.returncode, r.stderr[-2000:])
    assert "raised FMICallException" in r.stdout
