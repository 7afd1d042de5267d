"""Input a careless or hostile user gives: every case exits 0, 1 or 2 with one message that names
the thing at fault, prints no traceback, and writes nothing outside the folder it was given
(the working folder and the temporary folder are listed before and after)."""

import json
import os
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tethersat.cosim.archive import archive_problem
from tethersat.files.record import Recorder
from tethersat.limits import MAX_ARCHIVE_BYTES, MAX_ARCHIVE_ENTRIES, MAX_GRID_POINTS
from tethersat.model.schema import PARAMS

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "scenarios" / "default.toml"
SWEEP = ROOT / "sweeps" / "fig9.toml"
SYSTEM = ("--mass-kg", "500", "--length-km", "100")


def listing(*folders: Path) -> set[str]:
    return {str(p) for f in folders for p in f.rglob("*")}


def hostile(tmp_path: Path, *args, files: dict | None = None, out: str | None = None):
    """Run the CLI in a fresh working folder with its own TMPDIR; returns the completed process
    and the paths that appeared outside ``out`` (relative to the working folder)."""
    work, tmp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir(exist_ok=True)
    tmp.mkdir(exist_ok=True)
    for name, data in (files or {}).items():
        p = work / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data) if isinstance(data, bytes) else p.write_text(data)
    before = listing(tmp_path)
    r = subprocess.run(
        [sys.executable, "-m", "tethersat", *args],
        capture_output=True,
        text=True,
        cwd=work,
        env={**os.environ, "TMPDIR": str(tmp)},
        timeout=300,
    )
    allowed = str(work / out) if out else None
    new = {
        p
        for p in listing(tmp_path) - before
        if allowed is None or not (p == allowed or p.startswith(allowed + os.sep))
    }
    return r, new


def scenario_text(**edits) -> str:
    """The default scenario with lines replaced: key prefix -> new line."""
    lines = DEFAULT.read_text().splitlines()
    for prefix, line in edits.items():
        lines = [line if x.startswith(prefix) else x for x in lines]
    return "\n".join(lines) + "\n"


def sweep_text(grid: str) -> str:
    text = SWEEP.read_text()
    head, _, rest = text.partition("[sweep.grid]\n")
    return head + "[sweep.grid]\n" + grid + "\n" + rest[rest.index("\n[experiment]") :]


