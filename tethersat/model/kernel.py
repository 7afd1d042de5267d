"""The one transcription of the model: the right-hand side of Eqs. (17)-(24) with the orbiter
of Eq. (4) and the reel's length, the RK4 step and the outputs, written once.

The functions below are plain Python on floats and small arrays.
``tethersat.integrate.backend`` runs them compiled (ahead of time, or numba's just-in-time
compile of this very source) or as Python, by one rule; every path of the product takes its
functions from there: simulate, the batch, the equilibrium search, Floquet and the TetherSat
FMU. No function here knows
which backend runs it, and nothing here imports numba.

Arguments: ``k`` the coefficients (``Coefficients``, or its array ``coefficients(k)``),
``(kind, air, coef)`` the atmosphere (``atmosphere_form``: no air, a cubic spline of ln(rho),
the exponential model, a density held from outside; or, run as Python only, any density
model), ``reel`` the closed form of the unstretched length (LAM ... LAM_MAX), ``orb`` the
orbiter (EQ4_ORBIT: Eq. 4; or a polynomial in time from outside, ``polynomial_orbit``).
A step that would take the subsatellite out of the model's range stops with the offending
altitude, and the caller raises the model's own error.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..constants import RHO_SEA_LEVEL_KG_M3
from ..errors import AtmosphereRangeError
from .atmosphere import Exponential, HeldDensity, SplineTable
from .frame import altitude_m, eq4_offset, eq4_velocity, per_distinct
from .params import ParamBatch, SystemParams

# The kernel's float-or-array scheme for the coefficients: floats for one trajectory, arrays
# of shape (N,) over a batch.
Num = float | np.ndarray


class Coefficients(NamedTuple):
    """The groups the kernel needs, as floats or as arrays over a batch [-] (l_u, R0 in m),
    with the combinations the kernel would otherwise recompute at every call. The field order
    is the kernel's array's (``coefficients``; the positions PI_L ... SIN2_I)."""

    Pi_l: Num
    """Pi_l = R0 / l_u [-]."""
    Pi_s: Num
    """Pi_s = EA / (m omega^2 l_u) [-]."""
    Pi_A: Num
    """Pi_A = rho_L C_D S l_u / (2 m) [-]."""
    Pi_Omega: Num
    """Pi_Omega = Omega_E / omega [-]."""
    e: Num
    """The eccentricity [-]."""
    l_u: Num
    """[m], turns x into an altitude."""
    R0: Num
    """[m]."""
    e_Pi_l: Num
    """E Pi_l: the orbiter's offset amplitude, Eq. (4)."""
    wind_y: Num
    """1 - Pi_Omega cos i, Eq. (21)."""
    wind_z: Num
    """Pi_Omega sin i, Eq. (22)."""
    sin2_i: Num
    """Sin^2 i, for the latitude under the orbit."""

    @classmethod
    def of(cls, p: SystemParams | ParamBatch) -> Coefficients:
        """The coefficients of one point (floats) or of a batch (arrays of shape (N,), each
        equal to its point's to the bit).

        Args:
            p: one parameter point, or a batch of them.

        Returns:
            Coefficients: floats for a point, arrays (N,) for a batch.
        """
        i = p.inclination_rad
        si: Num
        ci: Num
        if isinstance(i, np.ndarray):
            si, ci = per_distinct(math.sin, i), per_distinct(math.cos, i)
        else:
            si, ci = math.sin(i), math.cos(i)
        return cls(
            p.Pi_l,
            p.Pi_s,
            p.Pi_A,
            p.Pi_Omega,
            p.eccentricity,
            p.length_m,
            p.orbit_radius_m,
            p.eccentricity * p.Pi_l,
            1.0 - p.Pi_Omega * ci,
            p.Pi_Omega * si,
            si * si,
        )

    @classmethod
    def stack(cls, params) -> Coefficients:
        """The coefficients of a batch, each field an array (N,).

        Args:
            params: a ParamBatch, or a sequence of SystemParams.

        Returns:
            Coefficients: arrays of shape (N,).
        """
        return cls.of(params if isinstance(params, ParamBatch) else ParamBatch.of(params))


