"""A reeled tether: the unstretched length l_u(t) under a reel (docs/model.md, Deployment and
retrieval).

Lengths stay scaled by a fixed reference length L, the tether's l_u at t = 0
(``SystemParams.length_m``): every group of the paper keeps its value, and the kernel carries
lam = l_u / L (1 at the start) beside the six states. The reel commands l_u' (positive pays
out); the command is saturated at +-max_rate_m_s and the length held within [min_length_m, the
longest l_u the model takes]. Over a segment (an output step, a communication step) with a
rate r held, or the exponential law l_u' = c l_u, the length is the closed form
lam(tau) = lam0 exp(c tau) + r tau (tethersat.model.kernel.reel_length): exact, not integrated.

``ReelProfile`` is an open-loop profile for ``simulate`` and the batch: a constant rate,
an exponential law, or a table of (time, rate) held from each time on. A closed loop (a
controller that reads the tension) is the Reel FMU's job, coupled to TetherSat by the master.
"""

from __future__ import annotations

import bisect
import csv
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ParameterError, number_text
from . import kernel
from .kernel import reel_length
from .params import SystemParams
from .schema import BY_NAME, MAX_TETHER_M

SATURATED, MIN_LENGTH, MAX_LENGTH = "reel_saturated", "reel_min_length", "reel_max_length"
# the TetherSat FMU's reel_status output: 0 the reel ran as commanded, else the event's kind
REEL_STATUS = {1: SATURATED, 2: MIN_LENGTH, 3: MAX_LENGTH}
STATUS_OF_KIND = {kind: code for code, kind in REEL_STATUS.items()}
REEL_PHASE = "reel_phase"  # the controller entered another phase (TensionLaw)
MAX_TABLE_ROWS = 100_000  # a reel table's rows (a CSV of one rate per second over a day)


