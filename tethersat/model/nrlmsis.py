"""The NRLMSIS 2.1 thermosphere (through ``pymsis``): density where and when the subsatellite is,
at the solar and geomagnetic activity given.

The model depends on the altitude, the geodetic latitude and longitude, the time and three
indices: F10.7 of the previous day, its 81-day mean and the daily Ap (the 3-hour ap history is
filled with the daily value: pymsis's default ``geomagnetic_activity`` switch uses the daily Ap
only). pymsis is called with these indices given, so it never looks up or downloads historical
data: it runs offline. NRLMSIS 2.1 as pymsis builds it computes in single precision: the density
is pymsis's float32 value as a double.

``NRLMSIS`` evaluates at any (h, latitude, longitude, t); ``NRLMSIS.column`` fixes the
place and time and offers the interface of the other atmosphere models (``delta``,
``density``, ``log_gradient``, ...), for the equilibrium and the linear analysis at one place.
The log-gradient is a fourth-order central difference of ln rho over +-0.5 km and +-1 km
(second-order one-sided within 1 km of the range's ends). NRLMSIS's single precision leaves
~1e-6 relative noise on rho; over these steps that is ~5e-5 of lambda at 150 km, and the
truncation error is smaller still (a +-50 m difference would carry ~5e-4 of noise).
"""

from __future__ import annotations

import datetime
import math

import numpy as np

from ..constants import RHO_SEA_LEVEL_KG_M3
from .atmosphere import SplineTable, _RangeChecked
from .epoch import DEFAULT_EPOCH, gmst_rad, parse_epoch, seconds_in_range
from .frame import ground_point_at
from .schema import BY_NAME, MAX_ALTITUDE_M, MIN_ALTITUDE_M

MSIS_VERSION = 2.1
GRADIENT_STEP_M = 500.0  # long enough to average out single precision, short for lambda
# d ln rho/dh from ln rho at h + offsets * GRADIENT_STEP_M: fourth-order central inside the
# range, second-order one-sided within two steps of an end (rows: central, forward, backward)
_OFFSETS = np.array([[-2, -1, 0, 1, 2], [0, 1, 2, 3, 4], [-4, -3, -2, -1, 0]], dtype=float)
_WEIGHTS = (
    np.array(
        [
            [1.0 / 12, -8.0 / 12, 0.0, 8.0 / 12, -1.0 / 12],
            [-1.5, 2.0, -0.5, 0.0, 0.0],
            [0.0, 0.0, 0.5, -2.0, 1.5],
        ]
    )
    / GRADIENT_STEP_M
)
_AT_H = np.array([2, 0, 4])  # where h itself is in each row


def _pymsis():
    import pymsis  # deferred: 0.1 s and its Fortran data, NRLMSIS runs only

    return pymsis


class NRLMSIS(_RangeChecked):
    """NRLMSIS 2.1 at fixed solar and geomagnetic activity, time counted from ``epoch``."""

    name = "NRLMSIS 2.1"
    h_min_m, h_max_m = MIN_ALTITUDE_M, MAX_ALTITUDE_M

    def __init__(
        self,
        epoch: str = DEFAULT_EPOCH,
        f107: float = float(BY_NAME["f107"].default),
        f107a: float = float(BY_NAME["f107a"].default),
        ap: float = float(BY_NAME["ap"].default),
    ):
        self.epoch_text = epoch
        self.epoch = parse_epoch(epoch)
        for name, value in (("f107", f107), ("f107a", f107a), ("ap", ap)):
            BY_NAME[name].check(value)
        self.f107, self.f107a, self.ap = float(f107), float(f107a), float(ap)
        # pymsis takes naive UTC datetime64
        self._t0 = np.datetime64(self.epoch.replace(tzinfo=None), "us")
        self._msis = _pymsis()

    def describe(self) -> dict:
        """What the model is, for a run's provenance: the version, the indices, the epoch."""
        return {
            "model": "nrlmsis",
            "version": MSIS_VERSION,
            "epoch": self.epoch_text,
            "f107": self.f107,
            "f107a": self.f107a,
            "ap": self.ap,
        }

    def _placeless(self, *_):
        raise TypeError(
            "NRLMSIS depends on the place and the time: use .column(lat_rad, lon_rad, t_s) "
            "for a density of altitude alone, or pass it to simulate() to follow the orbit"
        )

    density = log_gradient = delta = delta_array = density_and_gradient = _placeless

    def density_at(self, h_m, lat_rad, lon_rad, t_s=0.0) -> np.ndarray:
        """Total mass density [kg/m^3] at geodetic altitude h_m [m], geodetic latitude and east
        longitude [rad], t_s [s] after the epoch; arguments broadcast together."""
        h, lat, lon, t = np.broadcast_arrays(
            *(np.asarray(a, dtype=float) for a in (h_m, lat_rad, lon_rad, t_s))
        )
        self._check_array(h)
        seconds_in_range(self.epoch, t, "time after the epoch")
        n = h.size
        dates = self._t0 + np.round(t.ravel() * 1e6).astype("timedelta64[us]")
        out = self._msis.calculate(
            dates,
            np.degrees(lon.ravel()),
            np.degrees(lat.ravel()),
            h.ravel() / 1e3,
            np.full(n, self.f107),
            np.full(n, self.f107a),
            np.full((n, 7), self.ap),
            version=MSIS_VERSION,
        )
        rho = np.asarray(out[..., self._msis.Variable.MASS_DENSITY], dtype=float)
        return rho.reshape(h.shape)

    def density_and_log_gradient(self, h_m, lat_rad=0.0, lon_rad=0.0, t_s=0.0):
        """(rho [kg/m^3], d ln rho/dh [1/m]) at altitudes h_m (a float or an array) at one place
        and time, from one pymsis call (the module docstring says how the gradient is taken)."""
        h = np.asarray(h_m, dtype=float)
        self._check_array(h)
        kind = np.where(
            h - 2 * GRADIENT_STEP_M < self.h_min_m,
            1,
            np.where(h + 2 * GRADIENT_STEP_M > self.h_max_m, 2, 0),
        )
        rho5 = self.density_at(
            h[..., None] + GRADIENT_STEP_M * _OFFSETS[kind], lat_rad, lon_rad, t_s
        )
        lam = (np.log(rho5) * _WEIGHTS[kind]).sum(axis=-1)
        rho = np.take_along_axis(rho5, _AT_H[kind][..., None], axis=-1)[..., 0]
        return rho, lam

    def density_and_gradient_at(self, h_m: float, lat_rad, lon_rad, t_s=0.0):
        """(rho [kg/m^3], d rho/dh [kg/m^4]) at one place and time."""
        rho, lam = self.density_and_log_gradient(float(h_m), lat_rad, lon_rad, t_s)
        return float(rho), float(rho * lam)

    def column(self, lat_rad: float = 0.0, lon_rad: float = 0.0, t_s: float = 0.0) -> Column:
        """This atmosphere at one place and time, as a function of altitude only."""
        return Column(self, lat_rad, lon_rad, t_s)

    def ground_point(self, p, t_s: float, raan_rad: float = 0.0) -> tuple[float, float]:
        """(geodetic latitude, east longitude) [rad] under the reference point of p's circular
        orbit at t_s after the epoch, as the Orbit FMU computes them."""
        return ground_point_at(
            p.orbit_radius_m,
            p.inclination_rad,
            raan_rad,
            t_s,
            gmst_rad(self.epoch),
            p.earth_rate_rad_s,
        )

    def along_orbit(self, p, raan_rad: float = 0.0):
        """f(t_s, h_m) -> (rho, d rho/dh) at altitude h_m under p's orbit at t_s: what
        ``simulate`` holds over each output step, as TetherSat holds an Atmosphere FMU's
        outputs over a communication step."""

        def at(t_s: float, h_m: float) -> tuple[float, float]:
            lat, lon = self.ground_point(p, t_s, raan_rad)
            return self.density_and_gradient_at(h_m, lat, lon, t_s)

        return at

    def start_column(self, p, raan_rad: float = 0.0) -> Column:
        """This atmosphere where and when p's orbit starts (its equilibrium's atmosphere)."""
        return self.column(*self.ground_point(p, 0.0, raan_rad), 0.0)