# positions in the kernel's coefficient array: Coefficients' field order
_FIELD = Coefficients._fields.index
PI_L, PI_S, PI_A, PI_OMEGA = _FIELD("Pi_l"), _FIELD("Pi_s"), _FIELD("Pi_A"), _FIELD("Pi_Omega")
E, L_U, R0, E_PI_L = _FIELD("e"), _FIELD("l_u"), _FIELD("R0"), _FIELD("e_Pi_l")
WIND_Y, WIND_Z, SIN2_I = _FIELD("wind_y"), _FIELD("wind_z"), _FIELD("sin2_i")

# the atmosphere's kinds (``atmosphere_form``)
NO_AIR, TABLE, EXPONENTIAL, HELD = 0, 1, 2, 3
CLIPPED = 4  # added to a kind: altitudes held inside the model's range (the equilibrium search)
PYTHON_MODEL = 8  # any other density model, its own ``delta``: on the Python backend only
# numpy integers, not Python's: numba's ahead-of-time typing takes a Python int global as a
# literal of its own type and then cannot assign another status to the same variable
OK, OUT_OF_RANGE, NON_FINITE = np.int64(0), np.int64(1), np.int64(2)
LEFT = np.int64(3)  # advance_point: the end of the step outside the altitude range
_EMPTY = np.zeros((0, 4))

LAM, RATE, GROWTH, LAM_MIN, LAM_MAX = 0, 1, 2, 3, 4  # a reel's array (tethersat.model.reel)
NO_REEL = np.array([1.0, 0.0, 0.0, 0.0, np.inf])

EQ4, POLYNOMIAL = 0.0, 1.0  # an orbiter's form: orb[0]
EQ4_ORBIT = np.zeros(1)  # the orbiter of Eq. (4)

# inlined by numba into their callers (tethersat.integrate.backend): one function a step for LLVM
_altitude = altitude_m
_eq4_offset = eq4_offset
_eq4_velocity = eq4_velocity
_prange = range  # numba's prange where the backend compiles for all cores


def coefficients(k) -> np.ndarray:
    """The kernel's array of coefficients.

    Args:
        k: Coefficients of floats, or of arrays over a batch.

    Returns:
        np.ndarray: (11,) for a point, (N, 11) for a batch.
    """
    return np.ascontiguousarray(np.array(tuple(k), dtype=float).T)


def supports(model) -> bool:
    """Whether the compiled kernel has a form for a density model.

    Args:
        model: a density model (tethersat.model.atmosphere), or None for no air.

    Returns:
        bool: True for None, a spline table, the exponential model and a held density.
    """
    return model is None or isinstance(model, (SplineTable, Exponential, HeldDensity))


def atmosphere_form(model, aero: bool = True):
    """The atmosphere as the kernel takes it.

    Args:
        model: a density model (tethersat.model.atmosphere, tethersat.model.nrlmsis, or any with the
            DensityModel protocol).
        aero: False for no air at all.

    Returns:
        tuple: (kind, air, coef): the kind (NO_AIR, TABLE, EXPONENTIAL, HELD; PYTHON_MODEL
        for a model the compiled kernel has no form for, with the model as coef), its
        parameters and its polynomial coefficients.
    """
    if not aero:
        return NO_AIR, np.zeros(1), _EMPTY
    if isinstance(model, SplineTable):
        air = np.array([model.h_min_m, model.h_max_m, 1.0 / model.dh_m, model.dh_m])
        return TABLE, air, np.ascontiguousarray(np.column_stack(model.columns))
    if isinstance(model, Exponential):
        air = np.array([model.ln_delta0, model.h0, model.H, model.h_min_m, model.h_max_m])
        return EXPONENTIAL, air, _EMPTY
    if isinstance(model, HeldDensity):
        return HELD, np.array([model.rho, model.drho, model.h_ref, RHO_SEA_LEVEL_KG_M3]), _EMPTY
    return PYTHON_MODEL, np.array([model.h_min_m, model.h_max_m]), model