@dataclass(frozen=True)
class ReelProfile:
    """l_u' [m/s] over a run: ``rate_m_s`` constant, ``growth_1_s`` c of l_u' = c l_u, or
    ``table`` ((time [s], rate [m/s]), ...) held from each time on (zero before the first);
    saturated at ``max_rate_m_s``, stopped at ``min_length_m``."""

    rate_m_s: float = 0.0
    """A constant reel rate [m/s] (positive pays out)."""
    growth_1_s: float = 0.0
    """The exponential law's rate c [1/s] in l_u' = c l_u."""
    table: tuple[tuple[float, float], ...] = ()
    """A table of (time [s], rate [m/s]), each rate held from its time on."""
    max_rate_m_s: float = float(BY_NAME["max_reel_rate_m_s"].default)
    """The reel's fastest rate either way [m/s]."""
    min_length_m: float = float(BY_NAME["min_length_m"].default)
    """The shortest unstretched length it leaves out [m]."""

    def __post_init__(self):
        BY_NAME["reel_rate_m_s"].check(self.rate_m_s)
        BY_NAME["reel_growth_1_s"].check(self.growth_1_s)
        BY_NAME["max_reel_rate_m_s"].check(self.max_rate_m_s)
        BY_NAME["min_length_m"].check(self.min_length_m)
        kinds = [bool(self.rate_m_s), bool(self.growth_1_s), bool(self.table)]
        if sum(kinds) > 1:
            raise ParameterError(
                "a reel profile is one of a constant rate, an exponential law or a table, got "
                f"rate_m_s={self.rate_m_s!r}, growth_1_s={self.growth_1_s!r} and "
                f"{len(self.table)} table rows"
            )
        if len(self.table) > MAX_TABLE_ROWS:
            raise ParameterError(
                f"a reel table holds at most {MAX_TABLE_ROWS} rows, got {len(self.table)}"
            )
        last = -math.inf
        for j, (t, r) in enumerate(self.table):
            if not (math.isfinite(t) and t >= 0.0 and t > last):
                raise ParameterError(
                    f"reel table row {j + 1}: times must be finite, >= 0 s and increasing, "
                    f"got {t!r} after {last!r}"
                )
            BY_NAME["reel_rate_m_s"].check(r, name=f"reel table row {j + 1}: rate_m_s")
            last = t

    @classmethod
    def from_csv(cls, path, **kw) -> ReelProfile:
        """A table from a CSV of two columns, time [s] and rate [m/s] (a header row allowed)."""
        rows: list[tuple[float, float]] = []
        with open(path, newline="") as f:
            for j, row in enumerate(csv.reader(f)):
                if not row or (j == 0 and not _numeric(row[0])):
                    continue
                if len(row) < 2 or not (_numeric(row[0]) and _numeric(row[1])):
                    raise ParameterError(
                        f"{path}: line {j + 1}: a reel table row is time_s, rate_m_s, got {row!r}"
                    )
                rows.append((float(row[0]), float(row[1])))
                if len(rows) > MAX_TABLE_ROWS:
                    break
        if not rows:
            raise ParameterError(f"{path}: no rows of time_s, rate_m_s")
        return cls(table=tuple(rows), **kw)

    @cached_property
    def _times(self) -> list[float]:
        """The table's times, for the lookup (made once)."""
        return [t for t, _ in self.table]

    @property
    def moving(self) -> bool:
        """Whether the profile moves the tether at all."""
        return bool(self.rate_m_s or self.growth_1_s or self.table)

    def command_m_s(self, t_s: float, l_u_m: float) -> float:
        """The rate asked for at t_s [s] with the length l_u_m [m], before saturation."""
        if self.growth_1_s:
            return self.growth_1_s * l_u_m
        if self.table:
            j = bisect.bisect_right(self._times, t_s) - 1
            return self.table[j][1] if j >= 0 else 0.0
        return self.rate_m_s

    def pieces(self, t0_s: float, t1_s: float) -> list[tuple[float, float]]:
        """The span from t0_s to t1_s [s] cut at the table's times inside it: (start, end)
        [s] of each piece, over which the table's rate is one; the whole span for a rate or a
        law."""
        if not self.table:
            return [(t0_s, t1_s)]
        lo = bisect.bisect_right(self._times, t0_s)
        hi = bisect.bisect_left(self._times, t1_s)
        edges = [t0_s, *self._times[lo:hi], t1_s]
        return list(zip(edges[:-1], edges[1:]))

    def plan(self, p: SystemParams, times_s: np.ndarray, ends_s: np.ndarray):
        """The reel over output steps [times_s[j], ends_s[j]]: (rates (n, 2) of the kernel's
        RATE and GROWTH [-] per step, the length at each step's end [-], the steps saturated,
        and for a table the pieces of each step: [(start [s], duration [s], RATE [-]), ...],
        else None).
        Open loop: the exponential law keeps its closed form while it is within the rate;
        beyond it, and for a rate, the saturated rate is held over the step. A table's rate
        is held from its own time on: a step is cut where a row's time falls inside it, and
        ``rates`` holds the rate of its last piece."""
        L, w = p.length_m, p.omega
        n = len(times_s)
        rates = np.zeros((n, 2))
        lam_end = np.empty(n)
        held = np.zeros(n, dtype=bool)  # the steps whose command was saturated
        parts: list | None = [] if self.table else None
        reel = self.array(p)
        for j in range(n):
            mine = []
            for ta, tb in self.pieces(float(times_s[j]), float(ends_s[j])):
                lam = reel[kernel.LAM]
                want = self.command_m_s(ta, lam * L)
                c = self.growth_1_s / w
                if self.growth_1_s and abs(want) <= self.max_rate_m_s:
                    rates[j] = 0.0, c
                else:
                    rate = saturated(want, self.max_rate_m_s)
                    held[j] |= rate != want
                    rates[j] = rate / (w * L), 0.0
                reel[kernel.RATE], reel[kernel.GROWTH] = rates[j]
                reel[kernel.LAM] = reel_length(reel, w * (tb - ta))
                mine.append((ta, tb - ta, float(rates[j, 0])))
            lam_end[j] = reel[kernel.LAM]
            if parts is not None:
                parts.append(mine)
        return rates, lam_end, held, parts

    def array(self, p: SystemParams, lam: float = 1.0) -> np.ndarray:
        """The kernel's reel array (LAM, RATE, GROWTH, LAM_MIN, LAM_MAX) [-], at rest."""
        return np.array([lam, 0.0, 0.0, self.min_length_m / p.length_m, MAX_TETHER_M / p.length_m])


def saturated(rate_m_s: float, max_rate_m_s: float) -> float:
    """A reel command held within +-max_rate_m_s, the reel's fastest rate either way [m/s].

    Args:
        rate_m_s: the command [m/s].
        max_rate_m_s: the reel's fastest rate [m/s].

    Returns:
        float: the rate applied [m/s].
    """
    return min(max(rate_m_s, -max_rate_m_s), max_rate_m_s)


