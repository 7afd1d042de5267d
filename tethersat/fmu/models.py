"""The models behind the FMUs, free of any FMI library.

Each model holds the values of its table (``tethersat.fmu.tables``), calls the core, and keeps
everything that determines its future in ``get_state`` (FMU get/set/serialize state): a
state restored into a fresh instance replays bit for bit. The contract the pythonfmu glue relies
on is ``FMUModel``.

Errors: ``ParameterError`` means "refused" (a parameter or a request out
of its rule; the FMU answers fmi2Error and changes nothing); any other
``TetherSatError`` while stepping means "the physics cannot go on from
here" (fmi2Discard, the state stays at the start of the step).
"""

from __future__ import annotations

import math
from operator import itemgetter
from typing import Protocol

import numpy as np

from ..constants import PAPER_EARTH_RATE_RAD_S
from ..errors import ParameterError, PhysicalEvent, TetherSatError
from ..integrate.events import ENDED_BY
from ..integrate.outputs import ROW_KEYS
from ..integrate.propagator import Propagator
from ..integrate.simulation import initial_state
from ..model import kernel
from ..model.atmosphere import DensityModel, Exponential, default_us76
from ..model.epoch import gmst_rad, parse_epoch
from ..model.frame import (
    altitude_m,
    ground_point_at,
    orbit_rate_rad_s,
    orbiter_offset,
    orbiter_velocity,
)

# imported here, not where model 3 is built: a host that frees the FMU (and removes its unzip
# folder) and loads it again from another folder would find no late submodule of the private
# package (its __path__ names the first folder). pymsis itself loads when model 3 is built.
from ..model.nrlmsis import NRLMSIS
from ..model.params import SystemParams
from ..model.reel import (
    MAX_LENGTH,
    MIN_LENGTH,
    PHASE_NAMES,
    REEL_STATUS,
    SATURATED,
    STATUS_OF_KIND,
    Plant,
    TensionLaw,
    hold,
    saturated,
)
from ..model.schema import SYSTEM_FIELDS, TETHER_OUTPUTS, fmu_name, for_fmu
from .tables import ATMOSPHERE_VARS, ORBIT_VARS, REEL_VARS, TETHERSAT_VARS, Var, check_declared


class FMUModel(Protocol):
    """What the generic FMU glue needs of a model (in the spirit of the Reference FMUs'
    ``model.h``): the table, the values by name, and four calls."""

    spec: tuple[Var, ...]
    values: dict
    ready: bool  # initialize() has succeeded

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        """Check the parameters and compute the initial outputs; ParameterError if refused.
        The stop time [s] is the host's, when it gave one."""

    def step(self, t_s: float, dt_s: float) -> None:
        """Advance from t_s by dt_s [s]; on failure nothing changes."""

    def get_state(self) -> dict:
        """Everything that determines the future, as JSON-compatible data."""

    def set_state(self, d: dict) -> None:
        """Restore ``get_state``; raise (and change nothing) when ``d`` is not such a state."""


def validate_values(fmu: str, values: dict, inputs=()) -> None:
    """The schema's range checks of an FMU's parameters (and the named inputs), each message in
    the FMU's own variable name."""
    for p, name, causality in for_fmu(fmu):
        if p.type != "Boolean" and (causality == "parameter" or name in inputs):
            p.check(values[name], name=name)


def params_from_values(values: dict) -> SystemParams:
    """SystemParams from TetherSat FMU values (its parameters and the orbit inputs e, i); pure,
    for the FMU, scenario checks and sweeps alike. A ParameterError names the FMU's variable
    (``l_u``, not ``length_m``)."""
    validate_values("TetherSat", values, inputs=("e", "i"))
    kw: dict = {
        p.name: (bool if p.type == "Boolean" else float)(values[name])
        for p, name, _ in for_fmu("TetherSat")
        if p.name in SYSTEM_FIELDS
    }
    try:
        return SystemParams(**kw)
    except ParameterError as exc:
        if exc.name is not None and exc.name in kw:  # a rule across parameters: FMU names
            raise exc.renamed(fmu_name("TetherSat", exc.name)) from None
        raise


def check_values(fmu: str, values: dict) -> None:
    """What an FMU's initialization would refuse in these values; pure, no model made."""
    if fmu == "TetherSat":
        params_from_values(values)
    validate_values(fmu, values)


