"""The compiled kernel: RK4 on the 3-D equations of motion (Eqs. 17-24 with the orbiter offset
of Eq. 4), for one trajectory and for a batch of them in parallel.

The functions below are plain Python on floats and small arrays, written once. With numba
installed (a dependency of tethersat) ``load`` compiles them, cached on disk in the user's
cache folder (the compile, ~6.5 s, is paid once per kernel source); without it the very same
source runs as Python. Which runs take it is one rule (``BACKEND``, ``use_compiled``):
wherever numba works, unless TETHERSAT_KERNEL says otherwise. The arithmetic follows
``tethersat.dynamics.derivatives`` operation for operation, with no fast-math reordering,
except that a step's later stages take cos and sin from the angle-sum formulas: the compiled,
the pure and the numpy paths agree to rounding (tests/test_kernel.py).

An atmosphere enters as ``(kind, ap, coef)`` (``atmosphere_form``): no air, a cubic spline
of ln(rho) (US76, an NRLMSIS column's), the exponential model, or a density held from outside.
A step that would take the subsatellite out of the model's range stops with the offending
altitude, and the caller raises the model's own error.
"""

from __future__ import annotations

import hashlib
import math
import os
import types
from importlib.machinery import EXTENSION_SUFFIXES
from importlib.util import find_spec, module_from_spec, spec_from_file_location
from pathlib import Path

import numpy as np

from .atmosphere import Exponential, HeldDensity, SplineTable
from .constants import RHO_SEA_LEVEL_KG_M3
from .dynamics import Coefficients
from .errors import ParameterError, SimulationError
from .frame import altitude_m

# The one backend rule, for simulate, the batch, Floquet and the TetherSat FMU alike, and never
# depending on what the process did before: TETHERSAT_KERNEL = auto (the default: the compiled
# kernel wherever it works here), compiled (the compiled kernel, an error where it cannot load),
# jit (numba's just-in-time compile only, never the ahead-of-time module) or python (this
# module's source run as Python). The compiled kernel is the ahead-of-time module where
# `tethersat build` made one for these sources and this interpreter (``aot_path``: 0.8 MB,
# no numba in the process), else numba's just-in-time compile of the same source; both give
# the same bits (tests/test_kernel.py). simulate_batch's points and equilibrium searches of
# more than PARALLEL_POINTS points run on all cores (numba's parallel compile, imported then:
# ``parallel``); Floquet's few trajectories on one. Exceptions, the same in every process: a density
# model the kernel has no form for (``supports``) and an orbiter from outside (TetherSat's
# orbit_from_inputs) run as Python. numba is imported on first use (``load``), not with this
# module; its cache is in the user's cache folder, keyed by the kernel's source
# (``_cache_folder``), so an FMU's every extraction loads what the first compiled.
BACKENDS = ("auto", "compiled", "jit", "python")
BACKEND = os.environ.get("TETHERSAT_KERNEL", "auto").strip().lower() or "auto"
_prange = range
_altitude = altitude_m
# the functions callers take from this module (the rest are the ones these call) and the
# ahead-of-time module's name (tethersat.aot builds it with these exported)
PUBLIC = ("rk4_point", "advance_point", "run_point", "run_batch", "equilibrium_x")
AOT_MODULE = "_tethersat_kernel"
_INLINED = ("_delta", "_deriv", "reel_length", "outputs_row")  # into their callers, for LLVM
_PARALLEL = ("run_batch", "equilibrium_x")  # also on all cores (``parallel``)


NO_AIR, TABLE, EXPONENTIAL, HELD = 0, 1, 2, 3
CLIPPED = 4  # added to TABLE or EXPONENTIAL: altitudes held inside the model's range
# numpy integers, not Python's: numba's ahead-of-time typing takes a Python int global as a
# literal of its own type and then cannot assign another status to the same variable
OK, OUT_OF_RANGE, NON_FINITE = np.int64(0), np.int64(1), np.int64(2)
LEFT = np.int64(3)  # advance_point: the end of the step outside the altitude range
_EMPTY = np.zeros((0, 4))