class Column(_RangeChecked):
    """NRLMSIS at one place and time: the interface of ``tethersat.model.atmosphere``."""

    def __init__(self, msis: NRLMSIS, lat_rad: float, lon_rad: float, t_s: float):
        BY_NAME["latitude_rad"].check(lat_rad)
        BY_NAME["longitude_rad"].check(lon_rad)
        self.msis, self.lat, self.lon, self.t = msis, float(lat_rad), float(lon_rad), float(t_s)
        self.name = msis.name
        self.h_min_m, self.h_max_m = msis.h_min_m, msis.h_max_m

    def describe(self) -> dict:
        """What the column is, for a run's provenance: where and when it was taken."""
        when = self.msis.epoch + datetime.timedelta(seconds=self.t)
        return {
            **self.msis.describe(),
            "latitude_deg": math.degrees(self.lat),
            "longitude_deg": math.degrees(self.lon),
            "time_utc": when.isoformat().replace("+00:00", "Z"),
        }

    def density(self, h):
        """rho(h) [kg/m^3]."""
        out = self.msis.density_at(h, self.lat, self.lon, self.t)
        return float(out) if out.ndim == 0 else out

    def delta_array(self, h: np.ndarray) -> np.ndarray:
        """rho(h)/rho_L [-] at an array of altitudes h [m]."""
        return self.msis.density_at(h, self.lat, self.lon, self.t) / RHO_SEA_LEVEL_KG_M3

    def tabulated(self, dh_m: float = 1e3) -> SplineTable:
        """This column as the cubic spline of ln rho on a dh_m [m] grid over the model's range
        (one NRLMSIS call): what the compiled kernel runs, for analyses that integrate many
        orbits (tethersat.analysis.floquet). It follows NRLMSIS to 1e-4 in rho and 2e-3 in
        lambda."""
        h = np.arange(self.h_min_m, self.h_max_m + 0.5 * dh_m, dh_m)
        ln_rho = np.log(self.msis.density_at(h, self.lat, self.lon, self.t))
        return SplineTable.of_profile(f"{self.name} ({dh_m / 1e3:g}-km spline)", h, ln_rho)

    def delta(self, h: float) -> float:
        """rho(h)/rho_L [-] at one altitude h [m]."""
        return float(self.delta_array(np.asarray(h, dtype=float)))

    def log_gradient(self, h):
        """d ln(rho)/dh [1/m]."""
        _, lam = self.msis.density_and_log_gradient(h, self.lat, self.lon, self.t)
        return float(lam) if np.ndim(lam) == 0 else lam

    def density_and_gradient(self, h: float) -> tuple[float, float]:
        """(rho [kg/m^3], d rho/dh [kg/m^4]) at one altitude h [m]."""
        return self.msis.density_and_gradient_at(h, self.lat, self.lon, self.t)
