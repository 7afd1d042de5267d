"""Scenario files, the master, SSP round trip, bad files and failures mid-run."""

import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tethersat.cosim.run import run_scenario, simulate_scenario
from tethersat.cosim.scenario import load, tether_params
from tethersat.cosim.ssp import export_ssp, load_ssp, validate_ssp
from tethersat.errors import ScenarioError
from tethersat.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


def tethersat(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "tethersat", *args], capture_output=True, text=True, cwd=cwd
    )


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_scenario_checks_and_runs(path, build_dir, tmp_path):
    r = tethersat("check", str(path))
    assert r.returncode == 0, r.stderr
    sc = load(path, build_dir)
    sc.stop_s = 1200.0  # shortened: 2 % of 11 orbits
    summ = run_scenario(sc, tmp_path, progress=False)
    assert "error" not in summ
    for f in ("results.csv", "summary.json", "report.html"):
        assert (tmp_path / f).exists()
    assert list(tmp_path.glob("*.png"))
    assert summ["samples"] == 121 and summ["tension_N"]["min"] > 0
    # the co-simulation against the core: the same case in-process
    rows = list(csv.reader((tmp_path / "results.csv").open()))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(data[:, 0], np.arange(121) * sc.step_s)  # t_k = k h
    p, dy0 = tether_params(sc)
    internal = sc.component(sc.tether).parameters.get("internal_step", 5.0)
    ref = simulate(
        p, duration_s=1200.0, output_step_s=sc.step_s, perturbation_m=dy0, internal_step_s=internal
    )
    pitch = data[:, head.index(f"{sc.tether}.pitch")]
    external = sc.component(sc.tether).parameters.get("external_atmosphere", False)
    # the embedded US76 gives the core's numbers; an Atmosphere FMU, through the held density
    # and its gradient, a little less
    tol = 1e-4 if external else 1e-9
    assert np.abs(pitch - ref.out["pitch_rad"]).max() <= tol * np.ptp(ref.out["pitch_rad"])
    assert summ["equilibrium_pitch_rad"] == pytest.approx(ref.eq.pitch_rad, rel=1e-12)


def test_fig4_pair_shows_growth_and_the_effect_of_eccentricity(build_dir):
    runs = {}
    for name in ("fig4_circular", "fig4_eccentric"):
        sc = load(ROOT / "scenarios" / f"{name}.toml", build_dir)
        res = simulate_scenario(sc)
        runs[name] = res["tether.pitch"] - res["tether.pitch"][0]
    a = np.abs(runs["fig4_circular"])
    n = len(a) // 11
    assert a[-n:].max() > 2.0 * a[:n].max()  # e = 0: grows over 11 orbits
    assert np.abs(runs["fig4_eccentric"]).max() > 3.0 * a.max()  # "several times larger"


def test_default_scenario_toml_and_exported_ssp_agree(build_dir, tmp_path):
    sc = load(ROOT / "scenarios" / "default.toml", build_dir)
    sc.stop_s = 3000.0
    ssp = export_ssp(sc, tmp_path / "default.ssp")
    validate_ssp(ssp)
    a = simulate_scenario(sc)
    b = simulate_scenario(load_ssp(ssp, tmp_path / "unpacked"))
    assert list(a.data) == list(b.data)
    np.testing.assert_array_equal(a.time_s, b.time_s)
    for k in a.data:
        np.testing.assert_allclose(b[k], a[k], rtol=1e-12, atol=0)
    assert np.ptp(a["tether.pitch"]) > 1e-3


