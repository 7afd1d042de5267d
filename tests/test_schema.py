"""The one parameter schema: every surface (core, FMU tables, CLI) derives from it, and a rule
that spans parameters reads in each surface's own names and units."""

import dataclasses
import math
import subprocess
import sys

import pytest

from tethersat.errors import ParameterError
from tethersat.fmu.models import params_from_values
from tethersat.fmu.tables import SPECS
from tethersat.params import SystemParams
from tethersat.schema import BY_NAME, PARAMS, SYSTEM_FIELDS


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
    assert str(core.value).startswith("length_m must be in [100, 118275] m for this orbit")
    values = {v.name: v.start for v in SPECS["TetherSat"] if v.causality != "output"}
    with pytest.raises(ParameterError) as fmu:
        params_from_values({**values, "l_u": 130e3})
    assert str(fmu.value).startswith("l_u must be in [100, 118275] m for this orbit")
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
    assert "--length-km must be in [0.1, 118.275] km for this orbit and tether" in r.stderr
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
