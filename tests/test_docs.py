"""The documentation: each example notebook runs top to bottom in a fresh kernel and shows
what it says; the API reference lists public, documented names only; the generated parts of
the guides are their sources' text. The site itself is built strictly and rendered in
tests/test_browser.py (and, with the notebooks executed, by .ci/run)."""

import importlib
import re
import shutil
import sys
from pathlib import Path

import nbformat
import pytest
from conftest import docs_figures, docs_page
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted(p.name for p in (ROOT / "examples").glob("*.ipynb"))

# what each notebook must print: the numbers it is there to show
SHOWS = {
    "stability.ipynb": [
        r"Routh discriminant R = -2\.627e-03 \(paper: -2\.7e-3\), stable: False",
        r"critical length for 500 kg: 63\.2 km \(paper: 61 km\)",
        r"\|mu\| = 1\.0504 per orbit, unstable in pitch",
    ],
    "polar_cosim.ipynb": [r"largest pitch difference over two orbits: (\S+) rad"],
    "sweep.ipynb": [r"54 points in", r"the same numbers, to the bit: True"],
}


def test_there_are_the_three_notebooks_the_site_shows():
    assert NOTEBOOKS == ["polar_cosim.ipynb", "stability.ipynb", "sweep.ipynb"]
    nav = (ROOT / "mkdocs.yml").read_text()
    assert all(f"examples/{n}" in nav for n in NOTEBOOKS)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_each_notebook_runs_top_to_bottom_in_a_fresh_kernel(tmp_path, name):
    """In a copy of the folders it reads (its FMUs are built into the copy's build/)."""
    for d in ("examples", "scenarios", "sweeps"):
        shutil.copytree(ROOT / d, tmp_path / d)
    path = tmp_path / "examples" / name
    nb = nbformat.read(path, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")  # kept clean
    NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    ).execute()  # raises CellExecutionError on the first failing cell
    text = "\n".join(
        o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs
    )
    images = sum("image/png" in o.get("data", {}) for c in nb.cells for o in c.get("outputs", []))
    assert images >= 1, "no figure shown"
    for pattern in SHOWS[name]:
        m = re.search(pattern, text)
        assert m, f"{name} does not print {pattern!r}:\n{text}"
    if name == "polar_cosim.ipynb":  # the coupled run and TetherSat alone agree
        assert float(re.search(SHOWS[name][0], text).group(1)) < 1e-3


def _reference():
    """(page, object path, member names) of every ::: block of docs/api/."""
    out = []
    for page in sorted((ROOT / "docs" / "api").glob("*.md")):
        text = page.read_text()
        for m in re.finditer(r"^::: ([\w.]+)\n((?:    .*\n)*)", text, re.M):
            members = re.search(r"members: \[([^\]]*)\]", m.group(2))
            names = [n.strip() for n in members.group(1).split(",")] if members else []
            out.append((page.name, m.group(1), names))
    return out


def test_the_api_reference_lists_public_documented_names_that_exist():
    blocks = _reference()
    assert len(blocks) >= 20
    seen = set()
    for page, path, members in blocks:
        module_name, _, obj_name = path.rpartition(".")
        try:
            obj = importlib.import_module(path)
        except ModuleNotFoundError:
            obj = getattr(importlib.import_module(module_name), obj_name)
        assert (obj.__doc__ or "").strip(), f"{page}: {path} has no docstring"
        for name in members:
            assert not name.startswith("_"), f"{page}: {path}.{name} is private"
            member = getattr(obj, name)  # AttributeError: listed but not there
            if callable(member) and not isinstance(member, type(sys)):
                assert (member.__doc__ or "").strip(), f"{page}: {path}.{name} has no docstring"
            seen.add(f"{path}.{name}")
    # the entry points a newcomer reaches for are all in it
    for must in (
        "tethersat.integrate.simulation.simulate",
        "tethersat.analysis.stability.linear_analysis",
        "tethersat.analysis.floquet.floquet",
        "tethersat.analysis.verdict.verdict",
        "tethersat.cosim.run.run_scenario",
        "tethersat.cosim.sweep.batched.run_batched",
        "tethersat.fmu.build.build_fmus",
    ):
        assert must in seen, must


