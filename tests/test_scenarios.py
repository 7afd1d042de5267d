"""Scenario files, the master, SSP round trip, bad files and failures mid-run."""

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import check_edited

from tethersat.cosim.master import Result
from tethersat.cosim.plots import coupling_figure, overlapping_texts, scenario_figures
from tethersat.cosim.run import run_scenario, simulate_scenario
from tethersat.cosim.scenario import load, reel_law, tether_params
from tethersat.cosim.ssp import export_ssp, load_ssp, validate_ssp
from tethersat.errors import ScenarioError
from tethersat.files.record import read_results
from tethersat.integrate.simulation import simulate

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
    if sc.paper_figure is not None:  # a case of the paper's figures: the report compares
        assert summ["paper_figure"]["figure"] == sc.paper_figure
        report = (tmp_path / "report.html").read_text()
        assert f"The paper's Fig. {sc.paper_figure}" in report and "This run:" in report
    law = reel_law(sc)  # a Reel drives the tether: the in-process twin of the coupling
    assert summ["samples"] == 121 and (summ["tension_N"]["min"] > 0 or law is not None)
    # the co-simulation against the core: the same case in-process
    results = read_results(tmp_path / "results.csv")
    np.testing.assert_array_equal(results.data["time"], np.arange(121) * sc.step_s)  # t_k = k h
    p, dy0 = tether_params(sc)
    # a massive tether's report draws its nodes (from the core's twin of the run)
    assert bool(list(tmp_path.glob("*_shape.png"))) == (p.segments > 1)
    internal = sc.component(sc.tether).parameters.get("internal_step", 5.0)
    kw: dict = {}
    air = next((c for c in sc.system.components if sc.fmu_names[c.name] == "Atmosphere"), None)
    if air is not None and air.parameters.get("model") == 3:  # NRLMSIS along the orbit,
        from tethersat.integrate.simulation import initial_state
        from tethersat.model.atmosphere import default_us76  # from TetherSat's US76 start
        from tethersat.model.nrlmsis import NRLMSIS

        v = air.parameters
        kw["atmosphere"] = NRLMSIS(v["epoch"], v["f107"], v["f107a"], v["ap"])
        kw["state0"] = initial_state(p, default_us76(), dy0)[0]
    if law is not None:
        kw["controller"] = law
    ref = simulate(
        p,
        duration_s=1200.0,
        output_step_s=sc.step_s,
        perturbation_m=dy0,
        internal_step_s=internal,
        **kw,
    )
    pitch = results.data[f"{sc.tether}.pitch"]
    assert results.units[f"{sc.tether}.pitch"] == "rad"
    external = sc.component(sc.tether).parameters.get("external_atmosphere", False)
    # the embedded US76 gives the core's numbers; an Atmosphere FMU, through the held density
    # and its gradient, a little less
    tol = 1e-4 if external and "atmosphere" not in kw else 1e-9
    if sc.component(sc.tether).parameters.get("orbit_from_inputs", False):
        tol = 2e-5  # the Orbit FMU's orbiter extrapolated in each step: 6e-8 rad at the start
    assert np.abs(pitch - ref.out["pitch_rad"]).max() <= tol * np.ptp(ref.out["pitch_rad"])
    assert summ["equilibrium_pitch_rad"] == pytest.approx(ref.eq.pitch_rad, rel=1e-12)
    assert_summary_is_the_recorded_outputs(summ, results, sc.tether)


def assert_summary_is_the_recorded_outputs(summ: dict, results, tether: str) -> None:
    """Every figure of summary.json is the one results.csv holds: nothing recomputed from the
    starting parameters (a reeled run's tension was EA (l / l_u(0) - 1): 19.6 MN for 245 N)."""
    col = {k.partition(".")[2]: v for k, v in results.data.items() if k.startswith(tether + ".")}
    t = results.data["time"]
    assert summ["tension_N"] == {"min": col["tension"].min(), "max": col["tension"].max()}
    assert summ["max_abs_roll_rad"] == np.abs(col["roll"]).max()
    assert summ["max_abs_z_dev_m"] == np.abs(col["z"] - col["z"][0]).max()
    dev = np.abs(col["pitch"] - summ["equilibrium_pitch_rad"]).max()
    assert summ["max_abs_pitch_dev_rad"] == pytest.approx(dev, rel=1e-15, abs=1e-15)
    assert summ["duration_s"] == t[-1] and summ["samples"] == len(t)
    status = col["reel_status"]  # every reel event is a spell of TetherSat's reel_status
    spells = np.count_nonzero((status[1:] != status[:-1]) & (status[1:] != 0))
    counts = summ.get("event_counts", {})
    reel_kinds = ("reel_saturated", "reel_min_length", "reel_max_length")
    assert sum(counts.get(k, 0) for k in reel_kinds) == spells
    phases = [v for k, v in results.data.items() if k.endswith(".phase")]
    changes = sum(int(np.count_nonzero(np.diff(ph))) for ph in phases)
    assert counts.get("reel_phase", 0) == changes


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


