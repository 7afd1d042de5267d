"""Eqs. (17)-(24) against first principles, and the linear analysis against the kernel.

The reference here shares no code with ``tethersat.model``: the subsatellite's acceleration is
built with vector algebra in an Earth-centred inertial frame (node on the X axis, Earth rotation
along Z) and then projected on the paper's rotating frame (x = -e_r toward the Earth, y = -e_t
opposite to the orbital velocity, z = e_n along the orbit normal):

* gravity: the tidal term of a point-mass Earth at the reference point,
  (mu/R0^3) (3 (rho . e_r) e_r - rho), with the centrifugal -W x (W x rho) and Coriolis
  -2 W x rho' of the frame rotating at W = omega e_n ("reduced gravity", Sec. II);
* the tether: -EA eps (rho - rho_B)/(m l), eps = max(l/l_u - 1, 0), rho_B from Eq. (4);
* drag: -(rho C_D S / 2 m) |V| V with V the velocity relative to the air rotating with the Earth,
  rho' + (W - Omega_E) x r_v, where the transport velocities are taken on the local vertical
  through the subsatellite, r_v = (R0 - l_u x) e_r: the paper neglects the lateral offsets y and
  z there ("after some small terms have been neglected", Sec. III; docs/model.md);
* the density at the altitude |r_v| - R_E(phi), phi the geocentric latitude of r_v on the
  WGS-84 ellipsoid (Eq. 24), from an exponential density written out here.

Any flipped sign or swapped trigonometric function in the kernel's drag, wind or oblate-Earth
terms breaks the 1e-12 agreement (tools/mutation_check.py proves it).
"""

import math

import numpy as np
import pytest

from tethersat.analysis.stability import equilibrium, state_matrix
from tethersat.errors import ParameterError
from tethersat.model.dynamics import Coefficients, derivatives, no_air
from tethersat.model.params import SystemParams

MU = 3.986004418e14
A_WGS84, B_WGS84 = 6378137.0, 6356752.3
RHO_L = 1.225


def delta_exponential(h):
    """An exponential atmosphere [-]: 5.604e-7 kg/m^3 at 100 km, scale height 6.5 km."""
    return 5.604e-7 * math.exp(-(h - 100e3) / 6.5e3) / RHO_L


def first_principles(p: SystemParams, t: float, s, delta=delta_exponential) -> np.ndarray:
    """(du, dv, dw) [-] of the subsatellite by vector algebra in the inertial frame."""
    x, y, z, u, v, w = s
    R0, L = p.orbit_radius_m, p.length_m
    om = math.sqrt(MU / R0**3)
    ci, si = math.cos(p.inclination_rad), math.sin(p.inclination_rad)
    e_r = np.array([math.cos(t), math.sin(t) * ci, math.sin(t) * si])
    e_t = np.array([-math.sin(t), math.cos(t) * ci, math.cos(t) * si])
    e_n = np.cross(e_r, e_t)
    ex, ey, ez = -e_r, -e_t, e_n
    rho = L * (x * ex + y * ey + z * ez)
    rho_dot = L * om * (u * ex + v * ey + w * ez)
    W = om * e_n
    # gravity gradient and the rotating frame
    acc = (
        (MU / R0**3) * (3.0 * (rho @ e_r) * e_r - rho)
        - np.cross(W, np.cross(W, rho))
        - 2.0 * np.cross(W, rho_dot)
    )
    # the tether, toward the orbiter on its relative ellipse (Eq. 4)
    e = p.eccentricity
    rho_B = L * (e * (R0 / L) * math.cos(t) * ex - 2.0 * e * (R0 / L) * math.sin(t) * ey)
    d = rho - rho_B
    length = np.linalg.norm(d)
    stretch = max(length / L - 1.0, 0.0)
    acc += -p.ea_N * stretch * d / (p.mass_kg * length)
    # drag against the air that turns with the Earth, on the local vertical
    if p.aero:
        r_v = (R0 - L * x) * e_r
        omega_E = p.earth_rate_rad_s * np.array([0.0, 0.0, 1.0])
        V = rho_dot + np.cross(W - omega_E, r_v)
        sin_phi = r_v[2] / np.linalg.norm(r_v)
        cos_phi = math.sqrt(1.0 - sin_phi**2)
        R_E = A_WGS84 * B_WGS84 / math.hypot(B_WGS84 * cos_phi, A_WGS84 * sin_phi)
        rho_air = RHO_L * delta(np.linalg.norm(r_v) - R_E)
        acc += -(rho_air * p.cds_m2 / (2.0 * p.mass_kg)) * np.linalg.norm(V) * V
    a = acc / (om * om * L)
    return np.array([a @ ex, a @ ey, a @ ez])


