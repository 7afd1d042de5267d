"""What each FMU exposes, and the model behind it, free of any FMI library.

One table per FMU lists every variable with its unit, meaning and bounds: the pythonfmu slaves in
``fmu_src/`` register from it, and the build step writes units, bounds, descriptions and the
model structure into ``modelDescription.xml`` from it. The model classes hold the values, call
the core, and keep their whole state in :meth:`get_state` (FMU get/set/serialize state).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..atmosphere import Exponential, default_us76
from ..constants import (MU_EARTH_M3_S2, PAPER_CDS_M2, PAPER_EA_N, PAPER_EARTH_RATE_RAD_S, PAPER_R0_M,
                         WGS84_A_M)
from ..dynamics import orbiter_offset
from ..earth import radius_from_sin_latitude_m
from ..errors import ParameterError, TetherSatError
from ..params import MAX_ALTITUDE_M, MAX_ECCENTRICITY, SystemParams, check_range
from ..simulation import DEFAULT_INTERNAL_STEP_S, Propagator, initial_state


@dataclass(frozen=True)
class Var:
    name: str
    type: str                 # Real | Boolean | Integer
    causality: str            # parameter | input | output
    unit: str | None
    description: str
    start: float | bool | int | None = None
    min: float | None = None
    max: float | None = None
    depends: tuple[str, ...] = ()   # outputs: the inputs they depend on directly
    min_open: bool = False          # the lower bound itself is not allowed (a mass > 0)

    @property
    def variability(self) -> str:
        return "fixed" if self.causality == "parameter" else "continuous"


def P(name, unit, desc, start, lo=None, hi=None, type="Real", min_open=False):
    return Var(name, type, "parameter", unit, desc, start, lo, hi, min_open=min_open)


def In(name, unit, desc, start, lo=None, hi=None):
    return Var(name, "Real", "input", unit, desc, start, lo, hi)


def Out(name, unit, desc, depends=()):
    return Var(name, "Real", "output", unit, desc, depends=tuple(depends))


R0_MIN, R0_MAX = WGS84_A_M + 80e3, WGS84_A_M + MAX_ALTITUDE_M + 1e6

TETHERSAT_VARS = (
    P("m", "kg", "subsatellite mass", 500.0, 0.0, 1e6, min_open=True),
    P("l_u", "m", "unstretched tether length", 100e3, 0.0, 1e6, min_open=True),
    P("EA", "N", "tether axial stiffness (Young's modulus times cross section)", PAPER_EA_N, 0.0,
      1e12, min_open=True),
    P("CdS", "m2", "drag coefficient times reference area of the subsatellite", PAPER_CDS_M2, 0.0, 1e4),
    P("R0", "m", "radius of the reference circular orbit (semi-major axis)", PAPER_R0_M, R0_MIN, R0_MAX),
    P("Omega_E", "rad/s", "Earth (and atmosphere) rotation rate", PAPER_EARTH_RATE_RAD_S, 0.0, 1e-3),
    P("dy0", "m", "initial lateral offset from the equilibrium (along y)", 100.0, -5e5, 5e5),
    P("aero", None, "aerodynamic drag on the subsatellite on/off", True, type="Boolean"),
    P("internal_step", "s", "fixed RK4 step; a communication step is cut into equal steps no "
      "longer than this", DEFAULT_INTERNAL_STEP_S, 0.0, 600.0, min_open=True),
    P("external_atmosphere", None, "read rho and drho_dh from the inputs instead of the "
      "embedded US76", False, type="Boolean"),
    In("e", "1", "orbit eccentricity (first order, Eq. 4)", 0.0, 0.0, MAX_ECCENTRICITY),
    In("i", "rad", "orbit inclination", 0.0, 0.0, math.pi),
    In("rho", "kg/m3", "atmospheric density at the subsatellite (used when external_atmosphere)",
       0.0, 0.0, None),
    In("drho_dh", "kg/m4", "density gradient with altitude at the subsatellite (used when "
       "external_atmosphere)", 0.0),
    Out("pitch", "rad", "pitch: tether direction from the local vertical in the orbit plane, "
        "seen from the orbiter, atan2(y - y_B, x - x_B)", ["e"]),
    Out("roll", "rad", "roll: tether angle out of the orbit plane, asin((z - z_B)/l)", ["e"]),
    Out("tension", "N", "tether tension EA max(l/l_u - 1, 0)", ["e"]),
    Out("x", "m", "subsatellite position toward the Earth's centre (rotating frame on the "
        "reference circle)"),
    Out("y", "m", "subsatellite position opposite to the orbital velocity"),
    Out("z", "m", "subsatellite position along the orbit normal"),
    Out("u", "m/s", "dx/dt"),
    Out("v", "m/s", "dy/dt"),
    Out("w", "m/s", "dz/dt"),
    Out("altitude", "m", "subsatellite geometric altitude above the WGS-84 ellipsoid", ["i"]),
    Out("latitude", "rad", "geocentric latitude under the orbit", ["i"]),
)

ORBIT_VARS = (
    P("R0", "m", "radius of the reference circular orbit (semi-major axis)", PAPER_R0_M, R0_MIN, R0_MAX),
    P("e0", "1", "orbit eccentricity", 0.0, 0.0, MAX_ECCENTRICITY),
    P("i0", "rad", "orbit inclination", 0.0, 0.0, math.pi),
    Out("e", "1", "orbit eccentricity"),
    Out("i", "rad", "orbit inclination"),
    Out("arg_latitude", "rad", "argument of latitude of the reference point, omega t mod 2 pi "
        "(0 at the ascending node and perigee)"),
    Out("x_B", "m", "orbiter offset from the reference circle toward the Earth, e R0 cos(omega t)"),
    Out("y_B", "m", "orbiter offset opposite to the orbital velocity, -2 e R0 sin(omega t)"),
    Out("altitude", "m", "orbiter geometric altitude above the WGS-84 ellipsoid"),
)

ATMOSPHERE_VARS = (
    P("model", None, "density model: 1 = US Standard Atmosphere 1976 (80-1000 km), "
      "2 = exponential rho0 exp(-(h - h0)/H)", 1, 1, 2, type="Integer"),
    P("rho0", "kg/m3", "exponential model: density at h0", 5.604e-7, 0.0, 1e3, min_open=True),
    P("h0", "m", "exponential model: reference altitude", 100e3, -1e6, 1e7),
    P("H", "m", "exponential model: scale height", 6e3, 0.0, 1e7, min_open=True),
    In("altitude", "m", "geometric altitude", 100e3),
    Out("rho", "kg/m3", "density", ["altitude"]),
    Out("drho_dh", "kg/m4", "density gradient with altitude", ["altitude"]),
)


def _validate_against(spec, values, inputs=()) -> None:
    """Range checks of the table (Real parameters, and the named inputs), with name, value and
    range in the message."""
    for v in spec:
        if v.type == "Real" and v.min is not None and (v.causality == "parameter"
                                                        or v.name in inputs):
            check_range(v.name, values[v.name], v.min, v.max, low_open=v.min_open, unit=v.unit or "")


class _Model:
    spec: tuple = ()

    def __init__(self):
        # outputs are NaN until the model has computed them
        self.values = {v.name: math.nan if v.causality == "output" else v.start
                       for v in self.spec}

    def get_state(self) -> dict:
        return {"values": dict(self.values)}

    def set_state(self, d: dict) -> None:
        self.values = dict(d["values"])


class TetherSatModel(_Model):
    """The TetherSat FMU: the nonlinear 3-D model (Eqs. 17-24 with Eq. 4) in SI."""

    spec = TETHERSAT_VARS

    def __init__(self):
        super().__init__()
        self.prop: Propagator | None = None

    def params(self) -> SystemParams:
        v = self.values
        _validate_against(self.spec, v, inputs=("e", "i"))   # the orbit the physics needs
        return SystemParams(mass_kg=float(v["m"]), length_m=float(v["l_u"]), ea_N=float(v["EA"]),
                            cds_m2=float(v["CdS"]), orbit_radius_m=float(v["R0"]),
                            earth_rate_rad_s=float(v["Omega_E"]), eccentricity=float(v["e"]),
                            inclination_rad=float(v["i"]), aero=bool(v["aero"]))

    def initialize(self, start_time_s: float = 0.0) -> None:
        """Start at the MODEL.md initial state; the equilibrium is always found with the embedded
        US76 (the external density is not known before the first output exists)."""
        p = self.params()
        s0, _ = initial_state(p, default_us76(), float(self.values["dy0"]))
        self.prop = Propagator(p, s0, start_time_s, default_us76(),
                               float(self.values["internal_step"]))
        self._publish()

    def step(self, t_s: float, dt_s: float) -> None:
        v, p = self.values, self.prop.params
        if (v["e"], v["i"]) != (p.eccentricity, p.inclination_rad):   # the orbit changed
            self.prop.set_params(self.params())
        if v["external_atmosphere"]:
            self.prop.hold_density(float(v["rho"]), float(v["drho_dh"]), float(v["altitude"]))
        self.prop.advance(t_s, dt_s)
        self._publish()

    def _publish(self) -> None:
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
        if d["prop"] is not None:   # rebuilt from the restored values: step, parameters, inputs
            self.prop = Propagator(self.params(), d["prop"]["state"], d["prop"]["time_s"],
                                   default_us76(), float(self.values["internal_step"]))
            self.prop.set_state(d["prop"])


def orbit_outputs(R0_m: float, e: float, i_rad: float, t_s: float) -> dict:
    """The Orbit FMU's outputs at time t_s [s]: Eq. (4) in SI and the orbiter altitude."""
    omega = math.sqrt(MU_EARTH_M3_S2 / R0_m ** 3)
    t = omega * t_s
    x_B, y_B = (float(c) for c in orbiter_offset(e, 1.0, t))
    sin_phi = math.sin(i_rad) * math.sin(t)
    return {"e": e, "i": i_rad, "arg_latitude": math.fmod(t, 2.0 * math.pi),
            "x_B": x_B * R0_m, "y_B": y_B * R0_m,
            "altitude": R0_m - radius_from_sin_latitude_m(sin_phi) - x_B * R0_m}


