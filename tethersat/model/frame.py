"""The rotating frame of Sec. II and where things are in it, each written once.

The frame turns with the reference circle of radius R0 at omega = sqrt(mu/R0^3); x points to the
Earth's centre, y against the orbital velocity, z along the orbit normal; lengths are in l_u
(docs/model.md). Here: that rate, the orbiter's offset on its relative ellipse (Eq. 4), the
WGS-84 radius at a geocentric latitude (sin(phi) = sin(i) sin(t) under the orbit, t = 0 at the
ascending node) and the geometric altitude of a
point x below the reference circle (Eqs. 8, 24). Every function takes floats or numpy arrays
alike, so the kernel, the equilibria, the outputs, the batched runs and the FMUs share them.
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import EARTH_ROTATION_RAD_S, MU_EARTH_M3_S2, WGS84_A_M, WGS84_B_M

_B2 = WGS84_B_M**2
_A2_MINUS_B2 = WGS84_A_M**2 - WGS84_B_M**2
_AB = WGS84_A_M * WGS84_B_M


def per_distinct(f, values: np.ndarray) -> np.ndarray:
    """f (a function of one float) of every element, evaluated once per distinct value: a
    batch's value equals its point's to the bit, whatever numpy's vector sin or pow would do."""
    if np.size(values) <= 64:  # np.unique costs more than a few calls
        return np.array([f(float(v)) for v in np.ravel(values)], dtype=float).reshape(
            np.shape(values)
        )
    u, inv = np.unique(values, return_inverse=True)
    return np.array([f(float(v)) for v in u], dtype=float)[inv].reshape(np.shape(values))


def orbit_rate_rad_s(R0_m):
    """omega = sqrt(mu / R0^3) [rad/s]; the paper's (1 - e^2)^3 factor is dropped (Sec. II).
    A float, or an array of radii (a batch)."""
    if isinstance(R0_m, np.ndarray):
        return per_distinct(orbit_rate_rad_s, R0_m)
    return math.sqrt(MU_EARTH_M3_S2 / R0_m**3)


def state_scales_si(l_u_m: float, omega_rad_s: float) -> tuple[float, ...]:
    """The SI value of one unit of each state component (x, y, z, u, v, w): l_u [m] for the
    positions, l_u omega [m/s] for the rates (lengths in l_u, time in 1/omega)."""
    L, vL = l_u_m, l_u_m * omega_rad_s
    return (L, L, L, vL, vL, vL)


def _cos_sin(t):
    """cos t, sin t of a float (math: numpy's scalar call costs ~1 us) or of an array."""
    if isinstance(t, float):
        return math.cos(t), math.sin(t)
    return np.cos(t), np.sin(t)


def eq4_offset(e_Pi_l, cos_t, sin_t):
    """Orbiter position on its relative ellipse, first order in e [-]: Eq. (4), perigee at
    t = 0, from e Pi_l [-] and cos t, sin t: x_B = e Pi_l cos t, y_B = -2 e Pi_l sin t. The
    one transcription of Eq. (4): the kernel inlines it, the other paths call it."""
    return e_Pi_l * cos_t, -(e_Pi_l * (2.0 * sin_t))


def eq4_velocity(e_Pi_l, cos_t, sin_t):
    """d/dt of Eq. (4) [-] from e Pi_l [-] and cos t, sin t: (-e Pi_l sin t, -2 e Pi_l cos t)."""
    return -(e_Pi_l * sin_t), -(2.0 * e_Pi_l * cos_t)


def orbiter_offset(e, Pi_l, t):
    """Eq. (4) at time t [-] (``eq4_offset``): (x_B, y_B) [-]."""
    c, s = _cos_sin(t)
    return eq4_offset(e * Pi_l, c, s)


def orbiter_velocity(e, Pi_l, t):
    """d/dt of Eq. (4) at time t [-] (``eq4_velocity``): (u_B, v_B) [-]."""
    c, s = _cos_sin(t)
    return eq4_velocity(e * Pi_l, c, s)


