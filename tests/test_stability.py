"""Eq. (12) against a finite-difference Jacobian; Routh discriminant; equilibrium."""

import numpy as np
import pytest
from conftest import case
from paper_inplane import rhs_inplane

from tethersat.analysis.perturbation import jacobians
from tethersat.analysis.stability import (
    characteristic_matrix,
    critical_length_m,
    equilibrium,
    linear_analysis,
    routh_discriminant,
    state_matrix,
)


def fd_jacobian(f, x0, h=1e-7):
    x0 = np.asarray(x0, dtype=float)
    cols = []
    for j in range(len(x0)):
        d = np.zeros_like(x0)
        d[j] = h * max(1.0, abs(x0[j]))
        cols.append((f(x0 + d) - f(x0 - d)) / (2 * d[j]))
    return np.array(cols).T


@pytest.mark.parametrize("L, m", [(60, 500.0), (100, 500.0), (100, 1000.0), (85, 700.0)])
def test_eq12_matches_finite_difference_jacobian(us76, L, m):
    p = case(L, m)
    eq = equilibrium(p, us76)
    J = state_matrix(eq)
    fd = fd_jacobian(lambda xi: rhs_inplane(0.0, xi, p, us76), [eq.x, eq.y, 0.0, 0.0])
    np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-7 * np.abs(J).max())


def test_equilibrium_is_a_rest_point(us76):
    p = case(100)
    eq = equilibrium(p, us76)
    d = rhs_inplane(0.0, [eq.x, eq.y, 0, 0], p, us76)
    assert np.abs(d).max() < 1e-12 * p.Pi_s
    assert eq.l == pytest.approx(p.Pi_s / (p.Pi_s - 3.0), rel=1e-15)
    assert eq.tension_N == pytest.approx(3 * p.mass_kg * p.omega**2 * p.length_m * eq.l, rel=1e-12)


def test_routh_discriminant_sign_follows_the_eigenvalues(us76):
    for L in (40, 55, 75, 95, 110):
        la = linear_analysis(case(L), us76)
        assert la.stable == bool(np.all(la.eigenvalues.real < 0))


def test_routh_discriminant_of_a_known_polynomial():
    # (s^2 + 1)(s^2 + 4) is marginal: a1 = a3 = 0 -> R = 0
    assert routh_discriminant([1, 0, 5, 0, 4]) == 0.0
    # roots -1, -2, -3, -4: s^4 + 10 s^3 + 35 s^2 + 50 s + 24
    assert routh_discriminant([1, 10, 35, 50, 24]) == pytest.approx(
        (10 * 35 * 50 - 100 * 24 - 2500) / (35**2 - 96)
    )


def test_no_drag_libration_tends_to_sqrt3_for_a_stiff_tether(us76):
    la = linear_analysis(case(60, aero=False).with_(ea_N=2e10), us76)
    assert la.libration.eigenvalue.imag == pytest.approx(np.sqrt(3), rel=1e-5)
    assert la.elastic.eigenvalue.imag == pytest.approx(
        np.sqrt(la.equilibrium.params.Pi_s + 3), rel=1e-5
    )
    assert la.libration.damping_ratio == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("L, e, t", [(60, 1.5e-4, 0.7), (100, 1e-3, 3.1)])