# positions in the kernel's coefficient array: tethersat.dynamics.Coefficients' field order
_FIELD = Coefficients._fields.index
PI_L, PI_S, PI_A, PI_OMEGA = _FIELD("Pi_l"), _FIELD("Pi_s"), _FIELD("Pi_A"), _FIELD("Pi_Omega")
E, L_U, R0, E_PI_L = _FIELD("e"), _FIELD("l_u"), _FIELD("R0"), _FIELD("e_Pi_l")
WIND_Y, WIND_Z, SIN2_I = _FIELD("wind_y"), _FIELD("wind_z"), _FIELD("sin2_i")


def coefficients(k) -> np.ndarray:
    """A Coefficients (floats) as the kernel's array, or a batch's (arrays) as (N, 11)."""
    return np.ascontiguousarray(np.array(tuple(k), dtype=float).T)


def supports(model) -> bool:
    """Whether the kernel has a form for this density model (else the pure paths run)."""

    return isinstance(model, (SplineTable, Exponential, HeldDensity))


def atmosphere_form(model, aero: bool = True):
    """(kind, ap, coef) of a density model (tethersat.atmosphere) for the kernel."""

    if not aero:
        return NO_AIR, np.zeros(1), _EMPTY
    if isinstance(model, SplineTable):
        ap = np.array([model.h_min_m, model.h_max_m, model._inv_dh, model._dh])
        return TABLE, ap, np.ascontiguousarray(np.column_stack(model._cols))
    if isinstance(model, Exponential):
        return (
            EXPONENTIAL,
            np.array([model._ln_delta0, model.h0, model.H, model.h_min_m, model.h_max_m]),
            _EMPTY,
        )
    if isinstance(model, HeldDensity):
        return HELD, np.array([model.rho, model.drho, model.h_ref, RHO_SEA_LEVEL_KG_M3]), _EMPTY
    raise TypeError(f"no kernel form for the atmosphere {type(model).__name__}")


def _delta(h, kind, ap, coef):
    """rho/rho_L at altitude h [m], and whether h is inside the model (as atmosphere.py). The
    CLIPPED kinds hold the model's end values outside its range (the equilibrium search)."""
    if kind >= CLIPPED:
        kind -= CLIPPED
        lo, hi = (ap[0], ap[1]) if kind == TABLE else (ap[3], ap[4])
        h = min(max(h, lo), hi)
    if kind == NO_AIR:
        return 0.0 * h, True
    if kind == TABLE:
        if not (ap[0] <= h <= ap[1]):
            return 0.0, False
        q = (h - ap[0]) * ap[2]
        j = int(q)
        last = coef.shape[0] - 1
        if j > last:
            j = last
        s = (q - j) * ap[3]
        return math.exp(((coef[j, 0] * s + coef[j, 1]) * s + coef[j, 2]) * s + coef[j, 3]), True
    if kind == EXPONENTIAL:
        if not (ap[3] <= h <= ap[4]):
            return 0.0, False
        return math.exp(ap[0] - (h - ap[1]) / ap[2]), True
    rho = ap[0] + ap[1] * (h - ap[2])  # HELD
    if not rho >= 0.0:
        return 0.0, False
    return rho / ap[3], True


