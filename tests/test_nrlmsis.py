"""NRLMSIS 2.1 as an atmosphere (core and Atmosphere FMU model 3), the Orbit FMU's ground point,
and the orbit wired to the atmosphere: against pymsis itself, central differences, an
independent geodetic computation and the core's own along-orbit path."""

import datetime
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pymsis
import pytest
from conftest import check_edited
from fmpy import simulate_fmu

from tethersat.analysis.stability import linear_analysis
from tethersat.constants import EARTH_ROTATION_RAD_S, WGS84_A_M, WGS84_B_M
from tethersat.errors import AtmosphereRangeError, ParameterError
from tethersat.fmu.models.orbit import orbit_outputs
from tethersat.model.epoch import gmst_rad, parse_epoch
from tethersat.model.frame import geodetic_from_ecef
from tethersat.model.nrlmsis import NRLMSIS
from tethersat.model.params import SystemParams

ROOT = Path(__file__).resolve().parents[1]
CASES = [  # (epoch, t [s], latitude [deg], longitude [deg], altitude [km], f107, f107a, ap)
    ("1996-02-25T00:00:00Z", 0.0, 0.0, 0.0, 100.0, 70.0, 72.0, 4.0),
    ("1996-02-25T00:00:00Z", 3600.0, 45.0, -120.0, 150.0, 150.0, 150.0, 15.0),
    ("2003-10-29T06:00:00Z", 0.0, -60.0, 30.0, 250.0, 250.0, 180.0, 200.0),
    ("2019-12-21T12:00:00+00:00", 86400.0, 89.0, 179.0, 400.0, 68.0, 70.0, 2.0),
    ("2014-06-01T18:30:00Z", 120.0, 10.0, 300.0, 85.0, 120.0, 140.0, 30.0),
]


def _pymsis_rho(epoch, t, lat, lon, alt_km, f107, f107a, ap):
    date = np.datetime64(parse_epoch(epoch).replace(tzinfo=None)) + np.timedelta64(int(t), "s")
    out = pymsis.calculate(date, lon, lat, alt_km, f107, f107a, [[ap] * 7], version=2.1)
    return float(out[..., pymsis.Variable.MASS_DENSITY].ravel()[0])


@pytest.mark.parametrize("case", CASES)
def test_the_density_is_pymsis_at_the_same_date_place_altitude_and_indices(case):
    epoch, t, lat, lon, alt, f107, f107a, ap = case
    m = NRLMSIS(epoch, f107, f107a, ap)
    rho = float(m.density_at(alt * 1e3, math.radians(lat), math.radians(lon), t))
    assert rho == pytest.approx(_pymsis_rho(*case), rel=1e-9)
    # drho_dh agrees with a central difference over +-50 m (the difference itself carries
    # ~5e-4 of NRLMSIS's single-precision noise)
    r, g = m.density_and_gradient_at(alt * 1e3, math.radians(lat), math.radians(lon), t)
    up, down = (
        float(m.density_at(alt * 1e3 + d, math.radians(lat), math.radians(lon), t))
        for d in (50.0, -50.0)
    )
    assert r == rho
    assert g == pytest.approx((up - down) / 100.0, rel=3e-3)
    assert g < 0.0


@pytest.mark.parametrize("h0_km", [90.0, 120.0, 150.0, 250.0, 500.0])
def test_lambda_is_smooth_in_altitude(h0_km):
    """Over 2 km lambda follows a cubic to 1e-3 of itself (measured 4e-5 to 3e-4: NRLMSIS's
    single precision through the difference); the US76 table wiggles by 0.2-1 % (issue #13)."""
    col = NRLMSIS().column(0.3, 1.0, 3600.0)
    dh = np.linspace(-1.0, 1.0, 41)  # [km]
    lam = col.log_gradient(h0_km * 1e3 + dh * 1e3)
    assert np.all(lam < 0.0)
    resid = lam - np.polyval(np.polyfit(dh, lam, 3), dh)
    assert np.abs(resid).max() < 1e-3 * np.abs(lam).mean()


