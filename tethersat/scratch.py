"""Temporary folders of a run: removed on every exit path, and after a killed run by the next.

Each is ``<tmp>/tethersat_<kind>_<pid>_<random>``. :func:`scratch` removes its folder when the
block ends, normally, on an error or on Ctrl-C (the CLI turns SIGTERM into the same unwinding).
A process killed outright (SIGKILL, power loss) cannot clean up: the next :func:`scratch`
removes the folders whose process is gone.
"""

from __future__ import annotations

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


@contextmanager
def scratch(kind: str) -> Iterator[Path]:
    """A fresh temporary folder for ``kind`` (cosim, ssp, sweep, worker), removed afterwards."""
    remove_stale()
    d = Path(tempfile.mkdtemp(prefix=f"{PREFIX}{kind}_{os.getpid()}_"))
    try:
        yield d
    finally:
        shutil.rmtree(d, ignore_errors=True)