def _deriv(cos_t, sin_t, x, y, z, u, v, w, k, kind, ap, coef, lam):
    """Eqs. (17)-(24) at the time t with cos_t, sin_t = cos(t), sin(t) (the two middle stages
    of a step share theirs), as tethersat.dynamics.derivatives, with the unstretched length
    lam (units of the reference length; 1 without a reel); also ok and the altitude [m]."""
    dx = x - k[E_PI_L] * cos_t  # Eq. (4)
    dy = y + k[E_PI_L] * (2.0 * sin_t)
    l = (dx * dx + dy * dy + z * z) ** 0.5  # Eqs. (3), (20)
    stretch = l / lam - 1.0  # the strain of a tether of unstretched length lam
    eps = stretch if stretch > 0.0 else 0.0  # a slack tether pulls, it never pushes
    t_l = k[PI_S] * eps / l
    r = k[PI_L] - x
    h = _altitude(k[R0], x, k[L_U], k[SIN2_I] * (sin_t * sin_t))  # Eq. (24)
    d, ok = _delta(h, kind, ap, coef)
    wy = v - r * k[WIND_Y]  # Eq. (21)
    wz = w + r * k[WIND_Z] * cos_t  # Eq. (22)
    drag = (d * k[PI_A]) * (u * u + wy * wy + wz * wz) ** 0.5  # Eq. (23)
    du = 2.0 * v + 3.0 * x - t_l * dx - drag * u  # Eqs. (17), (5)
    dv = -2.0 * u - t_l * dy - drag * wy  # Eq. (18)
    dw = -z - t_l * z - drag * wz  # Eq. (19)
    return u, v, w, du, dv, dw, ok, h


LAM, RATE, GROWTH, LAM_MIN, LAM_MAX = 0, 1, 2, 3, 4  # a reel's array (tethersat.reel)
NO_REEL = np.array([1.0, 0.0, 0.0, 0.0, np.inf])


def reel_length(reel, tau):
    """The unstretched length tau [-] after the start of the reel's segment: the closed form
    of l_u' = r + c l_u (a rate held over the segment, or an exponential law), held within
    [LAM_MIN, LAM_MAX]. Without a reel (r = c = 0) exactly LAM."""
    lam = reel[LAM]
    if reel[GROWTH] != 0.0:
        lam = lam * math.exp(reel[GROWTH] * tau)
    if reel[RATE] != 0.0:
        lam = lam + reel[RATE] * tau
    return min(max(lam, reel[LAM_MIN]), reel[LAM_MAX])


def rk4_point(t0, s, h, n, k, kind, ap, coef, reel):
    """n RK4 steps of size h [-] from t0 [-] on the state s (six floats, updated in place),
    the unstretched length following ``reel`` (an array LAM, RATE, GROWTH, LAM_MIN, LAM_MAX
    [-]; NO_REEL for a fixed length) from t0, reel[LAM] set to its value at the end. Returns
    (status, altitude [m] where it failed); on failure s and reel are unchanged."""
    # the stages' cos and sin from those at t by the angle-sum formulas (one cos and one sin
    # per step instead of three of each; within a rounding of the direct values)
    trig = (math.cos(0.5 * h), math.sin(0.5 * h), math.cos(h), math.sin(h))
    return _rk4_steps(t0, s, h, n, k, kind, ap, coef, trig, reel)


def _rk4_steps(t0, s, h, n, k, kind, ap, coef, trig, reel):
    """rk4_point with the cos and sin of h/2 and h given: a caller that makes many calls of
    one step size (run_point) takes them once."""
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
        a1, a2, a3, a4, a5, a6, ok, alt = _deriv(ct, st, x, y, z, u, v, w, k, kind, ap, coef, la)
        if not ok:
            return OUT_OF_RANGE, alt
        b1, b2, b3, b4, b5, b6, ok, alt = _deriv(
            cm,
            sm,
            x + h2 * a1,
            y + h2 * a2,
            z + h2 * a3,
            u + h2 * a4,
            v + h2 * a5,
            w + h2 * a6,
            k,
            kind,
            ap,
            coef,
            lm,
        )
        if not ok:
            return OUT_OF_RANGE, alt
        c1, c2, c3, c4, c5, c6, ok, alt = _deriv(
            cm,
            sm,
            x + h2 * b1,
            y + h2 * b2,
            z + h2 * b3,
            u + h2 * b4,
            v + h2 * b5,
            w + h2 * b6,
            k,
            kind,
            ap,
            coef,
            lm,
        )
        if not ok:
            return OUT_OF_RANGE, alt
        d1, d2, d3, d4, d5, d6, ok, alt = _deriv(
            ct * c1h - st * s1h,
            st * c1h + ct * s1h,
            x + h * c1,
            y + h * c2,
            z + h * c3,
            u + h * c4,
            v + h * c5,
            w + h * c6,
            k,
            kind,
            ap,
            coef,
            lb,
        )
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