def _model_delta(h, model):
    """A density model's own delta at h [m] and whether h is inside it (kernel.PYTHON_MODEL):
    on the Python backend; the compiled kernel has this as a stub it never reaches."""
    try:
        return model.delta(h), True
    except AtmosphereRangeError:
        return 0.0, False


def _delta(h, kind, air, coef):
    """rho/rho_L at altitude h [m], and whether h is inside the model (as atmosphere.py). The
    CLIPPED kinds hold the model's end values outside its range (the equilibrium search)."""
    if kind >= CLIPPED and kind != PYTHON_MODEL:
        kind -= CLIPPED
        lo, hi = (air[3], air[4]) if kind == EXPONENTIAL else (air[0], air[1])
        h = min(max(h, lo), hi)
    if kind == PYTHON_MODEL:
        return _model_delta(h, coef)
    if kind == NO_AIR:
        return 0.0 * h, True
    if kind == TABLE:
        if not (air[0] <= h <= air[1]):
            return 0.0, False
        q = (h - air[0]) * air[2]
        j = int(q)
        last = coef.shape[0] - 1
        if j > last:
            j = last
        s = (q - j) * air[3]
        return math.exp(((coef[j, 0] * s + coef[j, 1]) * s + coef[j, 2]) * s + coef[j, 3]), True
    if kind == EXPONENTIAL:
        if not (air[3] <= h <= air[4]):
            return 0.0, False
        return math.exp(air[0] - (h - air[1]) / air[2]), True
    rho = air[0] + air[1] * (h - air[2])  # HELD
    if not rho >= 0.0:
        return 0.0, False
    return rho / air[3], True


def _rhs(cos_u, sin_u, dx, dy, x, z, u, v, w, k, d, lam):
    """Eqs. (17)-(23): the accelerations (du, dv, dw) from the subsatellite's offset (dx, dy,
    z) from the orbiter, the argument of latitude's cosine and sine, the density ratio d at
    its altitude and the unstretched length lam [-] (1 without a reel): the tether pulls with
    Pi_s max(l/lam - 1, 0)."""
    l = (dx * dx + dy * dy + z * z) ** 0.5  # Eqs. (3), (20)
    stretch = l / lam - 1.0  # the strain of a tether of unstretched length lam
    eps = stretch if stretch > 0.0 else 0.0  # a slack tether pulls, it never pushes
    t_l = k[PI_S] * eps / l
    r = k[PI_L] - x
    wy = v - r * k[WIND_Y]  # Eq. (21) (Eq. 6 at i = 0)
    wz = w + r * k[WIND_Z] * cos_u  # Eq. (22)
    drag = (d * k[PI_A]) * (u * u + wy * wy + wz * wz) ** 0.5  # delta Pi_A V, Eq. (23)
    du = 2.0 * v + 3.0 * x - t_l * dx - drag * u  # Eqs. (17), (5)
    dv = -2.0 * u - t_l * dy - drag * wy  # Eq. (18)
    dw = -z - t_l * z - drag * wz  # Eq. (19)
    return du, dv, dw


def polynomial_orbit(orb, t):
    """(x_B, y_B, u) [-, -, rad] at time t [-] of an orbiter given from outside: orb =
    (POLYNOMIAL, t_ref, m, then the m coefficients of x_B, of y_B and of u in t - t_ref,
    highest power first)."""
    d = t - orb[1]
    m = int(orb[2])
    x_B = y_B = a = 0.0
    for j in range(m):  # Horner
        x_B = x_B * d + orb[3 + j]
        y_B = y_B * d + orb[3 + m + j]
        a = a * d + orb[3 + 2 * m + j]
    return x_B, y_B, a