def test_perturbation_jacobians_B_and_C_match_finite_differences(us76, L, e, t):
    p = case(L, e=e)
    eq = equilibrium(p, us76)
    xi = np.array([eq.x + 1e-3, eq.y - 2e-3, 1e-3, -2e-3])
    B, C = jacobians(t, xi, p, us76)
    fdB = fd_jacobian(lambda s: rhs_inplane(t, s, p, us76, x_B=0.0, y_B=0.0), xi)
    fdC = fd_jacobian(lambda b: rhs_inplane(t, xi, p, us76, x_B=b[0], y_B=b[1]), [0.0, 0.0])
    np.testing.assert_allclose(B, fdB, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(C, fdC, rtol=1e-5, atol=1e-6)


def test_characteristic_matrix_is_singular_at_the_eigenvalues(us76):
    la = linear_analysis(case(100), us76)
    for sigma in la.eigenvalues:
        A = characteristic_matrix(la.equilibrium, sigma)
        assert abs(np.linalg.det(A)) < 1e-9 * abs(
            np.linalg.det(characteristic_matrix(la.equilibrium, sigma + 0.1))
        )


def test_scaling_the_density_leaves_the_critical_length_where_it_is(us76):
    """Every drag term of Eq. (13) is proportional to delta, so R's sign follows lambda alone:
    1.3 times the air moves R = 0 by nothing (docs/reproduction.md), while the damping grows
    by the factor."""
    from tethersat.analysis.reproduce import _Scaled, _Shifted

    p = case(60.0)
    base, dense = us76, _Scaled(us76, 1.3)
    assert critical_length_m(p, dense) == pytest.approx(critical_length_m(p, base), rel=1e-6)
    lb, ld = linear_analysis(p, base).libration, linear_analysis(p, dense).libration
    assert ld.eigenvalue.real == pytest.approx(1.3 * lb.eigenvalue.real, rel=0.05)
    # a changed gradient does move it: the profile read 4 km lower
    assert critical_length_m(p, _Shifted(us76, 4e3)) < critical_length_m(p, base) - 1e3


def _grid_batch():
    """A 6 x 5 grid of lengths and masses with the paper's other parameters, two orbits and
    drag on and off: as a ParamBatch and as the SystemParams it stands for."""
    from tethersat.model.params import ParamBatch, SystemParams

    L, m = np.meshgrid(np.linspace(20e3, 105e3, 6), np.linspace(100.0, 1500.0, 5))
    e = np.where(np.arange(L.size) % 3 == 0, 1.5e-4, 0.0)
    i = np.where(np.arange(L.size) % 2 == 0, 0.5, 0.0)
    aero = np.arange(L.size) % 7 != 0
    batch = ParamBatch(
        length_m=L.ravel(), mass_kg=m.ravel(), eccentricity=e, inclination_rad=i, aero=aero
    )
    points = [
        SystemParams(
            length_m=float(a),
            mass_kg=float(b),
            eccentricity=float(c),
            inclination_rad=float(d),
            aero=bool(f),
        )
        for a, b, c, d, f in zip(L.ravel(), m.ravel(), e, i, aero)
    ]
    return batch, points


def test_a_param_batch_has_its_points_groups_to_the_bit():
    from tethersat.model.dynamics import Coefficients

    batch, points = _grid_batch()
    assert list(batch) == points  # batch[j] is point j, validated
    for name in ("omega", "Pi_l", "Pi_s", "Pi_A", "Pi_Omega", "stretched_length"):
        np.testing.assert_array_equal(
            getattr(batch, name), [getattr(p, name) for p in points], err_msg=name
        )
    k = Coefficients.of(batch)
    for j, p in enumerate(points):
        assert tuple(float(c[j]) for c in k) == tuple(Coefficients.of(p))
    assert not batch.Pi_A[0] and batch.Pi_A[1] > 0.0  # point 0 has no drag


def test_linear_analyses_of_a_batch_equal_those_of_its_points(us76):
    from tethersat.analysis.stability import linear_analyses

    batch, points = _grid_batch()
    a, b = linear_analyses(batch, us76), linear_analyses(points, us76)
    np.testing.assert_array_equal(a.equilibria.x, b.equilibria.x)
    np.testing.assert_array_equal(a.eigenvalues, b.eigenvalues)
    np.testing.assert_array_equal(a.routh, b.routh)
    assert a.equilibria[4].params == points[4].with_(eccentricity=0.0, inclination_rad=0.0)


def test_a_param_batch_refuses_a_point_as_system_params_would_naming_its_index():
    from tethersat.errors import ParameterError
    from tethersat.model.params import ParamBatch, SystemParams

    L = np.full(12, 100e3)
    L[7] = 150e3  # the subsatellite would sit below 80 km
    with pytest.raises(ParameterError) as batch_err:
        ParamBatch(length_m=L)
    with pytest.raises(ParameterError) as point_err:
        SystemParams(length_m=150e3)
    assert str(batch_err.value) == str(point_err.value)
    assert batch_err.value.index == 7
    m = np.full(3, 500.0)
    m[2] = np.nan
    with pytest.raises(ParameterError, match="mass_kg must be in") as exc:
        ParamBatch(mass_kg=m)
    assert exc.value.index == 2
    with pytest.raises(ParameterError, match="aero must be true or false"):
        ParamBatch(aero=np.array([1, 0]))
