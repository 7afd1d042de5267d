"""The one parameter schema: every surface (core, FMU tables, CLI) derives from it, and a rule
that spans parameters reads in each surface's own names and units."""

import dataclasses
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tethersat.errors import ParameterError
from tethersat.fmu.models.base import params_from_values
from tethersat.fmu.tables import SPECS
from tethersat.model.params import SystemParams
from tethersat.model.schema import BY_NAME, PARAMS, SYSTEM_FIELDS


def test_system_params_fields_and_defaults_are_the_schemas():
    fields = {f.name: f.default for f in dataclasses.fields(SystemParams)}
    assert tuple(fields) == SYSTEM_FIELDS
    for name, default in fields.items():
        assert default == BY_NAME[name].default, name


@pytest.mark.parametrize("p", PARAMS, ids=[p.name for p in PARAMS])
def test_each_fmu_variable_of_an_entry_has_its_unit_bounds_and_start(p):
    for fmu, (var, causality) in p.fmu.items():
        v = next(x for x in SPECS[fmu] if x.name == var)
        assert (v.causality, v.unit, v.min, v.max, v.min_open, v.start, v.display_unit) == (
            causality,
            p.unit,
            p.min,
            p.max,
            p.min_open,
            p.default,
            p.display_unit,
        )


def test_every_option_of_the_schema_is_on_the_command_line_with_its_range():
    out = {
        cmd: subprocess.run(
            [sys.executable, "-m", "tethersat", cmd, "--help"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        for cmd in ("simulate", "linear")
    }
    for p in PARAMS:
        if p.cli:  # the place of NRLMSIS is linear's only: simulate follows the orbit
            assert (
                p.cli
                in out["linear" if p.name in ("latitude_rad", "longitude_rad") else "simulate"]
            ), p.cli
    assert "[km], in [0.1, 1000]" in out["simulate"] and "[deg], in [0, 180]" in out["simulate"]
    assert "[-90, 90]" in out["linear"]  # the latitude's range, in degrees


def test_a_rule_across_parameters_reads_in_each_surfaces_own_terms(tmp_path):
    with pytest.raises(ParameterError) as core:
        SystemParams(length_m=130e3)
    assert str(core.value).startswith("length_m must be in [100, 118275.2] m for this orbit")
    values = {v.name: v.start for v in SPECS["TetherSat"] if v.causality != "output"}
    with pytest.raises(ParameterError) as fmu:
        params_from_values({**values, "l_u": 130e3})
    assert str(fmu.value).startswith("l_u must be in [100, 118275.2] m for this orbit")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "tethersat",
            "simulate",
            "--length-km",
            "130",
            "--mass-kg",
            "500",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert "--length-km must be in [0.1, 118.2752] km for this orbit and tether" in r.stderr
    assert "got 130.0" in r.stderr  # the value as the user wrote it
    # the same bound in the three: 118275 m
    assert core.value.high == pytest.approx(118275, abs=0.5) == fmu.value.high
    assert core.value.renamed("--length-km", 1e3, "km").high == pytest.approx(118.275, abs=1e-3)


def test_degrees_on_the_command_line_are_radians_inside():
    p = BY_NAME["inclination_rad"]
    assert p.cli_scale == pytest.approx(math.pi / 180)
    with pytest.raises(
        ParameterError, match=r"--inclination-deg must be in \[0, 180\] deg, got 181"
    ):
        p.check(181.0, name=p.cli, scale=p.cli_scale, unit=p.cli_unit)


def test_the_core_computes_each_output_the_schema_names_and_the_fmu_publishes_them():
    from tethersat.fmu.tables import TETHERSAT_VARS
    from tethersat.integrate.outputs import outputs
    from tethersat.integrate.simulation import initial_state
    from tethersat.model.schema import TETHER_OUTPUTS

    p = SystemParams()
    keys = set(outputs(p, 0.0, list(initial_state(p)[0])))
    own = {"reel_rate_applied_m_s", "reel_status", "ended_by"}  # the FMU's reel and end
    assert keys | own == {o.key for o in TETHER_OUTPUTS}
    assert [v.name for v in TETHERSAT_VARS if v.causality == "output"] == [
        o.name for o in TETHER_OUTPUTS
    ]


# one new entry, as docs/development.md says to write it: a Real of the system, a TetherSat
# parameter, a command-line option
NEW_ENTRY = """    Param(
        "spin_rate_rad_s",
        "rad/s",
        "subsatellite spin rate (a test entry)",
        0.5,
        0.0,
        2.0,
        fmu={_T: ("spin", _PAR)},
        cli="--spin-rate-rad-s",
        system=True,
    ),
"""

NEW_ENTRY_CHECK = """
import dataclasses, sys
from pathlib import Path
import fmpy
from tethersat.errors import ParameterError
from tethersat.fmu.build import build_fmu
from tethersat.fmu.models.base import params_from_values
from tethersat.fmu.tables import SPECS
from tethersat.model.params import ParamBatch, SystemParams
from tethersat.integrate.simulation import simulate

names = [f.name for f in dataclasses.fields(SystemParams)]
assert names[-2:] == ["aero", "spin_rate_rad_s"], names
assert SystemParams().spin_rate_rad_s == 0.5
try:
    SystemParams(spin_rate_rad_s=3.0)
    raise SystemExit("not refused")
except ParameterError as exc:
    assert str(exc) == "spin_rate_rad_s must be in [0, 2] rad/s, got 3.0", str(exc)
assert list(ParamBatch(spin_rate_rad_s=[0.1, 0.2]).spin_rate_rad_s) == [0.1, 0.2]
assert "spin_rate_rad_s" in SystemParams.__doc__
spin = next(v for v in SPECS["TetherSat"] if v.name == "spin")
assert (spin.causality, spin.unit, spin.min, spin.max, spin.start) == (
    "parameter", "rad/s", 0.0, 2.0, 0.5)
values = {v.name: v.start for v in SPECS["TetherSat"] if v.causality != "output"}
assert params_from_values({**values, "spin": 1.5}).spin_rate_rad_s == 1.5
assert len(simulate(SystemParams(spin_rate_rad_s=1.0), duration_s=600.0).time_s) == 61
fmu = build_fmu("TetherSat", Path(sys.argv[1]))
md = fmpy.read_model_description(str(fmu))
var = next(v for v in md.modelVariables if v.name == "spin")
assert (var.causality, var.variability, var.unit, var.min) == ("parameter", "fixed", "rad/s", "0.0")
res = fmpy.simulate_fmu(str(fmu), stop_time=100.0, output_interval=10.0,
                        start_values={"spin": 1.0}, output=["tension"])
assert len(res) == 11 and res["tension"][-1] > 0
"""


def test_a_new_parameter_is_one_schema_entry(tmp_path):
    """Copy the package, add one entry to the schema and nothing else: SystemParams, ParamBatch,
    its docstring, the FMU's table, the built FMU's modelDescription and C front, and the
    command line all have it, with its range."""
    root = Path(__file__).resolve().parents[1]
    copy = tmp_path / "src"
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(root / "tethersat", copy / "tethersat", ignore=ignore)
    shutil.copytree(root / "fmu_src", copy / "tethersat" / "fmu_src", ignore=ignore)
    schema = copy / "tethersat" / "model" / "schema.py"
    text = schema.read_text()
    anchor = "    # --- a run ---"
    assert text.count(anchor) == 1
    schema.write_text(text.replace(anchor, NEW_ENTRY + anchor))
    env = {**os.environ, "PYTHONPATH": str(copy)}
    r = subprocess.run(
        [sys.executable, "-c", NEW_ENTRY_CHECK, str(tmp_path / "build")],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    run = [sys.executable, "-m", "tethersat", "simulate"]
    r = subprocess.run([*run, "--help"], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert "--spin-rate-rad-s" in r.stdout
    assert "(a test entry) [rad/s], in [0, 2] (0.5)" in " ".join(r.stdout.split()), r.stdout
    r = subprocess.run(
        [*run, "--mass-kg", "500", "--length-km", "20", "--spin-rate-rad-s", "5", "--out", "o"],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert r.returncode == 2 and "--spin-rate-rad-s must be in [0, 2] rad/s, got 5.0" in r.stderr