@pytest.mark.parametrize("name", ["default", "retrieval"])
def test_a_scenario_toml_and_its_exported_ssp_agree(build_dir, tmp_path, name):
    """The SSP carries every component, the Reel among them, and runs to the same numbers."""
    sc = load(ROOT / "scenarios" / f"{name}.toml", build_dir)
    sc.stop_s = 3000.0
    ssp = export_ssp(sc, tmp_path / f"{name}.ssp")
    validate_ssp(ssp)
    a = simulate_scenario(sc)
    from_ssp = load_ssp(ssp, tmp_path / "unpacked")
    b = simulate_scenario(from_ssp)
    # the report's coupling diagram drawn from the SSP is the TOML's
    texts = [
        sorted(t.get_text() for t in coupling_figure(s.system, "x")[0].axes[0].texts)
        for s in (sc, from_ssp)
    ]
    assert texts[0] == texts[1] and len(texts[0]) >= 5
    assert list(a.data) == list(b.data)
    np.testing.assert_array_equal(a.time_s, b.time_s)
    for k in a.data:
        np.testing.assert_allclose(b[k], a[k], rtol=1e-12, atol=0)
    assert np.ptp(a["tether.pitch"]) > 1e-3


def test_an_exported_ssp_describes_itself_to_another_tool(build_dir, tmp_path):
    """What a graphical SSP tool reads without tethersat: connector descriptions and units as
    the FMUs declare them, units on parameter values defined in their own file, boxes left to
    right in signal order with inputs left and outputs right, the generating tool and date, and
    the communication step as an annotation of the DefaultExperiment."""
    import zipfile

    from fmpy import read_model_description
    from lxml import etree

    from tethersat import __version__
    from tethersat.cosim.ssp import NS, STEP_ANNOTATION

    sc = load(ROOT / "scenarios" / "default.toml", build_dir)
    ssp = export_ssp(sc, tmp_path / "d.ssp")
    with zipfile.ZipFile(ssp) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    assert root.get("generationTool") == f"tethersat {__version__}"
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ", root.get("generationDateAndTime"))
    x1 = {}
    for comp in root.iterfind(".//ssd:Component", NS):
        md = read_model_description(str(build_dir / Path(comp.get("source")).name))
        declared = {v.name: v for v in md.modelVariables}
        for con in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            v = declared[con.get("name")]
            assert con.get("description") == v.description
            real = con.find("ssc:Real", NS)
            if real is not None:
                assert real.get("unit") == v.unit
            geo = con.find("ssd:ConnectorGeometry", NS)
            if con.get("kind") in ("input", "output"):
                assert float(geo.get("x")) == (0.0 if con.get("kind") == "input" else 1.0)
                assert 0.0 < float(geo.get("y")) < 1.0
        for par in comp.iterfind(".//ssv:Parameter", NS):
            val = par[0]
            if etree.QName(val).localname == "Real" and declared[par.get("name")].unit:
                unit = val.get("unit")
                assert unit == declared[par.get("name")].unit
                defined = par.getparent().getparent().find("ssv:Units", NS)
                assert unit in [u.get("name") for u in defined]
        g = comp.find("ssd:ElementGeometry", NS)
        x1[comp.get("name")] = float(g.get("x1"))
        assert float(g.get("x2")) > x1[comp.get("name")] and float(g.get("y2")) > 0.0
    # signal order: the orbit feeds the tether, which feeds the atmosphere
    assert x1["orbit"] < x1["tether"] < x1["atmosphere"]
    ann = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation", NS)
    assert ann.get("type") == STEP_ANNOTATION
    assert float(ann[0].get("communicationStepSize")) == sc.step_s and ann[0].get("unit") == "s"
    assert ann[0].get("algorithm") == "gauss-seidel"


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
    p2, p3 = s2.pop("provenance"), s3.pop("provenance")
    # the TOML names the paper's figure its case is; an SSP has no place for that
    assert s3.pop("paper_figure")["figure"] == "3" and "paper_figure" not in s2
    assert s2 == s3
    # the provenance names what each run read: the package or the TOML file, the same FMUs
    assert p2["scenario"]["file"].endswith("f3.ssp") and p3["scenario"]["file"] == str(toml)
    assert p2["fmus"] == p3["fmus"]
    # Fig. 3, e = 0: the ellipse of the paper (1.6e-3, 2.8e-3)
    assert s3["pitch_semi_axis_rad"] == pytest.approx(1.6e-3, rel=0.03)
    assert s3["pitch_rate_semi_axis_omega"] == pytest.approx(2.8e-3, rel=0.03)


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
        "components.t.parameters: l_u must be in [100, 118275.2] m for this orbit and tether",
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
    assert "i must be in [0, 3.141593] rad, got 3.147890552628" in r.stderr
    data = read_results(tmp_path / "o" / "results.csv").data
    assert data["time"][-1] == 2650.0 and len(data["time"]) == 266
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
            "communication step zero",
            lambda t: re.sub(r'communicationStepSize="[^"]+"', 'communicationStepSize="0"', t),
            "communicationStepSize must be a finite number > 0 s, got '0'",
        ),
        (
            "a mass run would refuse",
            lambda t: re.sub(
                r'(<ssv:Parameter name="m">\s*<ssv:Real value=")[^"]+', r"\g<1>-1.0", t
            ),
            "m must be in [1, 1e6] kg, got -1.0",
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
    assert "tethersat: error: --out /proc/version/x: is a system folder" in r.stderr
    r = tethersat(
        "--debug", "simulate", "--length-km", "60", "--mass-kg", "500", "--out", "/dev/null"
    )
    assert r.returncode == 1 and "Traceback (most recent call last)" in r.stderr


def test_the_default_coupling_error_is_second_order_and_under_a_tenth_of_a_percent(build_dir):
    """benchmarks/bench_coupling.py's headline: Gauss-Seidel at the default 10 s step keeps the
    pitch amplitude after 11 orbits within 0.1 % of the converged value (measured 0.023 %), and
    the error falls as the square of the step (RK4 at 0.5 s in every run: only the coupling
    changes)."""
    from tethersat.analysis.stability import equilibrium
    from tethersat.model.atmosphere import default_us76

    sc = load(ROOT / "scenarios" / "default.toml", build_dir)
    sc.component("tether").parameters["internal_step"] = 0.5
    p, _ = tether_params(sc)
    theta_s = equilibrium(p, default_us76()).pitch_rad
    amp = {}
    for h in (20.0, 10.0, 5.0):
        sc.step_s = h
        res = simulate_scenario(sc)
        assert res.error is None
        last = res.time_s >= 10.0 * 2.0 * math.pi / p.omega  # the eleventh orbit
        amp[h] = float(np.abs(res["tether.pitch"][last] - theta_s).max())
    d1, d2 = amp[20.0] - amp[10.0], amp[10.0] - amp[5.0]
    assert d1 / d2 == pytest.approx(4.0, rel=0.15)  # second order: halving the step quarters it
    converged = amp[5.0] - d2 / 3.0  # Richardson at order 2
    error_10 = amp[10.0] / converged - 1.0
    assert 1e-4 < error_10 < 5e-4  # 0.023 % in the benchmark; the tenth of a percent is 1e-3


def test_an_experiment_order_must_name_every_component_once(tmp_path):
    text = (ROOT / "scenarios" / "default_solar_max.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(
        text.replace('order = ["tether", "orbit", "atmosphere"]', 'order = ["tether", "orbit"]')
    )
    r = tethersat("check", str(bad))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert (
        "experiment.order: must name every component once (orbit, tether, atmosphere)" in r.stderr
    )


def test_one_earth_rate_per_coupled_system(tmp_path):
    for name in ("default", "default_solar_min", "default_solar_max", "orbit_driven"):
        sc = load(ROOT / "scenarios" / f"{name}.toml", build=False)
        rates = {c.name: c.parameters.get("Omega_E") for c in sc.system.components}
        assert rates["orbit"] == rates["tether"] == 7.292115e-5, name  # WGS-84, both
    r = check_edited(
        tmp_path,
        "default",
        "external_atmosphere = true, Omega_E = 7.292115e-5",
        "external_atmosphere = true",
    )
    assert r.returncode == 2
    assert "one Earth rate for the whole system" in r.stdout + r.stderr
    assert "orbit.Omega_E = 7.292115e-05, tether.Omega_E = 7.3e-05" in r.stdout + r.stderr


def test_a_reeled_runs_summary_events_and_verdict_are_the_runs_own(
    build_dir, reader_folder, reeled_runs
):
    """The deployment to 100 km and the retrieval to 2 km, run in full as docs/deployment.md
    shows them (`tethersat run scenarios/NAME.toml`, conftest.reeled_runs): the summary's
    figures are results.csv's, the Reel's phases and the reel's saturations are events, and
    the verdict is for the length the run holds at its end (station-keeping), not the length
    it started with."""
    for name in ("retrieval", "retrieval_uncontrolled", "deployment"):
        r = reeled_runs[f"tethersat run scenarios/{name}.toml"]
        assert r.returncode == 0, r.stderr
        sc = load(ROOT / "scenarios" / f"{name}.toml", build_dir)
        out = reader_folder / "results" / name
        summ = json.loads((out / "summary.json").read_text())
        results = read_results(out / "results.csv")
        assert_summary_is_the_recorded_outputs(summ, results, sc.tether)
        counts = summ["event_counts"]
        assert counts["reel_phase"] == 1  # ramp -> station-keeping
        st = summ["stability"]
        assert st["held"] == "station-keeping"
        phase = results.data["reel.phase"]
        span = phase == 3
        lengths = results.data["tether.unstretched_length"]
        assert st["held_length_m"] == pytest.approx(lengths[span].mean(), rel=1e-12)
        assert st["margin_m"] == pytest.approx(st["critical_length_m"] - st["held_length_m"])
        first = next(e for e in summ["events"] if e["kind"] == "reel_phase")
        assert first["time_s"] == results.data["time"][np.flatnonzero(span)[0]]
        assert "station-keeping phase" in first["detail"]
        pitch_deg = np.degrees(np.abs(results.data["tether.pitch"]).max())
        slack = counts.get("slack", 0)
        # docs/deployment.md's figures
        if name == "deployment":  # the tether flies at 95 km, beyond the 65 km critical length
            assert first["time_s"] / 3600.0 == pytest.approx(17.5, abs=0.05)
            assert lengths[span].min() == pytest.approx(93.3e3, abs=50.0)
            assert lengths[span].max() == pytest.approx(97.3e3, abs=50.0)
            assert lengths[-1] == pytest.approx(93.6e3, abs=50.0)
            assert st["held_length_m"] == pytest.approx(95.2e3, rel=1e-3)
            assert st["margin_m"] < -25e3 and st["classification"] == "unstable"
            assert counts["reel_saturated"] >= 1
            assert results.data["tether.tension"].max() < 300.0
            assert summ["tension_N"]["max"] < 300.0
        elif name == "retrieval":
            assert st["held_length_m"] == pytest.approx(1758.0, rel=1e-3)
            assert pitch_deg == pytest.approx(5.0, abs=0.05) and slack == 0
        else:  # open loop: the Coriolis force pumps the libration
            assert pitch_deg == pytest.approx(38.9, abs=0.05) and slack == 128
        assert "measured" not in summ and "needs at least 3" in summ["measured_left_out"]
        page = (out / "report.html").read_text()
        assert "it holds at the end of the run (station-keeping" in page
        # the report's first plot: the reel's five panels, the phases in its legend, no label
        # running into another (docs/deployment.md shows it)
        res = Result(results.data["time"], {k: v for k, v in results.data.items() if k != "time"})
        _, _, fig, caption = next(iter(scenario_figures(sc, res, None, None)))
        roll = ["roll [deg]"] if name == "deployment" else []  # in the plane: a flat roll
        assert [a.get_ylabel().split("\n")[0] for a in fig.axes if a.get_ylabel()] == [
            "unstretched_length", "length_rate", "pitch [deg]", *roll, "tension [N]",
        ]  # fmt: skip
        legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert legend == ["ramp", "station-keeping"] and "phases shaded" in caption
        assert overlapping_texts(fig) == []


def test_a_figure_scenarios_report_says_whether_the_run_agrees_with_the_paper(build_dir, tmp_path):
    """fig3_circular over its 11 orbits: the paper's ellipse (semi-axes 1.6e-3, 2.8e-3),
    reproduced; the same scenario at 100 km is no such ellipse, and the report says so. A
    paper_figure that no single run reproduces is refused."""
    sc = load(ROOT / "scenarios" / "fig3_circular.toml", build_dir)
    summ = run_scenario(sc, tmp_path / "61", progress=False)
    said = summ["paper_figure"]["verdict"]
    assert said.startswith("Reproduced: an ellipse of semi-axes 0.0016 rad and 0.0028"), said
    assert "bounded by two limit cycles" in (tmp_path / "61" / "report.html").read_text()
    sc.component("tether").parameters["l_u"] = 100e3
    summ = run_scenario(sc, tmp_path / "100", progress=False)
    assert summ["paper_figure"]["verdict"].startswith("Not reproduced: an ellipse of")
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "scenarios" / "fig3_circular.toml").read_text().replace(
        'paper_figure = "3"', 'paper_figure = "5"'))  # fmt: skip
    r = tethersat("check", str(bad))
    assert r.returncode == 2 and "paper_figure must be one of 2, 3, 4, 7, 8" in r.stderr
    assert "got '5'" in r.stderr and "Traceback" not in r.stderr
