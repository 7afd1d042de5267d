"""Atmosphere models: density rho(h) and its log-gradient lambda = d ln(rho)/dh.

The density gradient drives the instability (Eq. 13c), so ln(rho) must be smooth in h: the US76
model here is a C2 cubic spline of ln(rho) on a 1-km grid, 80-1000 km (table and its provenance in
``tools/make_us76_table.py``). Both models raise ``AtmosphereRangeError`` outside their valid
range instead of extrapolating.

Each model offers the same interface:
  * ``density(h)`` [kg/m^3], ``log_gradient(h)`` [1/m], ``density_gradient(h)`` [kg/m^4] on floats
    or arrays;
  * ``delta(h)``: rho/rho_L [-], the paper's delta (Eq. 8), fast on a float;
  * ``delta_array(h)``: the same on an array (the batched path).
"""

from __future__ import annotations

import math
from importlib import resources
from typing import Protocol

import numpy as np

from ..constants import RHO_SEA_LEVEL_KG_M3
from ..errors import AtmosphereRangeError, ParameterError, number_text
from .schema import BY_NAME, MAX_ALTITUDE_M, MIN_ALTITUDE_M

# U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562), Table I, geometric altitude [km] -> [kg/m^3].
# The values our table passes through (tools/make_us76_table.py, docs/model.md).
US76_PUBLISHED_KG_M3 = {
    86: 6.958e-6,
    90: 3.416e-6,
    100: 5.604e-7,
    110: 9.708e-8,
    120: 2.222e-8,
    130: 8.152e-9,
    140: 3.831e-9,
    150: 2.076e-9,
    160: 1.233e-9,
    180: 5.194e-10,
    190: 3.581e-10,
    200: 2.541e-10,
    250: 6.073e-11,
    300: 1.916e-11,
    400: 2.803e-12,
    500: 5.215e-13,
    600: 1.137e-13,
    700: 3.070e-14,
    800: 1.136e-14,
    900: 5.759e-15,
    1000: 3.561e-15,
}

_LN_RHO_L = math.log(RHO_SEA_LEVEL_KG_M3)


def _read_data(name: str) -> np.ndarray:
    # by this package's own name: inside an FMU it is frozen under a private one
    with resources.files(__package__).joinpath(f"data/{name}").open() as f:
        return np.loadtxt(f, delimiter=",", comments="#", skiprows=2)


# Read when the module loads (a few ms), not when US76 is first used: a host that frees an
# FMU, removes its unzip folder and loads it again keeps the first load's modules, whose
# folder is gone (docs/fmi-notes.md); data read late from it would not be found. The spline's
# coefficients are scipy's CubicSpline of the table, written by tools/make_us76_table.py (and
# checked against it by the tests): importing scipy.interpolate costs every process 0.5 s.
_US76_TABLE = _read_data("us76_density.csv")
_US76_SPLINE = _read_data("us76_spline.csv")


class DensityModel(Protocol):
    """What every atmosphere offers (US76, Exponential, HeldDensity)."""

    name: str
    h_min_m: float
    h_max_m: float

    def delta(self, h: float) -> float:
        """rho(h)/rho_L [-] at one altitude h [m]."""

    def delta_array(self, h: np.ndarray) -> np.ndarray:
        """rho(h)/rho_L [-] at an array of altitudes h [m]."""

    def density(self, h):
        """rho(h) [kg/m^3]."""

    def log_gradient(self, h):
        """d ln(rho)/dh [1/m]."""

    def density_and_gradient(self, h: float) -> tuple[float, float]:
        """(rho [kg/m^3], d rho/dh [kg/m^4]) at one altitude h [m]."""


class _RangeChecked:
    name: str
    h_min_m: float
    h_max_m: float

    def density(self, h):
        raise NotImplementedError

    def log_gradient(self, h):
        raise NotImplementedError

    def _out_of_range(self, h) -> AtmosphereRangeError:
        h = np.asarray(h, dtype=float)
        bad = h[~((h >= self.h_min_m) & (h <= self.h_max_m))]
        exc = AtmosphereRangeError(
            f"altitude_m must be in [{number_text(self.h_min_m)}, {number_text(self.h_max_m)}] m "
            f"for the {self.name} "
            f"atmosphere, got {float(bad.flat[0])!r}"
        )
        exc.altitude_m = float(bad.flat[0])
        return exc

    def _check_array(self, h: np.ndarray) -> None:
        if not (h.min() >= self.h_min_m and h.max() <= self.h_max_m):  # NaN fails too
            raise self._out_of_range(h)

    def density_gradient(self, h):
        """d rho/dh [kg/m^4]."""
        return self.density(h) * self.log_gradient(h)


