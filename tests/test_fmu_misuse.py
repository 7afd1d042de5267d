"""The FMUs off the happy path: every misuse gets an honest status and a message, never a crash,
a hang or a silently wrong number (FMI 2.0, sections 2.1.3 and 4.2.4).

Each case runs in a process of its own (tests/fmu_probe.py, through fmpy's FMU2Slave), since a
crash is what is tested for: a negative return code is a failure, and so is the timeout.
"""

import json
import math
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

from tethersat.fmu.build import build_fmu, private_package
from tethersat.fmu.tables import FMU_NAMES

PROBE = Path(__file__).with_name("fmu_probe.py")
OK, DISCARD, ERROR = 0, 2, 3


def probe(case, build_dir, timeout=300):
    r = subprocess.run(
        [sys.executable, str(PROBE), case, str(build_dir)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert r.returncode == 0, f"{case}: exit {r.returncode} (negative: a crash)\n{r.stderr[-3000:]}"
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    out = json.loads(r.stdout)
    out["text"] = " | ".join(m for _, _, m in out["log"])
    return out


def test_invalid_value_references_and_types_are_errors_and_the_instance_goes_on(build_dir):
    p = probe("invalid_value_reference", build_dir)
    st = p["status"]
    assert st["getReal 999"] == st["setReal 999"] == st["getBoolean of a Real"] == ERROR
    assert "TetherSat has no variable with value reference 999" in p["text"]
    assert "m (value reference 0) is a Real, not a Boolean" in p["text"]
    assert st["getReal x"] == st["reset"] == st["step after reset"] == OK
    assert 9e4 < p["values"]["x"][0] < 1.1e5  # a real position, not NaN


def test_setting_an_output_is_an_error_and_the_output_stays_computed(build_dir):
    p = probe("set_output", build_dir)
    assert p["status"]["setReal pitch"] == ERROR and p["status"]["exit"] == OK
    assert "pitch is an output: outputs cannot be set" in p["text"]
    assert p["values"]["pitch"][0] != 1.0 and math.isfinite(p["values"]["pitch"][0])


def test_steps_that_are_not_finite_positive_or_at_the_fmu_time_are_errors(build_dir):
    p = probe("step_not_finite_or_negative", build_dir)
    st = p["status"]
    for k in (
        "doStep h=inf",
        "doStep h=nan",
        "doStep h=-1",
        "doStep h=0",
        "doStep t=5 (FMU at 0)",
        "doStep h=1e300",
    ):
        assert st[k] == ERROR, k
    assert "communicationStepSize must be a finite number > 0 s, got inf" in p["text"]
    assert "currentCommunicationPoint must be the FMU's time 0.0 s, got 5.0 s" in p["text"]
    assert "needs 2e+299 RK4 steps, more than the 1000000 one step may take" in p["text"]
    # a host that computes t_k = k h instead of adding h is a few ulps off: accepted
    assert st["doStep good"] == st["doStep from 10 ulps off"] == OK


def test_work_per_step_is_bounded(build_dir):
    p = probe("internal_step_bounds", build_dir)
    st = p["status"]
    assert st["set internal_step 1e-300"] == ERROR
    assert "internal_step must be in [0.01, 600] s, got 1e-300" in p["text"]
    assert st["set internal_step 0.01"] == st["exit"] == OK
    assert st["doStep 1e5 s at 0.01 s"] == ERROR  # 1e7 RK4 steps: refused
    assert "make the step at most 10000 s" in p["text"]
    assert st["doStep 10 s"] == OK


def test_state_bytes_and_pointers_that_are_not_ours_are_refused(build_dir):
    p = probe("garbage_state_bytes", build_dir)
    st = p["status"]
    for k in ("garbage", "empty", "one bit flipped", "truncated", "Orbit's bytes", "Orbit's state"):
        assert st[k] == ERROR, k
    for needle in (
        'no "tethersat-state" format 1 tag',
        "too short",
        "checksum mismatch",
        "truncated or padded",
        "the state belongs to the FMU with GUID",
        "fmi2SetFMUstate: not a state of this FMU",
    ):
        assert needle in p["text"], needle
    assert st["own bytes"] == st["set own"] == OK
    assert len(p["values"]["after"]) == 2


def test_fixed_parameters_after_initialization_are_errors_and_change_nothing(build_dir):
    p = probe("fixed_parameter_after_initialization", build_dir)
    st = p["status"]
    assert st["set l_u after init"] == st["set aero after init"] == ERROR
    assert (
        "l_u is a fixed parameter: after fmi2ExitInitializationMode it can only be set to the "
        "value it has" in p["text"]
    )
    assert p["values"]["l_u"] == [60e3]
    # re-sent unchanged: fmi2OK and nothing changes; a changed one in the same call: all refused
    assert st["re-send l_u after init"] == st["re-send aero after init"] == OK
    assert st["re-send l_u and e after init"] == OK and p["values"]["e"] == [2e-4]
    assert st["re-send l_u, change m after init"] == ERROR and p["values"]["m"] == [500.0]
    assert st["step after re-sends"] == OK
    assert st["re-send Atmosphere model after init"] == OK
    assert st["change Atmosphere model after init"] == ERROR
    assert p["values"]["model"][0] == p["values"]["model"][1]
    assert st["set input e after init"] == OK  # inputs may change
    assert st["set Orbit e0 = nan after init"] == ERROR and st["Orbit step"] == OK
    assert all(math.isfinite(v) for v in p["values"]["orbit"])  # no NaN under fmi2OK
    assert p["values"]["orbit"][0] == 0.0


def test_out_of_range_values_are_errors_naming_the_variable_value_and_range(build_dir):
    p = probe("out_of_range_values", build_dir)
    st, text = p["status"], p["text"]
    for k in (
        "set m -1",
        "set m 0",
        "set i 4",
        "set rho nan",
        "set drho_dh inf",
        "set aero 5",
        "exit with l_u 200 km",
        "atm set model 7",
        "atm set altitude 50 km",
    ):
        assert st[k] == ERROR, k
    for needle in (
        "m must be in [1, 1e6] kg, got -1.0",
        "m must be in [1, 1e6] kg, got 0.0",
        "i must be in [0, 3.141593] rad, got 4.0",
        "rho must be in [0, inf) kg/m3, got nan",
        "drho_dh must be a finite number, got inf",
        "aero must be fmi2True (1) or fmi2False (0), got 5",
        "l_u must be in [100, 118275.2] m for this orbit and tether",
        "model must be in [1, 3], got 7",
        "altitude must be in [80000, 1e6] m, got 50000.0",
    ):
        assert needle in text, needle
    # refused at exit, the instance is still in initialization mode: corrected, it starts
    assert st["set l_u 60 km"] == st["exit with l_u 60 km"] == OK
    assert p["values"]["m"] == [500.0]
    assert st["atm exit"] == OK


def test_calls_in_the_wrong_state_are_errors_and_reset_recovers(build_dir):
    p = probe("wrong_call_sequence", build_dir)
    st = p["status"]
    for k in (
        "getReal before enter",
        "doStep before init",
        "exit before enter",
        "terminate before init",
        "enter again",
        "setup in init mode",
        "doStep in init mode",
        "exit again",
        "doStep after terminate",
        "terminate again",
        "cancelStep",
    ):
        assert st[k] == ERROR, k
    assert "fmi2DoStep: not allowed while the instance is terminated" in p["text"]
    for k in (
        "setup",
        "enter",
        "exit",
        "step",
        "terminate",
        "getReal after terminate",
        "reset",
        "step after reset",
        "free",
    ):
        assert st[k] == OK, k


def test_a_wrong_guid_gives_no_instance_and_says_why(build_dir):
    p = probe("wrong_guid", build_dir)
    assert p["status"]["instantiate"] == -1 and p["status"]["step"] == OK
    assert "GUID {00000000-1111-2222-3333-444444444444} is not this FMU's" in p["text"]


def test_a_freed_or_foreign_instance_pointer_is_refused_not_dereferenced(build_dir):
    p = probe("freed_instance_pointer", build_dir)
    st = p["status"]
    assert st["getReal on freed"] == st["doStep on freed"] == ERROR
    assert st["getReal on a foreign pointer"] == ERROR
    assert st["free twice"] == OK and st["a new instance after"] == OK


def test_fifty_failed_initializations_then_a_run_equal_to_a_clean_process(build_dir):
    failed = probe("fifty_failed_initializations", build_dir)
    clean = probe("clean_good_run", build_dir)
    assert failed["text"].count("l_u must be in [100, 118275.2] m for this orbit and tether") == 50
    assert failed["values"]["good"] == clean["values"]["good"]  # bit for bit
    assert len(clean["values"]["good"]) == 30


def test_a_host_with_a_broken_tethersat_still_gets_the_fmus_own_model(build_dir):
    """The host imports tethersat and breaks it; the FMU's frozen copy is imported under its
    private name, so its results equal a clean process's bit for bit."""
    broken = probe("host_imported_a_broken_tethersat", build_dir)
    clean = probe("clean_good_run", build_dir)
    assert broken["values"]["good"] == clean["values"]["good"]
    assert "host's tethersat" not in broken["text"]


def test_the_atmosphere_state_restored_into_a_fresh_instance_follows_its_input(build_dir):
    p = probe("atmosphere_state_into_fresh_instance", build_dir)
    v = p["values"]
    assert all(s == OK for s in p["status"].values()), p["status"]
    assert v["rho restored"][0] == pytest.approx(5.604e-7, rel=1e-3)  # US76 at 100 km
    assert v["rho at 300 km"][0] == pytest.approx(1.916e-11, rel=1e-3)  # not 100 km's
    assert v["rho at 120 km"][0] == pytest.approx(2.222e-8, rel=1e-3)


@pytest.mark.parametrize("self_contained", [False, True])
def test_two_builds_of_the_same_sources_are_the_same_fmu(fmus, sc_fmus, tmp_path, self_contained):
    """The plain build and the self-contained one, built again in this process (the
    self-contained one's runtime comes from the same files by the same steps)."""
    name = "Orbit" if self_contained else "TetherSat"  # Orbit: the smallest runtime
    built = (sc_fmus if self_contained else fmus)[name]
    again = build_fmu(name, tmp_path, self_contained)
    first = read_model_description(str(built))
    assert read_model_description(str(again)).guid == first.guid
    assert again.read_bytes() == built.read_bytes()  # byte for byte
    assert (
        "generationDateAndTime" not in zipfile.ZipFile(again).read("modelDescription.xml").decode()
    )
    guids = {read_model_description(str(f)).guid for f in [*fmus.values(), *sc_fmus.values()]}
    assert len(guids) == 2 * len(FMU_NAMES)  # each FMU and each build its own


def test_a_changed_equation_gives_a_new_guid(tmp_path, monkeypatch):
    """A copy of the package with one coefficient changed in kernel.py builds to another
    GUID and another private package name."""
    import shutil

    import tethersat.fmu.build as build

    src = build.package_dir()
    pkg = tmp_path / "tree" / "tethersat"
    shutil.copytree(src, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(build.sources_dir(), tmp_path / "tree" / "fmu_src")
    dyn = pkg / "model" / "kernel.py"
    text = dyn.read_text()
    assert "2.0 * v" in text or "2 * v" in text
    dyn.write_text(text.replace("2.0 * v", "2.01 * v", 1).replace("2 * v", "2.01 * v", 1))
    monkeypatch.setattr(build, "package_dir", lambda: pkg)
    changed = build.build_fmu("TetherSat", tmp_path / "out")
    monkeypatch.undo()
    original = build.build_fmu("TetherSat", tmp_path / "orig")
    g1 = read_model_description(str(changed)).guid
    g0 = read_model_description(str(original)).guid
    assert g1 != g0
    assert private_package("TetherSat", g1) != private_package("TetherSat", g0)