def default_values(spec) -> dict:
    """Start values of a table; outputs are NaN until the model has computed them."""
    return {v.name: math.nan if v.causality == "output" else v.start for v in spec}


def _typed(d, key: str, kind, what: str = "state"):
    """d[key] checked to be of ``kind`` (bool exactly, a finite float for float, a list, a
    dict); ParameterError naming the key otherwise: a state's payload is never trusted."""
    if not isinstance(d, dict) or key not in d:
        raise ParameterError(f"the {what} has no {key!r}")
    v = d[key]
    if kind is float:
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
    elif kind is bool:
        ok = isinstance(v, bool)
    else:
        ok = isinstance(v, kind)
    if not ok:
        raise ParameterError(f"the {what}'s {key!r} must be {kind.__name__}, got {v!r}")
    return float(v) if kind is float else v


def _finite_list(v, n: int | None, what: str) -> list[float]:
    if not (isinstance(v, list) and (n is None or len(v) == n)):
        raise ParameterError(f"{what} must be a list of {n or 'some'} numbers, got {v!r}")
    out = []
    for x in v:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise ParameterError(f"{what} must hold finite numbers, got {x!r}")
        out.append(float(x))
    return out


class _Model:
    spec: tuple[Var, ...] = ()

    def __init__(self):
        self.values = default_values(self.spec)
        self.ready = False  # initialize() has succeeded

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        raise NotImplementedError

    def step(self, t_s: float, dt_s: float) -> None:
        raise NotImplementedError

    def get_state(self) -> dict:
        return {"values": dict(self.values), "ready": self.ready}

    def set_state(self, d: dict) -> None:
        values = _typed(d, "values", dict)
        if set(values) != set(self.values):
            raise ParameterError(
                f"the state holds the variables {sorted(values)}, this model "
                f"has {sorted(self.values)}"
            )
        for v in self.spec:  # each value of its variable's type
            x = values[v.name]
            if v.causality == "output":
                continue
            good = {
                "Real": isinstance(x, (int, float)) and not isinstance(x, bool),
                "Integer": isinstance(x, int) and not isinstance(x, bool),
                "Boolean": isinstance(x, bool),
                "String": isinstance(x, str),
            }[v.type]
            if not good:
                raise ParameterError(f"the state's {v.name} must be a {v.type}, got {x!r}")
            if v.type in ("Real", "Integer"):  # and where the front lets a host set it
                check_declared(v, x, f"the state's {v.name}")
        self.values = dict(values)
        self.ready = _typed(d, "ready", bool)


# the schema's tether outputs as the FMU publishes them at every step: its variable names and
# the core's keys, in one order (made once: a property per output per step cost ~2 us)
_OUTPUT_NAMES = tuple(o.name for o in TETHER_OUTPUTS)
_OUTPUT_KEYS = tuple(o.key for o in TETHER_OUTPUTS)
# the same from the propagator's row (simulation.ROW_KEYS): the names of the row's entries the
# FMU publishes, their positions, and the one output that is not the tether state's
_ROW_NAMES = tuple(n for n, k in zip(_OUTPUT_NAMES, _OUTPUT_KEYS) if k in ROW_KEYS)
_ROW_AT = itemgetter(*(ROW_KEYS.index(k) for k in _OUTPUT_KEYS if k in ROW_KEYS))
_APPLIED = TETHER_OUTPUTS[_OUTPUT_KEYS.index("reel_rate_applied_m_s")].name

END_CODE = {kind: code for code, kind in ENDED_BY.items()}
ORBIT_SAMPLES = 4  # the communication points the orbiter's extrapolation is fitted through
ORBITER_INPUTS = ("x_B", "y_B", "arg_latitude")  # what orbit_from_inputs reads at every step