class SplineTable(_RangeChecked):
    """A density model of altitude alone: a cubic spline of ln rho on a uniform grid from
    h_min_m [m] in steps of dh_m [m], ``coef`` (n, 4) its polynomials in s = h - h_k (cubic
    first) per interval. The compiled kernel runs it (tethersat.model.kernel)."""

    def __init__(self, name: str, h_min_m: float, dh_m: float, coef: np.ndarray):
        self.name = name
        self.h_min_m, self.dh_m = float(h_min_m), float(dh_m)
        self.h_max_m = self.h_min_m + self.dh_m * len(coef)
        # the constant term shifted to give rho/rho_L
        c = np.array(coef, dtype=float)
        c[:, 3] -= _LN_RHO_L
        self._coef_rows = [tuple(map(float, row)) for row in c]
        # the polynomials' coefficients by power, cubic first: (n,) each
        self.columns = tuple(np.ascontiguousarray(c[:, j]) for j in range(4))
        self._inv_dh = 1.0 / self.dh_m
        self._last = len(self._coef_rows) - 1

    def delta(self, h: float) -> float:
        """rho(h)/rho_L [-] for one altitude h [m] (the scalar integrator's hot path)."""
        if not (self.h_min_m <= h <= self.h_max_m):
            raise self._out_of_range(h)
        q = (h - self.h_min_m) * self._inv_dh  # position on the 1-km grid
        k = int(q)
        if k > self._last:
            k = self._last
        s = (q - k) * self.dh_m
        c0, c1, c2, c3 = self._coef_rows[k]
        return math.exp(((c0 * s + c1) * s + c2) * s + c3)

    def density_and_gradient(self, h: float) -> tuple[float, float]:
        """(rho [kg/m^3], d rho/dh [kg/m^4]) at one altitude h [m], from the same polynomials."""
        if not (self.h_min_m <= h <= self.h_max_m):
            raise self._out_of_range(h)
        q = (h - self.h_min_m) * self._inv_dh
        k = int(q)
        if k > self._last:
            k = self._last
        s = (q - k) * self.dh_m
        c0, c1, c2, c3 = self._coef_rows[k]
        rho = RHO_SEA_LEVEL_KG_M3 * math.exp(((c0 * s + c1) * s + c2) * s + c3)
        return rho, rho * ((3.0 * c0 * s + 2.0 * c1) * s + c2)

    def _polynomials(self, h: np.ndarray):
        """(s, c0, c1, c2, c3) of every altitude h [m] (checked): its interval's polynomial."""
        self._check_array(h)
        q = (h - self.h_min_m) * self._inv_dh
        k = np.minimum(q.astype(np.intp), self._last)
        return ((q - k) * self.dh_m, *(col.take(k) for col in self.columns))

    def delta_array(self, h: np.ndarray) -> np.ndarray:
        """rho(h)/rho_L [-] for an array of altitudes h [m]."""
        s, c0, c1, c2, c3 = self._polynomials(h)
        return np.exp(((c0 * s + c1) * s + c2) * s + c3)

    def density(self, h):
        """rho(h) [kg/m^3]."""
        out = RHO_SEA_LEVEL_KG_M3 * self.delta_array(np.asarray(h, dtype=float))
        return float(out) if out.ndim == 0 else out

    def log_gradient(self, h):
        """lambda = d ln(rho)/dh [1/m] (negative: density falls with height)."""
        s, c0, c1, c2, _ = self._polynomials(np.asarray(h, dtype=float))
        out = (3.0 * c0 * s + 2.0 * c1) * s + c2
        return float(out) if out.ndim == 0 else out

    @classmethod
    def of_profile(cls, name: str, h_m: np.ndarray, ln_rho: np.ndarray) -> SplineTable:
        """The not-a-knot cubic spline of ln rho [ln(kg/m^3)] through a profile on a uniform
        altitude grid h_m [m] (scipy's CubicSpline, as tools/make_us76_table.py)."""
        from scipy.interpolate import CubicSpline  # deferred: 0.6 s, only where used

        h = np.asarray(h_m, dtype=float)
        return cls(name, float(h[0]), float(h[1] - h[0]), CubicSpline(h, ln_rho).c.T)


class US76(SplineTable):
    """U.S. Standard Atmosphere 1976 density, geometric altitude 80-1000 km."""

    def __init__(self):
        h = _US76_TABLE[:, 0]
        dh = float(h[1] - h[0])
        if not np.allclose(np.diff(h), dh) or len(_US76_SPLINE) != len(h) - 1:
            raise ValueError("US76 table must be on a uniform grid")  # a packaging defect
        # the not-a-knot cubic spline (C2 everywhere) of ln rho, shipped
        super().__init__("US76", float(h[0]), dh, _US76_SPLINE)


