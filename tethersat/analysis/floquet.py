"""Floquet stability of the motion on the orbit flown (inclined, eccentric, oblate Earth).

On an inclined or eccentric orbit the equations of motion (Eqs. 17-24 with Eq. 4) depend on
time through the latitude under the orbit (sin t: the oblate Earth's rise, twice per orbit), the
cross-track wind (cos t, once per orbit) and the orbiter's ellipse (once per orbit): they are
periodic with the orbit's period T = 2 pi / omega. The subsatellite then has no rest point but a
T-periodic motion, and its stability is Floquet's question: does a small deviation from that
motion grow from one period to the next? The answer is the monodromy matrix M (the deviation
after one period, as a linear map of the deviation at its start) and its eigenvalues, the
Floquet multipliers mu: the largest |mu| gives the growth rate ln|mu| / T [1/s].

``floquet`` finds the periodic motion by shooting (Newton on phi_T(s) - s = 0 from the
static equilibrium, phi_T the flow over one period, with Broyden's secant updates of the
Jacobian between finite-difference ones; on a circular orbit over half a period, by the
symmetry of ``REFLECT``), by pseudo-arclength continuation from the equator's rest point
where the forced response is out of Newton's reach, and M by central finite differences of
the flow, thirteen trajectories integrated as one batch by the same RK4 the runs use (the
compiled kernel where it loads). On the circular equatorial orbit the system is autonomous,
the periodic motion is the equilibrium and M = exp(J T): the growth rate is the eigenvalue
analysis's (Eq. 12) to ~1e-8 (tests/test_floquet.py).

Cost (benchmarks/bench_floquet.py, docs/benchmarks.md): a Broyden iteration integrates one
trajectory, a finite-difference Jacobian thirteen, over one orbit (half an orbit on a circular
one), ~1,100 RK4 steps an orbit. The polar default takes ~190 orbits of integration, 95 ms
in all (1.3x their cost on the compiled kernel, 2026-12-20); the circular equatorial case 13.5
(the monodromy over half a period, the motion's samples and its pairs' frequencies).
"""

from __future__ import annotations

import cmath
import functools
import math
from contextvars import ContextVar
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, SimulationError, number_text
from ..integrate import backend
from ..integrate.outputs import outputs
from ..integrate.propagator import resolved_step_s
from ..integrate.simulation import initial_state
from ..model import kernel
from ..model.atmosphere import default_us76
from ..model.kernel import Coefficients
from ..model.params import SystemParams
from ..model.schema import BY_NAME, DEFAULT_INTERNAL_STEP_S
from .stability import linear_analysis

# central-difference step of the monodromy [-] (lengths in l_u, rates in l_u omega): 1e-5 is
# good to ~6 digits, ten times larger or smaller moves the multipliers by < 1e-4
# (tests/test_floquet.py)
FD_STEP = 1e-5
FD_STRAIN_FRACTION = 0.1  # the largest step as a fraction of the static strain [-]
MAX_SAMPLES = 20_000  # the periodic motion's samples a period (the default's: 1,168)
NEWTON_TOL = 1e-10  # max |phi_T(s) - s| of the periodic motion [-]
MAX_JACOBIANS = 4  # the finite-difference Jacobians one shooting may take
# a drift above this between two periods (in tether lengths) is no small periodic response
MAX_RESIDUAL = 0.5
# |ln|mu|| per period below which the motion is neutral: the resolution of the analysis
# (drag off: |ln|mu|| ~1e-11; RK4 damps the elastic mode by ~7e-6 per orbit at 5 s, below the
# libration pair)
NEUTRAL_LOG_MULTIPLIER = 1e-6
MODES = ("elastic", "pitch", "roll")  # along the tether, in the orbit plane, out of it


class NoPeriodicSolution(SimulationError):
    """The motion on this orbit has no small periodic response to analyse; the message says
    why (it tumbles, goes slack, leaves the atmosphere, or shooting does not converge)."""


class WorkBound(SimulationError):
    """The analysis would take more RK4 steps than MAX_WORK_STEPS (a stiff tether's elastic
    mode asks for a short step); the message says what the case needs."""


# RK4 steps of one trajectory that one analysis (``floquet``, ``critical_length_flown_m``,
# ``critical_ea_N``) may take: ~20 s of the kernel's shooting on this project's 2-core
# machine (~0.4 us a trajectory-step, benchmarks/bench_floquet.py), so that no `linear` runs
# past a minute; the polar default takes 2e5, a circular orbit at EA = 1e12 N 2.6e7
MAX_WORK_STEPS = 50_000_000
_WORK: ContextVar[list | None] = ContextVar("tethersat_floquet_work", default=None)


def _bounded(fn):
    """``fn`` under one budget of MAX_WORK_STEPS (the outermost bounded call sets it)."""

    @functools.wraps(fn)
    def call(*args, **kw):
        if _WORK.get() is not None:
            return fn(*args, **kw)
        token = _WORK.set([0])
        try:
            return fn(*args, **kw)
        finally:
            _WORK.reset(token)

    return call


def _spend(flow, steps: int) -> None:
    """Count steps against the analysis's budget; WorkBound past it, naming what it needs."""
    spent = _WORK.get()
    if spent is None:
        return
    spent[0] += steps
    if spent[0] > MAX_WORK_STEPS:
        p = flow.p
        raise WorkBound(
            f"the Floquet analysis stopped after {MAX_WORK_STEPS:.3g} RK4 steps (its bound, "
            f"~20 s here): this tether's elastic mode, {p.elastic_rate_rad_s:.4g} rad/s at "
            f"EA = {number_text(p.ea_N)} N (--ea-n), asks for a "
            f"{flow.step_s:.3g} s step, {flow.n:,} an orbit, and the shooting needs more "
            "orbits of integration than that allows. A softer tether (the step grows as "
            "1/sqrt(EA)), or the circular equatorial orbit (eigenvalues, exact there), is what "
            "it would need"
        )