class TetherSatModel(_Model):
    """The TetherSat FMU: the nonlinear 3-D model (Eqs. 17-24 with Eq. 4) in SI.

    With ``orbit_from_inputs`` the orbiter's offset (x_B, y_B) and the argument of latitude come
    from the inputs: each is taken at every communication point (as FMI defines inputs: the
    values at the step's start) and extrapolated through the step by the polynomial through the
    last four points (cubic; linear from the value and its rate at the first step, then linear
    and quadratic through two and three points)."""

    spec = TETHERSAT_VARS

    def __init__(self):
        super().__init__()
        self.prop: Propagator | None = None
        self._applied = (0.0, 0)  # the reel rate of the last step [m/s], its reel_status
        self.samples: list[list[float]] = []  # [tau, x_B, y_B, u] [-] at communication points
        self._orbiter: tuple | None = None  # the (x_B, y_B, u) [-] of the outputs

    def params(self) -> SystemParams:
        return params_from_values(self.values)

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        """Start at the initial state of docs/model.md; the equilibrium is always found with the
        embedded US76 (the external density is not known before the first output exists). With
        orbit_from_inputs the start is placed about the orbiter the inputs give. The backend is
        the one rule of tethersat.integrate.backend (the compiled kernel wherever it loads, unless
        TETHERSAT_KERNEL says otherwise), resolved here rather than in the first step."""
        p = self.params()
        if float(self.values["min_length"]) > p.length_m:
            raise ParameterError(
                f"min_length must be at most l_u = {p.length_m!r} m (the reel cannot start "
                f"below its shortest length), got {self.values['min_length']!r}",
                name="min_length",
            )
        s0, _ = initial_state(p, default_us76(), float(self.values["dy0"]))
        self.samples = []
        if self.values["orbit_from_inputs"]:
            s0 = self._about_input_orbiter(p, s0)
            self._sample(p, start_time_s)
        h = float(self.values["internal_step"])
        self.prop = Propagator(p, s0, start_time_s, default_us76(), h)
        self.ready = True
        self._publish()

    def _about_input_orbiter(self, p: SystemParams, s0) -> tuple:
        """The docs/model.md start with the inputs' orbiter instead of Eq. (4)'s: the
        equilibrium offset from the orbiter's position, moving with its velocity."""
        v, L, vL = self.values, p.length_m, p.length_m * p.omega
        # Eq. (4) at t = 0, about which initial_state placed it
        x_B, y_B = (float(c) for c in orbiter_offset(p.eccentricity, p.Pi_l, 0.0))
        u_B, v_B = (float(c) for c in orbiter_velocity(p.eccentricity, p.Pi_l, 0.0))
        return (
            s0[0] - x_B + float(v["x_B"]) / L,
            s0[1] - y_B + float(v["y_B"]) / L,
            s0[2],
            s0[3] - u_B + float(v["u_B"]) / vL,
            s0[4] - v_B + float(v["v_B"]) / vL,
            s0[5],
        )

    def _sample(self, p: SystemParams, t_s: float) -> None:
        """The orbiter inputs at t_s as a sample [-] (one per communication point)."""
        row = [p.omega * t_s, *self._input_orbiter(p)]
        if self.samples and self.samples[-1][0] >= row[0]:  # the same point again: the latest
            self.samples[-1] = row
        else:
            self.samples = (self.samples + [row])[-ORBIT_SAMPLES:]
        if len(self.samples) > 1:  # the angle continuous across its wrap at 2 pi
            prev = self.samples[-2][3]
            self.samples[-1][3] = prev + math.remainder(row[3] - prev, 2.0 * math.pi)

    def _orbit(self, p: SystemParams) -> np.ndarray:
        """The orbiter (x_B, y_B, u) [-] through the step as the kernel's polynomial in time
        (kernel.polynomial_orbit): through the samples, or with one sample its value and rate
        (the inputs u_B, v_B and the orbit rate)."""
        v = self.values
        t_last = self.samples[-1][0]
        if len(self.samples) == 1:
            _, x0, y0, a0 = self.samples[0]
            vL = p.length_m * p.omega
            rx, ry = float(v["u_B"]) / vL, float(v["v_B"]) / vL
            coef = [[rx, x0], [ry, y0], [1.0, a0]]
        else:
            tau = [row[0] - t_last for row in self.samples]
            cols = list(zip(*(row[1:] for row in self.samples)))
            coef = [_lagrange_coefficients(tau, col) for col in cols]
        m = len(coef[0])
        return np.array([kernel.POLYNOMIAL, t_last, m, *coef[0], *coef[1], *coef[2]])

    def _input_orbiter(self, p: SystemParams) -> tuple[float, float, float]:
        v, L = self.values, p.length_m
        return float(v["x_B"]) / L, float(v["y_B"]) / L, float(v["arg_latitude"])

    def orbit_changed(self, name: str = "e") -> None:
        """The inputs e or i (or, with orbit_from_inputs, the orbiter's) were set: the outputs
        that depend on them directly (pitch, roll, tension on the orbiter's offset; altitude,
        latitude on i and the argument of latitude) follow at once, as the model description
        declares. If the new orbit breaks a rule (a tether too long for it), the outputs stay
        and the next step reports it."""
        v, prop = self.values, self.prop
        if prop is None:
            return
        changed = (v["e"], v["i"]) != (prop.params.eccentricity, prop.params.inclination_rad)
        if changed:
            try:
                prop.set_params(self.params())
            except TetherSatError:
                return
        if not v["orbit_from_inputs"]:
            if changed:
                self._publish()
            return
        # the orbiter the outputs were made with, with the component that was set replaced
        orbiter = list(self._orbiter or self._input_orbiter(prop.params))
        if name in ORBITER_INPUTS:
            j = ORBITER_INPUTS.index(name)
            orbiter[j] = self._input_orbiter(prop.params)[j]
        self._publish((orbiter[0], orbiter[1], orbiter[2]))

    def step(self, t_s: float, dt_s: float) -> None:
        v, prop = self.values, self.prop
        assert prop is not None, "step before initialize"  # the C front forbids it
        p = prop.params
        if (v["e"], v["i"]) != (p.eccentricity, p.inclination_rad):  # the orbit changed
            prop.set_params(self.params())
        if v["external_atmosphere"]:
            prop.hold_density(float(v["rho"]), float(v["drho_dh"]), float(v["altitude"]))
        orbit = None
        if v["orbit_from_inputs"]:
            kept = [list(row) for row in self.samples]
            self._sample(prop.params, t_s)
            orbit = self._orbit(prop.params)
        reel = self._reel(prop)
        try:
            prop.advance(t_s, dt_s, orbit, reel)
        except Exception as exc:
            if orbit is not None:
                self.samples = kept  # a refused step changes nothing
            if isinstance(exc, PhysicalEvent):  # the run ends here: the output says why
                v["ended_by"] = float(END_CODE[exc.kind])
            raise
        self._applied = self._applied_rate(reel, prop.lam)
        at_end = None
        if orbit is not None:
            at_end = kernel.polynomial_orbit(orbit.tolist(), prop.params.omega * prop.time_s)
        self._publish(at_end)

    def _reel(self, prop: Propagator):
        """The kernel's reel array for the next step (tethersat.model.reel.hold), None at rest: the
        input reel_rate held over the step, saturated at max_reel_rate."""
        v = self.values
        rate = float(v["reel_rate"])
        if rate == 0.0:
            return None
        reel, _ = hold(
            prop.params, prop.lam, rate, float(v["max_reel_rate"]), float(v["min_length"])
        )
        return reel

    def _applied_rate(self, reel, lam: float) -> tuple[float, int]:
        """The rate [m/s] the reel ran at (the saturated command, 0 at a length bound) and its
        reel_status code (tethersat.model.reel.REEL_STATUS)."""
        if reel is None:
            return 0.0, 0
        if lam <= reel[kernel.LAM_MIN] and reel[kernel.RATE] < 0.0:
            return 0.0, STATUS_OF_KIND[MIN_LENGTH]
        if lam >= reel[kernel.LAM_MAX] and reel[kernel.RATE] > 0.0:
            return 0.0, STATUS_OF_KIND[MAX_LENGTH]
        asked = float(self.values["reel_rate"])
        rate = saturated(asked, float(self.values["max_reel_rate"]))
        return rate, (STATUS_OF_KIND[SATURATED] if rate != asked else 0)

    def reel_changed(self) -> None:
        """reel_rate was set: reel_rate_applied and reel_status follow at once (direct
        feedthrough)."""
        if self.prop is not None:
            self._applied = self._applied_rate(self._reel(self.prop), self.prop.lam)
            self.values[_APPLIED], self.values["reel_status"] = map(float, self._applied)

    def _publish(self, orbiter=None) -> None:
        assert self.prop is not None
        v = self.values
        if orbiter is None and not v["orbit_from_inputs"]:  # Eq. (4)'s orbiter: the row
            v.update(zip(_ROW_NAMES, _ROW_AT(self.prop.outputs_row())))
            v[_APPLIED], v["reel_status"] = map(float, self._applied)
            v["ended_by"] = 0.0
            self._orbiter = None
            return
        if orbiter is None:
            orbiter = self._input_orbiter(self.prop.params)
        self._orbiter = orbiter
        rate = None
        if v["orbit_from_inputs"]:
            vL = self.prop.params.length_m * self.prop.params.omega
            rate = (float(v["u_B"]) / vL, float(v["v_B"]) / vL)
        out = self.prop.outputs(orbiter, rate)
        # the reel's and the end's, not the tether state's
        out["reel_rate_applied_m_s"], out["reel_status"] = map(float, self._applied)
        out["ended_by"] = 0.0
        v.update(zip(_OUTPUT_NAMES, map(out.__getitem__, _OUTPUT_KEYS)))

    def time_now(self) -> float | None:
        """The model's own time [s] (its propagator's), None before initialization."""
        return None if self.prop is None else self.prop.time_s

    def get_state(self) -> dict:
        d = super().get_state()
        d["prop"] = None if self.prop is None else self.prop.get_state()
        d["samples"] = [list(row) for row in self.samples]
        d["compiled"] = self.prop is not None and bool(self.prop.compiled)
        d["reel_applied"] = list(self._applied)
        return d

    def set_state(self, d: dict) -> None:
        super().set_state(d)
        self.prop = None
        self.samples = [_finite_list(row, 4, "an orbiter sample") for row in d.get("samples", [])]
        prop = d.get("prop")
        if self.ready and prop is None:  # an initialized model has its propagator
            raise ParameterError("the state says ready but holds no propagator")
        if prop is not None:
            _finite_list(_typed(prop, "state", list, "propagator"), 6, "the state vector")
            _typed(prop, "time_s", float, "propagator")
            if not 0.0 < _typed(prop, "lam", float, "propagator"):
                raise ParameterError("the state's unstretched length must be > 0")
            if prop.get("held") is not None:
                _finite_list(prop["held"], 3, "the held density")
            _typed(d, "compiled", bool)
        if d["prop"] is not None:  # rebuilt from the restored values: step, parameters, inputs
            self.prop = Propagator(  # on the path it ran on: the two agree to ~1e-13 only
                self.params(),
                d["prop"]["state"],
                d["prop"]["time_s"],
                default_us76(),
                float(self.values["internal_step"]),
                compiled=None if d.get("compiled") else False,
            )
            self.prop.set_state(d["prop"])
        applied = d.get("reel_applied", [0.0, 0])
        rate, status = _finite_list(applied, 2, "the applied reel rate and status")
        if status not in REEL_STATUS and status != 0:
            raise ParameterError(f"the state's reel status must be 0 or one of "
                                 f"{sorted(REEL_STATUS)}, got {status!r}")  # fmt: skip
        self._applied = (rate, int(status))