def test_every_function_of_the_reference_documents_its_arguments_and_result():
    """The reference's functions have Google-style Args (each parameter, by name) and Returns
    sections (ruff's D417 checks the names of a section that exists; this, that it exists)."""
    import inspect

    missing = []
    for _page, path, members in _reference():
        try:
            obj = importlib.import_module(path)
        except ModuleNotFoundError:
            continue  # a class's own block: its fields are its docstring
        for name in members:
            f = getattr(obj, name)
            if not inspect.isfunction(f):
                continue
            doc = inspect.getdoc(f) or ""
            params = [n for n in inspect.signature(f).parameters if n not in ("self", "cls")]
            args = doc.partition("Args:")[2].partition("Returns:")[0]
            for n in params:
                if not re.search(rf"^\s+{n}:", args, re.M):
                    missing.append(f"{path}.{name}({n})")
            if "Returns:" not in doc and inspect.signature(f).return_annotation not in (
                "None",
                None,
            ):
                missing.append(f"{path}.{name} -> ?")
    assert not missing, missing


def test_the_parameter_table_of_the_reference_is_the_schema():
    from tethersat.model.schema import PARAMS

    page = docs_page("api/params.md")
    for p in PARAMS:
        assert f"| `{p.name}`" in page, p.name
    assert "| `ea_N` (system) | N | 20000 | (0, 1e12] | TetherSat.`EA` (parameter)" in page


def test_every_image_the_docs_show_exists_is_small_and_is_current_for_its_sources():
    """The images in docs/ are made by one command, never by hand (tools/docs_figures.py):
    each one a page shows is there, with alt text and a caption below it, a PNG under 150 KB
    whose bytes are the ones the command wrote (its hash in its folder's figures.json), and
    each figures.json names the sources its images were drawn from as they are now. Every
    image is shown; a guide's picture on the page the command table names, which shows the
    commands that made it. The verdicts the reproduction page prints are figures.json's."""
    import hashlib
    import json

    from test_docs_commands import commands

    from tethersat.analysis import paper_figures

    made = docs_figures()
    rerun = f"is stale: run {made.MADE_BY}"
    paper, guides = ROOT / "docs" / "figures", made.GUIDES
    manifests = {
        folder: (json.loads((folder / paper_figures.MANIFEST).read_text()), now)
        for folder, now in ((paper, paper_figures.inputs_sha256()), (guides, made.guides_sha256()))
    }
    for folder, (manifest, now) in manifests.items():
        assert manifest["inputs_sha256"] == now, f"{folder.relative_to(ROOT)} {rerun}"
    shown: dict[Path, Path] = {}
    for page in sorted((ROOT / "docs").rglob("*.md")):
        text = page.read_text()
        for m in re.finditer(r"!\[([^\]]*)\]\(([^)]+)\)", text):
            alt, target = m.groups()
            path = (page.parent / target).resolve()
            shown[path] = page
            assert alt.strip(), f"{page.name}: {target} has no alt text"
            assert text[m.end() :].startswith("\n\n*"), f"{page.name}: {target} has no caption"
            assert path.is_file(), f"{page.name} links {target}, which is not there"
            data = path.read_bytes()
            assert data.startswith(b"\x89PNG") and len(data) < paper_figures.MAX_PNG_BYTES
            manifest = manifests[path.parent][0]
            assert hashlib.sha256(data).hexdigest() == manifest["files"][path.name], target
    for folder, (manifest, _) in manifests.items():
        assert {folder / f for f in manifest["files"]} <= set(shown)  # every image is shown
    on_disk = {p.resolve() for p in (ROOT / "docs").rglob("*.png")}
    assert on_disk == set(shown), "an image no page shows, or one the command did not make"
    table = [{**f.__dict__, "commands": list(f.commands)} for f in made.FIGURES]
    assert manifests[guides][0]["figures"] == table, f"docs/figures/guides {rerun}"
    for f in made.FIGURES:  # on its page, which shows the commands that made it
        page = shown[guides / f.file]
        assert page.name == f.page
        assert set(f.commands) <= set(commands(page.read_text())), (f.file, f.commands)
    page = (ROOT / "docs" / "reproduction.md").read_text()
    for f in paper_figures.read(paper):
        assert f"### Fig. {f.number}" in page and f.verdict in page and f.caption in page
