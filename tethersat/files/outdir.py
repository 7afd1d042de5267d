"""Output folders a run can trust: one run at a time, never a mix of two runs' files, and never
a file the tool did not write touched.

A command that writes results claims its folder with ``claim``:

* a lock file created exclusively (``.tethersat.lock``, holding the PID, host and start time):
  a second run into the same folder at the same time is refused at once, before it computes
  anything. A lock whose process is gone on this host (a run killed with SIGKILL, a closed
  terminal) is taken over, with a note on stderr;
* the manifest ``.tethersat-run.json`` lists the files a run wrote, and only those: the files
  already in the folder when it started (the user's own, ``foreign``) are recorded as such and
  never listed, removed or overwritten by name. A folder that holds another run's results is
  refused unless ``force``; with ``force`` exactly the files that run's manifest lists are
  removed, after every entry was checked (a plain name in this folder, a regular file, not a
  symlink, not the lock or the manifest): a manifest it cannot trust is refused before
  anything is removed. Without an explicit folder the command takes the first free one of
  ``results/<name>``, ``results/<name>-2``, ... (``fresh``) and says where;
* ``INCOMPLETE`` lies in the folder while the run writes and stays if it fails or is
  interrupted, beside what was computed; the manifest is written at the start (the run's
  foreign files, ``complete`` false) and again at the end with the run's files;
* the root, the home folder itself and the system's own folders are refused.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import TetherSatError

LOCK = ".tethersat.lock"
MANIFEST = ".tethersat-run.json"
INCOMPLETE = "INCOMPLETE"
OURS = (LOCK, MANIFEST, INCOMPLETE)
# what a run may write: a foreign file of such a name is refused, never written over
RESULT_NAMES = ("results.csv", "summary.json", "report.html", "coupling.png", "sweep.csv",
                "sweep.json")  # fmt: skip
RESULT_PATTERNS = ("plot*_*.png", "sweep_*.png")
# never an output folder: the root, and the system's own trees (anything under them)
SYSTEM_TREES = ("/bin", "/boot", "/dev", "/etc", "/lib", "/lib32", "/lib64", "/proc", "/sbin",
                "/sys", "/usr", "/var/lib", "/run")  # fmt: skip


class OutputFolderError(TetherSatError):
    """The output folder cannot be used (another run writes there, it holds results, its
    manifest cannot be trusted, or it is a system folder)."""


def _refuse_system(folder: Path, option: str) -> None:
    real = Path(os.path.realpath(folder))
    home = Path(os.path.realpath(Path.home()))
    if (
        real == Path("/")
        or real == home
        or any(real == Path(t) or Path(t) in real.parents for t in SYSTEM_TREES)
    ):
        raise OutputFolderError(
            f"{option} {folder}: is a system folder ({real}); choose a folder of its own, "
            "e.g. results/NAME"
        )


def _manifest(folder: Path, option: str) -> dict | None:
    """The earlier run's manifest, checked entry by entry; None when there is none."""
    path = folder / MANIFEST
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise OutputFolderError(f"{option} {folder}: {MANIFEST} is not a regular file")
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text())
        files, foreign = data["files"], data.get("foreign", [])
        complete = bool(data.get("complete", True))
        if not (isinstance(files, list) and isinstance(foreign, list)):
            raise TypeError("files and foreign must be lists")
    except (ValueError, KeyError, TypeError, UnicodeDecodeError) as exc:
        raise OutputFolderError(
            f"{option} {folder}: its {MANIFEST} is not a tethersat manifest ({exc}); nothing "
            "was removed: remove it by hand, or choose another folder"
        ) from None
    for name in [*files, *foreign]:
        bad = None
        if not isinstance(name, str) or not name or Path(name).name != name:
            bad = "not a plain file name of this folder"
        elif name in (".", "..") or name in OURS:
            bad = "the folder itself, its parent, or the lock, manifest or marker"
        elif name in files and (folder / name).is_symlink():
            bad = "a symbolic link"
        elif name in files and (folder / name).exists() and not (folder / name).is_file():
            bad = "not a regular file"
        if bad:
            raise OutputFolderError(
                f"{option} {folder}: its {MANIFEST} lists {name!r}, {bad}; nothing was "
                "removed: remove the manifest by hand, or choose another folder"
            )
    return {"files": files, "foreign": foreign, "complete": complete}


def _entries(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()} - set(OURS)


def _results_in(folder: Path, option: str = "--out") -> list[str]:
    """The files an earlier run wrote in folder (its manifest's; for one that did not finish,
    everything but what was there before it), existing ones only."""
    m = _manifest(folder, option)
    if m is None:
        return []
    if m["complete"]:
        return _plain_files(folder, m["files"])
    return _new_files(folder, m["foreign"])  # interrupted: what was not there before it


def _plain_files(folder: Path, names) -> list[str]:
    """Those of names that are regular files in folder (never a symlink or a folder)."""
    return sorted(n for n in names if (folder / n).is_file() and not (folder / n).is_symlink())


