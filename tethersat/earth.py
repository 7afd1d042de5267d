"""The Earth under the orbit: WGS-84 radius at a geocentric latitude, latitude from i and t."""

from __future__ import annotations

import numpy as np

from .constants import WGS84_A_M, WGS84_B_M

_A2_MINUS_B2 = WGS84_A_M**2 - WGS84_B_M**2
_AB = WGS84_A_M * WGS84_B_M


def wgs84_radius_m(latitude_rad):
    """Radius of the WGS-84 ellipsoid at geocentric latitude phi [m] (docs/model.md):
    r = a b / sqrt((b cos phi)^2 + (a sin phi)^2)."""
    s = np.sin(latitude_rad)
    return _AB / np.sqrt(WGS84_B_M**2 + _A2_MINUS_B2 * s * s)


def radius_from_sin_latitude_m(sin_phi):
    """The same radius from sin(phi) [m]: what the equations of motion have at hand; works on
    floats and arrays alike."""
    return _AB / (WGS84_B_M**2 + _A2_MINUS_B2 * sin_phi * sin_phi) ** 0.5


def radius_from_sin2_latitude_m(sin2_phi):
    """The same radius from sin^2(phi) [m]: sin^2(phi) = sin^2(i) sin^2(t) under an orbit."""
    return _AB / (WGS84_B_M**2 + _A2_MINUS_B2 * sin2_phi) ** 0.5


def latitude_rad(inclination_rad, t):
    """Geocentric latitude under a circular orbit [rad]: sin(phi) = sin(i) sin(t), with t the
    dimensionless time (argument of latitude), t = 0 at the ascending node (Sec. III)."""
    return np.arcsin(np.sin(inclination_rad) * np.sin(t))