@pytest.mark.parametrize("h_km, ratio", [(150.0, 1.4), (400.0, 5.0)])
def test_solar_maximum_is_denser_than_minimum(h_km, ratio):
    """F10.7 = 250, Ap = 50 against 70, 4: the thermosphere swells, the more the higher (at
    local midnight on the epoch's day measured 1.49 at 150 km and 27 at 400 km)."""
    kw = dict(h_m=h_km * 1e3, lat_rad=0.0, lon_rad=0.0, t_s=0.0)
    rmin = float(NRLMSIS(f107=70.0, f107a=70.0, ap=4.0).density_at(**kw))
    rmax = float(NRLMSIS(f107=250.0, f107a=250.0, ap=50.0).density_at(**kw))
    assert rmax > ratio * rmin


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"f107": -70.0}, "f107 must be in (0, 1000] sfu, got -70.0"),
        ({"ap": 500.0}, "ap must be in [0, 400], got 500.0"),
        ({"epoch": "25/02/1996"}, "epoch must be an ISO 8601 UTC time"),
        ({"epoch": "1996-02-25T00:00:00+01:00"}, "epoch must be an ISO 8601 UTC time"),
        ({"epoch": "1996-02-25T00:00:00"}, "epoch must be an ISO 8601 UTC time"),
    ],
)
def test_bad_indices_and_epochs_are_refused_by_name(kwargs, needle):
    with pytest.raises(ParameterError, match=None) as exc:
        NRLMSIS(**kwargs)
    assert needle in str(exc.value)


def test_an_altitude_outside_the_model_is_refused():
    with pytest.raises(AtmosphereRangeError, match=r"altitude_m must be in \[80000, 1e6\]"):
        NRLMSIS().density_at(60e3, 0.0, 0.0)


def test_the_sidereal_angle_of_a_known_date():
    # IAU 1982 at J2000.0 is its constant term; Vallado's Example 3-5: 1992-08-20 12:14 UT1
    assert math.degrees(gmst_rad(parse_epoch("2000-01-01T12:00:00Z"))) == pytest.approx(
        280.46061837, abs=1e-8
    )
    t = datetime.datetime(1992, 8, 20, 12, 14, tzinfo=datetime.timezone.utc)
    assert math.degrees(gmst_rad(t)) == pytest.approx(152.578787886, abs=1e-6)


def _ecef(lat, lon, h):
    """The forward geodetic -> Earth-fixed formula, independent of geodetic_from_ecef."""
    e2 = 1.0 - (WGS84_B_M / WGS84_A_M) ** 2
    n = WGS84_A_M / math.sqrt(1.0 - e2 * math.sin(lat) ** 2)
    return (
        (n + h) * math.cos(lat) * math.cos(lon),
        (n + h) * math.cos(lat) * math.sin(lon),
        (n * (1.0 - e2) + h) * math.sin(lat),
    )


@pytest.mark.parametrize("lat_deg", [-89.9, -45.0, 0.0, 30.0, 60.0, 89.99])
def test_geodetic_coordinates_invert_the_forward_formula(lat_deg):
    lat, lon, h = math.radians(lat_deg), math.radians(-75.0), 210e3
    got = geodetic_from_ecef(*_ecef(lat, lon, h))
    assert got[0] == pytest.approx(lat, abs=1e-12)
    assert got[1] == pytest.approx(lon, abs=1e-12)
    assert got[2] == pytest.approx(h, abs=1e-5)


def test_a_polar_ground_track_reaches_the_pole_and_drifts_west_by_the_earth_rate():
    R0 = 6.5779e6
    omega = math.sqrt(3.986004418e14 / R0**3)
    theta0 = gmst_rad(parse_epoch("1996-02-25T00:00:00Z"))
    quarter = (math.pi / 2) / omega  # arg_latitude = pi/2
    top = orbit_outputs(R0, 0.0, math.pi / 2, quarter, 0.0, theta0)
    assert math.degrees(top["latitude"]) == pytest.approx(90.0, abs=1e-9)
    # the node after one revolution lies west of the first by the Earth's turn in that time
    T = 2 * math.pi / omega
    n0 = orbit_outputs(R0, 0.0, math.pi / 2, 0.0, 0.0, theta0, EARTH_ROTATION_RAD_S)
    n1 = orbit_outputs(R0, 0.0, math.pi / 2, T, 0.0, theta0, EARTH_ROTATION_RAD_S)
    assert n0["latitude"] == pytest.approx(0.0, abs=1e-12)
    west = math.remainder(n0["longitude"] - n1["longitude"], 2 * math.pi)
    assert west == pytest.approx(EARTH_ROTATION_RAD_S * T, rel=1e-9)
    # the node's longitude is the right ascension less the sidereal angle
    assert n0["longitude"] == pytest.approx(math.remainder(-theta0, 2 * math.pi), abs=1e-12)