def _lagrange_coefficients(tau: list[float], values) -> list[float]:
    """Coefficients, highest power first, of the polynomial through (tau_j, values_j)."""
    return [
        float(c) for c in np.polyfit(np.array(tau), np.array(values, dtype=float), len(tau) - 1)
    ]


def orbit_outputs(
    R0_m: float,
    e: float,
    i_rad: float,
    t_s: float,
    raan_rad: float = 0.0,
    gmst0_rad: float = 0.0,
    earth_rate_rad_s: float = PAPER_EARTH_RATE_RAD_S,
) -> dict:
    """The Orbit FMU's outputs at time t_s [s] after the epoch: Eq. (4) in SI, the orbiter
    altitude, and the ground point of the reference point (the Earth's sidereal angle is
    gmst0_rad at the epoch, turning at earth_rate_rad_s, the parameter Omega_E)."""
    omega = orbit_rate_rad_s(R0_m)
    t = omega * t_s
    x_B, y_B = (float(c) for c in orbiter_offset(e, 1.0, t))
    u_B, v_B = (float(c) for c in orbiter_velocity(e, 1.0, t))
    sin_phi = math.sin(i_rad) * math.sin(t)
    lat, lon = ground_point_at(R0_m, i_rad, raan_rad, t_s, gmst0_rad, earth_rate_rad_s)
    return {
        "e": e,
        "i": i_rad,
        "arg_latitude": math.fmod(t, 2.0 * math.pi),
        "x_B": x_B * R0_m,
        "y_B": y_B * R0_m,
        "u_B": u_B * R0_m * omega,
        "v_B": v_B * R0_m * omega,
        "altitude": altitude_m(R0_m, x_B, R0_m, sin_phi * sin_phi),
        "latitude": lat,
        "longitude": lon,
    }


