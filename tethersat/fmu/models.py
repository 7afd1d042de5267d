"""The models behind the FMUs, free of any FMI library.

Each model holds the values of its table (:mod:`tethersat.fmu.tables`), calls the core, and keeps
everything that determines its future in :meth:`get_state` (FMU get/set/serialize state): a
state restored into a fresh instance replays bit for bit. The contract the pythonfmu glue relies
on is :class:`FMUModel`.

Errors: :class:`~tethersat.errors.ParameterError` means "refused" (a parameter or a request out
of its rule; the FMU answers fmi2Error and changes nothing); any other
:class:`~tethersat.errors.TetherSatError` while stepping means "the physics cannot go on from
here" (fmi2Discard, the state stays at the start of the step).
"""

from __future__ import annotations

import math
from typing import Protocol

from ..atmosphere import DensityModel, Exponential, default_us76
from ..constants import EARTH_ROTATION_RAD_S
from ..epoch import gmst_rad, parse_epoch
from ..errors import ParameterError, TetherSatError
from ..frame import altitude_m, ground_point, orbit_rate_rad_s, orbiter_offset

# imported here, not where model 3 is built: a host that frees the FMU (and removes its unzip
# folder) and loads it again from another folder would find no late submodule of the private
# package (its __path__ names the first folder). pymsis itself loads when model 3 is built.
from ..nrlmsis import NRLMSIS
from ..params import SystemParams
from ..schema import SYSTEM_FIELDS, fmu_name, for_fmu
from ..simulation import Propagator, initial_state
from .tables import ATMOSPHERE_VARS, ORBIT_VARS, TETHERSAT_VARS, Var


class FMUModel(Protocol):
    """What the generic FMU glue needs of a model (in the spirit of the Reference FMUs'
    ``model.h``): the table, the values by name, and four calls."""

    spec: tuple[Var, ...]
    values: dict
    ready: bool  # initialize() has succeeded

    def initialize(self, start_time_s: float = 0.0) -> None:
        """Check the parameters and compute the initial outputs; ParameterError if refused."""

    def step(self, t_s: float, dt_s: float) -> None:
        """Advance from t_s by dt_s [s]; on failure nothing changes."""

    def get_state(self) -> dict:
        """Everything that determines the future, as JSON-compatible data."""

    def set_state(self, d: dict) -> None:
        """Restore :meth:`get_state`; raise (and change nothing) when ``d`` is not such a state."""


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


class _Model:
    spec: tuple[Var, ...] = ()

    def __init__(self):
        self.values = default_values(self.spec)
        self.ready = False  # initialize() has succeeded

    def initialize(self, start_time_s: float = 0.0) -> None:
        raise NotImplementedError

    def step(self, t_s: float, dt_s: float) -> None:
        raise NotImplementedError

    def get_state(self) -> dict:
        return {"values": dict(self.values), "ready": self.ready}

    def set_state(self, d: dict) -> None:
        values = d["values"]
        if set(values) != set(self.values):
            raise ParameterError(
                f"the state holds the variables {sorted(values)}, this model "
                f"has {sorted(self.values)}"
            )
        self.values = dict(values)
        self.ready = bool(d["ready"])


class TetherSatModel(_Model):
    """The TetherSat FMU: the nonlinear 3-D model (Eqs. 17-24 with Eq. 4) in SI."""

    spec = TETHERSAT_VARS

    def __init__(self):
        super().__init__()
        self.prop: Propagator | None = None

    def params(self) -> SystemParams:
        return params_from_values(self.values)

    def initialize(self, start_time_s: float = 0.0) -> None:
        """Start at the initial state of docs/model.md; the equilibrium is always found with the
        embedded US76 (the external density is not known before the first output exists)."""
        p = self.params()
        s0, _ = initial_state(p, default_us76(), float(self.values["dy0"]))
        self.prop = Propagator(
            p, s0, start_time_s, default_us76(), float(self.values["internal_step"])
        )
        self.ready = True
        self._publish()

    def orbit_changed(self) -> None:
        """The inputs e or i were set: the outputs that depend on them directly (pitch, roll,
        tension on e through the orbiter's offset; altitude, latitude on i) follow at once, as
        the model description declares. If the new orbit breaks a rule (a tether too long for
        it), the outputs stay and the next step reports it."""
        v, prop = self.values, self.prop
        if prop is None or (v["e"], v["i"]) == (
            prop.params.eccentricity,
            prop.params.inclination_rad,
        ):
            return
        try:
            prop.set_params(self.params())
        except TetherSatError:
            return
        self._publish()

    def step(self, t_s: float, dt_s: float) -> None:
        v, prop = self.values, self.prop
        assert prop is not None, "step before initialize"  # the C front forbids it
        p = prop.params
        if (v["e"], v["i"]) != (p.eccentricity, p.inclination_rad):  # the orbit changed
            prop.set_params(self.params())
        if v["external_atmosphere"]:
            prop.hold_density(float(v["rho"]), float(v["drho_dh"]), float(v["altitude"]))
        prop.advance(t_s, dt_s)
        self._publish()

    def _publish(self) -> None:
        assert self.prop is not None
        out = self.prop.outputs()
        v = self.values
        v["pitch"], v["roll"], v["tension"] = out["pitch_rad"], out["roll_rad"], out["tension_N"]
        v["x"], v["y"], v["z"] = out["x_m"], out["y_m"], out["z_m"]
        v["u"], v["v"], v["w"] = out["u_m_s"], out["v_m_s"], out["w_m_s"]
        v["altitude"], v["latitude"] = out["altitude_m"], out["latitude_rad"]

    def get_state(self) -> dict:
        d = super().get_state()
        d["prop"] = None if self.prop is None else self.prop.get_state()
        return d

    def set_state(self, d: dict) -> None:
        super().set_state(d)
        self.prop = None
        if d["prop"] is not None:  # rebuilt from the restored values: step, parameters, inputs
            self.prop = Propagator(
                self.params(),
                d["prop"]["state"],
                d["prop"]["time_s"],
                default_us76(),
                float(self.values["internal_step"]),
            )
            self.prop.set_state(d["prop"])


