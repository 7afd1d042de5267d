"""Times as people write them: ISO 8601 UTC strings, and the sidereal angle they fix."""

from __future__ import annotations

import datetime
import math

import numpy as np

from ..errors import ParameterError

# 1996-02-25T00:00:00Z: the day of the TSS-1R deployment from STS-75
DEFAULT_EPOCH = "1996-02-25T00:00:00Z"
_J2000 = datetime.datetime(2000, 1, 1, 12, tzinfo=datetime.timezone.utc)


def parse_epoch(text, name: str = "epoch") -> datetime.datetime:
    """An ISO 8601 time with a UTC designator (``Z`` or ``+00:00``) as an aware datetime; a
    ParameterError naming ``name`` otherwise."""
    if isinstance(text, str):
        s = text.strip()
        try:
            # Python 3.10's fromisoformat does not take a trailing Z
            t = datetime.datetime.fromisoformat(s[:-1] + "+00:00" if s.endswith("Z") else s)
        except ValueError:
            t = None
        if t is not None and t.utcoffset() == datetime.timedelta(0):
            if 1900 <= t.year <= 2100:  # where NRLMSIS and the sidereal formula hold
                return t
    raise ParameterError(
        f"{name} must be an ISO 8601 UTC time between 1900 and 2100 such as "
        f"{DEFAULT_EPOCH!r}, got {text!r}",
        name=name,
    )


EARLIEST = datetime.datetime(1900, 1, 1, tzinfo=datetime.timezone.utc)
LATEST = datetime.datetime(2101, 1, 1, tzinfo=datetime.timezone.utc)


def seconds_in_range(epoch: datetime.datetime, t_s, name: str = "time") -> None:
    """ParameterError naming ``name`` unless epoch + t_s [s] (a float or an array) lies in
    1900-2100, where NRLMSIS and the sidereal formula hold (a NaT, an overflow, are refused)."""
    t = np.asarray(t_s, dtype=float)
    lo = (EARLIEST - epoch).total_seconds()
    hi = (LATEST - epoch).total_seconds()
    if not (t.size == 0 or (np.all(t >= lo) and np.all(t < hi))):  # NaN fails too
        bad = t.ravel()[~((t.ravel() >= lo) & (t.ravel() < hi))][0]
        raise ParameterError(
            f"{name} must put the epoch {epoch.isoformat()} plus it between 1900 and 2100, "
            f"i.e. in [{lo:.6g}, {hi:.6g}) s, got {float(bad)!r} s",
            name=name,
        )


def gmst_rad(t: datetime.datetime) -> float:
    """Greenwich mean sidereal angle at UTC time t [rad] (IAU 1982, UT1 taken as UTC: the
    difference, under 0.9 s, turns the Earth by less than 4e-3 deg)."""
    d = (t - _J2000).total_seconds() / 86400.0  # days from J2000.0
    T = d / 36525.0
    deg = 280.46061837 + 360.98564736629 * d + 0.000387933 * T * T - T**3 / 38710000.0
    return math.radians(deg % 360.0)
