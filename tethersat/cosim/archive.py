"""Limits on the archives a run unpacks (FMUs, SSPs), checked before anything is written.

zipfile (under fmpy.extract too) never writes more than an entry's declared size (a lying entry
fails its CRC instead), so the declared sizes bound what an extraction writes: refusing an
archive whose declared total or entry count is above the bounds of tethersat.limits refuses a
zip bomb before a byte lands on disk.
"""

from __future__ import annotations

import os
import stat
import zipfile
from pathlib import Path, PurePosixPath

from ..limits import MAX_ARCHIVE_BYTES, MAX_ARCHIVE_ENTRIES


def file_problem(path: Path, max_bytes: int) -> str | None:
    """Why the file at path may not be read (not a regular file: a FIFO, a device, a folder;
    larger than max_bytes), or None when it may. Nothing is opened before this says yes."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return f"{path}: no such file"
    except OSError as exc:
        return f"{path}: cannot be read ({exc.strerror})"
    if stat.S_ISDIR(st.st_mode):
        return f"{path}: is a folder, not a file"
    if not stat.S_ISREG(st.st_mode):
        return f"{path}: not a regular file (a pipe, a device or a socket): nothing was read"
    if st.st_size > max_bytes:
        return f"{path}: {st.st_size:,} bytes, more than the {max_bytes:,} read"
    return None


def archive_problem(path: Path) -> str | None:
    """Why the zip archive at path may not be unpacked, or None when it may: a regular file
    of at most MAX_ARCHIVE_BYTES, a readable zip, within the entry and size bounds, every
    entry a relative path inside the archive's folder."""
    bad = file_problem(path, MAX_ARCHIVE_BYTES)
    if bad:
        return bad
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
    except (zipfile.BadZipFile, OSError) as exc:
        return f"{path}: not a readable zip archive ({exc})"
    if len(infos) > MAX_ARCHIVE_ENTRIES:
        return f"{path}: {len(infos)} entries, at most {MAX_ARCHIVE_ENTRIES} are unpacked"
    for i in infos:
        parts = PurePosixPath(i.filename.replace("\\", "/")).parts
        if i.filename.startswith(("/", "\\")) or ".." in parts or (parts and ":" in parts[0]):
            return f"{path}: entry {i.filename!r} is not a relative path inside the archive"
    total = sum(i.file_size for i in infos)
    if total > MAX_ARCHIVE_BYTES:
        return (
            f"{path}: unpacks to {total / 1e6:.1f} MB, at most {MAX_ARCHIVE_BYTES / 1e6:g} MB "
            f"are unpacked (a zip bomb?)"
        )
    return None