def test_the_atmosphere_fmu_model_3_is_the_core_model(fmus):
    start = {
        "model": 3,
        "epoch": "2003-10-29T06:00:00Z",
        "f107": 250.0,
        "f107a": 180.0,
        "ap": 50.0,
        "altitude": 150e3,
        "latitude": 0.5,
        "longitude": -1.0,
    }
    res = simulate_fmu(
        str(fmus["Atmosphere"]),
        stop_time=60.0,
        output_interval=10.0,
        start_values=start,
        output=["rho", "drho_dh"],
    )
    m = NRLMSIS("2003-10-29T06:00:00Z", 250.0, 180.0, 50.0)
    for t, rho, drho in zip(res["time"], res["rho"], res["drho_dh"]):
        assert (rho, drho) == m.density_and_gradient_at(150e3, 0.5, -1.0, t)  # time counts
    assert res["rho"][-1] != res["rho"][0]


def test_the_atmosphere_fmu_refuses_a_malformed_epoch_with_its_reason(fmus):
    from tethersat.cosim.master import Component, Master, System

    system = System([Component("air", fmus["Atmosphere"], {"model": 3, "epoch": "yesterday"})], [])
    res = Master(system, 10.0, record=["air.rho"]).run(20.0)
    assert res.error is not None and "air: " in res.error
    assert "epoch must be an ISO 8601 UTC time" in res.error and "'yesterday'" in res.error


def test_the_orbit_drives_the_tether_and_nrlmsis_through_the_fmus_as_the_core(build_dir):
    """default_solar_max: the Orbit drives the tether's orbiter (orbit_from_inputs) and the
    atmosphere's place, TetherSat -> Atmosphere the altitude, through the master (the tether
    stepped first), against tethersat.simulate with NRLMSIS along the orbit, from the same
    initial state: the same numbers to rounding (the orbiter's extrapolation inside a step)."""
    from tethersat.cosim.run import simulate_scenario
    from tethersat.cosim.scenario import load, tether_params
    from tethersat.integrate.simulation import initial_state, simulate
    from tethersat.model.atmosphere import default_us76

    sc = load(ROOT / "scenarios" / "default_solar_max.toml", build_dir)
    sc.stop_s = 3000.0
    res = simulate_scenario(sc)
    p, dy0 = tether_params(sc)
    s0, _ = initial_state(p, default_us76(), dy0)  # TetherSat starts at its US76 equilibrium
    msis = NRLMSIS("1996-02-25T00:00:00Z", 250.0, 250.0, 50.0)
    core = simulate(
        p, duration_s=3000.0, output_step_s=sc.step_s, atmosphere=msis, state0=s0, compiled=False
    )
    np.testing.assert_allclose(res["tether.pitch"], core.out["pitch_rad"], rtol=0, atol=1e-12)
    assert np.ptp(core.out["pitch_rad"]) > 0.1
    # the orbit's ground point reaches the pole within the run
    assert np.abs(res["orbit.latitude"]).max() > math.radians(89.0)


def test_a_scenario_whose_orbit_and_atmosphere_count_from_different_epochs_is_refused(tmp_path):
    r = check_edited(
        tmp_path,
        "default_solar_max",
        'ap = 50.0, epoch = "1996-02-25T00:00:00Z"',
        'ap = 50.0, epoch = "1996-03-01T00:00:00Z"',
    )
    assert r.returncode == 2
    assert "must be the same time" in r.stderr and "Traceback" not in r.stderr


def test_linear_at_a_place_reports_the_nrlmsis_density_and_gradient():
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "tethersat",
            "linear",
            "--length-km",
            "100",
            "--mass-kg",
            "500",
            "--atmosphere",
            "nrlmsis",
            "--f107",
            "250",
            "--f107a",
            "250",
            "--ap",
            "50",
            "--latitude-deg",
            "45",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    col = NRLMSIS(f107=250.0, f107a=250.0, ap=50.0).column(math.radians(45.0), 0.0)
    air = d["atmosphere"]
    assert air["model"] == "nrlmsis"
    assert air["rho_kg_m3"] == pytest.approx(float(col.density(air["altitude_m"])), rel=1e-12)
    assert air["lambda_1_m"] == pytest.approx(float(col.log_gradient(air["altitude_m"])))
    p = SystemParams(length_m=100e3, mass_kg=500.0)
    assert d["routh_discriminant"] == pytest.approx(linear_analysis(p, col).routh, rel=1e-12)


def test_nrlmsis_without_a_place_says_how_to_use_it():
    p = SystemParams(length_m=60e3, mass_kg=500.0)
    with pytest.raises(TypeError, match=r"use \.column\(lat_rad, lon_rad, t_s\)"):
        linear_analysis(p, NRLMSIS())
