"""Output folders a run can trust: one run at a time, never a mix of two runs' files.

A command that writes results claims its folder with :func:`claim`:

* a lock file created exclusively (``.tethersat.lock``): a second run into the same folder at
  the same time is refused at once, before it computes anything;
* a folder that holds another run's results is refused unless ``force``; with ``force`` that
  run's files (those its manifest lists, or our known result names) are removed first, so the
  folder never describes two runs. Without an explicit folder the command takes the first free
  one of ``results/<name>``, ``results/<name>-2``, ... (:func:`fresh`) and says where;
* ``INCOMPLETE`` lies in the folder while the run writes and stays if it fails or is
  interrupted, beside what was computed; a run that completes removes it and writes the
  manifest ``.tethersat-run.json`` of its files.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import TetherSatError

LOCK = ".tethersat.lock"
MANIFEST = ".tethersat-run.json"
INCOMPLETE = "INCOMPLETE"
RESULT_NAMES = ("results.csv", "summary.json", "report.html", "sweep.csv", "sweep.json")
RESULT_PATTERNS = ("plot*_*.png", "sweep_*.png")


class OutputFolderError(TetherSatError):
    """The output folder cannot be used (another run writes there, or it holds results)."""


def _results_in(folder: Path) -> list[Path]:
    """The files of an earlier run in folder: its manifest's, or our known names."""
    manifest = folder / MANIFEST
    if manifest.exists():
        try:
            names = json.loads(manifest.read_text())["files"]
            listed = [folder / n for n in names if Path(n).name == n]  # never outside folder
        except (ValueError, KeyError, TypeError):
            listed = []
        return [p for p in listed if p.exists()] + [manifest]
    found = [folder / n for n in RESULT_NAMES if (folder / n).exists()]
    for pattern in RESULT_PATTERNS:
        found += sorted(folder.glob(pattern))
    if (folder / INCOMPLETE).exists():
        found.append(folder / INCOMPLETE)
    return found


def fresh(base: Path) -> Path:
    """base, or base-2, base-3, ...: the first that holds no run's results."""
    candidate, k = base, 1
    while candidate.exists() and (_results_in(candidate) or (candidate / LOCK).exists()):
        k += 1
        candidate = base.with_name(f"{base.name}-{k}")
    return candidate


class Claim:
    """A claimed folder; set ``failed`` when the run did not complete (INCOMPLETE stays)."""

    def __init__(self, path: Path):
        self.path = path
        self.failed = False


@contextmanager
def claim(folder: Path, force: bool = False, option: str = "--out") -> Iterator[Claim]:
    """The folder, locked for this run (see the module docstring)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputFolderError(f"{option} {folder}: is a file, not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / LOCK
    try:
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        raise OutputFolderError(
            f"{option} {folder}: another tethersat run is writing there (if none is, remove {lock})"
        ) from None
    try:
        os.write(fd, f"{os.getpid()}\n".encode())
        earlier = _results_in(folder)
        if earlier and not force:
            shown = sorted(p.name for p in earlier if p.name != MANIFEST)
            raise OutputFolderError(
                f"{option} {folder}: holds the results of another run ({', '.join(shown[:4])}"
                f"{', ...' if len(shown) > 4 else ''}); add --force to replace them, or choose "
                f"another folder"
            )
        for p in earlier:
            p.unlink()
        (folder / INCOMPLETE).write_text(
            "A tethersat run is writing this folder, or stopped before it finished: the files "
            "beside this one are what it computed so far.\n"
        )
        run = Claim(folder)
        yield run
        files = sorted(
            p.name for p in folder.iterdir() if p.is_file() and p.name not in (LOCK, INCOMPLETE)
        )
        (folder / MANIFEST).write_text(json.dumps({"files": files}, indent=1) + "\n")
        if not run.failed:
            (folder / INCOMPLETE).unlink()
    finally:
        os.close(fd)
        lock.unlink(missing_ok=True)
