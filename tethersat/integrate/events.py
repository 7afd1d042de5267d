"""Events of a run, as results: the tether going into rotation and back, a slack tether, the
subsatellite reaching the atmosphere's floor or leaving the model's range.

``EventDetector`` is fed the run's rows as they come (time [s], pitch [rad], tension [N]),
in chunks of any size, so a run of any length keeps only the events; times are interpolated
between rows (a crossing) or taken at the first row (a slack spell): their resolution is the
output step (the communication step in a co-simulation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ROTATION, ROTATION_END, SLACK = "rotation", "rotation_end", "slack"
FLOOR, CEILING = "floor", "ceiling"  # the physical events that end a run (PhysicalEvent.kind)
# the TetherSat FMU's ended_by output: 0 while the run goes on, else the kind that ended it
ENDED_BY = {1: FLOOR, 2: CEILING}
# events of each kind a run lists one by one (a tumbling tether goes slack and over the top
# every few minutes); beyond them only the counts per kind grow (EventDetector.counts)
MAX_LISTED = 20


@dataclass(frozen=True)
class Event:
    """An event of a run: its kind, time [s] and words."""

    kind: str  # rotation | rotation_end | slack | floor | ceiling | reel_* (tethersat.model.reel)
    time_s: float
    orbit: float  # time in orbits of the reference circle [-]
    detail: str  # a sentence a reader understands

    def as_dict(self) -> dict:
        """The event as JSON-ready values."""
        return {
            "kind": self.kind,
            "time_s": self.time_s,
            "orbit": self.orbit,
            "detail": self.detail,
        }


class EventDetector:
    """Rotation (|pitch| passing 90 deg, the subsatellite above the orbiter's horizontal) and
    slack spells (tension 0) from a run's rows; ``period_s`` [s] turns times into orbits."""

    def __init__(self, period_s: float):
        self.period_s = float(period_s)
        self.events: list[Event] = []
        self.counts: dict[str, int] = {}  # every event of each kind, listed or not
        self._last: tuple[float, float, float] | None = None  # (t, |pitch|, tension)
        self._slack_since: float | None = None

    def _orbit(self, t: float) -> float:
        return t / self.period_s

    def _add(self, kind: str, t: float, detail: str, always: bool = False) -> None:
        self.counts[kind] = self.counts.get(kind, 0) + 1
        if always or self.counts[kind] <= MAX_LISTED:
            self.events.append(Event(kind, float(t), self._orbit(t), detail))

    def add(self, kind: str, t: float, detail: str) -> None:
        """An event found by someone else (the reel's saturations, integrate.simulation)."""
        self._add(kind, t, detail)

    def feed(self, time_s, pitch_rad, tension_N) -> None:
        """Rows of the run, in time order (arrays or floats)."""
        t = np.atleast_1d(np.asarray(time_s, dtype=float))
        a = np.abs(np.atleast_1d(np.asarray(pitch_rad, dtype=float)))
        tn = np.atleast_1d(np.asarray(tension_N, dtype=float))
        if not len(t):
            return
        if self._last is not None:
            t = np.concatenate([[self._last[0]], t])
            a = np.concatenate([[self._last[1]], a])
            tn = np.concatenate([[self._last[2]], tn])
        else:  # the first row: a run that starts beyond 90 deg or slack says so at once
            if a[0] > 0.5 * math.pi:
                self._add(ROTATION, t[0], "the tether starts above the horizontal")
            if tn[0] <= 0.0:
                self._slack_since = float(t[0])
        over = a > 0.5 * math.pi
        for j in np.flatnonzero(over[1:] != over[:-1]):  # a crossing between rows j and j + 1
            f = (0.5 * math.pi - a[j]) / (a[j + 1] - a[j])
            tc = float(t[j] + f * (t[j + 1] - t[j]))
            if over[j + 1]:
                self._add(
                    ROTATION,
                    tc,
                    f"the tether went into rotation at orbit {self._orbit(tc):.1f} (t = "
                    f"{tc:.0f} s): its pitch passed 90 deg, the subsatellite rose above "
                    "the orbiter's horizontal",
                )
            else:
                self._add(
                    ROTATION_END,
                    tc,
                    f"the tether came back below the horizontal at orbit "
                    f"{self._orbit(tc):.1f} (t = {tc:.0f} s)",
                )
        slack = tn <= 0.0
        for j in np.flatnonzero(slack[1:] != slack[:-1]):
            if slack[j + 1]:
                self._slack_since = float(t[j + 1])
            else:
                self._close_slack(float(t[j + 1]))
        self._last = (float(t[-1]), float(a[-1]), float(tn[-1]))

    def _close_slack(self, t_end: float, still: bool = False) -> None:
        t0 = self._slack_since
        if t0 is None:
            return
        self._slack_since = None
        dur = t_end - t0
        self._add(
            SLACK,
            t0,
            f"the tether went slack (tension 0) at orbit {self._orbit(t0):.2f} (t = {t0:.0f} s)"
            + (" and was still slack at the end" if still else "")
            + f" for {dur:.0f} s",
        )

    def finish(self, ended=None) -> list[Event]:
        """Close an open slack spell; ``ended``: the PhysicalEvent that ended the run, if any
        (always listed, last). Returns the listed events in time order: the first
        MAX_LISTED of each kind, and the end."""
        if self._slack_since is not None and self._last is not None:
            self._close_slack(self._last[0], still=True)
        if ended is not None:
            t = ended.time_s
            self._add(
                ended.kind, t, f"the run ended at orbit {self._orbit(t):.1f}: {ended}", always=True
            )
        return sorted(self.events, key=lambda e: e.time_s)
