"""The command line: JSON keys, files, bad input exits 2 with name, value and range."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from tethersat import __version__
from tethersat.files.record import read_results


def tethersat(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "tethersat", *args], capture_output=True, text=True, cwd=cwd
    )


def test_linear_json_has_the_documented_keys():
    r = tethersat("linear", "--length-km", "100", "--mass-kg", "500", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["equilibrium"]) >= {"x_m", "y_m", "pitch_rad", "tension_N", "altitude_m"}
    for mode in ("libration", "elastic"):
        assert set(d["in_plane"][mode]) >= {"eigenvalue_omega", "frequency_rad_s", "damping_ratio"}
    assert d["routh_discriminant"] == pytest.approx(-2.627e-3, rel=1e-3)
    assert d["stable"] is False
    assert d["in_plane"]["elastic"]["frequency_rad_s"] == pytest.approx(0.0200, rel=1e-2)
    # every pair, named: the paper's tether has three, the in-plane two among them
    assert [m["kind"] for m in d["modes"]] == ["pitch", "roll", "elastic"]
    assert d["modes"][0]["frequency_omega"] == pytest.approx(
        d["in_plane"]["libration"]["eigenvalue_omega"][1], rel=1e-6
    )


def test_linear_draws_a_massive_tethers_shape_and_modes_and_refuses_a_bad_plot(tmp_path):
    """--plot FILE: the PNG and the same modes as --json; a paper tether, a name that is not
    a PNG, a folder or a missing folder are refused by name before anything is computed."""
    massive = ("linear", "--length-km", "100", "--mass-kg", "500", "--segments", "10",
               "--tether-density-kg-m", "1.4e-3")  # fmt: skip
    r = tethersat(*massive, "--plot", "shape.png", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "shape.png").read_bytes().startswith(b"\x89PNG")
    assert r.stderr.strip() == "wrote shape.png" and json.loads(r.stdout)["modes"]
    (tmp_path / "a_folder.png").mkdir()
    for args, said in (
        (("linear", "--length-km", "100", "--mass-kg", "500", "--plot", "p.png"),
         "--plot p.png: draws a massive tether's nodes and string modes; give --segments in "
         "[2, 200] with --tether-density-kg-m > 0, got --segments 1"),
        ((*massive, "--plot", "p.pdf"), "--plot p.pdf: expected a .png file name"),
        ((*massive, "--plot", "a_folder.png"), "--plot a_folder.png: is a folder, not a file"),
        ((*massive, "--plot", "no/p.png"), "--plot no/p.png: no folder no to write it in"),
    ):  # fmt: skip
        r = tethersat(*args, cwd=tmp_path)
        assert r.returncode == 2 and said in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert r.stdout == ""  # refused before the analysis
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a_folder.png", "shape.png"]
    # a file that cannot be written: the analysis printed first, then the error by name
    r = tethersat(*massive, "--plot", "/proc/tethersat-shape.png", cwd=tmp_path)
    assert r.returncode == 2 and "largest growth rate" in r.stdout and "Traceback" not in r.stderr
    assert "--plot /proc/tethersat-shape.png: cannot write it: " in r.stderr, r.stderr


def test_linear_gives_the_floquet_answer_of_the_orbit_flown():
    base = ("linear", "--length-km", "100", "--mass-kg", "500", "--json")
    eq = json.loads(tethersat(*base).stdout)
    polar = tethersat(*base, "--inclination-deg", "90")
    assert polar.returncode == 0, polar.stderr
    d = json.loads(polar.stdout)
    fl = d["floquet"]
    for key in (
        "growth_rate_1_s",
        "multiplier_abs",
        "mode",
        "period_s",
        "periodic_pitch_amplitude_rad",
        "periodic_roll_amplitude_rad",
    ):
        assert key in fl, key
    assert fl["mode"] == "pitch" and fl["classification"] == "unstable"
    assert fl["multiplier_abs"] == pytest.approx(1.05038, rel=1e-4)
    # the equilibrium and modes stay the circular equatorial analysis, Floquet follows the orbit
    assert d["routh_discriminant"] == eq["routh_discriminant"]
    omega = 2.0 * math.pi / fl["period_s"]
    sigma = eq["in_plane"]["libration"]["eigenvalue_omega"][0]
    assert eq["floquet"]["growth_rate_1_s"] == pytest.approx(sigma * omega, rel=1e-3)
    nodrag = json.loads(tethersat(*base, "--no-aero").stdout)
    assert nodrag["floquet"]["classification"] == "neutral"
    light = tethersat("linear", "--length-km", "100", "--mass-kg", "100", "--inclination-deg", "90")
    assert light.returncode == 0 and "no periodic motion found" in light.stdout


def test_simulate_writes_results_and_summary(tmp_path):
    r = tethersat(
        "simulate",
        "--length-km",
        "60",
        "--mass-kg",
        "500",
        "--orbits",
        "2",
        "--out",
        str(tmp_path),
        "--json",
    )
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert set(s) >= {
        "max_abs_pitch_dev_rad",
        "max_abs_roll_rad",
        "max_abs_z_dev_m",
        "tension_N",
        "pitch_semi_axis_rad",
        "pitch_rate_semi_axis_omega",
        "provenance",
    }
    assert s["pitch_semi_axis_rad"] == pytest.approx(100 / 60e3, rel=0.03)
    lines = (tmp_path / "results.csv").read_text().splitlines()
    head = next(line for line in lines if not line.startswith("#"))
    assert head == (
        "time [s],pitch [rad],roll [rad],tension [N],x [m],y [m],z [m],"
        "u [m/s],v [m/s],w [m/s],altitude [m],unstretched_length [m],length_rate [m/s],"
        "tension_orbiter [N],max_deflection [m]"
    )
    res = read_results(tmp_path / "results.csv")
    assert res.units["tension"] == "N" and res.units["u"] == "m/s"
    assert res.data["time"][0] == 0.0 and res.data["time"][1] == 10.0
    # the provenance opens the file, as in summary.json
    assert res.provenance["tethersat_version"] == __version__
    assert res.provenance["command"].startswith("tethersat simulate --length-km")
    assert s["provenance"]["command"] == res.provenance["command"]
    assert json.loads((tmp_path / "summary.json").read_text()) == s


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--length-km", "60", "--mass-kg", "0"], "--mass-kg must be in [1, 1e6] kg, got 0.0"),
        (
            ["--length-km", "-1", "--mass-kg", "500"],
            "--length-km must be in [0.1, 1000] km, got -1.0",
        ),
        (
            ["--length-km", "60", "--mass-kg", "500", "--ea-n", "-2"],
            "--ea-n must be in (0, 1e12] N",
        ),
        (
            ["--length-km", "60", "--mass-kg", "500", "--eccentricity", "0.02"],
            "--eccentricity must be in [0, 0.01], got 0.02",
        ),
        (
            ["--length-km", "60", "--mass-kg", "500", "--inclination-deg", "181"],
            "--inclination-deg must be in [0, 180] deg, got 181.0",
        ),
        (["--length-km", "130", "--mass-kg", "500"], "--length-km must be in [0.1, 118.2752] km"),
        (
            ["--length-km", "60", "--mass-kg", "500", "--orbits", "0"],
            "--orbits must be in (0, 1000]",
        ),
    ],
)
def test_bad_input_exits_2_with_name_value_and_range(args, needle, tmp_path):
    r = tethersat("simulate", *args, "--out", str(tmp_path))
    assert r.returncode == 2
    assert needle in r.stderr
    assert "Traceback" not in r.stderr


def test_reproduce_json_lists_claims(tmp_path, monkeypatch, capsys):
    (tmp_path / "empty").mkdir()
    r = tethersat(
        "reproduce", "--json", "--markdown", str(tmp_path / "r.md"),
        "--figures", str(tmp_path / "figs"), "--figures-dpi", "20", cwd=tmp_path / "empty",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    # the paper's figures, drawn again at low resolution: the same files, and the verdicts
    # (computed from the runs, not the pixels) those the documentation shows
    from tethersat.analysis import paper_figures

    docs_figures = ROOT / "docs" / "figures"
    mine, docs = paper_figures.read(tmp_path / "figs"), paper_figures.read(docs_figures)
    assert [f.number for f in mine] == [str(n) for n in range(2, 10)]
    assert mine == docs
    assert "](figs/fig2.png)" in (tmp_path / "r.md").read_text()  # relative to the page
    cs = json.loads(r.stdout)
    assert all(set(c) == {"claim", "paper", "tethersat", "unit", "note"} for c in cs)
    routh = next(c for c in cs if "Routh" in c["claim"])
    assert routh["paper"] == -2.7e-3 and routh["tethersat"] == pytest.approx(-2.627e-3, rel=1e-3)
    md = (tmp_path / "r.md").read_text()
    assert "| claim | paper |" in md and "## The critical length with the tether's own" in md
    assert list((tmp_path / "empty").iterdir()) == []  # only the --markdown file is written
    # without --markdown nothing is written, --json or not (the claims stubbed: the writing
    # is the command's, computed above)
    from types import SimpleNamespace

    import tethersat.cli as cli

    monkeypatch.setattr(cli, "claims", lambda: cs)
    monkeypatch.chdir(tmp_path / "empty")
    for as_json in (False, True):
        a = SimpleNamespace(markdown=None, json=as_json, figures=None, figures_dpi=None)
        assert cli.cmd_reproduce(a) == 0
        assert list((tmp_path / "empty").iterdir()) == []
    assert "Routh" in capsys.readouterr().out


def test_reproduce_refuses_a_bad_figures_option_before_it_computes(tmp_path):
    """Exit 2, the option as written, its value and what it may be; nothing written."""
    (tmp_path / "a_file").write_text("")
    for args, said in (
        (["--figures-dpi", "5"], "--figures-dpi must be in [10, 600], got 5"),
        (["--figures", str(tmp_path / "a_file")], "is a file, not a folder"),
    ):
        r = tethersat("reproduce", *args, cwd=tmp_path)
        assert r.returncode == 2 and said in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_version_and_every_argument_has_help_and_every_command_examples():
    from tethersat import __version__
    from tethersat.cli import EXAMPLES, parser

    r = tethersat("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"tethersat {__version__}"
    sub = next(a for a in parser()._actions if a.dest == "command")
    assert set(sub.choices) == set(EXAMPLES)
    for name, p in sub.choices.items():
        for action in p._actions:
            assert action.help, f"tethersat {name} {action.dest} has no help"
        assert "examples:" in p.format_help()
        for line in EXAMPLES[name].splitlines():
            assert line.strip().split()[1] == name  # each example runs this command


def test_check_reports_every_problem_once_with_suggestions_and_unit_hints(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(
        "[experiment]\nstop_orbits = 1\nstep_s = 10.0\nstepsize = 3\n"
        '[components.orbit]\nfmu = "Orbit"\nparameters = { e0 = 0.5, i0 = 90 }\n'
        '[components.tether]\nfmu = "TetherSat"\nparameters = { mass = 500.0, R0 = 6578 }\n'
    )
    r = tethersat("check", str(f))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert lines[-1] == f"{f}: 5 problem(s)"
    expected = [
        "experiment: unknown key 'stepsize' (did you mean 'step_s'?)",
        "tether.mass: no such variable in TetherSat.fmu (did you mean 'm'?)",
        "components.orbit.parameters: e0 must be in [0, 0.01], got 0.5",
        "i0 must be in [0, 3.141593] rad, got 90 (90 looks like deg: 90 deg = 1.570796 rad)",
        "R0 must be in [6.458137e6, 8.378137e6] m, got 6578 (6578 looks like km: "
        "6578 km = 6.578e6 m)",
    ]
    for e in expected:
        assert sum(e in line for line in lines) == 1, (e, lines)


ROOT = Path(__file__).resolve().parents[1]
NUMBER = r"[-+]?\d[\d,]*\.?\d*(?:e[-+]?\d+)?"


def _same_line(shown: str, got: str) -> bool:
    """The same words, and numbers equal to 4 digits; a number at rounding-noise level (below
    1e-9, as a circular orbit's periodic pitch of ~1e-12 deg) only needs to be as small."""
    import re

    if re.split(NUMBER, shown) != re.split(NUMBER, got):
        return False
    for a, b in zip(re.findall(NUMBER, shown), re.findall(NUMBER, got)):
        x, y = float(a.replace(",", "")), float(b.replace(",", ""))
        if not (abs(x - y) <= 1e-4 * abs(x) or max(abs(x), abs(y)) < 1e-9):
            return False
    return True


def test_the_readmes_tour_prints_what_the_readme_shows(build_dir, tmp_path):
    """Each `$ tethersat ...` of the README's five-minute tour, run in a fresh folder, prints
    every line the README shows for it (`...` elides); the fmpy snippet prints its comment."""
    import re
    import shutil
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    shutil.copytree(root / "scenarios", tmp_path / "scenarios")  # run from the repository
    tour = readme.split("## A five-minute tour", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"\n    \$ (tethersat [^\n]+)\n((?:    [^\n]*\n)+)", tour)
    assert [b[0].split()[1] for b in blocks] == ["linear", "simulate", "run", "linear"]
    for command, shown in blocks:
        args = command.split()[1:]
        if args[0] == "run":
            args += ["--build-dir", str(build_dir)]  # the session's FMUs, not a new build
        r = tethersat(*args, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
        got = r.stdout.splitlines()
        for line in shown.splitlines():
            line = line[4:]
            if line.strip() != "...":
                assert any(_same_line(line, g) for g in got), (command, line, r.stdout)
    code = re.search(r"```python\n(from fmpy import simulate_fmu\n.*?)```", tour, re.S).group(1)
    (tmp_path / "build").mkdir()
    shutil.copy(build_dir / "TetherSat.fmu", tmp_path / "build")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    expected = re.search(r"\n# (\d+ rows; [^\n]+)\n", code).group(1)
    assert r.stdout.strip() == expected


@pytest.mark.parametrize(
    "option, value, shown",
    [
        ("--reel-growth-1-s", "-1e-4", "--reel-growth-1-s must be in [-0.01, 0.01] 1/s, got -0.1"),
        ("--reel-rate-m-s", "-0.5", None),
        ("--inclination-deg", "-10", "--inclination-deg must be in [0, 180] deg, got -10.0"),
        ("--eccentricity", "-1e-3", "--eccentricity must be in [0, 0.01], got -0.001"),
        ("--ea-n", "-2E+4", "--ea-n must be in (0, 1e12] N, got -20000.0"),
    ],
)
def test_a_negative_number_in_any_notation_is_read_as_a_number(option, value, shown, tmp_path):
    """argparse took "-1e-4" after an option for an option of its own ("expected one
    argument"); every numeric option reads it as the number it is, in range or not."""
    from tethersat.cli import negatives_joined, parser

    args = parser().parse_args(
        negatives_joined(["simulate", "--length-km", "20", "--mass-kg", "500", option, value])
    )
    assert getattr(args, option[2:].replace("-", "_")) == float(value)
    if shown is not None:  # out of range: the range error, not a parse error
        bad = "-0.1" if option == "--reel-growth-1-s" else value
        r = tethersat("simulate", "--length-km", "20", "--mass-kg", "500", option, bad,
                      "--out", str(tmp_path))  # fmt: skip
        assert r.returncode == 2 and shown in r.stderr and "expected one argument" not in r.stderr


@pytest.mark.parametrize("path", sorted((ROOT / "sweeps").glob("*.toml")), ids=lambda p: p.stem)
def test_check_applies_a_sweeps_limits_and_passes_every_shipped_sweep(path, tmp_path):
    r = tethersat("check", str(path))
    assert r.returncode == 0, r.stderr
    assert f"{path}: ok (sweep, " in r.stdout
    bad = tmp_path / "bad.toml"
    text = path.read_text().replace("[sweep]", "[sweep]\nmod = 1", 1)
    bad.write_text(text.replace('"tether.m" = ', '"tether.m" = [0.0] #', 1))
    r = tethersat("check", str(bad))
    assert r.returncode == 2 and "sweep: unknown key 'mod'" in r.stderr