def _new_files(folder: Path, foreign) -> list[str]:
    """The plain files in folder that are neither ours nor foreign: what a run wrote."""
    return _plain_files(folder, _entries(folder) - set(foreign))


def _has_run(folder: Path) -> bool:
    return (folder / MANIFEST).exists() or (folder / LOCK).exists()


def fresh(base: Path) -> Path:
    """base, or base-2, base-3, ...: the first that holds no run's results."""
    candidate, k = base, 1
    while candidate.exists() and _has_run(candidate):
        k += 1
        candidate = base.with_name(f"{base.name}-{k}")
    return candidate


class Claim:
    """A claimed folder; set ``failed`` when the run did not complete (INCOMPLETE stays).
    ``foreign``: the files that were in the folder before the run (never touched)."""

    def __init__(self, path: Path, foreign: list[str]):
        self.path = path
        self.foreign = foreign
        self.failed = False


def _lock_text() -> str:
    return json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "started": time.time()})


def _stale(lock: Path) -> str | None:
    """Why the lock is stale (its process is gone on this host), or None if it may be live."""
    try:
        text = lock.read_text()
    except OSError:
        return None
    try:
        d = json.loads(text)
        pid, host = int(d["pid"]), str(d["host"])
    except (ValueError, KeyError, TypeError):
        try:  # an older tethersat wrote the PID alone
            pid, host = int(text.strip()), socket.gethostname()
        except ValueError:
            return None
    if host != socket.gethostname() or pid <= 0:
        return None  # another machine's run (a shared folder): not ours to judge
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return f"process {pid} on {host} is gone"
    except PermissionError:
        return None  # alive, another user's
    return None


def _take_lock(folder: Path, option: str) -> int:
    lock = folder / LOCK
    for attempt in (0, 1):
        try:
            return os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            why = _stale(lock) if attempt == 0 else None
            if why is None:
                raise OutputFolderError(
                    f"{option} {folder}: another tethersat run is writing there (its lock "
                    f"{lock}; if no run is, remove it)"
                ) from None
            print(f"tethersat: {lock}: a stale lock ({why}): taken over", file=sys.stderr)
            lock.unlink(missing_ok=True)
    raise AssertionError("unreachable")  # pragma: no cover


def _write_manifest(folder: Path, files: list[str], foreign: list[str], complete: bool) -> None:
    data = {"files": sorted(files), "foreign": sorted(foreign), "complete": complete}
    (folder / MANIFEST).write_text(json.dumps(data, indent=1) + "\n")


@contextmanager
def claim(folder: Path, force: bool = False, option: str = "--out") -> Iterator[Claim]:
    """The folder, locked for this run (see the module docstring)."""
    folder = Path(folder)
    if folder.is_symlink() and not folder.exists():
        raise OutputFolderError(f"{option} {folder}: is a dangling symbolic link")
    if folder.exists() and not folder.is_dir():
        raise OutputFolderError(f"{option} {folder}: is a file, not a folder")
    _refuse_system(folder, option)
    folder.mkdir(parents=True, exist_ok=True)
    fd = _take_lock(folder, option)
    lock = folder / LOCK
    try:
        os.write(fd, _lock_text().encode())
        earlier = _results_in(folder, option)  # checks the manifest before anything changes
        if (folder / MANIFEST).exists() and not force:
            shown = earlier or ["(its manifest)"]
            raise OutputFolderError(
                f"{option} {folder}: holds the results of another run ({', '.join(shown[:4])}"
                f"{', ...' if len(shown) > 4 else ''}); add --force to replace them, or choose "
                f"another folder"
            )
        for name in earlier:
            (folder / name).unlink()
        (folder / MANIFEST).unlink(missing_ok=True)
        (folder / INCOMPLETE).unlink(missing_ok=True)
        foreign = sorted(_entries(folder))
        clash = [
            n for n in foreign
            if n in RESULT_NAMES or any(Path(n).match(pat) for pat in RESULT_PATTERNS)
        ]  # fmt: skip
        if clash:
            raise OutputFolderError(
                f"{option} {folder}: holds {', '.join(clash[:4])}, not written by tethersat, "
                "where this run writes its results: move them, or choose another folder "
                "(nothing was changed)"
            )
        if foreign:
            print(
                f"tethersat: {option} {folder}: holds {len(foreign)} file(s) tethersat did not "
                f"write ({', '.join(foreign[:3])}{', ...' if len(foreign) > 3 else ''}): "
                "writing beside them, never over them",
                file=sys.stderr,
            )
        _write_manifest(folder, [], foreign, complete=False)
        (folder / INCOMPLETE).write_text(
            "A tethersat run is writing this folder, or stopped before it finished: the files "
            "beside this one are what it computed so far.\n"
        )
        run = Claim(folder, foreign)
        yield run
        _write_manifest(folder, _new_files(folder, foreign), foreign, complete=not run.failed)
        if not run.failed:
            (folder / INCOMPLETE).unlink()
    finally:
        os.close(fd)
        lock.unlink(missing_ok=True)