CASES = {
    # name: (args, files, exit code, what the message must say)
    "tiny mass": (("simulate", "--mass-kg", "5e-324", "--length-km", "100"), {}, 2, "--mass-kg"),
    "tiny tether": (("linear", "--mass-kg", "500", "--length-km", "1e-300"), {}, 2, "--length-km"),
    "tiny step": (("simulate", *SYSTEM, "--step-s", "5e-324"), {}, 2, "--step-s"),
    "tiny output step": (
        ("simulate", *SYSTEM, "--output-step-s", "1e-300"),
        {},
        2,
        "--output-step",
    ),
    "infinite orbits": (("simulate", *SYSTEM, "--orbits", "inf"), {}, 2, "--orbits"),
    "impossible tether": (
        ("linear", "--mass-kg", "500", "--length-km", "130"),
        {},
        2,
        "--length-km",
    ),
    "orbit radius": (
        ("linear", *SYSTEM, "--orbit-radius-m", "1"),
        {},
        2,
        "--orbit-radius-m must be in",
    ),
    "stiffness": (("linear", *SYSTEM, "--ea-n", "-1"), {}, 2, "--ea-n must be in"),
    "no equilibrium": (
        ("linear", "--mass-kg", "1", "--length-km", "0.1"),
        {},
        2,
        "no stationary equilibrium: drag exceeds the gravity gradient for a 0.1 km tether and "
        "a 1 kg",
    ),
    "perturbation": (  # typed by the user (the default for a short tether is a tenth of it)
        ("simulate", "--mass-kg", "500", "--length-km", "0.1", "--perturbation-m", "100"),
        {},
        2,
        "--perturbation-m must be in [-50, 50] m (at most half the tether length), got 100.0",
    ),
    "out is a device": (("simulate", *SYSTEM, "--out", "/dev/null"), {}, 2, "--out /dev/null"),
    "binary scenario": (("check", "s.toml"), {"s.toml": b"\x00\xff\xfe"}, 2, "not a text file"),
    "folder as scenario": (("check", "d"), {"d/x": ""}, 2, "d: is a folder"),
    "name is a path": (
        ("check", "s.toml"),
        {"s.toml": scenario_text(name='name = "../../escaped"')},
        2,
        "must be a plain name",
    ),
    "absolute name": (
        ("check", "s.toml"),
        {"s.toml": scenario_text(name='name = "/tmp/escaped"')},
        2,
        "must be a plain name",
    ),
    "infinite orbits in a file": (
        ("check", "s.toml"),
        {"s.toml": scenario_text(stop_orbits="stop_orbits = inf")},
        2,
        "experiment.stop_orbits",
    ),
    "huge stop": (
        ("check", "s.toml"),
        {"s.toml": scenario_text(stop_orbits="stop_s = 1e12")},
        2,
        "experiment.stop_s must be in (0, 5.309356e6] s, got 1000000000000.0 (at most 1000 orbits)",
    ),
    "tiny internal step": (
        ("check", "s.toml"),
        {
            "s.toml": scenario_text(
                **{"parameters = { l_u": "parameters = { l_u = 100e3, internal_step = 1e-300 }"}
            )
        },
        2,
        "internal_step",
    ),
    "fmu is a folder": (
        ("check", "s.toml"),
        {
            "s.toml": '[experiment]\nstop_s = 100\nstep_s = 10\n[components.x]\nfmu = "d.fmu"\n',
            "d.fmu/x": "",
        },
        2,
        "components.x.fmu: 'd.fmu' is neither",
    ),
    "unknown plot variable": (
        ("check", "s.toml"),
        {
            "s.toml": scenario_text()
            + '\n[[plots]]\nkind = "time"\nvariables = ["tether.nothing"]\n'
        },
        2,
        "tether.nothing",
    ),
    "build dir is a file": (
        ("run", str(DEFAULT), "--build-dir", "f", "--out", "o"),
        {"f": ""},
        2,
        "--build-dir f: is a file",
    ),
    "build out is a file": (("build", "--out", "f"), {"f": ""}, 2, "--out f: is a file"),
    "grid of 1e9 points": (
        ("sweep", "s.toml", "--out", "o"),
        {"s.toml": sweep_text('"tether.l_u" = { start = 60e3, stop = 100e3, num = 1000000000 }')},
        2,
        f"num: must be an integer in [1, {MAX_GRID_POINTS}]",
    ),
    "grid of 1e5 x 1e5": (
        ("sweep", "s.toml", "--out", "o"),
        {
            "s.toml": sweep_text(
                '"tether.l_u" = { start = 60e3, stop = 100e3, num = 100000 }\n'
                '"tether.m" = { start = 100, stop = 1000, num = 100000 }'
            )
        },
        2,
        "1e+10 points (100000 x 100000)",
    ),
    "grid start is text": (
        ("sweep", "s.toml", "--out", "o"),
        {"s.toml": sweep_text('"tether.l_u" = { start = "a", stop = 100e3, num = 3 }')},
        2,
        "tether.l_u.start: must be a finite number, got 'a'",
    ),
    "name with a newline": (
        ("check", "s.toml"),
        {"s.toml": 'name = "two\\nlines"\n' + DEFAULT.read_text().split("\n", 1)[1]},
        2,
        "name: must not contain control characters",
    ),
    "name with a NUL": (
        ("check", "s.toml"),
        {"s.toml": 'name = "a\\u0000b"\n' + DEFAULT.read_text().split("\n", 1)[1]},
        2,
        "name: must not contain control characters",
    ),
    "orbits 5e-324": (
        ("simulate", *SYSTEM, "--orbits", "5e-324"),
        {},
        2,
        "--orbits must be in [",
    ),
    "scale height 5e-324": (
        ("check", "s.toml"),
        {
            "s.toml": scenario_text(
                **{"parameters = { model": "parameters = { model = 2, H = 5e-324 }"}
            )
        },
        2,
        "H must be in [2000, 1e6] m",
    ),
    "device as scenario": (("check", "/dev/zero"), {}, 2, "/dev/zero: not a regular file"),
    "out is the root": (
        ("simulate", *SYSTEM, "--orbits", "0.1", "--out", "/"),
        {},
        2,
        "--out /: is a system folder",
    ),
    "workers 1000": (
        ("sweep", "s.toml", "--workers", "1000", "--out", "o"),
        {"s.toml": sweep_text('"tether.l_u" = [60e3, 80e3]')},
        2,
        "--workers must be in [1, 1] for this sweep",
    ),
    "scheduler not an address": (
        ("sweep", "s.toml", "--scheduler", "notaurl", "--out", "o"),
        {"s.toml": sweep_text('"tether.l_u" = [60e3, 80e3]')},
        2,
        "--scheduler 'notaurl': not a scheduler address",
    ),
    "grid value out of range": (
        ("sweep", "s.toml", "--out", "o"),
        {"s.toml": sweep_text('"tether.m" = [500.0, -1.0]')},
        2,
        "m must be in [1, 1e6] kg, got -1.0",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_hostile_input_is_one_message_and_nothing_escapes(case, tmp_path, build_dir):
    args, files, code, needle = CASES[case]
    out = args[args.index("--out") + 1] if "--out" in args else None
    r, new = hostile(tmp_path, *args, files=files, out=out)
    assert r.returncode == code, (r.stdout, r.stderr)
    assert needle in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert not new, f"written outside the output folder: {sorted(new)}"


def test_check_builds_nothing_and_run_says_where_it_builds(tmp_path):
    r, new = hostile(tmp_path, "check", str(DEFAULT))
    assert r.returncode == 0 and not new, (r.stderr, new)
    # a run from another folder builds into ./build, and says so
    r, new = hostile(tmp_path, "run", str(DEFAULT), "--out", "o")
    assert r.returncode == 0, r.stderr
    for name in ("Atmosphere", "Orbit", "TetherSat"):
        assert f"tethersat: building build/{name}.fmu (not built yet)" in r.stderr
    assert {Path(p).relative_to(tmp_path / "work").parts[0] for p in new} == {"build", "o"}


def _bomb(path: Path, nbytes: int) -> None:
    """A zip whose one entry unpacks to nbytes zeros (compressed to ~nbytes/1000)."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("bomb.bin", "w", force_zip64=True) as fh:
            block = bytes(1 << 20)
            for _ in range(nbytes >> 20):
                fh.write(block)


def test_a_zip_bomb_inside_an_ssp_is_refused_before_it_is_unpacked(tmp_path, build_dir):
    good = tmp_path / "good.ssp"
    r = subprocess.run(
        [sys.executable, "-m", "tethersat", "export-ssp", str(DEFAULT), "-o", str(good)]
        + ["--build-dir", str(build_dir)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    bomb = tmp_path / "bomb.fmu"
    _bomb(bomb, 200 << 20)
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(tmp_path / "bad.ssp", "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "resources/Orbit.fmu":
                data = bomb.read_bytes()
            dst.writestr(info, data)
    bad = (tmp_path / "bad.ssp").read_bytes()
    for cmd in ("check", "run"):
        r, new = hostile(tmp_path, cmd, "bad.ssp", files={"bad.ssp": bad}, out="o")
        assert r.returncode == 2, r.stderr
        assert "component 'orbit': source 'resources/Orbit.fmu': unpacks to 209.7 MB" in r.stderr
        assert f"at most {MAX_ARCHIVE_BYTES / 1e6:g} MB" in r.stderr and "Traceback" not in r.stderr
        assert not new, sorted(new)


def test_archive_limits_count_entries_and_declared_sizes(tmp_path):
    many = tmp_path / "many.zip"
    with zipfile.ZipFile(many, "w") as z:
        for j in range(MAX_ARCHIVE_ENTRIES + 1):
            z.writestr(f"f{j}", "")
    assert f"{MAX_ARCHIVE_ENTRIES + 1} entries, at most {MAX_ARCHIVE_ENTRIES}" in archive_problem(
        many
    )
    ok = tmp_path / "ok.zip"
    _bomb(ok, 1 << 20)
    assert archive_problem(ok) is None
    (tmp_path / "junk.zip").write_bytes(b"not a zip")
    assert "not a readable zip archive" in archive_problem(tmp_path / "junk.zip")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_a_signal_at_any_moment_unwinds_alike(tmp_path, build_dir, sig):
    """SIGTERM, SIGHUP (a closed terminal) and SIGINT, early in the run (the FMUs just
    unpacked, no output row yet): exit 128 + the signal, no traceback and no internal error,
    no scratch folder, INCOMPLETE kept, the lock released."""
    work, tmp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir()
    tmp.mkdir()
    p = subprocess.Popen(
        [sys.executable, "-m", "tethersat", "run", str(DEFAULT), "--out", "o"]
        + ["--build-dir", str(build_dir)],
        cwd=work,
        env={**os.environ, "TMPDIR": str(tmp)},
        stderr=subprocess.PIPE,
        text=True,
    )
    # wait until the master has unpacked the FMUs into its scratch folder, then signal
    for _ in range(600):
        if any(tmp.glob("tethersat_fmus_*/*")):
            break
        p.poll()
        assert p.returncode is None, p.stderr.read()
        subprocess.run(["sleep", "0.05"])
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 128 + sig, err
    assert "Traceback" not in err and "internal error" not in err, err
    assert f"interrupted ({signal.Signals(sig).name})" in err
    assert list(tmp.iterdir()) == []
    assert (work / "o" / "INCOMPLETE").exists()
    assert not (work / "o" / ".tethersat.lock").exists()


def test_a_killed_runs_scratch_folder_is_removed_by_the_next(tmp_path):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp / f"tethersat_cosim_{dead.pid}_abc"
    (stale / "fmu0").mkdir(parents=True)
    mine = tmp / f"tethersat_cosim_{os.getpid()}_abc"  # a live process's: kept
    mine.mkdir()
    r = subprocess.run(
        [
            sys.executable,
            "-c",
            "from tethersat.files.scratch import scratch\nwith scratch('x'): pass",
        ],
        env={**os.environ, "TMPDIR": str(tmp)},
    )
    assert r.returncode == 0
    assert sorted(p.name for p in tmp.iterdir()) == [mine.name]


def test_the_recorder_keeps_every_row_in_the_sink_and_a_bounded_decimated_copy():
    chunks = []
    rec = Recorder(2, sink=lambda rows: chunks.append(rows.copy()), keep=8, chunk=3)
    for k in range(21):
        rec.add((float(k), 10.0 * k))
    rec.flush()
    streamed = [row[0] for c in chunks for row in c]
    assert streamed == [float(k) for k in range(21)]
    kept = rec.rows()
    # 21 rows into 8: stride 4 (rows 0, 4, ..., 20), the last always kept
    assert rec.stride == 4 and list(kept[:, 0]) == [0.0, 4.0, 8.0, 12.0, 16.0, 20.0]
    assert list(kept[:, 1]) == [10.0 * x for x in kept[:, 0]]
    rec.add((21.0, 210.0))
    assert rec.rows()[-1, 0] == 21.0 and len(rec.rows()) == 7


# --- any value of any option or scenario key: exit 0, 1 or 2, never a traceback -------------

values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from(["", "a", "1e999", "-0", "0x10", "nan", "5e-324", "1e308"]),
)
OPTIONS = [p.cli for p in PARAMS if p.cli]


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(option=st.sampled_from(OPTIONS), value=values, cmd=st.sampled_from(["linear", "simulate"]))
def test_any_option_value_is_exit_0_1_or_2_without_traceback(option, value, cmd, tmp_path):
    args = [cmd, *SYSTEM, option, str(value)]
    if cmd == "simulate":
        args += ["--orbits", "0.05", "--out", "o", "--force"]
    r, new = hostile(tmp_path, *args, out="o")
    assert r.returncode in (0, 1, 2), r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr, r.stderr
    assert not new


TOML_VALUES = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.sampled_from(["inf", "nan", "-inf", '"a"', "true", "[]", "{}", "0", "-1", "1e300"]),
    st.integers(min_value=-(10**18), max_value=10**18).map(str),
)
KEYS = [
    ("stop_orbits", "stop_orbits = {}"),
    ("step_s", "step_s = {}"),
    ("algorithm", "algorithm = {}"),
    ("parameters = { R0", "parameters = {{ R0 = {}, e0 = 0.0, i0 = 1.5707963267948966 }}"),
    ("parameters = { l_u", "parameters = {{ l_u = {}, m = 500.0, external_atmosphere = true }}"),
    ("parameters = { model", "parameters = {{ model = {} }}"),
]


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(key=st.sampled_from(KEYS), value=TOML_VALUES)
def test_any_scenario_value_is_checked_without_traceback(key, value, tmp_path):
    prefix, line = key
    text = scenario_text(**{prefix: line.format(value)})
    r, new = hostile(tmp_path, "check", "s.toml", files={"s.toml": text})
    assert r.returncode in (0, 2), r.stderr
    assert "Traceback" not in r.stderr and "internal error" not in r.stderr, r.stderr
    assert not new


def test_a_sweep_workers_failure_keeps_the_fmus_own_reason_and_its_scratch_is_gone(
    tmp_path, build_dir, monkeypatch
):
    from tethersat.cosim.sweep.metrics import fmu_point_metrics
    from tethersat.cosim.sweep.spec import load_sweep

    # the argument of latitude fed into the inclination becomes invalid half an orbit in
    f = tmp_path / "fails.toml"
    f.write_text(
        'connections = [["o.arg_latitude", "t.i"]]\n[sweep]\nmode = "fmu"\n'
        'metrics = ["delta_z_m"]\n[sweep.grid]\n"t.l_u" = [60e3]\n[experiment]\n'
        'stop_orbits = 1\nstep_s = 10\n[components.o]\nfmu = "Orbit"\n[components.t]\n'
        'fmu = "TetherSat"\n'
    )
    from tethersat.files.scratch import process_scratch

    sw = load_sweep(f, build_dir)
    blobs = {p.name: p.read_bytes() for p in build_dir.glob("*.fmu")}
    process_scratch("fmus")  # this process's FMU folder exists already, wherever run first
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", None)  # TMPDIR read again
    r = fmu_point_metrics(sw.scenario_at(sw.points()[0]), sw.metrics, blobs)
    assert "t: fmi2SetReal failed at t = 2650.0 s" in r["error"]
    assert "FMU log: fmi2SetReal: i must be in [0, 3.141593] rad, got 3.14789" in r["error"]
    assert list((tmp_path / "tmp").iterdir()) == []


def test_a_fifo_is_refused_not_read(tmp_path):
    fifo = tmp_path / "s.toml"
    os.mkfifo(fifo)
    r = subprocess.run([sys.executable, "-m", "tethersat", "check", str(fifo)],
                       capture_output=True, text=True, timeout=60)  # fmt: skip
    assert r.returncode == 2 and "not a regular file" in r.stderr


def test_an_ssp_whose_name_is_a_path_is_refused(tmp_path, build_dir):
    ssp = tmp_path / "good.ssp"
    r = subprocess.run(
        [sys.executable, "-m", "tethersat", "export-ssp", str(DEFAULT), "-o", str(ssp)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(ssp) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "SystemStructure.ssd":
                data = data.replace(b'name="default"', b'name="../../../ESCAPED"', 1)
            zout.writestr(item, data)
    for cmd in ("check", "run"):
        r, new = hostile(tmp_path, cmd, str(bad), "--build-dir", str(build_dir)) if cmd == "run" \
            else hostile(tmp_path, cmd, str(bad))  # fmt: skip
        assert r.returncode == 2, r.stderr
        assert "name: must be a plain name" in r.stderr
        assert not new and not (tmp_path.parent / "ESCAPED").exists()


def test_an_fmu_with_an_absolute_entry_is_refused_by_check(tmp_path):
    fmu = tmp_path / "Evil.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", "<fmiModelDescription/>")
        z.writestr("/etc/evil", "x")
    toml = tmp_path / "s.toml"
    toml.write_text('[experiment]\nstop_s = 10\nstep_s = 1\n[components.e]\nfmu = "Evil.fmu"\n')
    r = subprocess.run([sys.executable, "-m", "tethersat", "check", str(toml)],
                       capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 2
    assert "entry '/etc/evil' is not a relative path inside the archive" in r.stderr
    assert str(fmu) in r.stderr


def test_a_corrupt_fmu_in_the_build_folder_is_built_again(tmp_path, build_dir):
    import shutil

    build = tmp_path / "build"
    shutil.copytree(build_dir, build)
    (build / "TetherSat.fmu").write_bytes(b"not a zip")
    r, _ = hostile(tmp_path, "run", str(ROOT / "scenarios" / "fig2.toml"), "--out", "o",
                   "--build-dir", str(build))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "building" in r.stderr and "unreadable" in r.stderr


SMALL_RUN = ("simulate", *SYSTEM, "--orbits", "0.05")


def test_force_never_removes_a_file_the_tool_did_not_write(tmp_path):
    out = tmp_path / "work" / "o"
    out.mkdir(parents=True)
    (out / "notes.txt").write_text("mine")
    (tmp_path / "target.txt").write_text("also mine")
    (out / "link").symlink_to(tmp_path / "target.txt")
    r, _ = hostile(tmp_path, *SMALL_RUN, "--out", "o", out="o")
    assert r.returncode == 0, r.stderr
    assert "holds 2 file(s) tethersat did not write" in r.stderr and "beside them" in r.stderr
    manifest = json.loads((out / ".tethersat-run.json").read_text())
    assert "notes.txt" not in manifest["files"] and "link" not in manifest["files"]
    assert set(manifest["foreign"]) == {"notes.txt", "link"}
    r, _ = hostile(tmp_path, *SMALL_RUN, "--out", "o", "--force", out="o")
    assert r.returncode == 0, r.stderr
    assert (out / "notes.txt").read_text() == "mine" and (out / "link").is_symlink()
    assert (tmp_path / "target.txt").read_text() == "also mine"


@pytest.mark.parametrize(
    "entry, why",
    [(".tethersat.lock", "the lock"), ("..", "the folder itself, its parent"),
     ("sub", "not a regular file"), ("../escape.txt", "not a plain file name")],
)  # fmt: skip
def test_a_manifest_it_cannot_trust_is_refused_before_anything_is_removed(tmp_path, entry, why):
    out = tmp_path / "work" / "o"
    r, _ = hostile(tmp_path, *SMALL_RUN, "--out", "o", out="o")
    assert r.returncode == 0, r.stderr
    (out / "sub").mkdir()
    m = json.loads((out / ".tethersat-run.json").read_text())
    m["files"] = [*m["files"], entry]
    (out / ".tethersat-run.json").write_text(json.dumps(m))
    before = sorted(p.name for p in out.iterdir())
    r, _ = hostile(tmp_path, *SMALL_RUN, "--out", "o", "--force", out="o")
    assert r.returncode == 2 and "nothing was removed" in r.stderr and why in r.stderr
    assert sorted(p.name for p in out.iterdir()) == before


def test_a_foreign_file_where_a_run_writes_is_refused_not_overwritten(tmp_path):
    out = tmp_path / "work" / "o"
    out.mkdir(parents=True)
    (out / "results.csv").write_text("my own table")
    r, _ = hostile(tmp_path, *SMALL_RUN, "--out", "o", out="o")
    assert r.returncode == 2 and "not written by tethersat" in r.stderr
    assert (out / "results.csv").read_text() == "my own table"


def test_a_signal_while_fmpy_loads_an_fmu_leaves_the_working_folder_alone(
    tmp_path, fmus, monkeypatch
):
    """fmpy changes into an FMU's binaries folder while it loads the library, and back after
    it, not in a finally: a signal there (Ctrl-C, SIGTERM, SIGHUP: the CLI raises
    KeyboardInterrupt) left the process in that folder, and the run's output folder, given
    relative, was then looked for there (its lock stayed behind, seen once in CI). The master
    puts the working folder back."""
    from fmpy import fmi1

    from tethersat.cosim.master import Component, Master, System

    def interrupted(path):
        raise KeyboardInterrupt

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(fmi1.cdll, "LoadLibrary", interrupted)
    system = System([Component("tether", fmus["TetherSat"], {})], [])
    with pytest.raises(KeyboardInterrupt):
        Master(system, 10.0, record=["tether.pitch"]).run(100.0)
    assert Path.cwd() == tmp_path
