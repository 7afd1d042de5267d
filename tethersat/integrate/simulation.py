"""Nonlinear simulation in SI: the propagator shared by `tethersat simulate` and the FMUs.

The state inside is dimensionless (the paper's); time at this boundary is in seconds, t = 0 at
perigee and at the ascending node.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..analysis.stability import Equilibrium, equilibria
from ..errors import (
    AtmosphereRangeError,
    ParameterError,
    PhysicalEvent,
    SimulationError,
    number_text,
)
from ..files.record import Recorder
from ..limits import (
    KEEP_SAMPLES,
    MAX_INTERNAL_STEP_S,
    MAX_ORBITS,
    MAX_POINTS_PER_RUN,
    MAX_STEPS_PER_ADVANCE,
    MIN_INTERNAL_STEP_S,
)
from ..model import kernel
from ..model.atmosphere import HeldDensity, default_us76
from ..model.frame import orbiter_offset, orbiter_velocity, state_scales_si
from ..model.kernel import Coefficients
from ..model.params import SystemParams
from ..model.reel import (
    MIN_LENGTH,
    REEL_PHASE,
    SATURATED,
    ReelProfile,
    TensionLaw,
    bound_text,
    hold,
    length_events,
    phase_text,
    saturated_text,
)
from ..model.schema import (
    DEFAULT_INTERNAL_STEP_S,
    MAX_ALTITUDE_M,
    MIN_ALTITUDE_M,
    PAPER_PERTURBATION_M,
    check_range,
)
from . import backend
from .events import CEILING, FLOOR, Event, EventDetector

DEFAULT_OUTPUT_STEP_S = 10.0  # result sampling [s]


def orbit_duration_s(p: SystemParams, orbits: float) -> float:
    """Duration of ``orbits`` revolutions of the reference orbit, 2 pi orbits / omega [s]."""
    return 2.0 * math.pi * orbits / p.omega


def default_perturbation_m(p: SystemParams) -> float:
    """docs/model.md: phase-plane (equatorial) runs start 100 m off (a tenth of the tether, for
    tethers shorter than 1 km); inclined runs unperturbed."""
    if p.inclination_rad != 0.0:
        return 0.0
    return min(PAPER_PERTURBATION_M, 0.1 * p.length_m)


def resolved_step_s(p: SystemParams, internal_step_s: float, lam_low: float = 1.0) -> float:
    """The RK4 step a run of p takes [s]: internal_step_s, or shorter where the tether's
    elastic mode needs it (SystemParams.max_step_s: omega_el h <= 0.5, tethersat.limits), at
    the shortest unstretched length lam_low [-] it reaches (a reel: the elastic rate grows as
    1/sqrt(l_u), the step shrinks as sqrt(lam_low); 1 for a fixed tether, sqrt(1) = 1)."""
    return min(float(internal_step_s), p.max_step_s * math.sqrt(lam_low))


def initial_states(ps, atmosphere=None, perturbation_m=None):
    """The docs/model.md initial state of each point, (N, 6) [-]: equilibrium, lateral offset
    (``perturbation_m`` [m], default ``default_perturbation_m``), and the orbiter's relative
    ellipse e xi_1(0) = e (Pi_l, 0, 0, -2 Pi_l); with the Equilibria."""
    ps = list(ps)
    dy = np.array(
        [default_perturbation_m(p) if perturbation_m is None else perturbation_m for p in ps],
        dtype=float,
    )
    L = np.array([p.length_m for p in ps])
    bad = ~(np.abs(dy) <= 0.5 * L)  # NaN fails too
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise ParameterError.out_of_range(
            "perturbation_m",
            float(dy[j]),
            -0.5 * L[j],
            0.5 * L[j],
            unit="m",
            note="(at most half the tether length)",
        )
    eq = equilibria(ps, atmosphere or default_us76())
    e_Pi_l = np.array([p.eccentricity * p.Pi_l for p in ps])
    zero = np.zeros(len(ps))
    states = np.stack([eq.x + e_Pi_l, eq.y + dy / L, eq.z, zero, -2.0 * e_Pi_l, zero], axis=1)
    return states, eq


def initial_state(p: SystemParams, atmosphere=None, perturbation_m: float | None = None):
    """``initial_states`` of one point: six floats [-] and its Equilibrium."""
    states, eq = initial_states([p], atmosphere, perturbation_m)
    return tuple(float(c) for c in states[0]), eq[0]


# the outputs' keys in the order of the kernel's row (kernel.outputs_of)
ROW_KEYS = (
    "pitch_rad",
    "roll_rad",
    "tension_N",
    "x_m",
    "y_m",
    "z_m",
    "u_m_s",
    "v_m_s",
    "w_m_s",
    "altitude_m",
    "latitude_rad",
    "unstretched_length_m",
    "length_rate_m_s",
)


def output_terms(p: SystemParams) -> tuple[float, ...]:
    """What the kernel's outputs take of p (kernel.outputs_of).

    Args:
        p: the parameter point.

    Returns:
        tuple: e Pi_l [-], sin i [-], L [m], L omega [m/s], EA [N], R0 [m].
    """
    L, _, _, vL, _, _ = state_scales_si(p.length_m, p.omega)
    terms = (p.eccentricity * p.Pi_l, math.sin(p.inclination_rad), L, vL, p.ea_N)
    return (*terms, p.orbit_radius_m)


def outputs(p: SystemParams, t, state, orbiter=None, lam=1.0, orbiter_rate=None) -> dict:
    """The SI outputs, by the kernel's one transcription (kernel.outputs_of).

    Args:
        p: the parameter point.
        t: the time [-]: a float with one state, or an array (n,) with states (n, 6).
        state: six floats [-], or an array (n, 6).
        orbiter: (x_B, y_B, u) [-, -, rad] from outside instead of Eq. (4) (one state only),
            with its rates ``orbiter_rate`` (u_B, v_B) [-] (zero when not given).
        lam: the unstretched length [-] in units of p.length_m (a float, or an array (n,)
            of the rows'); 1 for a fixed tether.
        orbiter_rate: see ``orbiter``.

    Returns:
        dict: ROW_KEYS to floats, or to arrays (n,) [units in the keys].
    """
    op = output_terms(p)
    if isinstance(t, float):
        s = [float(c) for c in state]
        row = [0.0] * len(ROW_KEYS)
        if orbiter is None:
            kernel.outputs_row(t, s, float(lam), op, row)
        else:
            du, dv = (0.0, 0.0) if orbiter_rate is None else orbiter_rate
            dx, dy = s[0] - orbiter[0], s[1] - orbiter[1]
            sin_u = math.sin(orbiter[2])
            kernel.outputs_of(dx, dy, s[3] - du, s[4] - dv, sin_u, s, float(lam), op, row)
        return dict(zip(ROW_KEYS, row))
    ts = np.ravel(np.asarray(t, dtype=float))
    states = np.asarray(state, dtype=float).reshape(len(ts), 6)
    lams = np.broadcast_to(np.asarray(lam, dtype=float), ts.shape)
    rows = np.empty((len(ts), len(ROW_KEYS)))
    backend.functions().outputs_rows(ts, states, np.ascontiguousarray(lams), np.array(op), rows)
    return {key: rows[:, j] for j, key in enumerate(ROW_KEYS)}


def pitch_and_tension(p: SystemParams, t, states, lam=1.0) -> tuple[np.ndarray, np.ndarray]:
    """Pitch [rad] and tension [N] of states (n, 6) at times t (n,) [-] with the unstretched
    length lam [-]: what the events need of ``outputs``."""
    out = outputs(p, t, states, lam=lam)
    return out["pitch_rad"], out["tension_N"]


def pitch_rate(p: SystemParams, t, state):
    """d theta/dt [-] (units of omega) from the state: theta = atan2(y - y_B, x - x_B)."""
    s = np.asarray(state, dtype=float)
    x_B, y_B = orbiter_offset(p.eccentricity, p.Pi_l, t)
    u_B, v_B = orbiter_velocity(p.eccentricity, p.Pi_l, t)
    dx, dy = s[..., 0] - x_B, s[..., 1] - y_B
    return (dx * (s[..., 4] - v_B) - dy * (s[..., 3] - u_B)) / (dx * dx + dy * dy)


def steps_per_advance(dt_s: float, internal_step_s: float) -> int:
    """RK4 steps of an advance over dt_s [s], ceil(dt/internal_step); ParameterError when dt
    is not finite and positive or needs more than MAX_STEPS_PER_ADVANCE (bounded work)."""
    if not (isinstance(dt_s, (int, float)) and 0.0 < dt_s < math.inf):
        raise ParameterError(f"the step must be a finite number > 0 s, got {dt_s!r}")
    n = max(1, math.ceil(dt_s / internal_step_s - 1e-9))
    if n > MAX_STEPS_PER_ADVANCE:
        raise ParameterError(
            f"a step of {dt_s:g} s at internal_step = {internal_step_s:g} s needs "
            f"{float(n):.3g} RK4 steps, more than the {MAX_STEPS_PER_ADVANCE} one step may "
            f"take: make the step at most {MAX_STEPS_PER_ADVANCE * internal_step_s:g} s"
        )
    return n


def _non_finite(t_start_s: float) -> SimulationError:
    return SimulationError(f"state became non-finite in the step from t={t_start_s!r} s")


def _left_atmosphere(t_start_s: float, h: float, why: str | None) -> PhysicalEvent:
    """The event of a step that would take the subsatellite out of the atmosphere models'
    range (the state stays at t_start_s)."""
    low = h < MIN_ALTITUDE_M
    where = (
        f"reached the atmosphere's floor at {MIN_ALTITUDE_M / 1e3:g} km"
        if low
        else f"left the atmosphere models' range at {MAX_ALTITUDE_M / 1e3:g} km"
    )
    return PhysicalEvent(
        f"the subsatellite {where} in the step from t = {t_start_s:.6g} s"
        + (f" ({why})" if why else ""),
        kind=FLOOR if low else CEILING,
        time_s=t_start_s,
        altitude_m=h,
    )


class Propagator:
    """One system integrated by RK4 at a fixed internal step; advanced by communication steps.

    Everything that determines the future is in ``get_state``: the state vector, the
    unstretched length ``lam`` [-] (units of p.length_m, 1 unless a reel moved it), the time and
    the held external density, so a restored propagator replays bit for bit.
    """

    def __init__(
        self,
        p: SystemParams,
        state,
        time_s: float = 0.0,
        atmosphere=None,
        internal_step_s: float = DEFAULT_INTERNAL_STEP_S,
        compiled: bool | None = None,
    ):
        check_range(
            "internal_step_s", internal_step_s, MIN_INTERNAL_STEP_S, MAX_INTERNAL_STEP_S, unit="s"
        )
        self._forms: tuple | None = None  # (params, K, output terms) of the compiled step
        self._air: tuple | None = None  # ((held, aero), the kernel's atmosphere form)
        self.params = p
        self.k = Coefficients.of(p)
        self.user_step_s = float(internal_step_s)
        self.internal_step_s = resolved_step_s(p, internal_step_s)
        self.state = tuple(float(c) for c in state)
        self.lam = 1.0
        self._rest = kernel.NO_REEL.copy()
        self.time_s = float(time_s)
        self.atmosphere = atmosphere or default_us76()
        # the kernel's functions for this atmosphere (tethersat.integrate.backend; False: as Python)
        self._asked = compiled
        self.fns = backend.functions(self.atmosphere, compiled)
        # (rho, drho_dh, h_ref) when the density comes from outside
        self.held: tuple[float, ...] | None = None
        self.rhs_evaluations = 0
        # the compiled step's outputs at its end (ROW_KEYS order), and what they were made of:
        # valid while the propagator still holds these very objects (``outputs_row``)
        self._row = np.zeros(len(ROW_KEYS))
        self._row_of: tuple = ()
        self._s = np.zeros(6)  # the compiled step's state array: self.state after a step
        self._steps_for: tuple = (None, None, 0)  # the last (dt_s, internal step, steps)

    @property
    def compiled(self) -> bool:
        """Whether the kernel runs compiled for this propagator's atmosphere."""
        return bool(self.fns.compiled)

    def set_params(self, p: SystemParams) -> None:
        """Change the parameters between steps (an FMU input such as e or i changed)."""
        self.params = p
        self.k = Coefficients.of(p)

    def hold_density(self, rho_kg_m3: float, drho_dh_kg_m4: float, h_ref_m: float) -> None:
        """Use an external density for the next steps: held at h_ref, linear in h (see docs)."""
        vals = (rho_kg_m3, drho_dh_kg_m4, h_ref_m)
        if not all(math.isfinite(v) for v in vals) or rho_kg_m3 < 0.0:
            raise SimulationError(
                f"external density must be finite with rho >= 0, got rho="
                f"{rho_kg_m3!r} kg/m^3, drho_dh={drho_dh_kg_m4!r} kg/m^4"
            )
        self.held = tuple(float(v) for v in vals)

    def _density(self):
        """The density model of the next step: the one held from outside, else the embedded."""
        return HeldDensity(*self.held) if self.held is not None else self.atmosphere

    def steps_for(self, dt_s: float) -> int:
        last = self._steps_for
        if last[0] == dt_s and last[1] == self.internal_step_s:  # a host's one step size
            return last[2]
        n = steps_per_advance(dt_s, self.internal_step_s)
        self._steps_for = (dt_s, self.internal_step_s, n)
        return n

    def advance(
        self, t_start_s: float, dt_s: float, orbit=None, reel=None, step_s: float | None = None
    ) -> None:
        """Integrate from t_start_s over dt_s [s] in n = ceil(dt/internal_step) equal steps.

        Args:
            t_start_s: the start [s].
            dt_s: the step [s].
            orbit: the orbiter from outside as the kernel's polynomial (an array: POLYNOMIAL,
                t_ref, m, the coefficients; kernel.polynomial_orbit) instead of Eq. (4).
            reel: the kernel's reel array for this step (tethersat.model.reel.hold; its LAM is
                taken from the propagator), None for a length at rest.
            step_s: the RK4 step to cut by (a run's own, resolved for its shortest length),
                instead of the one that resolves this step's lengths.

        Raises:
            PhysicalEvent: the step would take the subsatellite out of the atmosphere's range.
            SimulationError: the state became non-finite.

        On failure the state (and the length) stay at t_start_s.
        """
        omega = self.params.omega
        if reel is not None and (reel[kernel.RATE] != 0.0 or reel[kernel.GROWTH] != 0.0):
            reel = np.array(reel, dtype=float)
            reel[kernel.LAM] = self.lam
            if step_s is None:
                lam_low = min(self.lam, float(kernel.reel_length(reel, omega * dt_s)))
                step_s = resolved_step_s(self.params, self.user_step_s, lam_low)
        else:
            reel = None
        n = self.steps_for(dt_s) if step_s is None else steps_per_advance(dt_s, step_s)
        t0, h = omega * t_start_s, omega * dt_s / n
        if reel is None:  # the length at rest: one array, made once
            reel = self._rest
            reel[kernel.LAM] = self.lam
        orb = kernel.EQ4_ORBIT if orbit is None else orbit
        t_end = omega * (t_start_s + dt_s)
        u_end = t_end if orbit is None else kernel.polynomial_orbit(orbit, t_end)[2]
        new = self._advance_kernel(t0, h, n, reel, orb, float(u_end), t_start_s)
        self.rhs_evaluations += 4 * n  # a failed step changes nothing, this count included
        self.state = new
        self.lam = float(reel[kernel.LAM])
        self.time_s = t_start_s + dt_s
        self._row_of = (self.state, self.params, self.lam, self.time_s) if orbit is None else ()

    def _advance_kernel(self, t0: float, h: float, n: int, reel, orb, u_end, t_start_s) -> tuple:
        """The steps by the kernel (kernel.advance_point), with advance's checks and, with
        Eq. (4)'s orbiter, the outputs at the end (into ``_row``) in the same call."""
        # the parameters' arrays once per parameter change, the air's once per held density
        # (an Atmosphere FMU's changes at every step)
        if self._forms is None or self._forms[0] is not self.params:
            op = np.array(output_terms(self.params))
            self._forms = (self.params, kernel.coefficients(self.k), op)
        _, K, op = self._forms
        air_key = (self.held, self.params.aero)
        if self._air is None or self._air[0] != air_key:
            density = self._density()
            self._air = (air_key, kernel.atmosphere_form(density, self.params.aero))
            self.fns = backend.functions(density, self._asked)
        kind, ap, coef = self._air[1]
        s = self._s
        if not (self._row_of and self._row_of[0] is self.state):  # else it holds the state
            s[:] = self.state
        self._row_of = ()  # s changes now; a failed step leaves it unlike self.state
        status, alt = self.fns.advance_point(
            t0, s, h, n, K, kind, ap, coef, reel, orb, u_end, MIN_ALTITUDE_M, MAX_ALTITUDE_M,
            op, self._row,
        )  # fmt: skip
        if status == kernel.OUT_OF_RANGE:  # inside the steps: the model's own words
            try:
                self._density().delta(alt)
            except AtmosphereRangeError as exc:
                if exc.altitude_m is None:  # a held density extrapolated below 0: shorter steps
                    raise
                raise _left_atmosphere(t_start_s, exc.altitude_m, str(exc)) from exc
            raise _left_atmosphere(t_start_s, alt, None)
        if status == kernel.NON_FINITE:
            raise _non_finite(t_start_s)
        if status == kernel.LEFT:  # the end outside the models' range
            raise _left_atmosphere(t_start_s, alt, None)
        return tuple(s.tolist())

    def outputs(self, orbiter=None, orbiter_rate=None) -> dict:
        t = self.params.omega * self.time_s
        return outputs(self.params, t, self.state, orbiter, self.lam, orbiter_rate)

    def outputs_row(self) -> list[float]:
        """``outputs()`` as a list in ROW_KEYS order: the compiled step's own when it made
        the state held now (the same bits, tests/test_kernel.py), else computed here."""
        made = self._row_of
        if made and made[0] is self.state and made[1] is self.params:
            if made[2] is self.lam and made[3] is self.time_s:
                return self._row.tolist()
        out = self.outputs()
        return [out[k] for k in ROW_KEYS]

    def get_state(self) -> dict:
        return {
            "state": list(self.state),
            "lam": self.lam,
            "time_s": self.time_s,
            "held": self.held,
            "rhs_evaluations": self.rhs_evaluations,
        }

    def set_state(self, d: dict) -> None:
        self.state = tuple(float(c) for c in d["state"])
        self.lam = float(d.get("lam", 1.0))
        self.time_s = float(d["time_s"])
        self.held = None if d["held"] is None else tuple(d["held"])
        self.rhs_evaluations = int(d["rhs_evaluations"])


def _stepped_rows(prop: Propagator, n_out, output_step_s, duration_s, rec, local, reel=None):
    """simulate's output steps one Propagator.advance each (NRLMSIS along the orbit, held over
    each step; a reel table; a controller): (the PhysicalEvent that ended the run or None, an error
    or None), as ``_kernel_rows``. ``reel``: (the kernel's reel array, the plan's rates
    (n_out, 2)) of a reel profile, or None."""
    for k in range(n_out):
        t0 = k * output_step_s
        dt = min(output_step_s, duration_s - t0)
        held = None
        pieces = [(t0, dt, None)]
        if reel is not None:
            held = reel[0].copy()
            held[kernel.RATE], held[kernel.GROWTH] = reel[1][k]
            if reel[2] is not None:  # a table: the step cut at its times, each piece's rate
                pieces = reel[2][k]
        try:
            if local is not None and prop.params.aero:
                h = float(prop.outputs()["altitude_m"])
                rho, drho_dh = local(t0, h)
                prop.hold_density(rho, drho_dh, h)
            step = None if reel is None else prop.internal_step_s
            for start, d, rate in pieces:
                if rate is not None and held is not None:
                    held[kernel.RATE] = rate
                prop.advance(float(start), d, reel=held, step_s=step)
        except PhysicalEvent as exc:  # a result: the run ends here, on the physics
            return exc, None
        except SimulationError as exc:
            return None, str(exc)
        except ValueError as exc:  # atmosphere range and friends: keep what was computed
            return None, f"at t={t0!r} s: {exc}"
        rec.add((prop.time_s, *prop.state, prop.lam))
    return None, None


BLOCK_ROWS = 4096  # output rows the compiled kernel makes per call (progress, memory)


def _kernel_rows(
    prop: Propagator, n_out: int, output_step_s: float, duration_s: float, rec, reel=None
):
    """simulate's output steps by kernel.run_point, a block of rows per call: the same steps,
    the same bits as Propagator.advance one output step at a time. Returns (the PhysicalEvent
    that ended the run or None, an error or None); prop's state, length and time follow the
    run. ``reel`` as ``_stepped_rows``."""
    p = prop.params
    K = kernel.coefficients(prop.k)
    kind, ap, coef = kernel.atmosphere_form(prop.atmosphere, p.aero)
    s = np.array(prop.state)
    lengths = prop._rest.copy() if reel is None else reel[0].copy()
    lengths[kernel.LAM] = prop.lam
    no_rates = np.zeros((0, 2))
    per_step = prop.steps_for(min(output_step_s, duration_s))  # every output step but the last
    last = prop.steps_for(duration_s - (n_out - 1) * output_step_s)
    for k0 in range(0, n_out, BLOCK_ROWS):
        rows = np.empty((min(BLOCK_ROWS, n_out - k0), 8))
        rates = no_rates if reel is None else np.ascontiguousarray(reel[1][k0 : k0 + len(rows)])
        status, done, alt = prop.fns.run_point(
            s, K, p.omega, float(output_step_s), float(duration_s), prop.internal_step_s, k0,
            rows, kind, ap, coef, MIN_ALTITUDE_M, MAX_ALTITUDE_M, lengths, rates,
        )  # fmt: skip
        rec.add_rows(rows[:done])
        prop.state = tuple(s.tolist())
        prop.lam = float(lengths[kernel.LAM])
        if done:
            prop.time_s = float(rows[done - 1, 0])
        prop.rhs_evaluations += 4 * per_step * done
        if k0 + done == n_out:  # the last output step, shortened to end at the duration
            prop.rhs_evaluations += 4 * (last - per_step)
        if status == kernel.OK:
            continue
        t0 = (k0 + done) * output_step_s
        if status == kernel.NON_FINITE:
            return None, str(_non_finite(t0))
        why = None
        try:
            prop.atmosphere.delta(alt)  # the model's own words, where it has a range
        except AtmosphereRangeError as exc:
            why = str(exc)
        return _left_atmosphere(t0, alt, why), None
    return None, None


@dataclass
class Run:
    """A finished simulation: time [s], dimensionless states, SI outputs."""

    params: SystemParams
    time_s: np.ndarray
    states: np.ndarray
    eq: Equilibrium
    rhs_evaluations: int = 0
    error: str | None = None  # set when the run stopped early; the arrays hold what was done
    out: dict = field(default_factory=dict)
    samples: int | None = None  # rows the run made; more than len(time_s) when decimated
    events: list[Event] = field(default_factory=list)  # rotation, slack, floor (events.py)
    ended_by: Event | None = None  # the physical event that ended the run early, if any
    event_counts: dict = field(default_factory=dict)  # every event of each kind
    lam: np.ndarray | float = 1.0  # the unstretched length [-] per row (tethersat.model.reel)

    def __post_init__(self):
        self.out = outputs(self.params, self.t, self.states, lam=self.lam)

    def take_events(self, detector: EventDetector, ended: PhysicalEvent | None) -> None:
        """The run's events from the detector that saw its rows, and the one that ended it."""
        self.events = detector.finish(ended)
        self.event_counts = detector.counts
        self.ended_by = self.events[-1] if ended is not None else None

    @property
    def t(self) -> np.ndarray:
        return self.params.omega * self.time_s


def simulate(
    p: SystemParams,
    *,
    orbits: float = 11.0,
    duration_s: float | None = None,
    output_step_s: float = DEFAULT_OUTPUT_STEP_S,
    internal_step_s: float = DEFAULT_INTERNAL_STEP_S,
    perturbation_m: float | None = None,
    atmosphere=None,
    state0=None,
    sink: Callable[[np.ndarray], None] | None = None,
    keep: int = KEEP_SAMPLES,
    compiled: bool | None = None,
    reel: ReelProfile | None = None,
    controller: TensionLaw | None = None,
) -> Run:
    """Run the nonlinear model in-process from the docs/model.md initial state (or ``state0``).

    The output grid is t_k = k output_step_s; the last step is shortened to end at the duration.
    A failure mid-run (e.g. the subsatellite leaving the atmosphere table) ends the run early:
    the result keeps what was computed and carries the reason in ``error``. Memory is bounded
    (tethersat.files.record): ``sink`` receives every row (time [s], the six states [-]) in chunks
    as
    the run goes; the Run keeps at most ``keep`` rows, evenly decimated, and the last.
    ``compiled``: False runs the kernel as Python; None or True by the one backend rule
    (tethersat.integrate.backend: compiled wherever it loads, TETHERSAT_KERNEL to choose). The
    output
    rows are made in blocks (kernel.run_point) unless the run is stepped (NRLMSIS along the
    orbit, a reel table, a controller).
    An atmosphere that varies along the orbit (``tethersat.model.nrlmsis.NRLMSIS``) is evaluated at
    the subsatellite's altitude under the orbit at the start of each output step and held there
    linear in altitude, as TetherSat holds an Atmosphere FMU's outputs.
    ``reel``: the unstretched length follows an open-loop profile (tethersat.model.reel) from
    p.length_m, the reference length of the scaling; rows then carry it (the 8th column, [-]),
    the RK4 step resolves the tether at the shortest length the profile reaches, and the
    saturations and the length's bounds are events. ``controller``: a closed-loop reel law
    (tethersat.model.reel.TensionLaw) instead, stepped as the Reel FMU coupled to TetherSat by the
    master (Gauss-Seidel, the tether first): the rate of each output step from the state
    and the tether's outputs at its start, held over it, each step resolved at its shortest
    length; the controller's phases are events.
    """
    atmosphere = atmosphere or default_us76()
    local = None  # f(t_s, h_m) -> (rho, drho_dh) for an atmosphere that varies along the orbit
    if hasattr(atmosphere, "along_orbit"):
        local = atmosphere.along_orbit(p)
        atmosphere = atmosphere.start_column(p)
    if perturbation_m is None:
        perturbation_m = default_perturbation_m(p)
    s0, eq = initial_state(p, atmosphere, perturbation_m)
    if state0 is not None:
        s0 = tuple(state0)
    if duration_s is None:
        check_range("orbits", orbits, 0.0, MAX_ORBITS, low_open=True)
        duration_s = orbit_duration_s(p, orbits)
    if not (isinstance(output_step_s, (int, float)) and 0.0 < output_step_s <= duration_s):
        raise ParameterError(
            f"output_step_s must be in (0, {number_text(duration_s)}] s, got {output_step_s!r}"
        )
    n_out = math.ceil(duration_s / output_step_s - 1e-9)
    if n_out > MAX_POINTS_PER_RUN:
        raise ParameterError(
            f"output_step_s = {output_step_s!r} s gives {n_out} output points "
            f"over {duration_s:g} s, more than {MAX_POINTS_PER_RUN}: make it at "
            f"least {duration_s / MAX_POINTS_PER_RUN:g} s"
        )
    user_step_s = internal_step_s
    internal_step_s = resolved_step_s(p, internal_step_s)
    plan = None
    if reel is not None and reel.moving:
        times = np.arange(n_out) * output_step_s
        plan = reel.plan(p, times, np.minimum(times + output_step_s, duration_s))
        # the whole run at the step that resolves its shortest length (both paths alike)
        internal_step_s = resolved_step_s(p, user_step_s, min(1.0, float(plan[1].min())))
    steps_per_advance(min(output_step_s, duration_s), internal_step_s)  # bounded work
    prop = Propagator(p, s0, 0.0, atmosphere, user_step_s, compiled=compiled)
    prop.internal_step_s = internal_step_s
    events = EventDetector(orbit_duration_s(p, 1.0))
    lengths = None if plan is None or reel is None else (reel.array(p), plan[0], plan[3])

    def rows_out(rows: np.ndarray) -> None:  # every row: the events, then the caller's sink
        t = p.omega * rows[:, 0]
        events.feed(rows[:, 0], *pitch_and_tension(p, t, rows[:, 1:7], rows[:, 7]))
        if sink is not None:
            sink(rows)

    rec = Recorder(8, rows_out, keep)
    rec.add((0.0, *prop.state, prop.lam))
    if controller is not None:
        if plan is not None:
            raise ParameterError("give a reel profile or a controller, not both")
        ended, error = _controlled_rows(
            prop, n_out, output_step_s, duration_s, rec, controller, events
        )
    elif local is None and (lengths is None or lengths[2] is None):
        # the kernel makes the rows, a block per call (a reel table cuts steps: stepped)
        ended, error = _kernel_rows(prop, n_out, output_step_s, duration_s, rec, lengths)
    else:
        ended, error = _stepped_rows(prop, n_out, output_step_s, duration_s, rec, local, lengths)
    rec.flush()
    rows = rec.rows()
    run = Run(
        p, rows[:, 0], rows[:, 1:7], eq, prop.rhs_evaluations, error, samples=rec.count,
        lam=rows[:, 7],
    )  # fmt: skip
    if plan is not None and reel is not None:
        _reel_events(events, reel, p, plan, output_step_s, rec.count - 1)
    run.take_events(events, ended)
    return run


def _controlled_rows(prop, n_out, output_step_s, duration_s, rec, law: TensionLaw, events):
    """simulate's output steps under a closed-loop reel law, as the master couples the Reel
    FMU to TetherSat: (the PhysicalEvent that ended the run or None, an error or None)."""
    p = prop.params
    state = law.start(p.length_m)
    was_saturated = False
    out = prop.outputs()  # the tether's outputs at each step's start (the last step's end)
    for k in range(n_out):
        t0 = k * output_step_s
        dt = min(output_step_s, duration_s - t0)
        rate = law.rate_m_s(
            state, p, out["tension_N"], out["unstretched_length_m"], out["length_rate_m_s"],
            out["pitch_rad"],
        )  # fmt: skip
        held, saturated = hold(p, prop.lam, rate, law.max_rate_m_s, law.min_length_m)
        try:
            prop.advance(t0, dt, reel=held)
        except PhysicalEvent as exc:
            return exc, None
        except SimulationError as exc:
            return None, str(exc)
        except ValueError as exc:
            return None, f"at t={t0!r} s: {exc}"
        out = prop.outputs()
        new = law.advance(state, dt, float(out["pitch_rad"]))
        if new["phase"] != state["phase"]:
            t1 = t0 + dt
            events.add(REEL_PHASE, t1, phase_text(new["phase"], t1, new["l_c"]))
        if saturated and not was_saturated:
            events.add(SATURATED, t0, saturated_text(rate, law.max_rate_m_s, t0))
        was_saturated = saturated
        state = new
        rec.add((prop.time_s, *prop.state, prop.lam))
    return None, None


def _reel_events(events: EventDetector, reel: ReelProfile, p, plan, output_step_s, done):
    """The reel's events of the output steps done: each spell of a saturated command, and the
    length reaching its bounds while the reel pushes on (tethersat.model.reel)."""
    _, lam_end, saturated, _ = plan
    rates = plan[0][:done]
    sat = saturated[:done]
    for j in np.flatnonzero(sat & ~np.concatenate([[False], sat[:-1]])):
        t = j * output_step_s
        asked = reel.command_m_s(t, lam_end[max(j - 1, 0)] * p.length_m)
        events.add(SATURATED, t, saturated_text(asked, reel.max_rate_m_s, t))
    arr = reel.array(p)
    moving = (rates[:, 0] != 0.0) | (rates[:, 1] != 0.0)
    ends = (np.arange(done) + 1) * output_step_s
    hits = length_events(arr[kernel.LAM_MIN], arr[kernel.LAM_MAX], ends, lam_end[:done], moving)
    for kind, t in hits:
        bound = reel.min_length_m if kind == MIN_LENGTH else arr[kernel.LAM_MAX] * p.length_m
        events.add(kind, t, bound_text(kind, bound, t))
