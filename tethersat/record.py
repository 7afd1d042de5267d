"""Rows of a run as it makes them: streamed out in chunks, kept in memory decimated.

A run of any length has bounded memory: every row goes to ``sink`` (e.g. the results.csv
writer) in chunks of at most ``chunk`` rows as the run goes, and the recorder keeps at most
``keep`` rows for plots and summaries: every ``stride``-th row, the stride doubling whenever the
kept rows fill up, plus always the last row. Runs of up to ``keep`` rows (the paper's 11 orbits
at 10 s are 5,841) are kept whole.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .limits import KEEP_SAMPLES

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


class CSVSink:
    """A CSV file that rows are appended to as a run makes them (a :class:`Recorder` sink):
    ``preamble`` lines first (each written after "# "), then the header, then every chunk, each
    value with 17 significant digits (it reads back to the same double)."""

    def __init__(self, path, header: Sequence[str], preamble: Sequence[str] = ()):
        self._fh = open(path, "w", newline="")
        for line in preamble:
            self._fh.write(f"# {line}\n")
        self._fh.write(",".join(header) + "\n")
        self.width = len(header)

    def __call__(self, rows: np.ndarray) -> None:
        np.savetxt(self._fh, rows, delimiter=",", fmt="%.17g")
        self._fh.flush()  # what was computed is on disk, whatever happens next

    def close(self) -> None:
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