def _numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def hold(p: SystemParams, lam: float, rate_m_s: float, max_rate_m_s: float, min_length_m: float):
    """The kernel's reel array for a rate held over the next step (the TetherSat FMU's input):
    (the array, whether the command was saturated).

    Args:
        p: the parameter point (its length is the reference).
        lam: the unstretched length now [-].
        rate_m_s: the commanded rate [m/s].
        max_rate_m_s: the reel's fastest rate [m/s].
        min_length_m: the shortest length it leaves out [m].

    Returns:
        tuple: (the kernel's reel array, whether the command was saturated).
    """
    rate = saturated(rate_m_s, max_rate_m_s)
    reel = np.array(
        [lam, rate / (p.omega * p.length_m), 0.0, min_length_m / p.length_m,
         MAX_TETHER_M / p.length_m]
    )  # fmt: skip
    return reel, rate != rate_m_s


def saturated_text(asked_m_s: float | None, max_rate_m_s: float, t_s: float) -> str:
    """The words of a reel event of kind SATURATED from t_s [s] (``simulate`` and ``run``)."""
    asked = "" if asked_m_s is None else f" ({asked_m_s:.4g} m/s)"
    return (
        f"the reel command{asked} exceeded max_reel_rate = {number_text(max_rate_m_s)} m/s "
        f"from t = {t_s:.0f} s: the reel ran at its limit"
    )


def bound_text(kind: str, bound_m: float, t_s: float) -> str:
    """The words of a reel event of kind MIN_LENGTH or MAX_LENGTH at t_s [s]."""
    return (
        f"the tether reached its {'shortest' if kind == MIN_LENGTH else 'longest'} length, "
        f"{number_text(bound_m)} m, at t = {t_s:.0f} s: the reel stopped there"
    )


def phase_text(phase: int, t_s: float, l_c_m: float) -> str:
    """The words of a REEL_PHASE event: the controller entered ``phase`` at t_s [s]."""
    return (
        f"the reel controller entered its {PHASE_NAMES[phase]} phase at t = {t_s:.0f} s "
        f"(commanded length {l_c_m / 1e3:.3g} km)"
    )


def length_events(lam_min: float, lam_max: float, times_s, lam, moving) -> list[tuple[str, float]]:
    """(kind, time [s]) where the length reached its bounds while the reel pushed on.

    Args:
        lam_min: the shortest length [-].
        lam_max: the longest length [-].
        times_s: the output steps' ends [s].
        lam: the length at each [-].
        moving: whether the reel was driven in each step.

    Returns:
        list: (kind, time [s]) of each event.
    """
    out = []
    at_min = (lam <= lam_min) & moving
    at_max = (lam >= lam_max) & moving
    for kind, hit in ((MIN_LENGTH, at_min), (MAX_LENGTH, at_max)):
        starts = np.flatnonzero(hit & ~np.concatenate([[False], hit[:-1]]))
        out += [(kind, float(times_s[j])) for j in starts]
    return out


@dataclass(frozen=True)
class Plant:
    """What Rupp's law knows of the tethered system (``SystemParams`` has the same fields):
    the orbit rate ``omega`` [rad/s], the subsatellite's mass [kg] and the tether's EA [N]."""

    omega: float
    mass_kg: float
    ea_N: float


RAMP, PAUSED, STATION = 1, 2, 3  # the controller's phases
PHASE_NAMES = {RAMP: "ramp", PAUSED: "paused", STATION: "station-keeping"}


