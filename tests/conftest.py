import pytest

from tethersat.atmosphere import default_us76
from tethersat.params import SystemParams


@pytest.fixture(scope="session")
def us76():
    return default_us76()


def case(length_km, mass_kg=500.0, e=0.0, i_rad=0.0, aero=True):
    return SystemParams(mass_kg=mass_kg, length_m=length_km * 1e3, eccentricity=e,
                        inclination_rad=i_rad, aero=aero)