def _deriv(t, cos_t, sin_t, x, y, z, u, v, w, k, kind, air, coef, lam, orb):
    """The state's time derivatives at time t [-] (cos_t, sin_t its cosine and sine: the two
    middle stages of a step share theirs), with ok and the altitude [m]."""
    if orb[0] == EQ4:
        x_B, y_B = _eq4_offset(k[E_PI_L], cos_t, sin_t)  # Eq. (4)
        cos_u, sin_u = cos_t, sin_t
    else:
        x_B, y_B, arg = polynomial_orbit(orb, t)
        cos_u, sin_u = math.cos(arg), math.sin(arg)
    h = _altitude(k[R0], x, k[L_U], k[SIN2_I] * (sin_u * sin_u))  # Eq. (24)
    d, ok = _delta(h, kind, air, coef)
    du, dv, dw = _rhs(cos_u, sin_u, x - x_B, y - y_B, x, z, u, v, w, k, d, lam)
    return u, v, w, du, dv, dw, ok, h


def reel_length(reel, tau):
    """The unstretched length [-] tau [-] after the start of the reel's segment: the closed
    form of l_u' = r + c l_u (a rate held over the segment, or an exponential law), held
    within [LAM_MIN, LAM_MAX]. Without a reel (r = c = 0) exactly LAM."""
    lam = reel[LAM]
    if reel[GROWTH] != 0.0:
        lam = lam * math.exp(reel[GROWTH] * tau)
    if reel[RATE] != 0.0:
        lam = lam + reel[RATE] * tau
    return min(max(lam, reel[LAM_MIN]), reel[LAM_MAX])


def rk4_point(t0, s, h, n, k, kind, air, coef, reel):
    """n RK4 steps of size h [-] from t0 [-] on the state s (six floats, updated in place)
    with Eq. (4)'s orbiter, the unstretched length following ``reel`` from t0, reel[LAM] set
    to its value at the end. Returns (status, altitude [m] where it failed); on failure s and
    reel are unchanged."""
    # the stages' cos and sin from those at t by the angle-sum formulas (one cos and one sin
    # per step instead of three of each; within a rounding of the direct values)
    trig = (math.cos(0.5 * h), math.sin(0.5 * h), math.cos(h), math.sin(h))
    return _rk4_steps(t0, s, h, n, k, kind, air, coef, trig, reel, EQ4_ORBIT)


def _rk4_steps(t0, s, h, n, k, kind, air, coef, trig, reel, orb):
    """The RK4 step, written once: rk4_point with the cos and sin of h/2 and h given (a caller
    that makes many calls of one step size takes them once) and the orbiter ``orb``."""
    x, y, z, u, v, w = s[0], s[1], s[2], s[3], s[4], s[5]
    h2 = 0.5 * h
    h6 = h / 6.0
    ch, sh, c1h, s1h = trig
    moving = reel[RATE] != 0.0 or reel[GROWTH] != 0.0
    la = lm = lb = reel[LAM]  # the length at a step's start, middle and end
    for j in range(n):
        t = t0 + j * h
        ct, st = math.cos(t), math.sin(t)
        cm, sm = ct * ch - st * sh, st * ch + ct * sh
        if moving:
            la, lm, lb = (
                reel_length(reel, j * h),
                reel_length(reel, j * h + h2),
                reel_length(reel, (j + 1) * h),
            )
        a1, a2, a3, a4, a5, a6, ok, alt = _deriv(
            t, ct, st, x, y, z, u, v, w, k, kind, air, coef, la, orb
        )
        if not ok:
            return OUT_OF_RANGE, alt
        tm = t + h2
        b1, b2, b3, b4, b5, b6, ok, alt = _deriv(
            tm, cm, sm, x + h2 * a1, y + h2 * a2, z + h2 * a3, u + h2 * a4, v + h2 * a5,
            w + h2 * a6, k, kind, air, coef, lm, orb,
        )  # fmt: skip
        if not ok:
            return OUT_OF_RANGE, alt
        c1, c2, c3, c4, c5, c6, ok, alt = _deriv(
            tm, cm, sm, x + h2 * b1, y + h2 * b2, z + h2 * b3, u + h2 * b4, v + h2 * b5,
            w + h2 * b6, k, kind, air, coef, lm, orb,
        )  # fmt: skip
        if not ok:
            return OUT_OF_RANGE, alt
        d1, d2, d3, d4, d5, d6, ok, alt = _deriv(
            t + h, ct * c1h - st * s1h, st * c1h + ct * s1h, x + h * c1, y + h * c2,
            z + h * c3, u + h * c4, v + h * c5, w + h * c6, k, kind, air, coef, lb, orb,
        )  # fmt: skip
        if not ok:
            return OUT_OF_RANGE, alt
        x = x + h6 * (a1 + 2.0 * (b1 + c1) + d1)
        y = y + h6 * (a2 + 2.0 * (b2 + c2) + d2)
        z = z + h6 * (a3 + 2.0 * (b3 + c3) + d3)
        u = u + h6 * (a4 + 2.0 * (b4 + c4) + d4)
        v = v + h6 * (a5 + 2.0 * (b5 + c5) + d5)
        w = w + h6 * (a6 + 2.0 * (b6 + c6) + d6)
    s[0], s[1], s[2], s[3], s[4], s[5] = x, y, z, u, v, w
    if moving:
        reel[LAM] = reel_length(reel, n * h)
    return OK, 0.0


