"""Numbers of the paper, each tagged with its place. Tolerances are stated; where the model as
written does not reproduce the paper, the test pins our value and docs/reproduction.md explains."""

import math

import pytest

from tethersat.analysis import figures as analysis
from tethersat.analysis.reproduce import case, delta_y_ratio, delta_z, run_t
from tethersat.analysis.stability import critical_length_m, linear_analysis


def test_eigenvalues_at_60_km(us76):
    # Sec. II: sigma_1,2 = -4.7e-5 +- 1.74i, sigma_3,4 = -7e-5 +- 21.7i (l_u = 60 km, m = 500 kg)
    la = linear_analysis(case(60), us76)
    assert la.libration.eigenvalue.imag == pytest.approx(1.74, rel=0.01)
    assert la.elastic.eigenvalue.imag == pytest.approx(21.7, rel=0.01)
    assert la.elastic.eigenvalue.real == pytest.approx(-7e-5, rel=0.05)
    # Libration damping: ours is -5.69e-6, 8x below the paper's -4.7e-5 (reproduction.md): pinned.
    assert la.libration.eigenvalue.real == pytest.approx(-5.694e-6, rel=0.01)
    assert la.stable


def test_routh_and_damping_at_100_km(us76):
    # Sec. II (Fig. 4): R = -2.7e-3; text after Fig. 5: zeta = -1.1e-2 (500 kg), -1.9e-2 (1000 kg)
    la = linear_analysis(case(100), us76)
    assert la.routh == pytest.approx(-2.7e-3, rel=0.03)
    assert not la.stable
    assert la.libration.damping_ratio == pytest.approx(-1.1e-2, rel=0.06)
    assert linear_analysis(case(100, 1000.0), us76).libration.damping_ratio == pytest.approx(
        -1.9e-2, rel=0.06
    )


def test_tether_length_of_neutral_stability(us76):
    # Sec. II (Fig. 3): R = 0 at l_u = 61 km for 500 kg; ours 63.24 km (+3.7 %), pinned.
    L = critical_length_m(case(60), us76)
    assert L == pytest.approx(61e3, rel=0.05)
    assert L == pytest.approx(63.24e3, rel=2e-3)


def test_phase_plane_ellipse_at_61_km_circular():
    # Sec. II (Fig. 3): e = 0 ellipse, semi-axes theta = 1.6e-3, theta_dot = 2.8e-3
    th, thd = analysis.pitch_semi_axes(run_t(case(61), 70.0))
    assert th == pytest.approx(1.6e-3, rel=0.03)
    assert thd == pytest.approx(2.8e-3, rel=0.03)


def test_no_drag_ellipse_at_100_km():
    # Sec. II (Fig. 4 text): without aerodynamics, e = 1.5e-4: theta = 9.8e-4, theta_dot = 1.7e-3
    th, thd = analysis.pitch_semi_axes(run_t(case(100, e=1.5e-4, aero=False), 70.0))
    assert th == pytest.approx(9.8e-4, rel=0.03)
    assert thd == pytest.approx(1.7e-3, rel=0.03)


def test_fig4_eccentricity_makes_the_pitch_several_times_larger():
    # Sec. II (Fig. 4): e = 0 grows (unstable); e = 1.5e-4 "several times larger"
    a = run_t(case(100), 70.0)
    b = run_t(case(100, e=1.5e-4), 70.0)
    dev = abs(a.out["pitch_rad"] - a.eq.pitch_rad)
    n = len(dev) // 11
    assert dev[-n:].max() > 2.0 * dev[:n].max()  # grows over 11 orbits
    ratio = (
        analysis.summary(b)["max_abs_pitch_dev_rad"] / analysis.summary(a)["max_abs_pitch_dev_rad"]
    )
    assert ratio > 3.0


def test_fig5_ratio_is_one_for_short_tethers_and_large_for_long_ones():
    # Fig. 5: ~1 below 80 km; much larger above; smaller for the heavier subsatellite
    assert delta_y_ratio(60, 500.0) == pytest.approx(1.0, abs=0.02)
    assert delta_y_ratio(75, 500.0) == pytest.approx(1.0, abs=0.05)
    r500, r1000 = delta_y_ratio(90, 500.0), delta_y_ratio(90, 1000.0)
    assert r500 > 3.0 and 1.5 < r1000 < r500


def test_fig9_delta_z_grows_with_length_and_falls_with_mass():
    # Fig. 9: Delta z small below 80 km, exponential increase above; smaller for 1000 kg
    z = [delta_z(L, 500.0, math.pi / 2) for L in (60, 80, 90, 95)]
    assert z[0] < z[1] < z[2] < z[3]
    assert z[3] / z[2] > 1.5 and z[2] / z[1] > 2.5  # faster than linear above 80 km
    assert delta_z(90, 1000.0, math.pi / 2) < z[2]


def test_fig6_and_fig7_spectral_peaks():
    # Sec. III: z spectrum peaks at 1, 2, 3 (Fig. 6); y spectrum at sqrt(3) and 2 (Fig. 7)
    from tethersat.analysis.reproduce import z_only_run

    p = case(60, i_rad=math.pi / 2)
    t, z = z_only_run(p, 70.0, 0.0025)
    fz = [f for f, _ in analysis.spectrum_peaks(t, z - z[0], n_peaks=3, min_freq=0.5)]
    assert fz == pytest.approx([1.0, 2.0, 3.0], abs=0.03)
    r = run_t(p, 70.0)
    fy = [
        f
        for f, _ in analysis.spectrum_peaks(
            r.t, r.states[:, 1] - r.states[0, 1], n_peaks=2, min_freq=1.2
        )
    ]
    assert fy == pytest.approx([math.sqrt(3), 2.0], abs=0.03)


def test_polar_orbit_altitude_variation():
    # Sec. III: "as high as 20 km" for a polar orbit; WGS-84 gives a - b = 21.4 km
    r = run_t(case(60, i_rad=math.pi / 2), 2 * math.pi)
    alt = r.out["altitude_m"]
    assert alt.max() - alt.min() == pytest.approx(21.38e3, rel=0.01)