@dataclass(frozen=True)
class Floquet:
    """The periodic motion of p on its orbit and its Floquet multipliers."""

    params: SystemParams
    period_s: float  # T = 2 pi / omega [s]
    state0: np.ndarray  # the periodic motion at t = 0 (ascending node, perigee) [-], (6,)
    monodromy: np.ndarray  # M (6, 6) [-]
    multipliers: np.ndarray  # (6,) complex, largest modulus first
    modes: tuple[str, ...]  # the mode of each multiplier (MODES)
    left: np.ndarray  # (6, 6) complex: row j is multiplier j's left eigenvector
    iterations: int  # Newton iterations of the shooting
    internal_step_s: float  # the RK4 step used [s]
    periodic_pitch_amplitude_rad: float  # half the pitch's range over the periodic motion
    periodic_roll_amplitude_rad: float  # half the roll's range over the periodic motion
    min_tension_N: float  # the smallest tension on the periodic motion [N]
    libration_frequency_rad_s: float  # the pitch pair's frequency on this orbit [rad/s]
    elastic_frequency_rad_s: float  # the elastic pair's frequency on this orbit [rad/s]
    elastic_from: str = "floquet"  # where the elastic multipliers' modulus comes from

    @property
    def multiplier_abs(self) -> float:
        """The largest |mu| [-]."""
        return float(abs(self.multipliers[0]))

    @property
    def mode(self) -> str:
        """The mode of the largest multiplier."""
        return self.modes[0]

    @property
    def growth_rate_1_s(self) -> float:
        """ln|mu|_max / T [1/s]: > 0 grows, < 0 decays."""
        return math.log(self.multiplier_abs) / self.period_s

    def mode_growth_rate_1_s(self, mode: str) -> float:
        """ln|mu| / T of the mode's largest multiplier [1/s] (NaN if no multiplier is of it)."""
        mus = [abs(m) for m, k in zip(self.multipliers, self.modes) if k == mode]
        return math.log(max(mus)) / self.period_s if mus else math.nan

    @property
    def classification(self) -> str:
        """'stable', 'unstable' or 'neutral' (no drag: |ln|mu|| within the resolution)."""
        g = math.log(self.multiplier_abs)
        if abs(g) <= NEUTRAL_LOG_MULTIPLIER:
            return "neutral"
        return "unstable" if g > 0.0 else "stable"

    def as_dict(self) -> dict:
        """The ``floquet`` block of `tethersat linear --json` and of summary.json."""
        return {
            "growth_rate_1_s": self.growth_rate_1_s,
            "multiplier_abs": self.multiplier_abs,
            "mode": self.mode,
            "classification": self.classification,
            "period_s": self.period_s,
            "periodic_pitch_amplitude_rad": self.periodic_pitch_amplitude_rad,
            "periodic_roll_amplitude_rad": self.periodic_roll_amplitude_rad,
            "min_tension_N": self.min_tension_N,
            "libration_frequency_rad_s": self.libration_frequency_rad_s,
            "elastic_frequency_rad_s": self.elastic_frequency_rad_s,
            "elastic_from": self.elastic_from,
            "multipliers": [[float(m.real), float(m.imag)] for m in self.multipliers],
            "multiplier_modes": list(self.modes),
            "mode_growth_rates_1_s": {m: self.mode_growth_rate_1_s(m) for m in MODES},
            "newton_iterations": self.iterations,
            "internal_step_s": self.internal_step_s,
        }

    def modal_amplitude(self, deviation) -> np.ndarray:
        """|w^H d| of deviations d (..., 6) from the periodic motion at t = kT [-]: the
        component along the largest multiplier's mode, which grows by |mu| per period (a
        plain norm of d is biased by a rotating complex pair)."""
        return np.abs(np.asarray(deviation, dtype=float) @ self.left[0])


# the reflection of the out-of-plane coordinates z, w: on a circular orbit the equations are
# unchanged by it together with half a period's shift (the latitude's sin t, the cross-track
# wind's cos t and the oblate rise's sin^2 t become -sin t, -cos t, sin^2 t)
REFLECT = np.diag([1.0, 1.0, -1.0, 1.0, 1.0, -1.0])