def orbit_outputs(
    R0_m: float, e: float, i_rad: float, t_s: float, raan_rad: float = 0.0, gmst0_rad: float = 0.0
) -> dict:
    """The Orbit FMU's outputs at time t_s [s] after the epoch: Eq. (4) in SI, the orbiter
    altitude, and the ground point of the reference point (the Earth's sidereal angle is
    gmst0_rad at the epoch)."""
    omega = orbit_rate_rad_s(R0_m)
    t = omega * t_s
    x_B, y_B = (float(c) for c in orbiter_offset(e, 1.0, t))
    sin_phi = math.sin(i_rad) * math.sin(t)
    lat, lon = ground_point(R0_m, i_rad, raan_rad, t, gmst0_rad + EARTH_ROTATION_RAD_S * t_s)
    return {
        "e": e,
        "i": i_rad,
        "arg_latitude": math.fmod(t, 2.0 * math.pi),
        "x_B": x_B * R0_m,
        "y_B": y_B * R0_m,
        "altitude": altitude_m(R0_m, x_B, R0_m, sin_phi * sin_phi),
        "latitude": lat,
        "longitude": lon,
    }


class OrbitModel(_Model):
    """The Orbit FMU: the reference orbit and the orbiter's first-order relative ellipse."""

    spec = ORBIT_VARS

    def initialize(self, start_time_s: float = 0.0) -> None:
        validate_values("Orbit", self.values)
        self.ready = True
        self._publish(start_time_s)

    def step(self, t_s: float, dt_s: float) -> None:
        self._publish(t_s + dt_s)

    def _publish(self, t_s: float) -> None:
        v = self.values
        gmst0 = gmst_rad(parse_epoch(v["epoch"]))
        v.update(
            orbit_outputs(
                float(v["R0"]), float(v["e0"]), float(v["i0"]), t_s, float(v["raan"]), gmst0
            )
        )


class AtmosphereModel(_Model):
    """The Atmosphere FMU: rho(h) and drho/dh(h), direct feedthrough from the altitude input."""

    spec = ATMOSPHERE_VARS

    def __init__(self):
        super().__init__()
        self.atm: DensityModel | None = None
        self.msis = None  # model 3: a tethersat.nrlmsis.NRLMSIS
        self.error: str | None = None
        self.time_s = 0.0  # the time the outputs belong to [s after the epoch]
        self._at: tuple[float, ...] | None = None  # (altitude, latitude, longitude, time)

    def initialize(self, start_time_s: float = 0.0) -> None:
        validate_values("Atmosphere", self.values)
        self._build()
        self.time_s = float(start_time_s)
        self.ready = True
        self.evaluate()

    def _build(self) -> None:
        v = self.values
        if v["model"] not in (1, 2, 3):
            raise ParameterError(
                f"model must be 1 (US76), 2 (exponential) or 3 (NRLMSIS 2.1), got {v['model']!r}"
            )
        self.atm = self.msis = None
        if v["model"] == 1:
            self.atm = default_us76()
        elif v["model"] == 2:
            self.atm = Exponential(float(v["rho0"]), float(v["h0"]), float(v["H"]))
        else:
            self.msis = NRLMSIS(v["epoch"], float(v["f107"]), float(v["f107a"]), float(v["ap"]))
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
        self.time_s = float(d.get("time_s", 0.0))
        if self.ready:  # the model and its parameters as they were, then the outputs
            self._build()  # for the restored inputs and time
            self.evaluate()


MODELS: dict[str, type[_Model]] = {
    "TetherSat": TetherSatModel,
    "Orbit": OrbitModel,
    "Atmosphere": AtmosphereModel,
}