def advance_point(t0, s, h, n, k, kind, ap, coef, reel, u_end, lo, hi, op, row):
    """Propagator.advance's compiled step with its checks and the outputs at its end, in one
    call: rk4_point's n steps on s (six floats, updated in place) and reel; then the end state
    checked finite and its altitude at the argument of latitude u_end [rad] within [lo, hi]
    [m]; then ``outputs_row`` at u_end into ``row``. ``op``: what the outputs take of the
    parameters (``outputs_row``). Returns (status, altitude [m]): OK; OUT_OF_RANGE inside the
    steps (the altitude there; s and reel unchanged); NON_FINITE; LEFT, the end outside
    [lo, hi] (its altitude)."""
    st, alt = rk4_point(t0, s, h, n, k, kind, ap, coef, reel)
    if st != OK:
        return st, alt
    for c in range(6):
        if not math.isfinite(s[c]):
            return NON_FINITE, 0.0
    su = math.sin(u_end)
    alt = _altitude(k[R0], s[0], k[L_U], k[SIN2_I] * (su * su))
    if not (lo <= alt <= hi):
        return LEFT, alt
    outputs_row(u_end, s, reel[LAM], op, row)
    return OK, 0.0


def outputs_row(t, s, lam, op, row):
    """tethersat.simulation.outputs with Eq. (4)'s orbiter at time t [-] for the state s and
    the unstretched length lam [-], operation for operation, into ``row`` in the order of
    simulation.ROW_KEYS: pitch, roll [rad], tension [N], x, y, z [m], u, v, w [m/s], altitude
    [m], latitude [rad], unstretched length [m], length rate [m/s]. ``op``: e Pi_l [-],
    sin i [-], the reference length L [m], L omega [m/s], EA [N] and R0 [m]
    (simulation.output_terms)."""
    x, y, z, u, v, w = s[0], s[1], s[2], s[3], s[4], s[5]
    eP, sin_u, cos_u = op[0], math.sin(t), math.cos(t)
    dx = x - eP * cos_u  # Eq. (4)
    dy = y + 2.0 * eP * sin_u
    du, dv = u + eP * sin_u, v + 2.0 * eP * cos_u  # minus Eq. (4)'s rates
    l = math.sqrt(dx * dx + dy * dy + z * z)
    sin_phi = op[1] * sin_u
    L, vL = op[2], op[3]
    q = z / l
    stretch = l / lam - 1.0
    row[0] = math.atan2(dy, dx)
    row[1] = math.asin(-1.0 if q < -1.0 else (1.0 if q > 1.0 else q))
    row[2] = op[4] * (stretch if stretch > 0.0 else 0.0)
    row[3], row[4], row[5] = x * L, y * L, z * L
    row[6], row[7], row[8] = u * vL, v * vL, w * vL
    row[9] = _altitude(op[5], x, L, sin_phi * sin_phi)
    row[10] = math.asin(sin_phi)
    row[11] = lam * L
    row[12] = (dx * du + dy * dv + z * w) / l * vL


