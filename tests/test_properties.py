"""Hypothesis properties: parameter validation and the slack tether."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tethersat.errors import ParameterError
from tethersat.model.dynamics import Coefficients, derivatives, no_air
from tethersat.model.params import SystemParams

finite = st.floats(allow_nan=False, allow_infinity=False)


@given(mass=finite.filter(lambda m: m <= 0) | st.just(math.nan) | st.just(math.inf))
def test_nonpositive_or_nonfinite_mass_is_refused_by_name(mass):
    with pytest.raises(ParameterError, match=r"mass_kg must be in \[1, 1e6\] kg, got"):
        SystemParams(mass_kg=mass)


@given(e=finite.filter(lambda e: e < 0 or e > 0.01))
def test_eccentricity_outside_first_order_range_is_refused(e):
    with pytest.raises(ParameterError, match=r"eccentricity must be in \[0, 0.01\]"):
        SystemParams(eccentricity=e, length_m=50e3)


@given(
    L=st.floats(1e3, 118e3),
    m=st.floats(50.0, 5000.0),
    e=st.floats(0.0, 0.01),
    i=st.floats(0.0, math.pi),
)
def test_valid_parameters_keep_the_subsatellite_in_the_atmosphere_table(L, m, e, i):
    try:
        p = SystemParams(mass_kg=m, length_m=L, eccentricity=e, inclination_rad=i)
    except ParameterError as exc:
        assert "length_m" in str(exc) or "ea_N" in str(exc)
        return
    lo, hi = p.subsatellite_altitude_range_m
    assert 80e3 <= lo <= hi <= 1000e3
    assert p.Pi_s > 3.0


@settings(max_examples=200)
@given(x=st.floats(-1.5, 1.5), y=st.floats(-1.5, 1.5), z=st.floats(-1.5, 1.5), t=st.floats(0, 70))
def test_slack_tether_carries_no_tension_and_taut_tether_only_pulls(x, y, z, t):
    p = SystemParams(length_m=60e3, aero=False)
    k = Coefficients.of(p)
    l = math.sqrt(x * x + y * y + z * z)
    if l < 1e-6:
        return
    _, _, _, du, dv, dw = derivatives(t, x, y, z, 0.0, 0.0, 0.0, k, no_air)
    # remove gravity gradient and Coriolis (u = v = w = 0): what is left is the tether force
    fx, fy, fz = du - 3 * x, dv, dw + z
    if l <= 1.0:
        assert fx == 0.0 and fy == 0.0 and fz == 0.0
    else:
        radial = (fx * x + fy * y + fz * z) / l
        assert radial == pytest.approx(-p.Pi_s * (l - 1.0), rel=1e-9)  # toward the orbiter
        assert np.hypot(np.hypot(fx, fy), fz) == pytest.approx(abs(radial), rel=1e-9)