class OrbitModel(_Model):
    """The Orbit FMU: the reference orbit and the orbiter's first-order relative ellipse."""

    spec = ORBIT_VARS

    def __init__(self):
        super().__init__()
        self._gmst: tuple[str, float] | None = None  # (epoch, its sidereal angle [rad])

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        validate_values("Orbit", self.values)
        self.ready = True
        self._publish(start_time_s)

    def step(self, t_s: float, dt_s: float) -> None:
        self._publish(t_s + dt_s)

    def _publish(self, t_s: float) -> None:
        v = self.values
        if self._gmst is None or self._gmst[0] != v["epoch"]:  # parsed once per epoch
            self._gmst = (v["epoch"], gmst_rad(parse_epoch(v["epoch"])))
        gmst0 = self._gmst[1]
        v.update(
            orbit_outputs(
                float(v["R0"]),
                float(v["e0"]),
                float(v["i0"]),
                t_s,
                float(v["raan"]),
                gmst0,
                float(v["Omega_E"]),
            )
        )


def density_model(values: dict):
    """The Atmosphere FMU's density model from its values: US76 (model 1), the exponential
    model (2) or NRLMSIS 2.1 (3, a function of place and time too)."""
    v = values
    if v["model"] not in (1, 2, 3):
        raise ParameterError(
            f"model must be 1 (US76), 2 (exponential) or 3 (NRLMSIS 2.1), got {v['model']!r}"
        )
    if v["model"] == 1:
        return default_us76()
    if v["model"] == 2:
        return Exponential(float(v["rho0"]), float(v["h0"]), float(v["H"]))
    return NRLMSIS(v["epoch"], float(v["f107"]), float(v["f107a"]), float(v["ap"]))


