"""The layering: the core knows no FMI library; only fmu_src/ imports pythonfmu and only
tethersat.cosim imports fmpy."""

import ast
import re
import subprocess
import sys
from pathlib import Path

from tethersat.fmu.tables import FMU_NAMES

ROOT = Path(__file__).resolve().parents[1]

BLOCK = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('fmpy', 'pythonfmu'):
            raise ImportError('blocked: ' + name)
sys.meta_path.insert(0, Block())
"""


def test_core_imports_and_runs_with_fmpy_and_pythonfmu_blocked():
    code = (
        BLOCK
        + """
import tethersat, tethersat.model.params, tethersat.model.atmosphere, tethersat.model.frame
import tethersat.model.dynamics, tethersat.analysis.stability, tethersat.analysis.perturbation
import tethersat.integrate.reference, tethersat.integrate.simulation
import tethersat.analysis.figures, tethersat.analysis.reproduce, tethersat.cli, tethersat.fmu.models
from tethersat.integrate.simulation import simulate
from tethersat.model.params import SystemParams
r = simulate(SystemParams(length_m=60e3), orbits=0.1)
print(len(r.time_s))
"""
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert int(r.stdout) == 55


def fmi_imports(f: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return names & {"fmpy", "pythonfmu"}


def test_fmi_imports_stay_in_their_layer():
    for f in (ROOT / "tethersat").rglob("*.py"):
        found = fmi_imports(f)
        assert not found or (found == {"fmpy"} and "cosim" in f.parts), f"{f}: {found}"
    # pythonfmu only in the glue; the slave scripts only name their model
    assert fmi_imports(ROOT / "fmu_src" / "_slave_base.py") == {"pythonfmu"}
    slaves = [
        f
        for f in (ROOT / "fmu_src").glob("*.py")
        if f.name not in ("__init__.py", "_slave_base.py")
    ]
    assert len(slaves) == len(FMU_NAMES) and not any(fmi_imports(f) for f in slaves)


# a document with its folder (docs/model.md), a capitalised one (README.md), a benchmark; in
# markdown also a bare sibling (reproduction.md)
REFERENCE = re.compile(
    r"(?<![\w/.-])((?:[\w-]+/)+[\w-]+\.md|[A-Z][\w-]*\.md|"
    r"benchmarks/[\w-]+\.py)\b"
)
SIBLING = re.compile(r"\]\(([\w-]+\.md)\)")


def test_every_document_and_benchmark_the_sources_name_is_in_the_repository():
    files = [
        ROOT / "README.md",
        *ROOT.glob("docs/*.md"),
        *ROOT.glob("tethersat/**/*.py"),
        *ROOT.glob("fmu_src/*.py"),
        *ROOT.glob("tests/*.py"),
        *ROOT.glob("tools/*.py"),
        *ROOT.glob("benchmarks/*.py"),
        *ROOT.glob("scenarios/*.toml"),
        *ROOT.glob("sweeps/*.toml"),
        ROOT / "pyproject.toml",
    ]
    missing, seen = [], 0
    for f in files:
        text = f.read_text()
        assert "shared" + "/" not in text, f"{f} points at notes outside the repository"
        refs = REFERENCE.findall(text) + (SIBLING.findall(text) if f.suffix == ".md" else [])
        for ref in refs:
            seen += 1
            if not any((base / ref).exists() for base in (ROOT, f.parent, ROOT / "docs")):
                missing.append(f"{f.relative_to(ROOT)}: {ref}")
    assert not missing
    assert seen > 20  # the pattern finds the references (docs/model.md, README.md, ...)


def test_imports_are_at_the_top_but_for_heavy_ones_deferred_with_a_reason():
    """A function-level import is a heavy dependency (numba, dask, matplotlib and its Pillow,
    pymsis, scipy) or, in the CLI, the co-simulation layer (the core commands run without
    fmpy), and the line or the one before says why it is deferred."""
    heavy = ("numba", "dask", "matplotlib", "PIL", "pymsis", "scipy")
    bad = []
    for f in [*ROOT.glob("tethersat/**/*.py"), *ROOT.glob("fmu_src/*.py")]:
        lines = f.read_text().splitlines()
        for node in ast.walk(ast.parse("\n".join(lines))):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for sub in ast.walk(node):
                if not isinstance(sub, (ast.Import, ast.ImportFrom)):
                    continue
                mod = sub.module if isinstance(sub, ast.ImportFrom) else sub.names[0].name
                level = getattr(sub, "level", 0)
                allowed = (level == 0 and (mod or "").split(".")[0] in heavy) or (
                    f.name == "cli.py" and level == 1 and (mod or "").startswith("cosim.")
                )
                # the reason: on the line, or in a comment run just above (one block of
                # deferred imports shares one)
                k = sub.lineno - 1
                while k > 0 and lines[k - 1].strip().startswith(("from ", "import ")):
                    k -= 1
                comment = []  # the comment block just above the run of imports
                while k > 0 and lines[k - 1].strip().startswith("#"):
                    comment.append(lines[k - 1])
                    k -= 1
                said = "deferred" in lines[sub.lineno - 1] or any("deferred" in c for c in comment)
                if not (allowed and said):
                    bad.append(f"{f.relative_to(ROOT)}:{sub.lineno}: {lines[sub.lineno - 1]}")
    assert not bad, "\n".join(bad)
