"""The frame module: the WGS-84 radius, the altitude under an inclined orbit, Eq. (4), omega."""

import math

import numpy as np
import pytest

from tethersat.model.frame import altitude_m, earth_radius_m, orbit_rate_rad_s, orbiter_offset

A, B = 6378137.0, 6356752.3


def test_wgs84_radius_is_a_at_the_equator_and_b_at_the_poles():
    assert earth_radius_m(0.0) == pytest.approx(A, rel=1e-15)
    assert earth_radius_m(1.0) == pytest.approx(B, rel=1e-15)
    # at 45 deg geocentric: a b / sqrt((a^2 + b^2) / 2)
    assert earth_radius_m(0.5) == pytest.approx(A * B / math.sqrt((A * A + B * B) / 2), rel=1e-14)
    phi = 0.7
    # the ellipse in polar form, written out: r^2 (cos^2/a^2 + sin^2/b^2) = 1
    r = earth_radius_m(math.sin(phi) ** 2)
    assert (r * math.cos(phi) / A) ** 2 + (r * math.sin(phi) / B) ** 2 == pytest.approx(1.0, 1e-15)


def test_a_polar_orbit_sees_the_altitude_vary_by_a_minus_b_at_twice_the_orbit_rate():
    t = np.linspace(0, 2 * math.pi, 361)
    h = altitude_m(6.5779e6, 1.0, 100e3, (math.sin(math.pi / 2) * np.sin(t)) ** 2)
    assert np.ptp(h) == pytest.approx(A - B, rel=1e-9)  # the paper: "as high as 20 km"
    assert h[0] == pytest.approx(6.5779e6 - A - 100e3, rel=1e-15)  # node: the equator
    assert h.argmax() in (90, 270)  # over the poles: highest
    equatorial = altitude_m(6.5779e6, np.array([0.0, 1.0]), 100e3)
    assert list(equatorial) == [6.5779e6 - A, 6.5779e6 - A - 100e3]


def test_the_orbiter_starts_at_perigee_on_its_relative_ellipse():
    x_B, y_B = orbiter_offset(1e-3, 65.779, np.array([0.0, math.pi / 2, math.pi]))
    np.testing.assert_allclose(x_B, [65.779e-3, 0.0, -65.779e-3], atol=1e-15)
    np.testing.assert_allclose(y_B, [0.0, -2 * 65.779e-3, 0.0], atol=1e-15)


def test_the_reference_rate_is_keplers_for_the_circle():
    omega = orbit_rate_rad_s(6.5779e6)
    assert omega**2 * 6.5779e6**3 == pytest.approx(3.986004418e14, rel=1e-14)
    assert 2 * math.pi / omega == pytest.approx(5309.356, rel=1e-6)  # ~88.5 min at 200 km