class AtmosphereModel(_Model):
    """The Atmosphere FMU: rho(h) and drho/dh(h), direct feedthrough from the altitude input."""

    spec = ATMOSPHERE_VARS

    def __init__(self):
        super().__init__()
        self.atm: DensityModel | None = None
        self.msis = None  # model 3: a tethersat.model.nrlmsis.NRLMSIS
        self.error: str | None = None
        self.time_s = 0.0  # the time the outputs belong to [s after the epoch]
        self._at: tuple[float, ...] | None = None  # (altitude, latitude, longitude, time)

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        validate_values("Atmosphere", self.values)
        self._build()
        self.time_s = float(start_time_s)
        self.ready = True
        self.evaluate()

    def _build(self) -> None:
        model = density_model(self.values)
        self.atm, self.msis = (None, model) if isinstance(model, NRLMSIS) else (model, None)
        self._at = None

    def evaluate(self) -> None:
        """Outputs from the current inputs (and, for NRLMSIS, the time); on a bad altitude
        they become NaN and ``error`` says why (do_step then reports it)."""
        if self.atm is None and self.msis is None:
            return
        v = self.values
        h = float(v["altitude"])
        key: tuple[float, ...] = (h, float(v["latitude"]), float(v["longitude"]), self.time_s)
        if self.msis is None:
            key = key[:1]  # US76 and the exponential model depend on altitude alone
        if key == self._at:
            return
        self._at = key
        try:
            if self.msis is not None:
                v["rho"], v["drho_dh"] = self.msis.density_and_gradient_at(
                    h, key[1], key[2], key[3]
                )
            else:
                assert self.atm is not None
                v["rho"], v["drho_dh"] = self.atm.density_and_gradient(h)
            self.error = None
        except TetherSatError as exc:
            v["rho"] = v["drho_dh"] = math.nan
            self.error = str(exc)

    def step(self, t_s: float, dt_s: float) -> None:
        before = self.time_s
        self.time_s = t_s + dt_s
        self.evaluate()
        if self.error:
            self.time_s = before  # a refused step changes nothing
            raise TetherSatError(self.error)

    def get_state(self) -> dict:
        return {**super().get_state(), "time_s": self.time_s}

    def set_state(self, d: dict) -> None:
        super().set_state(d)
        self.atm, self.msis, self.error, self._at = None, None, None, None
        self.time_s = _typed(d, "time_s", float) if "time_s" in d else 0.0
        if self.ready:  # the model and its parameters as they were, then the outputs
            self._build()  # for the restored inputs and time
            self.evaluate()


