"""Events as results: a tether that goes into rotation, goes slack, or takes the subsatellite
to the atmosphere's floor is reported with its time, and a run that ends on one is not a failure
(in-process, in the FMU, through the master and on the command line)."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from conftest import case
from fmpy.fmi1 import FMICallException
from test_fmu import Slave

from tethersat.integrate.events import EventDetector
from tethersat.integrate.simulation import simulate

POLAR = math.pi / 2
FMI2_TERMINATED, FMI2_LAST_SUCCESSFUL_TIME = 3, 2


def test_crossings_are_interpolated_and_chunks_do_not_matter():
    t = np.arange(0.0, 1000.0, 10.0)
    pitch = np.where(t < 500.0, t / 500.0 * 2.0, (1000.0 - t) / 500.0 * 2.0)  # up to 2 rad, back
    tension = np.where((t >= 200.0) & (t < 300.0), 0.0, 100.0)
    whole = EventDetector(1000.0)
    whole.feed(t, pitch, tension)
    parts = EventDetector(1000.0)
    for a in range(0, len(t), 7):
        parts.feed(t[a : a + 7], pitch[a : a + 7], tension[a : a + 7])
    got = whole.finish()
    assert [e.as_dict() for e in got] == [e.as_dict() for e in parts.finish()]
    kinds = [(e.kind, e.time_s) for e in got]
    up = 0.5 * math.pi / 2.0 * 500.0  # |pitch| = pi/2 exactly here
    assert kinds[0] == ("slack", 200.0) and "for 100 s" in got[0].detail
    assert kinds[1][0] == "rotation" and kinds[1][1] == pytest.approx(up, rel=1e-12)
    assert kinds[2][0] == "rotation_end" and kinds[2][1] == pytest.approx(1000.0 - up, rel=1e-12)
    assert got[1].orbit == pytest.approx(up / 1000.0)


def test_the_default_polar_case_tumbles_near_orbit_29_and_ends_on_the_floor():
    p = case(100, i_rad=POLAR)
    run = simulate(p, orbits=300)
    assert run.error is None  # a result, not a failure
    first = next(e for e in run.events if e.kind == "rotation")
    assert 28.0 < first.orbit < 31.0 and "went into rotation at orbit" in first.detail
    assert any(e.kind == "rotation_end" for e in run.events)
    assert run.event_counts["rotation"] >= run.event_counts["rotation_end"] >= 1
    assert run.ended_by is not None and run.ended_by.kind == "floor"
    assert run.ended_by is run.events[-1]
    assert "reached the atmosphere's floor at 80 km" in run.ended_by.detail
    T = 2 * math.pi / p.omega
    assert 30 < run.time_s[-1] / T < 300
    assert run.ended_by.time_s == run.time_s[-1]  # the state stays at the start of that step
    assert run.out["altitude_m"].min() >= 80e3
    # no tumbling before the first rotation: |pitch| below 90 deg throughout
    before = run.time_s < first.time_s
    assert np.abs(run.out["pitch_rad"][before]).max() < 0.5 * math.pi


def test_a_slack_tether_is_an_event_with_its_duration():
    run = simulate(case(0.1), orbits=0.2)  # 100 m: the 10 m lateral start slackens it
    slack = [e for e in run.events if e.kind == "slack"]
    assert slack
    tension = run.out["tension_N"]
    for e in slack:
        j = int(np.searchsorted(run.time_s, e.time_s))
        assert tension[j] == 0.0 and (j == 0 or tension[j - 1] > 0.0)
        dur = float(e.detail.rsplit("for ", 1)[1].split(" s")[0])
        k = int(np.searchsorted(run.time_s, e.time_s + dur))
        assert tension[j:k].max() == 0.0 and (k == len(tension) or tension[k] > 0.0)


def _falls_fast():
    # a tether near its longest, started 40 km off the vertical: the swing through the vertical
    # stretches it below 80 km within half an orbit
    return {"l_u": 115e3, "dy0": 40e3}


def test_the_fmu_ends_the_run_with_discard_and_terminated_and_says_so_to_a_retry(fmus):
    sl = Slave(fmus["TetherSat"])
    sl.init(**_falls_fast())
    t = 0.0
    with pytest.raises(FMICallException, match="discard"):
        for _ in range(1000):
            sl.s.doStep(t, 10.0)
            t += 10.0
    assert sl.s.getBooleanStatus(FMI2_TERMINATED)  # no host retries it
    assert sl.s.getRealStatus(FMI2_LAST_SUCCESSFUL_TIME) == t
    assert "reached the atmosphere's floor at 80 km" in sl.messages()
    assert sl.real("ended_by") == [1.0]  # the kind, as an output: no host parses the text
    altitude = sl.real("altitude")[0]
    assert altitude >= 80e3
    n = len(sl.log)
    with pytest.raises(FMICallException, match="discard"):  # a retry: the same answer at once
        sl.s.doStep(t, 1.0)
    assert "the run has ended (fmi2Terminated is true)" in sl.log[n][2]
    assert sl.real("altitude")[0] == altitude
    # the same run in-process ends at the same time
    run = simulate(case(115), orbits=1, perturbation_m=40e3, output_step_s=10.0)
    assert run.ended_by.time_s == pytest.approx(t)
    sl.s.reset()  # a fresh start: the run has not ended
    sl.init(**_falls_fast())
    assert not sl.s.getBooleanStatus(FMI2_TERMINATED)
    sl.s.doStep(0.0, 10.0)
    assert sl.real("ended_by") == [0.0]


def test_a_run_that_ends_on_the_floor_exits_0_and_reports_it(build_dir, tmp_path):
    toml = tmp_path / "falls.toml"
    toml.write_text(
        'name = "falls"\ndescription = "a tether that stretches below the floor"\n'
        "[experiment]\nstop_orbits = 1\nstep_s = 10.0\n"
        '[components.tether]\nfmu = "TetherSat"\n'
        "parameters = { l_u = 115e3, dy0 = 40e3 }\n"
    )
    out = tmp_path / "out"
    r = subprocess.run(
        [sys.executable, "-m", "tethersat", "run", str(toml), "--out", str(out),
         "--build-dir", str(build_dir)],
        capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    assert "the run ended at orbit 0.4" in r.stdout
    summ = json.loads((out / "summary.json").read_text())
    assert "error" not in summ
    assert summ["ended_by"]["kind"] == "floor"
    assert summ["ended_by"]["time_s"] == pytest.approx(1940.0)
    page = (out / "report.html").read_text()
    assert "reached the atmosphere&#x27;s floor at 80 km" in page
    assert "not a software failure" in page
