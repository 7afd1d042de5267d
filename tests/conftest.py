import pytest

from tethersat.atmosphere import default_us76
from tethersat.params import SystemParams


@pytest.fixture(scope="session")
def build_dir(tmp_path_factory):
    """The three FMUs, built once for the whole test session."""
    from tethersat.fmu.build import build_fmus

    d = tmp_path_factory.mktemp("build")
    build_fmus(d)
    return d


@pytest.fixture(scope="session")
def fmus(build_dir):
    return {p.stem: p for p in sorted(build_dir.glob("*.fmu"))}


@pytest.fixture(scope="session")
def us76():
    return default_us76()


def case(length_km, mass_kg=500.0, e=0.0, i_rad=0.0, aero=True):
    return SystemParams(
        mass_kg=mass_kg, length_m=length_km * 1e3, eccentricity=e, inclination_rad=i_rad, aero=aero
    )
