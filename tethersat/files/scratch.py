"""Temporary folders of a run: removed on every exit path, and after a killed run by the next.

Each is ``<tmp>/tethersat_<kind>_<pid>_<random>``. ``scratch`` removes its folder when the
block ends, normally, on an error or on Ctrl-C (the CLI turns SIGTERM into the same unwinding);
``process_scratch``'s lives as long as the process and goes at its exit. A process killed
outright (SIGKILL, power loss) cannot clean up: the next process's first scratch folder removes
the folders whose process is gone.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

PREFIX = "tethersat_"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def remove_stale() -> None:
    """Remove the scratch folders of tethersat processes that no longer run."""
    for d in Path(tempfile.gettempdir()).glob(f"{PREFIX}*_*_*"):
        pid = d.name[len(PREFIX) :].split("_")[1]
        if d.is_dir() and pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            shutil.rmtree(d, ignore_errors=True)


_checked: set[int] = set()  # the processes (pids: a fork inherits this) that ran remove_stale


def _new(kind: str) -> Path:
    if os.getpid() not in _checked:  # once per process: it reads the whole temporary folder
        remove_stale()
        _checked.add(os.getpid())
    return Path(tempfile.mkdtemp(prefix=f"{PREFIX}{kind}_{os.getpid()}_"))


_process: dict[tuple[str, int], Path] = {}


def process_scratch(kind: str) -> Path:
    """A temporary folder for ``kind`` that lives as long as this process (FMUs extracted once
    per process): removed at its exit, or after a kill by the next process."""
    key = (kind, os.getpid())
    d = _process.get(key)
    if d is None or not d.is_dir():
        d = _process[key] = _new(kind)
        atexit.register(_remove_own, d, os.getpid())
    return d


def _remove_own(d: Path, pid: int) -> None:
    if os.getpid() == pid:  # not from a forked child that inherited the handler
        shutil.rmtree(d, ignore_errors=True)


@contextmanager
def scratch(kind: str) -> Iterator[Path]:
    """A fresh temporary folder for ``kind`` (cosim, ssp, sweep, worker), removed afterwards."""
    d = _new(kind)
    try:
        yield d
    finally:
        shutil.rmtree(d, ignore_errors=True)
