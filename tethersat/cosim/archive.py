"""Limits on the archives a run unpacks (FMUs, SSPs), checked before anything is written.

zipfile (under fmpy.extract too) never writes more than an entry's declared size (a lying entry
fails its CRC instead), so the declared sizes bound what an extraction writes: refusing an
archive whose declared total or entry count is above the bounds of tethersat.limits refuses a
zip bomb before a byte lands on disk.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

from ..limits import MAX_ARCHIVE_BYTES, MAX_ARCHIVE_ENTRIES


def archive_problem(path: Path) -> str | None:
    """Why the zip archive at path may not be unpacked, or None when it may."""
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
    except (zipfile.BadZipFile, OSError) as exc:
        return f"{path}: not a readable zip archive ({exc})"
    if len(infos) > MAX_ARCHIVE_ENTRIES:
        return f"{path}: {len(infos)} entries, at most {MAX_ARCHIVE_ENTRIES} are unpacked"
    total = sum(i.file_size for i in infos)
    if total > MAX_ARCHIVE_BYTES:
        return (
            f"{path}: unpacks to {total / 1e6:.1f} MB, at most {MAX_ARCHIVE_BYTES / 1e6:g} MB "
            f"are unpacked (a zip bomb?)"
        )
    return None
