"""Output folders: one run at a time, never a mix of two runs' files, a failed run marked."""

import json
import subprocess
import sys

SMALL = (
    'name = "small"\n[experiment]\nstop_s = 600\nstep_s = 10\n'
    '[components.t]\nfmu = "TetherSat"\nparameters = { l_u = 60e3 }\n'
)


def tethersat(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "tethersat", *args], capture_output=True, text=True, cwd=cwd
    )


def listing(folder):
    return sorted(p.name for p in folder.iterdir())


def test_a_folder_with_another_runs_results_is_refused_unless_forced(build_dir, tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    out = tmp_path / "o"
    r = tethersat("run", str(f), "--build-dir", str(build_dir), "--out", str(out))
    assert r.returncode == 0, r.stderr
    # the verdict on the terminal, as the report gives it: 60 km is below R = 0's 63.2 km
    assert (
        "verdict (eigenvalues, US76): stable (least damped: pitch); critical length on "
        "this orbit 63.2 km" in r.stdout
    )
    first = listing(out)
    assert "plot3_spectrum.png" in first and "INCOMPLETE" not in first
    r = tethersat("run", str(f), "--build-dir", str(build_dir), "--out", str(out))
    assert r.returncode == 2 and "holds the results of another run" in r.stderr
    assert "--force" in r.stderr and listing(out) == first  # nothing touched
    # forced, with one plot only: the first run's other plots go, the folder describes one run
    f.write_text(SMALL + '[[plots]]\nkind = "time"\nvariables = ["t.pitch"]\n')
    r = tethersat("run", str(f), "--build-dir", str(build_dir), "--out", str(out), "--force")
    assert r.returncode == 0, r.stderr
    files = json.loads((out / ".tethersat-run.json").read_text())["files"]
    assert files == ["plot1_time.png", "report.html", "results.csv", "summary.json"]
    assert listing(out) == sorted([".tethersat-run.json", *files])


def test_without_out_a_run_takes_the_next_free_folder_and_says_where(build_dir, tmp_path):
    (tmp_path / "small.toml").write_text(SMALL)
    for _ in range(2):
        r = tethersat("run", "small.toml", "--build-dir", str(build_dir), cwd=tmp_path)
        assert r.returncode == 0, r.stderr
    assert "results/small holds an earlier run: writing to results/small-2" in r.stderr
    assert listing(tmp_path / "results") == ["small", "small-2"]


def test_a_folder_being_written_is_refused_at_once(build_dir, tmp_path):
    import os
    import socket

    out = tmp_path / "o"
    out.mkdir()
    live = json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started": 0.0})
    (out / ".tethersat.lock").write_text(live)  # this test's own process: alive
    r = tethersat("simulate", "--length-km", "60", "--mass-kg", "500", "--out", str(out))
    assert r.returncode == 2 and "another tethersat run is writing there" in r.stderr
    assert listing(out) == [".tethersat.lock"]


def test_a_lock_whose_process_is_gone_is_taken_over_with_a_note(tmp_path):
    import os
    import socket

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()  # fmt: skip
    out = tmp_path / "o"
    out.mkdir()
    lock = json.dumps({"pid": int(dead), "host": socket.gethostname(), "started": 0.0})
    (out / ".tethersat.lock").write_text(lock)
    r = tethersat("simulate", "--length-km", "60", "--mass-kg", "500", "--orbits", "0.1",
                  "--out", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert f"a stale lock (process {dead} on {socket.gethostname()} is gone): taken over" in (
        r.stderr
    )
    assert ".tethersat.lock" not in listing(out) and "results.csv" in listing(out)
    # another host's lock is not ours to judge: refused
    (out / ".tethersat.lock").write_text(json.dumps({"pid": 1, "host": "elsewhere"}))
    r = tethersat("simulate", "--length-km", "60", "--mass-kg", "500", "--out", str(out),
                  "--force")  # fmt: skip
    assert r.returncode == 2 and "another tethersat run is writing there" in r.stderr
    assert os.path.exists(out / ".tethersat.lock")


def test_a_failed_run_leaves_its_results_marked_incomplete(build_dir, tmp_path):
    f = tmp_path / "fails.toml"
    f.write_text(
        'connections = [["o.arg_latitude", "t.i"]]\n[experiment]\nstop_orbits = 1\n'
        'step_s = 10\n[components.o]\nfmu = "Orbit"\n[components.t]\n'
        'fmu = "TetherSat"\nparameters = { l_u = 60e3 }\n'
    )
    out = tmp_path / "o"
    r = tethersat("run", str(f), "--build-dir", str(build_dir), "--out", str(out))
    assert r.returncode == 1
    assert {"INCOMPLETE", "results.csv", "summary.json"} <= set(listing(out))
    assert ".tethersat.lock" not in listing(out)


def test_two_runs_into_one_folder_at_once_leave_one_complete_run(build_dir, tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    out = tmp_path / "o"
    cmd = [
        sys.executable,
        "-m",
        "tethersat",
        "run",
        str(f),
        "--build-dir",
        str(build_dir),
        "--out",
        str(out),
    ]
    procs = [
        subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    codes = sorted(p.wait(timeout=300) for p in procs)
    assert codes == [0, 2], [p.stderr.read() for p in procs]
    files = json.loads((out / ".tethersat-run.json").read_text())["files"]
    assert listing(out) == sorted([".tethersat-run.json", *files])  # one run, complete
    assert "INCOMPLETE" not in files