class OrbitModel(_Model):
    """The Orbit FMU: the reference orbit and the orbiter's first-order relative ellipse."""

    spec = ORBIT_VARS

    def initialize(self, start_time_s: float = 0.0) -> None:
        _validate_against(self.spec, self.values)
        self._publish(start_time_s)

    def step(self, t_s: float, dt_s: float) -> None:
        self._publish(t_s + dt_s)

    def _publish(self, t_s: float) -> None:
        v = self.values
        v.update(orbit_outputs(float(v["R0"]), float(v["e0"]), float(v["i0"]), t_s))


class AtmosphereModel(_Model):
    """The Atmosphere FMU: rho(h) and drho/dh(h), direct feedthrough from the altitude input."""

    spec = ATMOSPHERE_VARS

    def __init__(self):
        super().__init__()
        self.atm = None
        self.error: str | None = None
        self._at = None          # the altitude the outputs belong to

    def initialize(self, start_time_s: float = 0.0) -> None:
        v = self.values
        if v["model"] not in (1, 2):
            raise ParameterError(f"model must be 1 (US76) or 2 (exponential), got {v['model']!r}")
        self.atm = default_us76() if v["model"] == 1 else Exponential(
            float(v["rho0"]), float(v["h0"]), float(v["H"]))
        self._at = None
        self.evaluate()

    def evaluate(self) -> None:
        """Outputs from the current altitude; on a bad altitude they become NaN and
        ``error`` says why (do_step then reports it)."""
        if self.atm is None:
            return
        v = self.values
        h = float(v["altitude"])
        if h == self._at:
            return
        self._at = h
        try:
            v["rho"], v["drho_dh"] = self.atm.density_and_gradient(h)
            self.error = None
        except TetherSatError as exc:
            v["rho"] = v["drho_dh"] = math.nan
            self.error = str(exc)

    def step(self, t_s: float, dt_s: float) -> None:
        self.evaluate()
        if self.error:
            raise ParameterError(self.error)

    def set_state(self, d: dict) -> None:
        super().set_state(d)
        self._at = None
        self.evaluate()


MODELS = {"TetherSat": TetherSatModel, "Orbit": OrbitModel, "Atmosphere": AtmosphereModel}
SPECS = {"TetherSat": TETHERSAT_VARS, "Orbit": ORBIT_VARS, "Atmosphere": ATMOSPHERE_VARS}
