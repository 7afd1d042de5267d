"""Rows of a run as it makes them: streamed out in chunks, kept in memory decimated.

A run of any length has bounded memory: every row goes to ``sink`` (e.g. the results.csv
writer) in chunks of at most ``chunk`` rows as the run goes, and the recorder keeps at most
``keep`` rows for plots and summaries: every ``stride``-th row, the stride doubling whenever the
kept rows fill up, plus always the last row. Runs of up to ``keep`` rows (the paper's 11 orbits
at 10 s are 5,841) are kept whole.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from ..limits import KEEP_SAMPLES
from ..model.schema import SUFFIX_OF_UNIT, UNIT_SUFFIXES
from .provenance import read_header

CHUNK_ROWS = 4096


class Recorder:
    """Rows of ``width`` floats (time first): see the module docstring."""

    def __init__(
        self,
        width: int,
        sink: Callable[[np.ndarray], None] | None = None,
        keep: int = KEEP_SAMPLES,
        chunk: int = CHUNK_ROWS,
    ):
        if keep < 2 or keep % 2:
            raise ValueError(f"keep must be an even number >= 2, got {keep!r}")
        self.sink = sink
        self._buf = np.empty((chunk if sink is not None else 0, width))
        self._n_buf = 0
        self._kept = np.empty((keep, width))
        self._n_kept = 0
        self._last: Sequence[float] | None = None
        self.stride = 1  # the kept rows are rows 0, stride, 2 stride, ... of the run
        self.count = 0  # rows added

    def add(self, row: Sequence[float]) -> None:
        """Add one row (time [s], the state...) to the record."""
        if self.sink is not None:
            self._buf[self._n_buf] = row
            self._n_buf += 1
            if self._n_buf == len(self._buf):
                self.flush()
        if self.count % self.stride == 0:
            if self._n_kept == len(self._kept):  # full: keep every other row, double the stride
                half = len(self._kept) // 2
                self._kept[:half] = self._kept[::2]
                self._n_kept, self.stride = half, 2 * self.stride
            if self.count % self.stride == 0:
                self._kept[self._n_kept] = row
                self._n_kept += 1
        self._last = row  # the caller's fresh row: no copy per row
        self.count += 1

    def add_rows(self, rows: np.ndarray) -> None:
        """Rows (m, width) at once: the same as ``add`` of each in turn (the same rows kept,
        the same rows handed to the sink), for a path that makes its rows in blocks."""
        n = len(rows)
        if not n:
            return
        if self.sink is not None:
            self.flush()
            self.sink(rows)
        j = 0
        while j < n:
            first = j + (-(self.count + j)) % self.stride  # the next row at a multiple of stride
            idx = np.arange(first, n, self.stride)
            room = len(self._kept) - self._n_kept
            take = idx[:room]
            self._kept[self._n_kept : self._n_kept + len(take)] = rows[take]
            self._n_kept += len(take)
            if len(idx) <= room:
                break
            half = len(self._kept) // 2  # full: keep every other row, double the stride
            self._kept[:half] = self._kept[::2]
            self._n_kept, self.stride = half, 2 * self.stride
            j = int(idx[room])
        self._last = rows[-1].copy()
        self.count += n

    def flush(self) -> None:
        """Hand the buffered rows to the sink."""
        if self.sink is not None and self._n_buf:
            self.sink(self._buf[: self._n_buf])
            self._n_buf = 0

    def rows(self) -> np.ndarray:
        """The kept rows (a copy), the last row of the run always among them."""
        kept = self._kept[: self._n_kept]
        if self._last is not None and (self.count - 1) % self.stride:
            kept = np.vstack([kept, np.asarray(self._last, dtype=float)])
        return kept.copy()


def split_key(key: str) -> tuple[str, str | None]:
    """(name, unit) of a key that ends in its unit: ``u_m_s`` -> (``u``, ``m/s``),
    ``growth_rate_1_s`` -> (``growth_rate``, ``1/s``); (key, None) without a suffix.

    Args:
        key: a key with its unit suffix.

    Returns:
        tuple: (name, unit or None).
    """
    for suffix, unit in UNIT_SUFFIXES:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], unit
    return key, None


def unit_key(name: str, unit: str | None) -> str:
    """A JSON key that carries its unit as a suffix (the inverse of ``split_key``):
    (``tether.l_u``, ``m``) -> ``tether.l_u_m``; no suffix without a unit or for a pure number
    (``1``); a unit with no suffix of its own in brackets, as a column header."""
    if unit is None or unit == "1":
        return name
    suffix = SUFFIX_OF_UNIT.get(unit)
    return name + suffix if suffix else column_header(name, unit)


def column_header(name: str, unit: str | None) -> str:
    """A results.csv column header: the name, then the unit in brackets (``tether.pitch [rad]``,
    ``time [s]``); a variable without a unit keeps its bare name.

    Args:
        name: the column's name.
        unit: its unit, or None.

    Returns:
        str: the header.
    """
    return f"{name} [{unit}]" if unit else name


def key_header(key: str) -> str:
    """The header of a key that carries its unit as a suffix: ``pitch_rad`` -> ``pitch [rad]``."""
    return column_header(*split_key(key))


def split_header(header: str) -> tuple[str, str | None]:
    """(name, unit) of a column header written by ``column_header``."""
    name, sep, rest = header.partition(" [")
    return (name, rest[:-1]) if sep and rest.endswith("]") else (header, None)


class Results(NamedTuple):
    """A results.csv as read back: columns by name (without units), their units, and the
    provenance lines that open the file."""

    data: dict
    """Name -> np.ndarray."""
    units: dict
    """Name -> unit or None."""
    provenance: dict
    """Flattened key -> value string."""


def read_results(path) -> Results:
    """Read a results.csv written by ``tethersat run`` or ``tethersat simulate``: the ``# ``
    provenance lines, the header with units, the rows (any reader that skips ``#`` lines does
    the same: ``pandas.read_csv(path, comment="#")``).

    Args:
        path: the results.csv.

    Returns:
        Results: the provenance, the columns by name with their units, the rows.
    """

    with open(path) as fh:  # one pass: the provenance, the header, then the rows
        prov, header = read_header(fh)
        rows = np.loadtxt(fh, delimiter=",", ndmin=2)
    cols = [split_header(h) for h in (header or "").split(",")]
    data = {n: rows[:, j] for j, (n, _) in enumerate(cols)}
    return Results(data, dict(cols), prov)


class CSVSink:
    """A CSV file that rows are appended to as a run makes them (a ``Recorder`` sink):
    ``preamble`` lines first (each written after "# ": the provenance), then the header (units
    in brackets, ``column_header``), then every chunk, each value with 17 significant
    digits (it reads back to the same double)."""

    def __init__(self, path, header: Sequence[str], preamble: Sequence[str] = ()):
        self._fh = open(path, "w", newline="")
        for line in preamble:
            self._fh.write(f"# {line}\n")
        self._fh.write(",".join(header) + "\n")
        self.width = len(header)

    def __call__(self, rows: np.ndarray) -> None:
        """Write rows to the CSV file."""
        np.savetxt(self._fh, rows, delimiter=",", fmt="%.17g")
        self._fh.flush()  # what was computed is on disk, whatever happens next

    def close(self) -> None:
        """Close the CSV file."""
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
