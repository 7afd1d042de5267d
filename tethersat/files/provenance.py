"""Where a result came from: the tethersat version, the date, the command line and the hashes of
the files it read. One dict, written into summary.json (``provenance``), as the ``# `` lines
that open results.csv, and as the report's provenance table, so a result can be traced to the
run that made it."""

from __future__ import annotations

import datetime
import hashlib
import platform

from .. import __version__


def file_sha256(path) -> str:
    """The SHA-256 of a file's bytes, hex."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def provenance(command: str | None, **inputs) -> dict:
    """The provenance of a run made by ``command`` (the command line as typed; None when called
    from Python); ``inputs`` are the files it read or their descriptions, by role (a scenario,
    the FMUs)."""

    d = {
        "tethersat_version": __version__,
        "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": command,
        "python": platform.python_version(),
    }
    d.update(inputs)
    return d


def scenario_file(path) -> dict:
    """A scenario or SSP file as provenance: its path and hash."""
    return {"file": str(path), "sha256": file_sha256(path)}


def header_lines(prov: dict, prefix: str = "") -> list[str]:
    """The provenance as ``key: value`` lines, nested dicts flattened to dotted keys."""
    lines = []
    for k, v in prov.items():
        if isinstance(v, dict):
            lines += header_lines(v, f"{prefix}{k}.")
        elif v is not None:
            lines.append(f"{prefix}{k}: " + " ".join(str(v).splitlines()))
    return lines


def read_header(fh) -> tuple[dict, str | None]:
    """From an open results.csv: its provenance ({dotted key: value string}) and the first line
    after it (the column header; None for an empty file), the file left after that line."""
    out: dict[str, str] = {}
    for line in fh:
        if not line.startswith("# "):
            return out, line.rstrip("\n")
        k, _, v = line[2:].rstrip("\n").partition(": ")
        out[k] = v
    return out, None
