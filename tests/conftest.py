import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from tethersat.analysis.reproduce import case  # noqa: F401  (one copy: the paper's cases)
from tethersat.integrate import aot, backend
from tethersat.model.atmosphere import default_us76


def pytest_sessionstart(session):
    """The kernel's ahead-of-time module before anything loads a kernel (as `tethersat build`
    makes it): every test then runs on one backend, whatever its order. TETHERSAT_KERNEL=jit
    and python (.ci/run) run without it."""
    aot.ensure()


@pytest.fixture(scope="session")
def build_dir(tmp_path_factory):
    """Every FMU (FMU_NAMES), built once for the whole test session."""
    from tethersat.fmu.build import build_fmus

    d = tmp_path_factory.mktemp("build")
    build_fmus(d)
    return d


@pytest.fixture(scope="session")
def sc_build_dir(build_dir):
    """Every FMU as a self-contained build, once: in the session's build folder's
    self-contained/, where the README's `tethersat build --self-contained`, run as written
    in the reader's folder (tests/test_docs_commands.py), puts them too; built here unless
    that run made them from these sources."""
    from tethersat.fmu.build import build_fmus, carries_runtime, source_files
    from tethersat.fmu.tables import FMU_NAMES

    d = build_dir / "self-contained"
    newest = max(p.stat().st_mtime for p in source_files())
    fmus = [d / f"{n}.fmu" for n in FMU_NAMES]
    if not all(p.is_file() and p.stat().st_mtime > newest and carries_runtime(p) for p in fmus):
        build_fmus(d, self_contained=True)
    return d


@pytest.fixture(scope="session")
def sc_fmus(sc_build_dir):
    return {p.stem: p for p in sorted(sc_build_dir.glob("*.fmu"))}


@pytest.fixture(scope="session")
def reader_folder(build_dir, tmp_path_factory):
    """One working folder as a reader's clone is: the repository's scenarios and sweeps, and
    the FMUs built for this test session as build/ (tools/docs_figures.py's folder)."""
    return docs_figures().reader_folder(tmp_path_factory.mktemp("reader"), build_dir)


def reader_run(command: str, folder: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """A documented `tethersat ...` command as a reader types it, in ``folder``."""
    return subprocess.run(
        [sys.executable, "-m", "tethersat", *shlex.split(command)[1:]],
        capture_output=True, text=True, cwd=folder, timeout=timeout,
    )  # fmt: skip


REELED = ("deployment", "retrieval", "retrieval_uncontrolled")


@pytest.fixture(scope="session")
def reeled_runs(reader_folder):
    """`tethersat run scenarios/NAME.toml` of the three reeled scenarios, as
    docs/deployment.md shows it, in the reader's folder, once a session (22 s): {the command:
    its CompletedProcess}; each writes results/NAME/ there."""
    runs = {}
    for name in REELED:
        command = f"tethersat run scenarios/{name}.toml"
        runs[command] = reader_run(command, reader_folder, timeout=600)
    return runs


@pytest.fixture(scope="session")
def fmus(build_dir):
    return {p.stem: p for p in sorted(build_dir.glob("*.fmu"))}


def docs_page(name: str) -> str:
    """docs/NAME as the site shows it: its generated parts written (tools/docs_hooks.py)."""
    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "tools"))
    try:
        from docs_hooks import expand
    finally:
        sys.path.pop(0)
    return expand((root / "docs" / name).read_text())


def docs_figures():
    """tools/docs_figures.py, the one command that makes the site's images."""
    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "tools"))
    try:
        import docs_figures as module
    finally:
        sys.path.pop(0)
    return module


@pytest.fixture(scope="session")
def us76():
    return default_us76()


def pytest_collection_modifyitems(config, items):
    """TETHERSAT_KERNEL=python runs the physics tests on the pure backend (.ci/run); the few
    that would take minutes there (needs_compiled) run on the compiled backend only."""
    if backend.resolve().compiled:
        return
    skip = pytest.mark.skip(reason="minutes on the python backend: covered on the compiled one")
    for item in items:
        if "needs_compiled" in item.keywords:
            item.add_marker(skip)


SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def check_edited(tmp_path, name: str, old: str, new: str):
    """`tethersat check` of scenarios/<name>.toml with ``old`` replaced by ``new`` (which must
    be there): the completed process."""
    text = (SCENARIOS / f"{name}.toml").read_text()
    assert old in text, old
    bad = tmp_path / f"edited_{name}.toml"
    bad.write_text(text.replace(old, new))
    return subprocess.run(
        [sys.executable, "-m", "tethersat", "check", str(bad)], capture_output=True, text=True
    )