def earth_radius_m(sin2_phi):
    """Radius of the WGS-84 ellipsoid at geocentric latitude phi [m], from sin^2(phi):
    r = a b / sqrt((b cos phi)^2 + (a sin phi)^2) (docs/model.md)."""
    return _AB / (_B2 + _A2_MINUS_B2 * sin2_phi) ** 0.5


def altitude_m(R0_m, x, l_u_m, sin2_phi=0.0):
    """Geometric altitude over the ellipsoid [m] of a point x [-] below the reference circle,
    at a latitude with sin^2(phi) = sin2_phi: h = R0 - R_E(phi) - x l_u (Eqs. 8, 24); the
    spherical (equatorial) case of Sec. II is sin2_phi = 0. One expression: the kernel's hot
    path calls it at every right-hand side."""
    return R0_m - _AB / (_B2 + _A2_MINUS_B2 * sin2_phi) ** 0.5 - x * l_u_m


def geodetic_from_ecef(x_m, y_m, z_m) -> tuple[float, float, float]:
    """(geodetic latitude [rad], east longitude [rad] in (-pi, pi], height [m]) over WGS-84 of an
    Earth-fixed point (Bowring's iteration; five rounds reach 1e-12 rad for any height above
    -100 km)."""
    a, b = WGS84_A_M, WGS84_B_M
    e2 = 1.0 - (b / a) ** 2
    p = math.hypot(x_m, y_m)
    lon = math.atan2(y_m, x_m)

    def curvature_and_height(lat):  # prime vertical radius and height at a latitude [m]
        n = a / math.sqrt(1.0 - e2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - n if abs(lat) < 1.5 else z_m / math.sin(lat) - n * (1.0 - e2)
        return n, h

    lat = math.atan2(z_m, p * (1.0 - e2))
    for _ in range(5):
        n, h = curvature_and_height(lat)
        lat, last = math.atan2(z_m, p * (1.0 - e2 * n / (n + h))), lat
        if lat == last:  # a fixed point: further rounds give it again, to the bit
            break
    return lat, lon, curvature_and_height(lat)[1]


def ground_point(R0_m, i_rad, raan_rad, u_rad, earth_angle_rad) -> tuple[float, float]:
    """(geodetic latitude, east longitude) [rad] under the point at argument of latitude u of
    the circular orbit of radius R0, inclination i and right ascension of the ascending node
    raan, with the Earth turned by ``earth_angle_rad`` (the sidereal angle) from the inertial
    frame."""
    cu, su = math.cos(u_rad), math.sin(u_rad)
    ci, si = math.cos(i_rad), math.sin(i_rad)
    lam = raan_rad - earth_angle_rad  # the node's longitude
    cl, sl = math.cos(lam), math.sin(lam)
    x = R0_m * (cl * cu - sl * su * ci)
    y = R0_m * (sl * cu + cl * su * ci)
    z = R0_m * su * si
    lat, lon, _ = geodetic_from_ecef(x, y, z)
    return lat, lon


def ground_point_at(
    R0_m, i_rad, raan_rad, t_s, gmst0_rad, earth_rate_rad_s=EARTH_ROTATION_RAD_S
) -> tuple[float, float]:
    """``ground_point`` t_s [s] after the epoch, on the circular orbit (u = omega t_s from
    the ascending node) and the Earth turning at earth_rate_rad_s from its sidereal angle
    gmst0_rad at the epoch: what the Orbit FMU outputs and where NRLMSIS is evaluated along the
    orbit (with the tether's own Omega, so that its wind and its ground track share one
    Earth)."""
    earth = gmst0_rad + earth_rate_rad_s * t_s
    return ground_point(R0_m, i_rad, raan_rad, orbit_rate_rad_s(R0_m) * t_s, earth)