class _Flow:
    """phi_T: N states of p carried over one period by RK4 at n equal steps (n even), as one
    batch. With ``half``, the half-period map R phi_(T/2) (R = REFLECT) over the first n/2 of
    those steps: on a circular orbit its fixed point is the periodic motion that the reflection
    leaves as it is, the one continued from the equator's equilibrium, and the monodromy there
    is the square of its Jacobian (``_monodromy``)."""

    def __init__(self, p: SystemParams, atmosphere, internal_step_s: float, half: bool = False):
        self.p, self.atmosphere, self.half = p, atmosphere, half
        self.T = 2.0 * math.pi / p.omega
        self.n = 2 * max(1, math.ceil(0.5 * self.T / resolved_step_s(p, internal_step_s) - 1e-9))
        # a stiff tether's samples every ``every`` steps, at most MAX_SAMPLES a period (the
        # pitch and roll vary over the orbit, not over the elastic mode's 0.0035 s); n then a
        # multiple of 2 every, the step a little shorter
        self.every = max(1, math.ceil(self.n / MAX_SAMPLES))
        self.n = 2 * self.every * math.ceil(self.n / (2 * self.every))
        self.step_s = self.T / self.n
        self.sample_s = self.every * self.step_s
        self.span_s = 0.5 * self.T if half else self.T  # how long a call carries a state [s]
        self.n_span = self.n // 2 if half else self.n
        self.K = kernel.coefficients(Coefficients.of(p))
        self.air = kernel.atmosphere_form(atmosphere, p.aero)
        self.run_batch = backend.functions(atmosphere if p.aero else None).run_batch

    def __call__(self, states: np.ndarray, samples: bool = False) -> np.ndarray:
        """The states (N, 6) after the span (reflected by R on a half map); with ``samples``,
        (n_span / every + 1, N, 6) at every ``every``-th step, not reflected."""
        N = states.shape[0]
        _spend(self, N * self.n_span)
        out = np.ascontiguousarray(states, dtype=float).copy()
        n_out, dt = (self.n_span // self.every, self.sample_s) if samples else (1, self.span_s)
        kept = np.zeros((n_out + 1, N, 6) if samples else (0, N, 6))
        status = np.zeros(N, np.int64)
        fail_k, fail_h = np.zeros(N, np.int64), np.zeros(N)
        kind, ap, coef = self.air
        self.run_batch(
            out, np.repeat(self.K[None, :], N, axis=0), self.p.omega, dt, self.span_s,
            np.full(N, self.step_s), n_out, kind, ap, coef, np.zeros(N), np.zeros(N),
            status, fail_k, fail_h, kept, np.repeat(kernel.NO_REEL[None, :], N, axis=0),
        )  # fmt: skip
        if (status == kernel.OUT_OF_RANGE).any():
            h = float(fail_h[np.flatnonzero(status)[0]])
            raise NoPeriodicSolution(
                f"the motion leaves the atmosphere's range (altitude {h / 1e3:.1f} km) "
                "within one orbit"
            )
        if (status != kernel.OK).any():
            raise NoPeriodicSolution("the motion becomes non-finite within one orbit")
        return kept if samples else self._reflected(out)

    def _reflected(self, out: np.ndarray) -> np.ndarray:
        return out @ REFLECT if self.half else out  # REFLECT is diagonal: rows times R


def _monodromy(flow: _Flow, P: np.ndarray) -> np.ndarray:
    """The monodromy from the Jacobian P of the flow's map at its fixed point: P itself, or on
    a half map (R phi_(T/2)) P^2, as phi_T = (R phi_(T/2))^2 on a circular orbit."""
    return P @ P if flow.half else P


def _shoot(flow: _Flow, s: np.ndarray, fd_step: float):
    """map(s) - s and the map's Jacobian at s by central differences, 13 trajectories (the
    map: phi_T, or R phi_(T/2) on a half flow), along the state's axes. A probe that stretches
    the tether by more than FD_STRAIN_FRACTION of its static strain (a stiff tether stretches
    by 2e-8 of its length at EA = 1e10 N; a probe of 1e-5 made it go slack, which gave |mu| =
    5,920 for a stable case) is taken along and across the tether instead: across it (pitch,
    roll and their rates) at fd_step, along it at the strain's fraction."""
    strain = FD_STRAIN_FRACTION * (flow.p.stretched_length - 1.0)
    basis, steps = np.eye(6), np.full(6, fd_step)
    if strain < fd_step:
        along, across, out = _tether_axes(flow.p, s)
        axes = np.column_stack([along, across, out])
        basis = np.zeros((6, 6))
        basis[:3, :3] = basis[3:, 3:] = axes  # columns: along, across, out; their rates
        # along the tether: the position at the strain's fraction; its rate too, scaled by the
        # elastic mode's rate sqrt(Pi_s) [omega], which turns it into a stretch
        steps[0] = strain
        steps[3] = min(fd_step, strain * math.sqrt(flow.p.Pi_s))
    probes = np.repeat(s[None, :], 13, axis=0)
    for j in range(6):
        probes[1 + 2 * j] += steps[j] * basis[:, j]
        probes[2 + 2 * j] -= steps[j] * basis[:, j]
    end = flow(probes)
    M = np.empty((6, 6))
    for j in range(6):
        M[:, j] = (end[1 + 2 * j] - end[2 + 2 * j]) / (2.0 * steps[j])
    return end[0] - s, M @ basis.T  # the basis is orthonormal: its inverse is its transpose


def _tether_axes(p: SystemParams, s: np.ndarray):
    """Unit vectors along the tether, across it in the orbit plane and out of the plane, at
    t = 0 on the state s (the orbiter at (e Pi_l, 0, 0), Eq. 4)."""
    d = np.array([s[0] - p.eccentricity * p.Pi_l, s[1], s[2]])
    along = d / np.linalg.norm(d)
    across = np.array([-d[1], d[0], 0.0]) / math.hypot(d[0], d[1])
    out = np.cross(along, across)
    return along, across, out


@_bounded
def floquet(
    p: SystemParams,
    atmosphere=None,
    *,
    internal_step_s: float = DEFAULT_INTERNAL_STEP_S,
    fd_step: float = FD_STEP,
) -> Floquet:
    """The T-periodic motion of p on its own orbit and its Floquet multipliers (module
    docstring). An NRLMSIS column runs as its 1-km spline (``Column.tabulated``).
    ``internal_step_s`` [s] bounds the RK4 step (the case's elastic mode may ask
    for a shorter one, ``SystemParams.max_step_s``); ``fd_step`` [-] is the monodromy's
    central-difference step. Raises ``NoPeriodicSolution`` (with the reason) when there
    is no small periodic motion: shooting does not converge, the response tumbles (pitch past
    90 deg), the tether goes slack, or the motion leaves the atmosphere."""
    return _floquet(p, atmosphere, internal_step_s, fd_step)[0]


def _floquet(
    p: SystemParams, atmosphere, internal_step_s: float, fd_step: float, guess=None,
    frequencies: bool = True,
):  # fmt: skip
    """``floquet`` and the shooting's last Jacobian: (Floquet, (state0, J)). ``guess`` is a
    neighbouring case's (state0, J), tried first (a tether a little longer or shorter has a
    periodic motion close to this one's, in units of its length). Without ``frequencies`` the
    pairs' frequencies are NaN, not computed (a search that reads only growth rates)."""
    atmosphere = atmosphere or default_us76()
    if not kernel.supports(atmosphere) and hasattr(atmosphere, "tabulated"):
        atmosphere = atmosphere.tabulated()  # NRLMSIS at one place: its spline, for the kernel
    # shooting on the half-period map where the orbit is circular (``_Flow``), else on phi_T
    shooting = _Flow(p, atmosphere, internal_step_s, half=p.eccentricity == 0.0)
    # the whole period, for the motion's samples
    flow = _Flow(p, atmosphere, internal_step_s) if shooting.half else shooting
    s, P, it, J = _periodic(shooting, atmosphere, internal_step_s, fd_step, guess)
    M = _monodromy(shooting, P)
    mu, V = np.linalg.eig(M)
    order = np.argsort(-np.abs(mu), kind="stable")
    mu, V = mu[order], V[:, order]
    left = np.linalg.inv(V)  # row j: w_j^H with w_j^H v_k = delta_jk
    axes = _tether_axes(p, s)
    modes = tuple(MODES[int(np.argmax([abs(a @ V[:3, j]) for a in axes]))] for j in range(6))
    path = flow(s[None, :], samples=True)[:, 0, :]
    pitch, roll, tension = _angles(p, flow, path)
    if np.abs(pitch).max() >= 0.5 * math.pi:
        raise NoPeriodicSolution("the periodic motion tumbles: its pitch passes 90 deg")
    if tension.min() <= 0.0:
        raise NoPeriodicSolution("the tether goes slack on the periodic motion (tension 0)")
    f_pitch = f_elastic = math.nan
    elastic_from = "floquet"
    if frequencies:
        ref = linear_analysis(p, atmosphere)
        f_pitch = _pair_frequency(flow, s, mu, V, modes, "pitch", ref.libration.frequency_rad_s)
        mu, f_elastic, elastic_from = _elastic_unbiased(
            mu, modes, flow, ref,
            lambda: _pair_frequency(flow, s, mu, V, modes, "elastic", ref.elastic.frequency_rad_s),
        )  # fmt: skip
        order = np.argsort(-np.abs(mu), kind="stable")
        mu, V, left = mu[order], V[:, order], left[order]
        modes = tuple(modes[j] for j in order)
    fl = Floquet(
        p,
        flow.T,
        s,
        M,
        mu,
        modes,
        left,
        it,
        flow.step_s,
        0.5 * float(pitch.max() - pitch.min()),
        0.5 * float(roll.max() - roll.min()),
        float(tension.min()),
        f_pitch,
        f_elastic,
        elastic_from,
    )
    return fl, (s, J)


# the least |mu| per orbit of an elastic pair whose RK4 damping is taken out: the multipliers'
# noise is ~1e-5 (3e-6 and 5e-6 where RK4 leaves e^-18 of the mode, at EA = 1e10 N), and the
# drag damps the mode by ~2 % an orbit, so the rate is good to 1e-3 only above 0.5 (0.96 at
# EA = 1e6 N, 100 km, 500 kg: 1e-7 off the eigenvalues; 0.17 at 1e8 N)
ELASTIC_NOISE = 0.5


def _rk4_exponent(w: complex) -> complex:
    """z with RK4's amplification 1 + z + z^2/2 + z^3/6 + z^4/24 = w, near log(w) (Newton)."""
    z = cmath.log(w)
    for _ in range(50):
        R = 1 + z * (1 + z * (0.5 + z * (1 / 6 + z / 24)))
        dz = (R - w) / (1 + z * (1 + z * (0.5 + z / 6)))
        z -= dz
        if abs(dz) < 1e-15 * max(1.0, abs(z)):
            break
    return z


def _elastic_unbiased(mu, modes, flow: _Flow, ref, frequency):
    """The multipliers with RK4's own damping of the elastic pair taken out: (multipliers, the
    pair's frequency [rad/s] (``frequency()`` on this flow, else the eigenvalues'), where the
    elastic rate comes from). At the step that keeps RK4 stable (omega_el h = 0.5)
    each step damps an oscillation by |R(i omega_el h)| = 0.99989, e^-18 over an orbit of a
    stiff tether, where drag damps it by 2 %: the elastic multiplier measured the step, not
    the tether. Per step the pair's multiplier is w = |mu|^(1/n) e^(i f h) (f its frequency on
    this flow), RK4's R(z) = w gives the mode's exponent z / h, exact for a constant-
    coefficient system (the equator) and the elastic mode's fast part elsewhere. A pair lost in
    the differences' noise (|mu| < ELASTIC_NOISE) takes the eigenvalue analysis's rate (exact
    on the circular equatorial orbit; there frozen at the node otherwise)."""
    mu = np.array(mu, dtype=complex)
    js = [j for j in range(len(mu)) if modes[j] == "elastic"]
    pair = [j for j in js if mu[j].imag != 0.0]
    h, n, T = flow.step_s, flow.n, flow.T
    if len(pair) == 2 and min(abs(mu[j]) for j in pair) >= ELASTIC_NOISE:
        f = frequency()
        w = abs(mu[pair[0]]) ** (1.0 / n) * cmath.exp(1j * f * h)
        rate, source = _rk4_exponent(w).real / h, "floquet, RK4's damping taken out"
    else:
        f = ref.elastic.frequency_rad_s
        rate = ref.elastic.eigenvalue.real * flow.p.omega
        source = "eigenvalues: the step cannot resolve the elastic mode's damping"
    for j in js:
        phase = mu[j] / abs(mu[j]) if mu[j] != 0.0 else 1.0
        mu[j] = math.exp(rate * T) * phase
    return mu, f, source


def _periodic(shooting: _Flow, atmosphere, internal_step_s: float, fd_step: float, guess):
    """The periodic motion of shooting.p: (state, the map's Jacobian P there, iterations, J),
    shot from ``guess`` (a neighbour's (state, J)) where there is one and it converges, else
    from the static equilibrium, else by continuation from the equator (``_continued``)."""
    p = shooting.p
    if guess is not None:
        try:
            return _newton(shooting, guess[0], fd_step, MAX_JACOBIANS, guess[1])
        except NoPeriodicSolution:
            pass  # too far from this case's motion: as if there were no neighbour
    s0 = np.array(initial_state(p, atmosphere, 0.0)[0])  # the static equilibrium's start
    try:
        return _newton(shooting, s0, fd_step, MAX_JACOBIANS)
    except NoPeriodicSolution as direct:
        if not (p.inclination_rad or p.eccentricity):
            raise
        return _continued(p, atmosphere, internal_step_s, fd_step, direct)


def _residual(flow: _Flow, s: np.ndarray) -> np.ndarray | None:
    """map(s) - s (``_Flow``), one trajectory; None where the motion leaves the atmosphere's
    range."""
    try:
        return flow(s[None, :])[0] - s
    except NoPeriodicSolution:
        return None


def _broyden(residual, jacobian, x, A, tol: float, max_jacobians: int, length_m: float):
    """Newton on G(x) = 0 from x to max |G| <= tol with Broyden's rank-one updates of its
    Jacobian A: an iteration costs one residual (one trajectory), not a finite-difference
    Jacobian (thirteen). ``residual(x)`` is G, None where the motion leaves the atmosphere's
    range; ``jacobian(x)`` is (G, A) by finite differences, taken at the start when A is None
    and whenever a step on the secant A fails or only halves the residual less than once.
    With a fresh A the step is damped (halved until the residual falls); shooting gives up when
    even that cannot lower it, or when it would need more than ``max_jacobians``
    finite-difference Jacobians. Returns (x, A, iterations, whether A is the fresh one at x)."""
    fresh = A is None  # A is the finite-difference Jacobian at x, not a secant estimate
    if A is None:
        G, A = jacobian(x)
    else:
        G = residual(x)
        if G is None:
            raise NoPeriodicSolution("the guess leaves the atmosphere's range within one orbit")
    r_norm, it, jacobians = math.inf, 0, 1
    while jacobians <= max_jacobians:
        it += 1
        r_norm = float(np.abs(G).max())
        if not r_norm <= MAX_RESIDUAL:
            raise NoPeriodicSolution(
                f"no periodic motion near the equilibrium: after one orbit the state is "
                f"{r_norm * length_m / 1e3:.3g} km from where it started"
            )
        if r_norm <= tol:
            return x, A, it, fresh
        try:
            dx = np.linalg.solve(A, -G)
        except np.linalg.LinAlgError as exc:
            raise NoPeriodicSolution(
                "a Floquet multiplier is exactly 1: the periodic motion is not isolated"
            ) from exc
        lam, G_t = 1.0, residual(x + dx)
        if fresh:  # damped Newton: halve the step until the residual falls
            while (G_t is None or np.abs(G_t).max() >= r_norm) and lam > 1.0 / 256.0:
                lam *= 0.5
                G_t = residual(x + lam * dx)
        if G_t is None or not np.abs(G_t).max() < r_norm:
            if fresh:
                raise NoPeriodicSolution(
                    f"shooting stalls after {it} Newton iterations: no step along Newton's "
                    f"direction lowers the drift of {r_norm * length_m:.3g} m per orbit"
                )
            (G, A), fresh, jacobians = jacobian(x), True, jacobians + 1  # the secant went stale
            continue
        step = lam * dx
        x = x + step
        if fresh or np.abs(G_t).max() <= 0.5 * r_norm:
            A = A + np.outer(G_t - G - A @ step, step) / float(step @ step)  # Broyden's update
            G, fresh = G_t, False
        else:  # a slow step on a secant Jacobian: a fresh one at the new point
            (G, A), fresh, jacobians = jacobian(x), True, jacobians + 1
    raise NoPeriodicSolution(
        f"shooting did not converge in {it} Newton iterations with {max_jacobians} "
        f"monodromies (the state drifts by {r_norm * length_m:.3g} m per orbit)"
    )


def _newton(
    flow: _Flow, s: np.ndarray, fd_step: float, max_iter: int = MAX_JACOBIANS,
    J: np.ndarray | None = None,
):  # fmt: skip
    """The periodic motion from the guess s by shooting, Newton-Broyden (``_broyden``) on
    F(s) = map(s) - s (the flow's map: phi_T, or R phi_(T/2)) with Jacobian J = P - I, from
    the finite-difference P at s or from ``J`` (a neighbouring case's): (state, the
    finite-difference P at it, iterations, J), at most ``max_iter`` finite-difference Ps."""
    eye = np.eye(6)

    def jacobian(x):
        F, P = _shoot(flow, x, fd_step)
        return F, P - eye

    s, J, it, fresh = _broyden(
        lambda x: _residual(flow, x), jacobian, s, J, NEWTON_TOL, max_iter, flow.p.length_m
    )
    P = J + eye if fresh else _shoot(flow, s, fd_step)[1]  # at the periodic motion itself
    return s, P, it, J


# pseudo-arclength continuation in (state, lambda): the first step and the largest, the
# iterations that let the next step be twice as long, the steps the branch takes before
# giving up; lambda's difference step
ARC_FIRST, ARC_MAX, ARC_EASY, ARC_STEPS = 0.02, 0.2, 6, 200
ARC_TOL = 1e-6  # max |G| of a corrector [-]
ARC_MIN = 1e-4  # the shortest step: continuation stops there
# the least cosine between two successive steps: a step that turns further has left the
# branch for another one close by (where a multiplier crosses +1) or cut across a tight bend
ARC_COS = math.cos(math.radians(60.0))
D_LAMBDA = 1e-4


def _continued(p: SystemParams, atmosphere, internal_step_s, fd_step, direct):
    """The periodic motion by continuation from the circular equatorial orbit (where it is the
    equilibrium) to p's inclination and eccentricity, scaled together by lambda in [0, 1]: a
    large forced response (a polar orbit's ~30 deg) is out of Newton's reach from the static
    equilibrium, not from the motion of a slightly less inclined orbit.

    Pseudo-arclength continuation of the branch that starts at the equator's equilibrium:
    the unknowns are the state and lambda, the equations F(s, lambda) = map(s) - s = 0 (the
    half-period map on a circular orbit, ``_Flow``) and a step of given length along the
    branch's tangent (the null vector of [dF/ds, dF/dlambda]). It passes where dF/ds is nearly
    singular along the way, which stops a continuation in lambda alone (default_solar_max's
    NRLMSIS column on the polar orbit, at 7 %); it stops where the branch folds back (a light
    subsatellite on the polar orbit) and says so. The last point is solved at lambda = 1 by
    shooting alone."""
    i, e, h, L = p.inclination_rad, p.eccentricity, internal_step_s, p.length_m
    eye = np.eye(6)

    def flow(lam: float) -> _Flow:
        q = p.with_(inclination_rad=lam * i, eccentricity=lam * e)
        return _Flow(q, atmosphere, h, half=e == 0.0)

    def residual(x: np.ndarray) -> np.ndarray | None:  # x: the state and lambda
        if not 0.0 <= x[6] <= 1.0:
            return None  # no orbit there to shoot on (past p's own i and e, maybe none)
        return _residual(flow(float(x[6])), x[:6])

    def jacobian(x: np.ndarray):  # [dF/ds, dF/dlambda] by differences: 14 trajectories
        F, P = _shoot(flow(float(x[6])), x[:6], fd_step)
        d = D_LAMBDA if x[6] < D_LAMBDA else -D_LAMBDA  # within [0, 1]: orbits that exist
        F_d = residual(x + d * np.eye(7)[6])
        if F_d is None:
            raise NoPeriodicSolution("the branch leaves the atmosphere's range")
        return F, np.column_stack([P - eye, (F_d - F) / d])

    def tangent(A: np.ndarray, along: np.ndarray) -> np.ndarray:
        tn = np.linalg.svd(A)[2][-1]  # the null vector of the 6 x 7 Jacobian
        return tn if tn @ along >= 0.0 else -tn

    s0 = initial_state(p.with_(inclination_rad=0.0, eccentricity=0.0), atmosphere, 0.0)[0]
    x = np.append(s0, 0.0)
    _, A = jacobian(x)
    t = tangent(A, np.eye(7)[6])  # the branch's direction: towards lambda = 1
    ds, total = ARC_FIRST, 0
    last_chord = None  # the direction of the last step taken
    for _ in range(ARC_STEPS):
        if t[6] > 0.0 and x[6] + ds * t[6] >= 1.0:  # the step passes lambda = 1: solve there
            guess = x[:6] + (1.0 - x[6]) / t[6] * t[:6]
            try:
                s, M, it, J = _newton(flow(1.0), guess, fd_step, MAX_JACOBIANS, A[:, :6])
                return s, M, total + it, J
            except NoPeriodicSolution:
                ds *= 0.5
                continue
        x0 = x

        def augmented(y, x0=x0, t=t, ds=ds):
            G = residual(y)
            return None if G is None else np.append(G, t @ (y - x0) - ds)

        def augmented_jacobian(y, x0=x0, t=t, ds=ds):
            G, Ay = jacobian(y)
            return np.append(G, t @ (y - x0) - ds), np.vstack([Ay, t])

        try:
            x, A_aug, it, _ = _broyden(
                augmented, augmented_jacobian, x0 + ds * t, np.vstack([A, t]), ARC_TOL,
                MAX_JACOBIANS, L,
            )  # fmt: skip
        except NoPeriodicSolution:
            x, ds = x0, 0.5 * ds
            if ds < ARC_MIN:
                break
            continue
        chord = (x - x0) / np.linalg.norm(x - x0)
        if last_chord is not None and chord @ last_chord < ARC_COS:
            # the branch turned more than a step may: a shorter one, along the tangent of a
            # finite-difference Jacobian (a secant one may point off the branch)
            x, ds = x0, 0.5 * ds
            if ds < ARC_MIN:
                break
            _, A = jacobian(x)
            t = tangent(A, t)
            continue
        if x[6] < x0[6]:  # the branch folds back: this periodic motion merges with another
            x = x0
            break
        A, t, total, last_chord = A_aug[:6], tangent(A_aug[:6], t), total + it, chord
        if it <= ARC_EASY:
            ds = min(ARC_MAX, 2.0 * ds)
    raise NoPeriodicSolution(
        f"no periodic motion found near the static equilibrium: continuation from the "
        f"equatorial orbit (where the motion is at rest) stops at {100 * x[6]:.3g} % of this "
        f"orbit's inclination and eccentricity, where the forced response stops being "
        f"periodic (a fold or a resonance); shooting from the equilibrium: {direct}"
    ) from direct


def _pair_frequency(flow: _Flow, s, mu, V, modes, mode: str, near: float) -> float:
    """The angular frequency [rad/s] of the mode's complex pair (its largest), else ``near``.
    arg(mu)/T fixes it only up to multiples of omega: the deviation along the mode is
    e^(sigma t) q(t) with q T-periodic, and the frequency is Im(sigma) plus q's dominant
    harmonic, found from the mode propagated over one period (three trajectories)."""
    js = [j for j in range(len(mu)) if modes[j] == mode and mu[j].imag > 0.0]
    if not js:
        return near
    j = js[0]
    v = V[:, j] / np.abs(V[:, j]).max()
    eps = 1e-6  # small enough for the mode's linear part over one period
    path = flow(np.array([s, s + eps * v.real, s + eps * v.imag]), samples=True)
    dev = (path[:, 1, :3] - path[:, 0, :3]) + 1j * (path[:, 2, :3] - path[:, 0, :3])
    sigma = cmath.log(complex(mu[j])) / flow.T
    m = flow.n // flow.every  # samples a period
    t = flow.sample_s * np.arange(m)
    q = dev[:-1] * np.exp(-sigma * t)[:, None]
    power = (np.abs(np.fft.fft(q, axis=0)) ** 2).sum(axis=1)
    k = int(np.argmax(power))
    k = k if k <= m // 2 else k - m
    return abs(sigma.imag + k * flow.p.omega)


def _angles(p: SystemParams, flow: _Flow, path: np.ndarray):
    """Pitch [rad], roll [rad] and tension [N] along sampled states (n + 1, 6)."""
    t = p.omega * flow.sample_s * np.arange(len(path))
    out = outputs(p, t, path)
    return out["pitch_rad"], out["roll_rad"], out["tension_N"]


@_bounded
def critical_length_flown_m(
    p: SystemParams, atmosphere=None, lo_m: float = 20e3, hi_m: float | None = None,
    n_scan: int = 9,
) -> float:  # fmt: skip
    """The shortest tether length [m] at which the libration (pitch) on p's own orbit turns
    unstable for p's mass: the zero of the pitch mode's Floquet growth rate along the length
    (on the circular equatorial orbit it is the R = 0 of Eq. 12). SimulationError when the
    growth keeps one sign over [lo_m, hi_m] or the motion has no periodic solution there."""
    from scipy.optimize import brentq  # deferred: 0.6 s, only where used

    atmosphere = atmosphere or default_us76()
    hi_m = min(hi_m or p.max_length_m * 0.999, p.max_length_m * 0.999)

    solved: dict[float, tuple] = {}  # length [m] -> (growth rate, periodic motion, Jacobian)

    def g(L: float) -> float:
        L = float(L)
        if L not in solved:  # brentq asks again for the bracket's ends
            # from the two nearest lengths solved, along the line through their motions (in
            # units of the length, a motion changes little with it) and with the nearest
            # one's Jacobian: shooting from there follows the branch the scan is on
            near = sorted(solved, key=lambda k: abs(k - L))[:2]
            guess = None
            if near:
                s, J = solved[near[0]][1]
                if len(near) == 2:
                    s1 = solved[near[1]][1][0]
                    s = s + (s - s1) * (L - near[0]) / (near[0] - near[1])
                guess = (s, J)
            q = p.with_(length_m=L)
            fl, motion = _floquet(q, atmosphere, DEFAULT_INTERNAL_STEP_S, FD_STEP, guess, False)
            solved[L] = (fl.mode_growth_rate_1_s("pitch"), motion)
        return solved[L][0]

    grid = np.linspace(lo_m, hi_m, n_scan)
    prev = None
    for L in grid:
        gl = g(L)
        if prev is not None and prev[1] < 0.0 <= gl:
            return float(brentq(g, prev[0], L, xtol=1.0))
        prev = (L, gl)
    raise SimulationError(
        f"the libration's Floquet growth rate does not turn positive in length_m "
        f"[{lo_m:g}, {hi_m:g}] m for mass_kg={p.mass_kg!r} on this orbit"
    )


def deviation_growth(fl: Floquet, time_s, states) -> dict | None:
    """A run's deviation from the periodic motion once per period, against the prediction:
    the modal amplitude |w^H (s(kT) - s_p)| at t = kT (states interpolated linearly between
    output rows) and the least-squares slope of its logarithm from the second period on [1/s];
    None for a run of fewer than three periods. The periods are those of the orbit (t = kT)
    within the rows given, which may start later than t = 0 (a span of a run)."""
    time_s = np.asarray(time_s, dtype=float)
    states = np.asarray(states, dtype=float)
    k0 = math.ceil(time_s[0] / fl.period_s - 1e-9)
    n = int(time_s[-1] // fl.period_s + 1e-9) - k0
    if n < 3:
        return None
    tk = fl.period_s * np.arange(k0, k0 + n + 1)
    at = np.column_stack([np.interp(tk, time_s, states[:, j]) for j in range(6)])
    amp = fl.modal_amplitude(at - fl.state0)
    rate = float(np.polyfit(tk[1:], np.log(np.maximum(amp[1:], 1e-300)), 1)[0])
    return {
        "growth_rate_1_s": rate,
        "predicted_growth_rate_1_s": fl.growth_rate_1_s,
        "period_modal_amplitude": [float(a) for a in amp],
    }


EA_MAX_N = float(BY_NAME["ea_N"].max or math.inf)  # the stiffest tether the schema takes [N]


def _3(x: float) -> str:
    """x to three significant digits, as number_text writes it: 77000, 1.55e5, 1e12."""
    return number_text(float(f"{x:.3g}"))


@_bounded
def critical_ea_N(
    p: SystemParams, atmosphere=None, per_decade: int = 2, known: Floquet | None = None
) -> tuple[float | None, str]:
    """The tether stiffness EA [N] at which p's libration (the pitch mode) changes stability on
    p's own orbit, and the finding in words: (EA, text), or (None, text) when its growth rate
    keeps one sign over the stiffnesses scanned. From p's EA the scan goes up (an unstable
    libration) to 1e12 N, or down (a stable one) to the softest EA that keeps the subsatellite
    in the atmosphere, ``per_decade`` points a decade, continued from each neighbour as the
    critical length is; the crossing by brentq in log10 EA (to 0.2 %). The rate is the
    eigenvalues' on the circular equatorial orbit, Floquet's on any other; there the search
    first tries a bracket of +-5 % about the circular equatorial orbit's critical EA (the
    polar default's is 3 % above it), and ``known``, p's own analysis, is its first point."""
    from scipy.optimize import brentq  # deferred: 0.6 s, only where used

    atmosphere = atmosphere or default_us76()
    equatorial = p.inclination_rad == 0.0 and p.eccentricity == 0.0
    solved: dict[float, tuple] = {}  # log10 EA -> (pitch growth rate [1/s], motion)

    def g(x: float) -> float:
        x = float(x)
        if x not in solved:
            q = p.with_(ea_N=10.0**x)
            if equatorial:
                w = q.omega
                solved[x] = (linear_analysis(q, atmosphere).libration.eigenvalue.real * w, None)
            else:
                near = min(solved, key=lambda k: abs(k - x), default=None)
                guess = None if near is None else solved[near][1]
                fl, motion = _floquet(q, atmosphere, DEFAULT_INTERNAL_STEP_S, FD_STEP, guess, False)
                solved[x] = (fl.mode_growth_rate_1_s("pitch"), motion)
        return solved[x][0]

    x0 = math.log10(p.ea_N)
    if known is not None and not equatorial:
        solved[x0] = (known.mode_growth_rate_1_s("pitch"), (known.state0, None))
    unstable = g(x0) > 0.0
    step = (1.0 if unstable else -1.0) / per_decade
    a, why = x0, ""
    if not equatorial:  # the equator's answer, found by eigenvalues, as the first bracket
        flat = p.with_(inclination_rad=0.0, eccentricity=0.0)
        ea_eq = critical_ea_N(flat, atmosphere, per_decade)[0]
        if ea_eq is not None and (ea_eq > p.ea_N) == unstable:
            lo, hi = math.log10(ea_eq) - 0.02, math.log10(ea_eq) + 0.02
            try:
                if (g(lo) > 0.0) != (g(hi) > 0.0):
                    return _crossing(p, 10.0 ** float(brentq(g, lo, hi, xtol=1e-3)), unstable)
            except (NoPeriodicSolution, ParameterError):
                pass  # the scan below finds where the answers stop
    while True:
        b = a + step
        if unstable and b > math.log10(EA_MAX_N):
            b = math.log10(EA_MAX_N)
        try:
            gb = g(b)
        except ParameterError:  # softer: the subsatellite would sag out of the atmosphere
            why = f"; below {_3(10.0**a)} N the tether sags too far"
            break
        except (NoPeriodicSolution, WorkBound) as exc:
            why = f"; beyond {_3(10.0**a)} N Floquet has no answer ({exc})"
            break
        if (gb > 0.0) != unstable:
            lo, hi = (a, b) if a < b else (b, a)
            return _crossing(p, 10.0 ** float(brentq(g, lo, hi, xtol=1e-3)), unstable)
        a = b
        if unstable and a >= math.log10(EA_MAX_N):
            break
    seen = f"{_3(10.0 ** min(a, x0))} to {_3(10.0 ** max(a, x0))} N"
    if unstable:
        return None, f"the libration is unstable at every EA from {seen}: stable for no EA" + (
            f" up to {_3(EA_MAX_N)} N" if not why else ""
        ) + why
    return None, f"the libration is stable at every EA from {seen}{why}"


def _crossing(p: SystemParams, ea: float, unstable: bool) -> tuple[float, str]:
    """``critical_ea_N``'s answer for a crossing at ea [N]: (ea, the finding in words)."""
    if unstable:
        return ea, (
            f"the libration is stable for a tether stiffer than {_3(ea)} N "
            f"({ea / p.ea_N:.3g} times this tether's EA)"
        )
    return ea, (
        f"the libration is stable for any tether stiffer than {_3(ea)} N, this one "
        f"({number_text(p.ea_N)} N) included"
    )
