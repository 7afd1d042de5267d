"""US76 against the standard's published table (docs/model.md), smoothness of lambda, ranges."""

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from tethersat.errors import AtmosphereRangeError
from tethersat.model.atmosphere import US76_PUBLISHED_KG_M3, Exponential, default_us76

# U.S. Standard Atmosphere 1976, Table I [km -> kg/m^3]: the authority the table is made from
PUBLISHED = US76_PUBLISHED_KG_M3


@pytest.mark.parametrize("h_km, rho", sorted(PUBLISHED.items()))
def test_us76_within_one_percent_of_published_value(us76, h_km, rho):
    assert us76.density(h_km * 1e3) == pytest.approx(rho, rel=0.01)
    assert us76.delta(h_km * 1e3) * 1.225 == pytest.approx(rho, rel=0.01)


@pytest.mark.parametrize("h_km", [95.0, 165.0, 350.0, 750.0])
def test_us76_between_published_values_is_bracketed_log_linearly(us76, h_km):
    # ln(rho) is convex-ish between table points: it must lie between its neighbours.
    keys = sorted(PUBLISHED)
    lo = max(k for k in keys if k < h_km)
    hi = min(k for k in keys if k > h_km)
    r = us76.density(h_km * 1e3)
    assert us76.density(hi * 1e3) < r < us76.density(lo * 1e3)


def test_lambda_has_no_jump_above_half_a_percent_in_80_to_400_km(us76):
    h = np.arange(80e3, 400e3 + 1.0, 5.0)
    lam = us76.log_gradient(h)
    assert np.all(lam < 0.0)
    jumps = np.abs(np.diff(lam) / lam[:-1])
    assert jumps.max() < 0.005
    # and at the 1-km knots, left and right limits agree (C2 spline, so to rounding)
    knots = np.arange(81e3, 400e3, 1e3)
    left, right = us76.log_gradient(knots - 1e-6), us76.log_gradient(knots + 1e-6)
    assert np.max(np.abs(left - right) / np.abs(left)) < 1e-6


def test_lambda_is_smooth_between_the_published_altitudes(us76):
    """The smoothed table (tools/make_us76_table.py): over every 4 km of 80-400 km lambda
    follows a cubic to 3e-3 of itself (measured 2.0e-3; the table through the published values
    before, like ussa1976's own profile, wiggled by 1.4e-2 at a 3 km wavelength)."""
    h = np.arange(80e3, 400e3, 100.0)
    lam = us76.log_gradient(h)
    worst = 0.0
    for c in np.arange(82e3, 398e3, 2e3):
        sel = np.abs(h - c) <= 2e3
        x, y = (h[sel] - c) / 1e3, lam[sel]
        resid = y - np.polyval(np.polyfit(x, y, 3), x)
        worst = max(worst, float(np.abs(resid).max() / np.abs(y).mean()))
    assert worst < 3e-3


def test_the_stability_boundary_bends_one_way(us76):
    """R = 0 against the mass, 700-1500 kg (equilibria at 150-170 km, where the old table's
    lambda bent the stability map's boundary at 35-48 km): convex, its second differences of
    one sign (measured 10-29 m per 25 kg; the old table's ran from -390 to +450 m)."""
    from tethersat.analysis.stability import critical_length_m
    from tethersat.model.params import SystemParams

    ms = np.arange(700.0, 1501.0, 25.0)
    L = np.array([critical_length_m(SystemParams(length_m=60e3, mass_kg=m), us76) for m in ms])
    d2 = np.diff(L, 2)
    assert np.all(d2 > 0.0), d2
    assert np.all(np.diff(L) < 0.0)  # heavier subsatellites: shorter safe tethers


def test_lambda_is_the_derivative_of_ln_rho(us76):
    h = np.array([85e3, 120e3, 140e3, 250e3, 700e3])
    d = 1.0
    fd = (np.log(us76.density(h + d)) - np.log(us76.density(h - d))) / (2 * d)
    np.testing.assert_allclose(us76.log_gradient(h), fd, rtol=1e-6)


def test_scalar_and_array_paths_agree(us76):
    h = np.linspace(80e3, 1000e3, 1237)
    np.testing.assert_allclose(us76.delta_array(h), [us76.delta(float(v)) for v in h], rtol=1e-14)
    np.testing.assert_allclose(us76.delta_array(h) * 1.225, us76.density(h), rtol=1e-12)


@pytest.mark.parametrize("h", [79_999.0, 1_000_001.0, math.nan])
def test_out_of_range_is_an_error_never_extrapolated(us76, h):
    with pytest.raises(AtmosphereRangeError, match="altitude_m must be in"):
        us76.delta(h)
    with pytest.raises(AtmosphereRangeError):
        us76.density(np.array([100e3, h]))


def test_exponential_model_is_analytic():
    atm = Exponential(rho0_kg_m3=1e-9, h0_m=150e3, scale_height_m=20e3)
    assert atm.density(170e3) == pytest.approx(1e-9 / math.e, rel=1e-14)
    assert atm.log_gradient(123e3) == pytest.approx(-1 / 20e3, rel=1e-14)
    assert atm.density_gradient(150e3) == pytest.approx(-1e-9 / 20e3, rel=1e-14)


@pytest.mark.skipif(importlib.util.find_spec("ussa1976") is None, reason="needs ussa1976")
def test_committed_table_regenerates_from_its_script(tmp_path):
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("mk", root / "tools" / "make_us76_table.py")
    mk = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mk)
    fresh = mk.table()
    committed = np.loadtxt(
        root / "tethersat" / "model" / "data" / "us76_density.csv", delimiter=",", skiprows=2
    )
    np.testing.assert_allclose(committed, fresh, rtol=1e-12, atol=0)


def test_the_shipped_spline_is_scipys_cubic_spline_of_the_shipped_table():
    """US76 evaluates the coefficients tools/make_us76_table.py wrote (no scipy.interpolate at
    run time): they must be those of scipy's not-a-knot CubicSpline of the table, and the
    density and lambda US76 gives must be the spline's."""
    from scipy.interpolate import CubicSpline

    data = Path(__file__).resolve().parents[1] / "tethersat" / "model" / "data"
    tab = np.loadtxt(data / "us76_density.csv", delimiter=",", skiprows=2)
    shipped = np.loadtxt(data / "us76_spline.csv", delimiter=",", skiprows=2)
    spline = CubicSpline(tab[:, 0], tab[:, 1])
    np.testing.assert_array_equal(shipped, spline.c.T)
    h = np.linspace(80e3, 1000e3, 9001)
    atm = default_us76()
    np.testing.assert_allclose(atm.density(h), np.exp(spline(h)), rtol=1e-13)
    np.testing.assert_allclose(atm.log_gradient(h), spline.derivative()(h), rtol=1e-11)
    assert atm.density(100e3) == pytest.approx(5.604e-7, rel=2e-3)  # the published value
