import pytest

from tethersat.atmosphere import default_us76
from tethersat.reproduce import case  # noqa: F401  (one copy: the paper's cases)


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