MODELS: dict[str, type[_Model]] = {
    "TetherSat": TetherSatModel,
    "Orbit": OrbitModel,
    "Atmosphere": AtmosphereModel,
}


def reel_law(values: dict, tether: dict | None = None) -> TensionLaw:
    """The Reel FMU's law from its values (and a TetherSat's, for the reel's limits)."""
    t = tether or {}
    limits = {k: float(t[n]) for k, n in (("max_rate_m_s", "max_reel_rate"),
                                          ("min_length_m", "min_length")) if n in t}  # fmt: skip
    return TensionLaw(
        target_length_m=float(values["target_length"]),
        phase_rate_1_s=float(values["phase_rate"]),
        k_length=float(values["k_length"]),
        k_rate=float(values["k_rate"]),
        servo_time_s=float(values["servo_time"]),
        pitch_limit_rad=float(values["pitch_limit"]),
        control=bool(values["control"]),
        max_ramp_rate_m_s=float(values["max_ramp_rate"]),
        **limits,
    )


class ReelModel(_Model):
    """The Reel FMU: tethersat.model.reel.TensionLaw over TetherSat's outputs. The rate follows the
    inputs at once (direct feedthrough); the commanded length and the phase advance with each
    step, from the pitch at the step's end (the master steps TetherSat first)."""

    spec = REEL_VARS

    def __init__(self):
        super().__init__()
        self.law_state: dict | None = None
        self.plant: Plant | None = None  # from the fixed parameters, at initialization

    def _law(self) -> TensionLaw:
        return reel_law(self.values)

    def _plant(self) -> Plant:
        v = self.values
        return Plant(orbit_rate_rad_s(float(v["R0"])), float(v["m"]), float(v["EA"]))

    def initialize(self, start_time_s: float = 0.0, stop_time_s: float | None = None) -> None:
        validate_values("Reel", self.values)
        v = self.values
        # the law reads the orbit rate, m and EA only: no SystemParams of the input length,
        # whose rules across parameters are TetherSat's to apply (a length the Reel declares
        # and TetherSat's R0 refuses is TetherSat's error, not the Reel's)
        self.plant = self._plant()
        self.law_state = self._law().start(float(v["unstretched_length"]))
        self.ready = True
        self.evaluate()

    def evaluate(self) -> None:
        """The outputs from the state and the inputs as they are now."""
        if self.law_state is None or self.plant is None:
            return
        v = self.values
        v["reel_rate"] = self._law().rate_m_s(
            self.law_state, self.plant, float(v["tension"]),
            float(v["unstretched_length"]), float(v["length_rate"]), float(v["pitch"]),
        )  # fmt: skip
        v["commanded_length"] = float(self.law_state["l_c"])
        v["phase"] = float(self.law_state["phase"])

    def step(self, t_s: float, dt_s: float) -> None:
        assert self.law_state is not None, "step before initialize"  # the C front forbids it
        self.law_state = self._law().advance(self.law_state, dt_s, float(self.values["pitch"]))
        self.evaluate()

    def get_state(self) -> dict:
        d = super().get_state()
        d["law"] = None if self.law_state is None else dict(self.law_state)
        return d

    def set_state(self, d: dict) -> None:
        super().set_state(d)
        law = d.get("law")
        if law is None:
            if self.ready:
                raise ParameterError("the state says ready but holds no controller state")
            self.law_state = None
            return
        phase = law.get("phase") if isinstance(law, dict) else None
        if phase not in PHASE_NAMES or isinstance(phase, bool):
            raise ParameterError(f"the state's controller phase must be one of "
                                 f"{sorted(PHASE_NAMES)}, got {phase!r}")  # fmt: skip
        l_c = _typed(law, "l_c", float, "controller state")
        if not l_c > 0.0:
            raise ParameterError(f"the state's commanded length must be > 0, got {l_c!r}")
        validate_values("Reel", self.values)  # the fixed parameters the plant is made of
        self.law_state = {"l_c": l_c, "phase": int(phase)}
        self.plant = self._plant()