def advance_point(t0, s, h, n, k, kind, air, coef, reel, orb, u_end, lo, hi, op, row):
    """Propagator.advance's step with its checks and the outputs at its end, in one call:
    n RK4 steps on s (six floats, updated in place) and reel with the orbiter ``orb``; then
    the end state checked finite and its altitude at the argument of latitude u_end [rad]
    within [lo, hi] [m]; then, with Eq. (4)'s orbiter, ``outputs_row`` at u_end into ``row``.
    ``op``: what the outputs take of the parameters (``outputs_row``). Returns (status,
    altitude [m]): OK; OUT_OF_RANGE inside the steps (the altitude there; s and reel
    unchanged); NON_FINITE; LEFT, the end outside [lo, hi] (its altitude)."""
    trig = (math.cos(0.5 * h), math.sin(0.5 * h), math.cos(h), math.sin(h))
    st, alt = _rk4_steps(t0, s, h, n, k, kind, air, coef, trig, reel, orb)
    if st != OK:
        return st, alt
    for c in range(6):
        if not math.isfinite(s[c]):
            return NON_FINITE, 0.0
    su = math.sin(u_end)
    alt = _altitude(k[R0], s[0], k[L_U], k[SIN2_I] * (su * su))
    if not (lo <= alt <= hi):
        return LEFT, alt
    if orb[0] == EQ4:
        outputs_row(u_end, s, reel[LAM], op, row)
    return OK, 0.0


def outputs_of(dx, dy, du, dv, sin_u, s, lam, op, row):
    """The outputs, written once, into ``row`` in the order of simulation.ROW_KEYS: pitch,
    roll [rad], tension [N], x, y, z [m], u, v, w [m/s], altitude [m], latitude [rad],
    unstretched length [m], length rate [m/s]; from the subsatellite's offset (dx, dy) and
    relative rates (du, dv) [-] to the orbiter, the sine of the argument of latitude, the
    state s and the unstretched length lam [-]. ``op``: e Pi_l [-], sin i [-], the reference
    length L [m], L omega [m/s], EA [N] and R0 [m] (simulation.output_terms)."""
    x, y, z, u, v, w = s[0], s[1], s[2], s[3], s[4], s[5]
    l = math.sqrt(dx * dx + dy * dy + z * z)
    sin_phi = op[1] * sin_u
    L, vL = op[2], op[3]
    q = z / l
    stretch = l / lam - 1.0
    row[0] = math.atan2(dy, dx)  # seen from the orbiter (docs/model.md)
    row[1] = math.asin(-1.0 if q < -1.0 else (1.0 if q > 1.0 else q))
    row[2] = op[4] * (stretch if stretch > 0.0 else 0.0)
    row[3], row[4], row[5] = x * L, y * L, z * L
    row[6], row[7], row[8] = u * vL, v * vL, w * vL
    row[9] = _altitude(op[5], x, L, sin_phi * sin_phi)
    row[10] = math.asin(sin_phi)
    row[11] = lam * L
    row[12] = (dx * du + dy * dv + z * w) / l * vL  # of the stretched length