def run_point(
    s, k, omega, out_step_s, duration_s, step_s, k0, rows, kind, ap, coef, lo, hi, reel, rates
):
    """Output steps k0, k0 + 1, ... of one run, one row each of ``rows`` (m, 8): the time [s],
    the state after the step and the unstretched length [-]; s (six floats) and reel[LAM]
    advanced in place. ``rates`` (m, 2), or empty, is each row's (RATE, GROWTH) of the reel
    (an open-loop profile, tethersat.reel). Each output step is cut into RK4 steps as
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
        if rates.shape[0] > 0:
            reel[RATE], reel[GROWTH] = rates[r, 0], rates[r, 1]
        st, alt = _rk4_steps(omega * t0, s, h, n, k, kind, ap, coef, trig, reel)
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
        rows[r, 1:7] = s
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
    ap,
    coef,
    dz,
    dye,
    status,
    fail_k,
    fail_h,
    kept,
    reels,
):
    """Every point of the batch over the whole output grid (on all cores: ``parallel``).

    states (N, 6) [-] is advanced in place at each point's own RK4 step steps_s (N,) [s]; per
    point: dz = max |z - z(0)|, dye = max
    |y - y(0) - y_B| (the orbiter's Eq. 4 offset), and on failure its status, the output
    step it failed in and the altitude. ``kept`` (n_out + 1, N, 6), or empty, receives the
    states on the output grid. ``reels`` (N, 5) is each point's reel held over the run (a
    constant rate or an exponential law, tethersat.reel; NO_REEL rows for fixed lengths), its
    LAM advanced in place. The cut of each output
    step into RK4 steps is Propagator.advance's, so each point equals its own one-at-a-time
    run."""
    N = states.shape[0]
    keep = kept.shape[0] > 0
    for p in _prange(N):
        s = states[p].copy()
        k = K[p]
        reel = reels[p].copy()
        y0, z0 = s[1], s[2]
        if keep:
            kept[0, p, :] = s
        for j in range(n_out):
            t0 = j * out_step_s
            dt = min(out_step_s, duration_s - t0)
            n = max(1, math.ceil(dt / steps_s[p] - 1e-9))
            st, alt = rk4_point(omega * t0, s, omega * dt / n, n, k, kind, ap, coef, reel)
            if st == OK:
                for c in range(6):
                    if not math.isfinite(s[c]):
                        st = NON_FINITE
            if st != OK:
                status[p], fail_k[p], fail_h[p] = st, j, alt
                break
            dz[p] = max(dz[p], abs(s[2] - z0))
            y_B = -2.0 * k[E_PI_L] * math.sin(omega * (t0 + dt))  # Eq. (4)
            dye[p] = max(dye[p], abs(s[1] - y0 - y_B))
            if keep:
                kept[j + 1, p, :] = s
        states[p] = s
        reels[p] = reel


def equilibrium_x(K, l_s, kind, ap, coef, x_out, ok):
    """x [-] of each point's static equilibrium by bisection on [l_s/2, l_s], as
    tethersat.stability.equilibria (the same halvings, 64 of them, to the last bit): y, z
    from Eqs. (18)-(19) at rest with Pi_s eps/l = 3. ``kind`` CLIPPED + the model for the
    search; ``ok`` false where drag exceeds the gravity gradient (no equilibrium). Once the
    bracket is two neighbouring floats the midpoint is one of them and nothing changes any more:
    the search stops there, with the numpy path's result to the bit."""
    for p in _prange(K.shape[0]):
        k = K[p]
        ls2 = l_s[p] * l_s[p]
        lo, hi = 0.5 * l_s[p], l_s[p]
        for j in range(65):
            x = lo if j == 0 else 0.5 * (lo + hi)
            _, _, _, _, dv, dw, _, _ = _deriv(
                1.0, 0.0, x, 0.0, 0.0, 0.0, 0.0, 0.0, k, kind, ap, coef, 1.0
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
        x_out[p] = 0.5 * (lo + hi)


def check_backend() -> str:
    """TETHERSAT_KERNEL as given, checked: ParameterError naming it when it is none of
    BACKENDS (the CLI checks it before anything is written)."""
    if BACKEND not in BACKENDS:
        raise ParameterError(
            f"TETHERSAT_KERNEL must be one of {', '.join(BACKENDS)}, got {BACKEND!r}",
            name="TETHERSAT_KERNEL",
        )
    return BACKEND


def use_compiled(model=None) -> bool:
    """The backend rule (above): whether a run in the density model ``model`` (None: no air
    or a held one) steps on the compiled kernel. Loads it when it does."""
    check_backend()
    if not COMPILED or (model is not None and not supports(model)):
        return False
    if load():
        return True
    if BACKEND in ("compiled", "jit"):
        raise SimulationError(
            f"TETHERSAT_KERNEL={BACKEND}, but the compiled kernel cannot load here (numba "
            + ("is not installed" if find_spec("numba") is None else "failed to compile it")
            + "): install numba, or set TETHERSAT_KERNEL=python or auto"
        )
    return False


def load() -> bool:
    """Load the compiled kernel once per process: the ahead-of-time module where one is built
    for these sources and this interpreter (not with TETHERSAT_KERNEL=jit), else numba's
    compile (from its cache on disk); True when the public functions of this module (PUBLIC)
    are now compiled ones. Where neither works here (numba not installed, no cache folder it
    can write, a failed compile), False and the pure ones stay."""
    global _loaded
    if not COMPILED or _failed:
        return False
    if not _loaded:
        compiled = None if BACKEND == "jit" else _ahead_of_time()
        if compiled is None:
            ns = _jit()
            if ns is None:
                _fail()
                return False
            compiled = {name: ns[name] for name in PUBLIC}
        globals().update(compiled)
        _loaded = True
    return True


def parallel(name: str):
    """The public function ``name`` on all cores (numba's parallel compile, which imports
    numba), for many points (a sweep's batch, a map's equilibria): the same bits as ``name``,
    point by point. The loaded one where numba's compile cannot load (the ahead-of-time
    module is serial)."""
    ns = _jit() if load() else None
    return globals()[name] if ns is None else ns[f"{name}_parallel"]


def _ahead_of_time() -> dict | None:
    """PUBLIC from the ahead-of-time module (``aot_path``), or None where there is none for
    this interpreter or it does not import (built for another numpy, a damaged file)."""
    path = aot_path()
    if not os.path.isfile(path):
        return None
    try:
        spec = spec_from_file_location(AOT_MODULE, path)
        if spec is None or spec.loader is None:
            return None
        mod = module_from_spec(spec)
        spec.loader.exec_module(mod)
        return {name: getattr(mod, name) for name in PUBLIC}
    except Exception:  # numba's JIT then, or the pure functions
        return None


def aot_path() -> str:
    """Where `tethersat build` puts the ahead-of-time module of these sources for this
    interpreter: in the kernel's cache folder (``_cache_folder``), a subfolder per numpy major
    version (the module is built against numpy's C API), named with this interpreter's
    extension suffix (cpython-311-x86_64-linux-gnu), so another Python never finds it."""
    folder = os.path.join(_cache_folder(), f"aot-numpy{np.__version__.partition('.')[0]}")
    return os.path.join(folder, AOT_MODULE + EXTENSION_SUFFIXES[0])


def _cache_folder() -> str:
    """numba's cache for this kernel: the user's cache folder (XDG_CACHE_HOME or ~/.cache), a
    subfolder named by the SHA-256 of the sources the compiled code is made of (this module,
    tethersat.frame's altitude, tethersat.dynamics's coefficient order): every copy of the same
    sources (the installed package, each extraction of an FMU) shares it, and a changed source
    gets a new one."""

    here = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for name in ("kernel.py", "frame.py", "dynamics.py"):
        digest.update((here / name).read_bytes())
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(root, "tethersat", "numba", f"kernel-{digest.hexdigest()[:20]}")


def _register_locator(folder: str) -> None:
    """numba's cache for this module's functions (and frame's inlined altitude) in ``folder``
    (a subfolder per package) rather than next to the source: numba looks for a cache through
    its list of locator classes, and this one goes first (numba.core.caching, stable since
    numba 0.47; where it cannot be registered, numba caches next to the source as before)."""
    from numba.core import caching  # deferred: numba's, as above

    here = os.path.dirname(os.path.abspath(__file__))
    ours = {os.path.join(here, "kernel.py"), os.path.join(here, "frame.py")}

    class _Locator(caching._CacheLocator):
        def __init__(self, py_func, py_file):
            self._lineno = py_func.__code__.co_firstlineno
            self._file = os.path.basename(py_file)
            # one subfolder per package: the cached code names its module (tethersat, or an
            # FMU's private copy, the same in each of its extractions)
            self._path = os.path.join(folder, py_func.__module__.partition(".")[0])

        def get_cache_path(self):
            return self._path

        def get_source_stamp(self):
            return os.path.basename(folder)  # the sources' hash names the folder

        def get_disambiguator(self):
            return f"{self._file}-{self._lineno}"

        @classmethod
        def from_function(cls, py_func, py_file):
            return cls(py_func, py_file) if os.path.abspath(py_file) in ours else None

    # first in numba's list; each copy's locator (the installed package's, an FMU's) claims
    # only its own files, so the others stay
    impl = caching.CacheImpl
    impl._locator_classes = [_Locator, *impl._locator_classes]


def _jit() -> dict | None:
    """numba's compile of this module's functions, once per process: a namespace of its own
    (a copy of this module's, the functions rebound to it), so that the compiled functions
    call one another while this module's stay what ``load`` made them; PUBLIC and
    ``<name>_parallel`` (run_batch, equilibrium_x on all cores). None where numba cannot work
    here. Cached on disk; uncached where numba finds no folder for its cache (an FMU's frozen
    copy whose extraction folder a host removed and loaded again from another)."""
    global _jitted
    if _jitted is None and not _failed:
        for cache in (True, False):
            try:
                _jitted = _jit_namespace(cache)
                break
            except Exception:  # numba missing or unusable here
                continue
    return _jitted


def _jit_namespace(cache: bool) -> dict:
    import numba  # deferred: 0.3 s and ~130 MB, and the other backends run without it

    global _located
    if cache and not _located:
        try:
            _register_locator(_cache_folder())
            _located = True
        except Exception:  # an older numba: its own cache next to the source
            pass

    # error_model numpy: no zero-division checks; inline: one function per RK4 step for LLVM
    # (measured 472 -> 325 ns per step, the C limit 280)
    jit = numba.njit(cache=cache, nogil=True, error_model="numpy")
    inline = numba.njit(cache=cache, nogil=True, error_model="numpy", inline="always")
    parallel = numba.njit(cache=cache, nogil=True, parallel=True, error_model="numpy")
    ns = dict(_SOURCE)

    def own(name):  # the pure function, its globals this namespace
        f = _SOURCE[name]
        return types.FunctionType(f.__code__, ns, f.__name__, f.__defaults__, f.__closure__)

    ns.update(_altitude=inline(altitude_m), _prange=numba.prange)
    ns.update({name: inline(own(name)) for name in _INLINED})
    ns.update({name: jit(own(name)) for name in ("_rk4_steps", *PUBLIC)})
    ns.update({f"{name}_parallel": parallel(own(name)) for name in _PARALLEL})
    return ns


def warm_up() -> bool:
    """Compile rk4_point now (a call of no steps) rather than in the first step that needs it;
    False, and the pure functions back, if the compile fails here."""
    if not load():
        return False
    try:
        rk4_point(0.0, np.zeros(6), 0.0, 0, np.zeros(len(Coefficients._fields)), HELD,
                  np.zeros(4), _EMPTY, NO_REEL.copy())  # fmt: skip
    except Exception:
        globals().update(_PURE)
        _fail()
        return False
    return True


def _fail() -> None:
    global _failed, _loaded
    _failed, _loaded = True, False


_SOURCE = dict(globals())  # this module's functions as written: the pure backend and numba's
_PURE = {name: _SOURCE[name] for name in PUBLIC}  # restored if a compiled call fails
_jitted: dict | None = None
_failed = False
_located = False  # this module's cache locator is registered with numba
PARALLEL_POINTS = 1000  # points above which the equilibrium search runs on all cores
# a compiled kernel may load: numba, or an ahead-of-time module (that needs no numba)
COMPILED = BACKEND != "python" and (
    find_spec("numba") is not None or (BACKEND != "jit" and os.path.isfile(aot_path()))
)
_loaded = False


def loaded() -> bool:
    """Whether this process has loaded the compiled kernel already (then it costs nothing)."""
    return _loaded
