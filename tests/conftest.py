import pytest

from tethersat import kernel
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


def pytest_collection_modifyitems(config, items):
    """TETHERSAT_KERNEL=python runs the physics tests on the pure backend (.ci/run); the few
    that would take minutes there (needs_compiled) run on the compiled backend only."""
    if kernel.COMPILED:
        return
    skip = pytest.mark.skip(reason="minutes on the python backend: covered on the compiled one")
    for item in items:
        if "needs_compiled" in item.keywords:
            item.add_marker(skip)