def outputs_row(t, s, lam, op, row):
    """``outputs_of`` with Eq. (4)'s orbiter at time t [-]."""
    sin_u, cos_u = math.sin(t), math.cos(t)
    x_B, y_B = _eq4_offset(op[0], cos_u, sin_u)
    u_B, v_B = _eq4_velocity(op[0], cos_u, sin_u)
    outputs_of(s[0] - x_B, s[1] - y_B, s[3] - u_B, s[4] - v_B, sin_u, s, lam, op, row)


def outputs_rows(t, state_rows, lam, op, rows):
    """``outputs_row`` of every row: times t (n,) [-], states state_rows (n, 6), lengths lam
    (n,) [-], into rows (n, 13)."""
    for r in range(len(t)):
        outputs_row(t[r], state_rows[r], lam[r], op, rows[r])


def run_point(
    s, k, omega, out_step_s, duration_s, step_s, k0, rows, kind, air, coef, lo, hi, reel, rates
):
    """Output steps k0, k0 + 1, ... of one run, one row each of ``rows`` (m, 8): the time [s],
    the state after the step and the unstretched length [-]; s (six floats) and reel[LAM]
    advanced in place. ``rates`` (m, 2), or empty, is each row's (RATE, GROWTH) of the reel
    (an open-loop profile, tethersat.model.reel). Each output step is cut into RK4 steps as
    Propagator.advance cuts it (step_s: the step that resolves the tether at the shortest
    length of the run), so the run equals stepping it one output step at a time, to the bit;
    the end of each step must lie within [lo, hi] m of altitude, as there. Returns (status,
    rows done, altitude [m] where it failed); on failure s and reel are as at the start of the
    failing step."""
    h_last, trig = -1.0, (1.0, 0.0, 1.0, 0.0)
    for r in range(rows.shape[0]):
        j = k0 + r
        t0 = j * out_step_s
        dt = min(out_step_s, duration_s - t0)
        n = max(1, math.ceil(dt / step_s - 1e-9))
        b0, b1, b2, b3, b4, b5 = s[0], s[1], s[2], s[3], s[4], s[5]  # no array per step
        h = omega * dt / n
        if h != h_last:  # the trigonometry of the step, once per step size (as rk4_point)
            h_last, trig = h, (math.cos(0.5 * h), math.sin(0.5 * h), math.cos(h), math.sin(h))
        if len(rates) > 0:
            reel[RATE], reel[GROWTH] = rates[r][0], rates[r][1]
        st, alt = _rk4_steps(omega * t0, s, h, n, k, kind, air, coef, trig, reel, EQ4_ORBIT)
        if st == OK:
            for c in range(6):
                if not math.isfinite(s[c]):
                    st = NON_FINITE
        if st == OK:
            su = math.sin(omega * (t0 + dt))
            alt = _altitude(k[R0], s[0], k[L_U], k[SIN2_I] * (su * su))
            if not (lo <= alt <= hi):
                st = OUT_OF_RANGE
        if st != OK:
            s[0], s[1], s[2], s[3], s[4], s[5] = b0, b1, b2, b3, b4, b5
            return st, r, alt
        rows[r, 0] = t0 + dt
        for c in range(6):
            rows[r, 1 + c] = s[c]
        rows[r, 7] = reel[LAM]
    return OK, rows.shape[0], 0.0