def random_cases(n, seed):
    rng = np.random.default_rng(seed)
    made = 0
    while made < n:
        try:
            p = SystemParams(
                mass_kg=rng.uniform(200, 2000),
                length_m=rng.uniform(30e3, 100e3),
                ea_N=rng.uniform(1e4, 5e4),
                cds_m2=rng.uniform(0.5, 4.0),
                eccentricity=rng.choice([0.0, rng.uniform(0, 0.01)]),
                inclination_rad=rng.uniform(0.0, math.pi),
                earth_rate_rad_s=rng.uniform(0.0, 1e-4),
            )
        except ParameterError:  # a tether too long for that orbit: draw again
            continue
        made += 1
        t = rng.uniform(0.0, 40.0)
        s = (
            rng.uniform(0.85, 1.15),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.1, 0.1),
            rng.uniform(-0.02, 0.02),
            rng.uniform(-0.02, 0.02),
            rng.uniform(-0.02, 0.02),
        )
        yield p, t, s


@pytest.mark.parametrize("seed", range(4))
def test_the_kernel_is_the_inertial_vector_algebra_to_1e_12(seed):
    n = 0
    for p, t, s in random_cases(50, seed):
        k = Coefficients.of(p)
        got = np.array(derivatives(t, *s, k, delta_exponential)[3:])
        ref = first_principles(p, t, s)
        scale = np.abs(ref).max()
        assert np.abs(got - ref).max() <= 1e-12 * scale, (p, t, s, got, ref)
        # the drag alone, and the gravity and tether alone, each against the reference
        free = np.array(derivatives(t, *s, k, no_air)[3:])
        ref_free = first_principles(p.with_(aero=False), t, s)
        assert np.abs(free - ref_free).max() <= 1e-12 * scale
        drag = got - free
        assert np.abs(drag - (ref - ref_free)).max() <= 1e-12 * scale
        n += np.abs(drag).max() > 1e-6 * scale  # the drag really was exercised
    assert n >= 30


def test_a_slack_tether_pulls_nothing_in_the_reference_and_the_kernel():
    p = SystemParams(inclination_rad=1.0, aero=False)
    s = (0.5, 0.2, 0.05, 0.0, 0.0, 0.0)  # l < 1: slack
    got = np.array(derivatives(3.0, *s, Coefficients.of(p), no_air)[3:])
    ref = first_principles(p, 3.0, s)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(got, [3 * 0.5, 0.0, -0.05], rtol=0, atol=1e-14)  # Hill only


def test_the_cross_wind_of_a_polar_orbit_pushes_along_the_orbit_normal_as_cos_t():
    """Eq. (22): at the node (t = 0) the air, turning with the Earth, crosses a polar orbit
    eastward, so the relative wind (and the drag with it) points along -z; at t = pi/2 (over the
    pole) there is none."""
    p = SystemParams(inclination_rad=math.pi / 2)
    s = (1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    k = Coefficients.of(p)
    at_node = derivatives(0.0, *s, k, delta_exponential)[5] - derivatives(0.0, *s, k, no_air)[5]
    at_pole = (
        derivatives(math.pi / 2, *s, k, delta_exponential)[5]
        - derivatives(math.pi / 2, *s, k, no_air)[5]
    )
    assert at_node < 0.0
    assert abs(at_pole) < 1e-12 * abs(at_node)
    assert at_node == pytest.approx(
        first_principles(p, 0.0, s)[2] - first_principles(p.with_(aero=False), 0.0, s)[2], rel=1e-12
    )


@pytest.mark.parametrize("length_km, mass_kg", [(60, 500.0), (100, 500.0), (100, 1000.0)])
def test_the_linear_state_matrix_is_the_finite_difference_jacobian_of_the_kernel(
    us76, length_km, mass_kg
):
    """Eq. (12) with Eqs. (13a-c) against central differences of the 3-D kernel about the
    equilibrium (e = 0, i = 0), in the in-plane variables (x, y, u, v)."""
    p = SystemParams(length_m=length_km * 1e3, mass_kg=mass_kg)
    eq = equilibrium(p, us76)
    k = Coefficients.of(p)
    s0 = np.array([eq.x, eq.y, 0.0, 0.0, 0.0, 0.0])
    cols = (0, 1, 3, 4)  # x, y, u, v in the 6-state
    J = np.zeros((4, 4))
    for j, c in enumerate(cols):
        hstep = 1e-6 * max(1.0, abs(s0[c]))
        sp, sm = s0.copy(), s0.copy()
        sp[c] += hstep
        sm[c] -= hstep
        fp = np.array(derivatives(0.0, *sp, k, us76.delta))
        fm = np.array(derivatives(0.0, *sm, k, us76.delta))
        J[:, j] = ((fp - fm) / (2 * hstep))[list(cols)]
    lin = state_matrix(eq)
    np.testing.assert_allclose(lin, J, rtol=1e-6, atol=1e-9 * np.abs(lin).max())
    # Y_x (13c) is where the density gradient drives the instability: it was exercised
    assert abs(lin[3, 0] + p.Pi_s * eq.x * eq.y / eq.l**3) > 1e-6