@dataclass(frozen=True)
class TensionLaw:
    """Rupp's tension control law (C. C. Rupp, *A tether tension control law for tethered
    subsatellites deployed along local vertical*, NASA TM X-64963, 1975) with a reel servo,
    for a reel that commands a rate (docs/model.md, Deployment and retrieval).

    The commanded length l_c ramps exponentially, l_c' = c l_c (c = ``phase_rate_1_s``: > 0
    deploys, < 0 retrieves), at most at ``max_ramp_rate_m_s`` (the exponential-then-constant
    profile of the TSS missions), from the length at the start to ``target_length_m``, then
    holds it (station-keeping). The tension asked for is Rupp's

        T_c = m omega^2 [3 l_c + k_l (l - l_c) + k_v (l' - l_c') / omega],   T_c >= 0,

    l the stretched length (from the tension: l = l_u (1 + T / EA)), l_c' the ramp's rate
    (Rupp's law in its tracking form). The reel servo makes the tension T_c: it follows the
    length's own rate l' and closes on the unstretched length that gives T_c at this l,
    l_u* = l / (1 + T_c / EA), with the time constant ``servo_time_s``. Linearised
    about the local vertical at l_c, the length obeys dl'' + k_v omega dl' + (k_l - 3) omega^2
    dl = 0: stable for k_l > 3 and k_v > 0; k_l = 4, k_v = 2 damps it critically. The ramp
    pauses while |pitch| exceeds ``pitch_limit_rad`` and goes on below half of it. With
    ``control`` off the reel runs the ramp open loop, l_u' = c l_u (the uncontrolled case)."""

    target_length_m: float
    """The length the ramp ends at [m]: then station-keeping."""
    phase_rate_1_s: float
    """The ramp's rate c [1/s] (> 0 deploys, < 0 retrieves)."""
    k_length: float = 4.0
    """Rupp's length gain k_l [-] (stable above 3)."""
    k_rate: float = 2.0
    """Rupp's rate gain k_v [-] (stable above 0)."""
    servo_time_s: float = 30.0
    """The reel servo's time constant [s]."""
    pitch_limit_rad: float = 0.6
    """The |pitch| above which the ramp pauses [rad]."""
    control: bool = True
    """Rupp's law on; off, the ramp runs open loop."""
    max_ramp_rate_m_s: float = 2.0
    """The ramp's fastest rate [m/s]."""
    max_rate_m_s: float = float(BY_NAME["max_reel_rate_m_s"].default)
    """The reel's fastest rate either way [m/s]."""
    min_length_m: float = float(BY_NAME["min_length_m"].default)
    """The shortest unstretched length it leaves out [m]."""

    def rate_m_s(
        self, state: dict, p: SystemParams | Plant, tension_N, l_u_m, length_rate_m_s, pitch
    ):
        """The reel rate [m/s] asked for now, from the controller's ``state`` (l_c [m], phase)
        and the tether's outputs; of ``p`` it reads the orbit rate, the mass and EA only."""
        ramp = state["phase"] == RAMP
        if not self.control:
            return self.ramp_rate_m_s(l_u_m) if ramp else 0.0
        w, m, ea = p.omega, p.mass_kg, p.ea_N
        l_c = state["l_c"]
        l_c_rate = self.ramp_rate_m_s(l_c) if ramp else 0.0
        l = l_u_m * (1.0 + tension_N / ea)
        t_c = (
            m
            * w
            * w
            * (
                3.0 * l_c
                + self.k_length * (l - l_c)
                + self.k_rate * (length_rate_m_s - l_c_rate) / w
            )
        )
        t_c = max(t_c, 0.0)
        # the servo: follow the length's own rate, and close on the unstretched length that
        # gives T_c at this stretched length
        return length_rate_m_s * (l_u_m / l) + (l / (1.0 + t_c / ea) - l_u_m) / self.servo_time_s

    def ramp_rate_m_s(self, l_m: float) -> float:
        """The ramp's l' at the length l_m: c l, at most max_ramp_rate_m_s either way."""
        c, v = self.phase_rate_1_s, self.max_ramp_rate_m_s
        return math.copysign(min(abs(c) * l_m, v), c) if c else 0.0

    def ramp_length_m(self, l_m: float, dt_s: float) -> float:
        """The ramp's closed form over dt_s [s] from l_m: exponential below the length where
        |c| l reaches the rate limit, linear beyond it."""
        c, v = self.phase_rate_1_s, self.max_ramp_rate_m_s
        if c == 0.0:
            return l_m
        knee = v / abs(c)  # the length where the two laws meet
        if c > 0.0:
            if l_m >= knee:
                return l_m + v * dt_s
            t_knee = math.log(knee / l_m) / c
            return l_m * math.exp(c * dt_s) if dt_s <= t_knee else knee + v * (dt_s - t_knee)
        if l_m <= knee:
            return l_m * math.exp(c * dt_s)
        t_knee = (l_m - knee) / v
        return l_m - v * dt_s if dt_s <= t_knee else knee * math.exp(c * (dt_s - t_knee))

    def start(self, l_u_m: float) -> dict:
        """The controller's state at the start: the ramp from the tether's length toward the
        target, or (phase_rate 0, or the target already passed) station-keeping at it."""
        c, target = self.phase_rate_1_s, self.target_length_m
        if c == 0.0 or (l_u_m - target) * c >= 0.0:
            return {"l_c": target, "phase": STATION}
        return {"l_c": l_u_m, "phase": RAMP}

    def advance(self, state: dict, dt_s: float, pitch: float) -> dict:
        """The state after dt_s [s]: the ramp's closed form, its end at the target, its pause
        while the libration is beyond the limit."""
        l_c, phase = state["l_c"], state["phase"]
        if phase == RAMP and abs(pitch) > self.pitch_limit_rad:
            phase = PAUSED
        elif phase == PAUSED and abs(pitch) < 0.5 * self.pitch_limit_rad:
            phase = RAMP
        if phase == RAMP:
            l_c = self.ramp_length_m(l_c, dt_s)
            if (l_c - self.target_length_m) * self.phase_rate_1_s >= 0.0:
                l_c, phase = self.target_length_m, STATION
        return {"l_c": l_c, "phase": phase}
