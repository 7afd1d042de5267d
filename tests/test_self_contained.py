"""The self-contained build on a machine that has never seen Python.

Each run below happens in a mount namespace whose root is a folder holding glibc's libraries,
the plain C programs of tests/c_host/ and the unzipped FMU files, and nothing else: no
python on PATH, no libpython, no /usr/lib/python3*, no virtual environment, no pyenv, no
tethersat. The numbers are compared with fmpy's run of the plain build in this process.
"""

import math
import os
import re
import shutil
import subprocess
import types
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from test_cross_tool import MISUSE_SRC, OUTS, START, assert_honest_misuse, compile_c, vrs

from tethersat.cosim.master import _Instance, exchange_stages, step_order
from tethersat.cosim.run import simulate_scenario
from tethersat.cosim.scenario import load
from tethersat.fmu.runtime import GLIBC_LIBS, MANIFEST, RUNTIME
from tethersat.fmu.tables import FMU_NAMES

ROOT = Path(__file__).resolve().parents[1]
COSIM_SRC = ROOT / "tests" / "c_host" / "cosim.c"
HOST_SRC = ROOT / "tests" / "c_host" / "host.c"
ONE_ORBIT_S = 5310.0
CHROOT = shutil.which("chroot") or "/usr/sbin/chroot"
LIBDIRS = ("/lib/x86_64-linux-gnu", "/usr/lib/x86_64-linux-gnu", "/lib64", "/usr/lib64")


@pytest.fixture(scope="module")
def programs(tmp_path_factory):
    d = tmp_path_factory.mktemp("c_programs")
    return {
        "host": compile_c(HOST_SRC, d / "host"),
        "cosim": compile_c(COSIM_SRC, d / "cosim"),
        "misuse": compile_c(MISUSE_SRC, d / "misuse"),
    }


def _enter():
    """How this machine makes a namespace with its own root: as root, or as a user mapped to
    root in a user namespace."""
    for prefix in (["unshare", "--mount", "--fork"], ["unshare", "--user", "--map-root-user",
                   "--mount", "--fork"]):  # fmt: skip
        if (
            shutil.which("unshare")
            and subprocess.run([*prefix, "true"], capture_output=True).returncode == 0
        ):
            return prefix
    pytest.skip("no mount namespace can be made here (unshare refused): CI runs as root")


@pytest.fixture(scope="module")
def bare(tmp_path_factory, programs, sc_fmus):
    """A root folder with glibc, the C programs in /bin and each self-contained FMU unzipped in
    /fmu/NAME; checked to hold nothing of Python outside the FMUs."""
    root = tmp_path_factory.mktemp("bare") / "root"
    (root / "bin").mkdir(parents=True)
    (root / "tmp").mkdir()
    for d in ("lib/x86_64-linux-gnu", "lib64"):
        (root / d).mkdir(parents=True)
    for lib in GLIBC_LIBS - {"linux-vdso.so.1"}:
        found = [Path(d, lib) for d in LIBDIRS if Path(d, lib).exists()]
        if found:
            dest = "lib64" if lib.startswith("ld-linux") else "lib/x86_64-linux-gnu"
            shutil.copy2(found[0].resolve(), root / dest / lib)
    for name, p in programs.items():
        shutil.copy2(p, root / "bin" / name)
    for name, fmu in sc_fmus.items():
        with zipfile.ZipFile(fmu) as z:
            z.extractall(root / "fmu" / name)
    outside = [
        p.relative_to(root) for p in root.rglob("*") if p.relative_to(root).parts[0] != "fmu"
    ]
    bad = [
        p for p in outside if re.search(r"python|pyenv|venv|site-packages|tethersat", str(p), re.I)
    ]
    assert outside and not bad, bad  # all the Python there is: in the FMU files
    assert sorted(os.listdir(root / "bin")) == sorted(programs)
    return root


def run_bare(root, args, read_only=False, timeout=300):
    """A program of /bin run with ``root`` as its whole file system (read-only: no folder of
    it, /tmp and the FMUs included, can be written); env: PATH=/bin, TMPDIR=/tmp."""
    env = {"PATH": "/bin", "TMPDIR": "/tmp", "HOME": "/tmp"}
    if read_only:
        script = f"mount --bind '{root}' '{root}' && mount -o remount,bind,ro '{root}' && "
        script += f"exec '{CHROOT}' '{root}' " + " ".join(f"'{a}'" for a in args)
        cmd = [*_enter(), shutil.which("sh") or "/bin/sh", "-c", script]
    else:
        cmd = [*_enter(), CHROOT, str(root), *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)


def guid(fmu):
    return read_model_description(str(fmu)).guid


def real_outputs(fmu):
    md = read_model_description(str(fmu))
    return [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]


