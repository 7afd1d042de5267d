"""The Earth under the orbit: WGS-84 radius and the latitude under an inclined orbit."""

import math

import numpy as np
import pytest

from tethersat.earth import latitude_rad, radius_from_sin2_latitude_m, wgs84_radius_m


def test_wgs84_radius_is_a_at_the_equator_and_b_at_the_poles():
    assert wgs84_radius_m(0.0) == pytest.approx(6378137.0, rel=1e-15)
    assert wgs84_radius_m(math.pi / 2) == pytest.approx(6356752.3, rel=1e-15)
    # at 45 deg geocentric: a b / sqrt((a^2 + b^2) / 2)
    a, b = 6378137.0, 6356752.3
    assert wgs84_radius_m(math.pi / 4) == pytest.approx(
        a * b / math.sqrt((a * a + b * b) / 2), rel=1e-14
    )


def test_latitude_under_the_orbit_follows_sin_i_sin_t():
    t = np.linspace(0, 2 * math.pi, 9)
    assert np.allclose(latitude_rad(math.pi / 2, t)[:3], [0.0, math.pi / 4, math.pi / 2])
    assert np.abs(latitude_rad(0.3, t)).max() == pytest.approx(0.3, rel=1e-12)
    phi = latitude_rad(1.1, 0.7)
    assert radius_from_sin2_latitude_m(math.sin(phi) ** 2) == pytest.approx(
        wgs84_radius_m(phi), rel=1e-15
    )