def run_batch(
    states,
    K,
    omega,
    out_step_s,
    duration_s,
    steps_s,
    n_out,
    kind,
    air,
    coef,
    dz,
    dye,
    status,
    fail_k,
    fail_h,
    kept,
    reels,
):
    """Every point of the batch over the whole output grid (on all cores where the backend
    compiles it so).

    states (N, 6) [-] is advanced in place at each point's own RK4 step steps_s (N,) [s]; per
    point: dz = max |z - z(0)|, dye = max |y - y(0) - y_B| (the orbiter's Eq. 4 offset), and
    on failure its status, the output step it failed in and the altitude. ``kept``
    (n_out + 1, N, 6), or empty, receives the states on the output grid. ``reels`` (N, 5) is
    each point's reel held over the run (a constant rate or an exponential law,
    tethersat.model.reel; NO_REEL rows for fixed lengths), its LAM advanced in place. The cut of
    each output step into RK4 steps is Propagator.advance's, so each point equals its own
    one-at-a-time run."""
    N = len(states)
    keep = kept.shape[0] > 0
    for p in _prange(N):
        s = states[p].copy()
        k = K[p]
        reel = reels[p].copy()
        y0, z0 = s[1], s[2]
        if keep:
            for c in range(6):
                kept[0, p, c] = s[c]
        for j in range(n_out):
            t0 = j * out_step_s
            dt = min(out_step_s, duration_s - t0)
            n = max(1, math.ceil(dt / steps_s[p] - 1e-9))
            st, alt = rk4_point(omega * t0, s, omega * dt / n, n, k, kind, air, coef, reel)
            if st == OK:
                for c in range(6):
                    if not math.isfinite(s[c]):
                        st = NON_FINITE
            if st != OK:
                status[p], fail_k[p], fail_h[p] = st, j, alt
                break
            dz[p] = max(dz[p], abs(s[2] - z0))
            t1 = omega * (t0 + dt)
            _, y_B = _eq4_offset(k[E_PI_L], math.cos(t1), math.sin(t1))  # Eq. (4)
            dye[p] = max(dye[p], abs(s[1] - y0 - y_B))
            if keep:
                for c in range(6):
                    kept[j + 1, p, c] = s[c]
        for c in range(6):
            states[p][c] = s[c]
        reels[p][LAM] = reel[LAM]


def equilibrium_x(K, l_s, kind, air, coef, x_out, y_out, z_out, ok):
    """Each point's static equilibrium (x, y, z) [-] by bisection of x on [l_s/2, l_s]: y, z
    from Eqs. (18)-(19) at rest with Pi_s eps/l = 3. ``kind`` CLIPPED + the model for the
    search; ``ok`` false where drag exceeds the gravity gradient (no equilibrium). Once the
    bracket is two neighbouring floats the midpoint is one of them and nothing changes any
    more: the search stops there (at most 64 halvings, to the last bit)."""
    for p in _prange(len(K)):
        k = K[p]
        ls2 = l_s[p] * l_s[p]
        lo, hi = 0.5 * l_s[p], l_s[p]
        for j in range(65):
            x = lo if j == 0 else 0.5 * (lo + hi)
            _, _, _, _, dv, dw, _, _ = _deriv(
                0.0, 1.0, 0.0, x, 0.0, 0.0, 0.0, 0.0, 0.0, k, kind, air, coef, 1.0, EQ4_ORBIT
            )
            y, z = dv / 3.0, dw / 4.0
            neg = x * x + y * y + z * z - ls2 <= 0.0
            if j == 0:
                ok[p] = neg
                if not neg:
                    break
            elif x == lo or x == hi:
                break
            elif neg:
                lo = x
            else:
                hi = x
        x = 0.5 * (lo + hi)
        _, _, _, _, dv, dw, _, _ = _deriv(
            0.0, 1.0, 0.0, x, 0.0, 0.0, 0.0, 0.0, 0.0, k, kind, air, coef, 1.0, EQ4_ORBIT
        )
        x_out[p], y_out[p], z_out[p] = x, dv / 3.0, dw / 4.0


# the functions callers take from tethersat.integrate.backend (the rest are the ones these call),
# those it inlines into their callers for LLVM, and those it also compiles for all cores
PUBLIC = ("rk4_point", "advance_point", "run_point", "run_batch", "equilibrium_x", "outputs_rows")
INLINED = ("_delta", "_rhs", "_deriv", "polynomial_orbit", "reel_length", "outputs_of",
           "outputs_row")  # fmt: skip
PARALLEL = ("run_batch", "equilibrium_x")
FRAME = ("_altitude", "_eq4_offset", "_eq4_velocity")  # tethersat.model.frame's, inlined too