def test_run_cli_on_an_ssp_gives_the_toml_summary(build_dir, tmp_path):
    toml = ROOT / "scenarios" / "fig3_circular.toml"
    r1 = tethersat(
        "export-ssp", str(toml), "-o", str(tmp_path / "f3.ssp"), "--build-dir", str(build_dir)
    )
    assert r1.returncode == 0, r1.stderr
    r2 = tethersat("run", str(tmp_path / "f3.ssp"), "--json", "--out", str(tmp_path / "a"))
    r3 = tethersat(
        "run", str(toml), "--json", "--out", str(tmp_path / "b"), "--build-dir", str(build_dir)
    )
    assert r2.returncode == 0 and r3.returncode == 0, r2.stderr + r3.stderr
    s2, s3 = json.loads(r2.stdout), json.loads(r3.stdout)
    assert s2 == s3
    # Fig. 3, e = 0: the ellipse of the paper (1.6e-3, 2.8e-3)
    assert s3["pitch_semi_axes"][0] == pytest.approx(1.6e-3, rel=0.03)
    assert s3["pitch_semi_axes"][1] == pytest.approx(2.8e-3, rel=0.03)


BAD = {
    "name_is_a_path": (
        'name = "../../escaped"\n[experiment]\nstop_s = 100\nstep_s = 10\n[components.t]\n'
        'fmu = "TetherSat"\n',
        "name: must be a plain name (it names the output folder results/<name>), not a path, "
        "got '../../escaped'",
    ),
    "unknown_key": (
        '[experiment]\nstop_s = 100\nstep_s = 10\nfoo = 1\n[components.t]\nfmu = "TetherSat"\n',
        "experiment: unknown key 'foo'",
    ),
    "wrong_type": (
        '[experiment]\nstop_s = "long"\nstep_s = 10\n[components.t]\nfmu = "TetherSat"\n',
        "experiment.stop_s: expected int/float",
    ),
    "unknown_variable": (
        'record = ["t.pitch"]\n[experiment]\nstop_s = 100\nstep_s = 10\n'
        '[components.t]\nfmu = "TetherSat"\nparameters = { mass = 3.0 }\n',
        "t.mass: no such variable in TetherSat.fmu",
    ),
    "connected_twice": (
        'connections = [["o.e", "t.e"], ["o.i", "t.e"]]\n'
        "[experiment]\nstop_s = 100\nstep_s = 10\n[components.t]\n"
        'fmu = "TetherSat"\n[components.o]\nfmu = "Orbit"\n',
        "input t.e is connected twice",
    ),
    "output_to_output": (
        'connections = [["o.e", "t.pitch"]]\n[experiment]\nstop_s = 100\n'
        'step_s = 10\n[components.t]\nfmu = "TetherSat"\n[components.o]\n'
        'fmu = "Orbit"\n',
        "t.pitch is an output, the connection needs an input",
    ),
    "out_of_range": (
        '[experiment]\nstop_s = 100\nstep_s = 10\n[components.o]\nfmu = "Orbit"\n'
        "parameters = { e0 = 0.5 }\n",
        "components.o.parameters: e0 must be in [0, 0.01], got 0.5",
    ),
    "physics": (
        '[experiment]\nstop_s = 100\nstep_s = 10\n[components.t]\nfmu = "TetherSat"\n'
        "parameters = { l_u = 150e3 }\n",
        "components.t.parameters: l_u must be in [100, 118275] m for this orbit and tether",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scenario_files_name_file_key_and_problem(case, build_dir, tmp_path):
    text, needle = BAD[case]
    f = tmp_path / f"{case}.toml"
    f.write_text(text)
    with pytest.raises(ScenarioError) as exc:
        load(f, build_dir)
    assert any(needle in p and str(f) in p for p in exc.value.problems), exc.value.problems
    r = tethersat("check", str(f))
    assert r.returncode == 2 and needle in r.stderr
    r = tethersat("run", str(f), "--build-dir", str(build_dir), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and not (tmp_path / "o").exists()


def test_fmu_failing_mid_run_keeps_partial_results_and_says_where(build_dir, tmp_path):
    # the argument of latitude (0 .. 2 pi) fed into the inclination input (0 .. pi) becomes
    # invalid half an orbit in: TetherSat refuses the input (fmi2Error from fmi2SetReal)
    f = tmp_path / "fails.toml"
    f.write_text(
        'connections = [["o.arg_latitude", "t.i"]]\n[experiment]\nstop_orbits = 1\n'
        'step_s = 10\n[components.o]\nfmu = "Orbit"\n[components.t]\n'
        'fmu = "TetherSat"\nparameters = { l_u = 60e3 }\n'
    )
    r = tethersat("run", str(f), "--build-dir", str(build_dir), "--out", str(tmp_path / "o"))
    assert r.returncode == 1
    # Gauss-Seidel: the orbit steps first, so the step from 2650 s sees i = omega * 2660 s > pi
    w = math.sqrt(3.986004418e14 / 6.5779e6**3)
    assert w * 2650 < math.pi < w * 2660
    assert "t: fmi2SetReal failed at t = 2650.0 s" in r.stderr
    assert "status 3 (error)" in r.stderr
    assert "i must be in [0, 3.14159] rad, got 3.147890552628" in r.stderr
    data = np.genfromtxt(tmp_path / "o" / "results.csv", delimiter=",", names=True)
    assert data["time_s"][-1] == 2650.0 and len(data) == 266
    summ = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert "fmi2SetReal" in summ["error"]
    assert "stopped early" in (tmp_path / "o" / "report.html").read_text()


def _tampered_ssp(build_dir, tmp_path, edit) -> Path:
    """The default scenario exported, its SystemStructure.ssd changed by ``edit(text)``."""
    import zipfile

    sc = load(ROOT / "scenarios" / "default.toml", build_dir)
    good = export_ssp(sc, tmp_path / "good.ssp")
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(good) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "SystemStructure.ssd":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
    return bad


@pytest.mark.parametrize(
    "case, edit, needle",
    [
        (
            "absolute source",
            lambda t: t.replace('source="resources/TetherSat.fmu"', 'source="/etc/TetherSat.fmu"'),
            "source '/etc/TetherSat.fmu' must be an .fmu inside the package's resources/",
        ),
        (
            "source outside",
            lambda t: t.replace('source="resources/Orbit.fmu"', 'source="../../Orbit.fmu"'),
            "source '../../Orbit.fmu' must be an .fmu inside the package's resources/",
        ),
        (
            "missing source",
            lambda t: t.replace('source="resources/Orbit.fmu"', 'source="resources/Nothere.fmu"'),
            "source 'resources/Nothere.fmu' is not in the package",
        ),
        (
            "stop time inf",
            lambda t: re.sub(r'stopTime="[^"]+"', 'stopTime="INF"', t),
            "DefaultExperiment/stopTime must be a finite number > 0 s, got 'INF'",
        ),
        (
            "a mass run would refuse",
            lambda t: re.sub(
                r'(<ssv:Parameter name="m">\s*<ssv:Real value=")[^"]+', r"\g<1>-1.0", t
            ),
            "m must be in [1, 1e+06] kg, got -1.0",
        ),
    ],
)
def test_an_ssp_is_checked_as_strictly_as_a_toml_scenario(build_dir, tmp_path, case, edit, needle):
    bad = _tampered_ssp(build_dir, tmp_path, edit)
    r = tethersat("check", str(bad))
    assert r.returncode == 2, r.stdout
    assert needle in r.stderr and "Traceback" not in r.stderr
    listing = sorted(p.name for p in tmp_path.iterdir())
    assert listing == ["bad.ssp", "good.ssp"]  # nothing written beside them


def test_a_path_that_cannot_be_written_is_a_message_and_debug_shows_the_traceback(tmp_path):
    r = tethersat("simulate", "--length-km", "60", "--mass-kg", "500", "--out", "/dev/null")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "tethersat: error: --out /dev/null: is a file, not a folder" in r.stderr
    r = tethersat("simulate", "--length-km", "60", "--mass-kg", "500", "--out", "/proc/version/x")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "tethersat: error: Not a directory: /proc/version/x" in r.stderr
    r = tethersat(
        "--debug", "simulate", "--length-km", "60", "--mass-kg", "500", "--out", "/dev/null"
    )
    assert r.returncode == 1 and "Traceback (most recent call last)" in r.stderr