def test_the_bare_root_runs_programs_and_has_nothing_but_glibc_and_the_fmus(bare):
    r = run_bare(bare, ["/bin/host"])  # its usage: the program runs there
    assert r.returncode == 2 and "usage: host" in r.stderr
    libs = {p.name for p in bare.rglob("*.so*") if p.relative_to(bare).parts[0] != "fmu"}
    assert libs <= GLIBC_LIBS and "libc.so.6" in libs
    assert sorted(os.listdir(bare)) == ["bin", "fmu", "lib", "lib64", "tmp"]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_each_self_contained_fmu_runs_one_orbit_with_no_python_as_fmpy_runs_the_plain_one(
    bare, fmus, sc_fmus, name
):
    fmu, plain = sc_fmus[name], fmus[name]
    vr = vrs(fmu)
    start = {k: v for k, v in START.items() if k in vr} if name == "TetherSat" else {}
    outs = OUTS if name == "TetherSat" else real_outputs(fmu)
    sets = [a for k, v in start.items() for a in ("--set", f"{vr[k]}={v!r}")]
    r = run_bare(
        bare,
        ["/bin/host", f"/fmu/{name}", name, repr(ONE_ORBIT_S), "10", "--guid", guid(fmu),
         *sets, "--get", ",".join(str(vr[o]) for o in outs)],
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert f"{name} runs in the CPython" in r.stderr and "this FMU carries" in r.stderr
    host = np.loadtxt(r.stdout.splitlines(), delimiter=",", ndmin=2)
    ref = simulate_fmu(
        str(plain), stop_time=ONE_ORBIT_S, output_interval=10.0, start_values=start, output=outs
    )
    np.testing.assert_array_equal(host[:, 0], ref["time"])
    for j, o in enumerate(outs, start=1):
        scale = max(np.abs(ref[o]).max(), 1e-300)
        assert np.abs(host[:, j] - ref[o]).max() <= 1e-12 * scale, o
    if name == "TetherSat":
        assert np.ptp(host[:, 2]) > 1e-4  # a real roll, not a constant


def _plan(sc, root_dir):
    """cosim.c's plan of scenario ``sc`` with its FMUs unzipped in root_dir/NAME: the master's
    own stages of the initial exchange and stepping order (tethersat.cosim.master)."""
    md = {c.name: read_model_description(str(c.fmu)) for c in sc.system.components}
    insts = {n: types.SimpleNamespace(md=m) for n, m in md.items()}
    for ns in insts.values():
        ns.feedthrough = types.MethodType(_Instance.feedthrough, ns)
    ref = {n: {v.name: v for v in m.modelVariables} for n, m in md.items()}
    lines = []
    for c in sc.system.components:
        lines.append(f"fmu {c.name} {root_dir}/{c.ours} {c.ours} {md[c.name].guid}")
        for k, v in c.parameters.items():
            var = ref[c.name][k]
            kind = {"Real": "real", "Integer": "integer", "Boolean": "boolean"}[var.type]
            lines.append(f"{kind} {c.name} {var.valueReference} {float(v)!r}")
    for stage in exchange_stages(sc.system, insts):
        lines.append("stage")
        for con in stage:
            lines.append(
                f"link {con.src} {ref[con.src][con.src_var].valueReference} "
                f"{con.dst} {ref[con.dst][con.dst_var].valueReference}"
            )
    lines += [f"order {n}" for n in step_order(sc.system)]
    for r in sc.record:
        inst, var = r.split(".", 1)
        lines.append(f"record {inst} {ref[inst][var].valueReference}")
    lines.append(f"run 0.0 {sc.stop_s!r} {sc.step_s!r}")
    return "\n".join(lines) + "\n"


def test_the_default_systems_fmus_share_one_bundled_python_in_a_c_master_as_our_master_runs(
    bare, build_dir, sc_build_dir
):
    """The Orbit, TetherSat and Atmosphere of the default scenario, from three self-contained
    files, in one C process with no Python on the machine: the first starts the Python it
    carries, the others find it; the coupled run equals our master's run of the plain FMUs
    (Gauss-Seidel) to 1e-12, for two orbits."""
    plain = load(ROOT / "scenarios" / "default.toml", build_dir, build=False)
    plain.stop_s = 2 * ONE_ORBIT_S
    plain.record = ["tether.pitch", "tether.roll", "tether.tension", "atmosphere.rho"]
    sc = load(ROOT / "scenarios" / "default.toml", sc_build_dir, build=False)
    sc.stop_s, sc.record = plain.stop_s, plain.record
    (bare / "tmp" / "plan.txt").write_text(_plan(sc, "/fmu"))
    r = run_bare(bare, ["/bin/cosim", "/tmp/plan.txt"])
    assert r.returncode == 0, r.stderr
    said = [line for line in r.stderr.splitlines() if " runs in " in line]
    assert len(said) == 3 and "started by this FMU" in said[0], said
    assert all("another self-contained FMU carries" in line for line in said[1:]), said
    theirs = np.loadtxt(r.stdout.splitlines(), delimiter=",")
    mine = simulate_scenario(plain)
    assert mine.error is None
    np.testing.assert_array_equal(theirs[:, 0], mine.time_s[1:])
    for j, rec in enumerate(plain.record, start=1):
        a, b = theirs[:, j], mine[rec][1:]
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max(), rec
    assert np.ptp(mine["tether.pitch"]) > 1e-3


def test_a_self_contained_fmu_runs_with_every_folder_read_only(bare, fmus, sc_fmus):
    """Nothing is written: the root, /tmp and the FMU's folder read-only, the same numbers."""
    fmu = sc_fmus["TetherSat"]
    vr = vrs(fmu)
    args = ["/bin/host", "/fmu/TetherSat", "TetherSat", "600", "10", "--guid", guid(fmu),
            "--get", ",".join(str(vr[o]) for o in OUTS)]  # fmt: skip
    ro = run_bare(bare, args, read_only=True)
    assert ro.returncode == 0, ro.stderr
    rw = run_bare(bare, args)
    assert ro.stdout == rw.stdout and len(ro.stdout.splitlines()) == 61


def test_calls_in_forbidden_orders_get_honest_statuses_with_no_python(bare, sc_fmus):
    """tests/c_host/misuse.c's sequence (a C tool's misuses, as the Compliance Checker's) on the
    bundled Python: every refusal an fmi2Error, nothing fatal, the final good run ends."""
    fmu = sc_fmus["TetherSat"]
    vr = vrs(fmu)
    r = run_bare(
        bare,
        ["/bin/misuse", "/fmu/TetherSat", guid(fmu), str(vr["m"]), str(vr["l_u"]),
         str(vr["x"]), str(vr["pitch"])],
    )  # fmt: skip
    assert_honest_misuse(r)


def _damaged(bare, tmp_path, change):
    """A copy of the TetherSat FMU folder in the bare root, changed by ``change(folder)``."""
    d = bare / "fmu" / f"TetherSat-{tmp_path.name}"
    shutil.copytree(bare / "fmu" / "TetherSat", d, symlinks=True)
    change(d / RUNTIME)
    return d


@pytest.mark.parametrize(
    "change, needle",
    [
        (lambda rt: (rt / "lib" / "libffi.so.8").unlink(), "runtime/lib/libffi.so.8 is missing"),
        (
            lambda rt: (rt / "lib" / "python3.11" / "os.pyc").write_bytes(b"x"),
            "runtime/lib/python3.11/os.pyc has 1 bytes, not",
        ),
        (
            lambda rt: (rt / MANIFEST).write_text(
                re.sub(r"glibc \S+", "glibc 9.99", (rt / MANIFEST).read_text())
            ),
            "needs glibc 9.99 or newer, and this machine has glibc ",
        ),
        (lambda rt: (rt / MANIFEST).unlink(), "runtime/runtime.txt is missing"),
    ],
)
def test_a_runtime_that_cannot_start_gives_no_instance_and_names_what_is_missing(
    bare, sc_fmus, tmp_path, change, needle
):
    d = _damaged(bare, tmp_path, change)
    r = run_bare(
        bare, ["/bin/host", f"/fmu/{d.name}", "TetherSat", "60", "10", "--guid",
               guid(sc_fmus["TetherSat"])],
    )  # fmt: skip
    assert r.returncode == 3 and "fmi2Instantiate returned NULL" in r.stderr
    assert "cannot start the Python it carries" in r.stderr and needle in r.stderr, r.stderr
    assert "[LOG 4]" not in r.stderr and r.stdout == ""
    shutil.rmtree(d)


def test_in_a_python_host_it_runs_in_the_hosts_python_with_the_plain_builds_numbers(fmus, sc_fmus):
    """fmpy: the host's own interpreter, said in the log, and the plain build's bits."""
    log = []

    def logger(*args):
        log.append(args[-1].decode() if isinstance(args[-1], bytes) else str(args[-1]))

    runs = [
        simulate_fmu(
            str(f), stop_time=600.0, output_interval=10.0, start_values=START, output=OUTS,
            debug_logging=True, logger=logger,
        )
        for f in (sc_fmus["TetherSat"], fmus["TetherSat"])
    ]  # fmt: skip
    for o in OUTS:
        np.testing.assert_array_equal(runs[0][o], runs[1][o])
    assert any("runs in the host's own CPython" in m for m in log), log[:5]


def test_the_model_description_and_documentation_say_what_the_receiver_needs(sc_fmus, fmus):
    for name, fmu in sc_fmus.items():
        with zipfile.ZipFile(fmu) as z:
            names = set(z.namelist())
            md = z.read("modelDescription.xml").decode()
            doc = z.read("documentation/index.html").decode()
            manifest = z.read(f"{RUNTIME}/{MANIFEST}").decode()
        glibc = re.search(r"^glibc (\S+)$", manifest, re.M).group(1)
        assert 'needsExecutionTool="false"' in md
        assert f"needs nothing but Linux x86_64 with glibc {glibc} or newer" in md
        assert "Self-contained build" in doc and "nothing: unzip the FMU" in doc
        licences = {n for n in names if n.startswith("documentation/licenses/")}
        assert "documentation/licenses/python-LICENSE.txt" in licences
        assert any("numpy" in n for n in licences)
        assert any("pymsis" in n for n in licences) == (name == "Atmosphere")
        assert not any("/scipy/" in n or "/numba/" in n or "/llvmlite/" in n for n in names)
        kernels = [n for n in names if "_tethersat_kernel" in n]
        assert len(kernels) == (name == "TetherSat")
        # every file of the runtime is in the manifest with its size
        listed = dict(re.findall(r"^file (\S+) (\d+)$", manifest, re.M))
        with zipfile.ZipFile(fmu) as z:
            for info in z.infolist():
                if info.filename.startswith(RUNTIME + "/") and not info.filename.endswith(MANIFEST):
                    assert int(listed[info.filename[len(RUNTIME) + 1 :]]) == info.file_size
        with zipfile.ZipFile(fmus[name]) as z:
            plain_md = z.read("modelDescription.xml").decode()
        assert 'needsExecutionTool="true"' in plain_md and "Plain build" in plain_md
    assert math.isfinite(float(glibc.split(".")[1]))


def test_export_ssp_self_contained_puts_the_fmus_that_carry_their_runtime_in_the_ssp(
    sc_build_dir, tmp_path, capsys
):
    from tethersat.cli import main

    (tmp_path / "build").mkdir()
    (tmp_path / "build" / "self-contained").symlink_to(sc_build_dir)  # built: nothing to do
    target = tmp_path / "default.ssp"
    rc = main(["export-ssp", str(ROOT / "scenarios" / "default.toml"), "-o", str(target),
               "--self-contained", "--build-dir", str(tmp_path / "build")])  # fmt: skip
    assert rc == 0 and "validated against the SSP 1.0 schema" in capsys.readouterr().out
    with zipfile.ZipFile(target) as ssp:
        fmus = [n for n in ssp.namelist() if n.endswith(".fmu")]
        assert len(fmus) == 3
        for n in fmus:
            assert ssp.read(n) == (sc_build_dir / Path(n).name).read_bytes()


def test_self_contained_fmus_of_two_builds_run_side_by_side_each_with_its_own_model(
    bare, sc_fmus, tmp_path, monkeypatch
):
    """An Orbit FMU of another build (one comment changed: another GUID, another private
    package) in the same C process as this build's: the second finds the Python the first
    started and runs its own model; both give the same orbit."""
    import tethersat.fmu.build as build

    pkg = tmp_path / "tree" / "tethersat"
    shutil.copytree(build.package_dir(), pkg, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(build.sources_dir(), tmp_path / "tree" / "fmu_src")
    orbit = pkg / "fmu" / "models" / "orbit.py"
    orbit.write_text(orbit.read_text() + "# another build\n")
    monkeypatch.setattr(build, "package_dir", lambda: pkg)
    other = build.build_fmu("Orbit", tmp_path / "other", self_contained=True)
    monkeypatch.undo()
    assert guid(other) != guid(sc_fmus["Orbit"])
    with zipfile.ZipFile(other) as z:
        z.extractall(bare / "fmu" / "Orbit-other")
    vr = vrs(other)["altitude"]
    plan = (
        f"fmu mine /fmu/Orbit Orbit {guid(sc_fmus['Orbit'])}\n"
        f"fmu theirs /fmu/Orbit-other Orbit {guid(other)}\n"
        f"order mine\norder theirs\nrecord mine {vr}\nrecord theirs {vr}\nrun 0.0 600.0 10.0\n"
    )
    (bare / "tmp" / "two.txt").write_text(plan)
    r = run_bare(bare, ["/bin/cosim", "/tmp/two.txt"])
    shutil.rmtree(bare / "fmu" / "Orbit-other")
    assert r.returncode == 0, r.stderr
    said = [line for line in r.stderr.splitlines() if " runs in " in line]
    assert "started by this FMU" in said[0] and "another self-contained FMU" in said[1], said
    out = np.loadtxt(r.stdout.splitlines(), delimiter=",")
    assert out.shape == (60, 3) and out[:, 1].min() > 1e5
    np.testing.assert_array_equal(out[:, 1], out[:, 2])