class Exponential(_RangeChecked):
    """rho = rho0 exp(-(h - h0)/H): a single scale height, for analytic tests."""

    name = "exponential"

    def __init__(
        self,
        rho0_kg_m3: float = float(BY_NAME["rho0_kg_m3"].default),
        h0_m: float = float(BY_NAME["h0_m"].default),
        scale_height_m: float = float(BY_NAME["scale_height_m"].default),
        h_min_m: float = MIN_ALTITUDE_M,
        h_max_m: float = MAX_ALTITUDE_M,
    ):
        for name, value in (
            ("rho0_kg_m3", rho0_kg_m3),
            ("h0_m", h0_m),
            ("scale_height_m", scale_height_m),
        ):
            BY_NAME[name].check(value)
        if not h_min_m < h_max_m:
            raise ParameterError(f"h_min_m must be < h_max_m, got {h_min_m!r} >= {h_max_m!r}")
        self.rho0, self.h0, self.H = float(rho0_kg_m3), float(h0_m), float(scale_height_m)
        self.h_min_m, self.h_max_m = float(h_min_m), float(h_max_m)
        self.ln_delta0 = math.log(self.rho0) - _LN_RHO_L

    def delta(self, h: float) -> float:
        """rho(h)/rho_L [-] at one altitude h [m]."""
        if not (self.h_min_m <= h <= self.h_max_m):
            raise self._out_of_range(h)
        return math.exp(self.ln_delta0 - (h - self.h0) / self.H)

    def delta_array(self, h: np.ndarray) -> np.ndarray:
        """rho(h)/rho_L [-] at an array of altitudes h [m]."""
        self._check_array(h)
        return np.exp(self.ln_delta0 - (h - self.h0) / self.H)

    def density_and_gradient(self, h: float) -> tuple[float, float]:
        """(rho [kg/m^3], d rho/dh [kg/m^4]) at one altitude h [m]."""
        rho = self.delta(h) * RHO_SEA_LEVEL_KG_M3
        return rho, -rho / self.H

    def density(self, h):
        """rho(h) [kg/m^3]."""
        h = np.asarray(h, dtype=float)
        self._check_array(h)
        out = self.rho0 * np.exp(-(h - self.h0) / self.H)
        return float(out) if out.ndim == 0 else out

    def log_gradient(self, h):
        """d ln(rho)/dh [1/m]: -1/H."""
        h = np.asarray(h, dtype=float)
        self._check_array(h)
        out = np.full(h.shape, -1.0 / self.H)
        return float(out) if out.ndim == 0 else out


class HeldDensity(_RangeChecked):
    """Density supplied from outside (an Atmosphere FMU): rho and drho/dh held from a
    communication point at altitude h_k, extrapolated linearly inside the step,
    rho(h) = rho_k + drho_dh_k (h - h_k)."""

    name = "held external"
    h_min_m, h_max_m = -math.inf, math.inf

    def __init__(self, rho_kg_m3: float, drho_dh_kg_m4: float, h_ref_m: float):
        self.rho, self.drho, self.h_ref = float(rho_kg_m3), float(drho_dh_kg_m4), float(h_ref_m)

    def delta(self, h: float) -> float:
        """rho(h)/rho_L [-] extrapolated linearly from the held point."""
        rho = self.rho + self.drho * (h - self.h_ref)
        if not rho >= 0.0:
            raise AtmosphereRangeError(
                f"rho extrapolated to altitude_m={h!r} from rho={self.rho!r} kg/m^3, "
                f"drho_dh={self.drho!r} kg/m^4 at {self.h_ref!r} m is {rho!r}: must be >= 0"
            )
        return rho / RHO_SEA_LEVEL_KG_M3

    def delta_array(self, h: np.ndarray) -> np.ndarray:
        """rho(h)/rho_L [-] at an array of altitudes h [m]."""
        return np.array([self.delta(float(v)) for v in np.ravel(h)]).reshape(np.shape(h))

    def density(self, h):
        """rho(h) [kg/m^3]."""
        return self.delta(float(h)) * RHO_SEA_LEVEL_KG_M3

    def log_gradient(self, h):
        """d ln(rho)/dh [1/m] at h."""
        return self.drho / self.density(h)


_US76 = None


def default_us76() -> US76:
    """The shared US76 instance (the table is read once per process).

    Returns:
        US76: one instance per process.
    """
    global _US76
    if _US76 is None:
        _US76 = US76()
    return _US76
