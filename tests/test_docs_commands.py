"""Every command the README and the guides show runs as written (issue: a documented command
exited with "expected one argument"). Commands are taken from code blocks (fenced or indented,
with or without a "$ " prompt) and from inline code; synopsis lines with placeholders
([--opt N], FILE, DIR, ...) are forms, not commands, and are left out."""

import re
from pathlib import Path

import pytest
from conftest import docs_figures, reader_run

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# a synopsis, not a command: an ellipsis, brackets, alternatives, a wildcard, a placeholder
FORM = re.compile(r"\.\.\.|[\[\]|*]|\b[A-Z]{2,}\b|\bX\.ssp\b|\bN\b")


def commands(text: str) -> list[str]:
    """The tethersat commands of a Markdown page, in order, each once."""
    found, fence = [], False
    lines = text.splitlines()
    for j, line in enumerate(lines):
        if line.strip().startswith("```"):
            fence = not fence
            continue
        indented = line.startswith("    ") and (
            j == 0 or not lines[j - 1].strip() or lines[j - 1].startswith("    ")
        )
        if fence or indented:
            m = re.search(r"(?:^|&& )(tethersat .*?)\s*(?:#.*)?$", line.strip().removeprefix("$ "))
            found += [m.group(1)] if m else []
        else:
            found += re.findall(r"`(tethersat [^`]+)`", line)
    return [c for c in dict.fromkeys(found) if _runnable(c)]


def _runnable(c: str) -> bool:
    """A whole command: no placeholder, and a subcommand with arguments (or --help)."""
    return not FORM.search(c) and (len(c.split()) > 2 or c.split()[1].startswith("--"))


CASES = [(page, c) for page in PAGES for c in commands(page.read_text())]
# each command once, on the first page that shows it (four pages show the default's run)
FIRST: dict[str, Path] = {}
for _page, _c in CASES:
    FIRST.setdefault(_c, _page)


def test_the_pages_show_commands_to_run():
    assert len(CASES) >= 15
    assert any("--reel-growth-1-s -1e-4" in c for _, c in CASES)


@pytest.mark.parametrize("page", [p for p in PAGES if p in FIRST.values()], ids=lambda p: p.name)
def test_every_command_on_the_page_runs_as_written(page, reader_folder, reeled_runs):
    """The page's commands in their order, those no earlier page showed, in one reader's
    folder for every page (fmus.md's export-ssp leaves its file for scenarios.md's run); the
    reeled scenarios' runs are the session's (tests/test_scenarios.py reads them too)."""
    for c in commands(page.read_text()):
        if FIRST[c] != page:
            continue
        if c in reeled_runs:
            r = reeled_runs[c]
            assert r.returncode == 0, f"{page.name}: {c}\n{r.stderr[-2000:]}"
            continue
        r = reader_run(c, reader_folder)
        assert r.returncode == 0, f"{page.name}: {c}\n{r.stderr[-2000:]}"
        assert "Traceback" not in r.stderr


def test_each_guides_picture_is_the_file_its_pages_commands_write(reader_folder):
    """The guides' pictures (tools/docs_figures.py's table): the commands their pages show,
    run above in the reader's folder, write the file each picture is made from, a PNG of the
    picture's size (its pixels are the run's, re-encoded; tests/test_docs.py checks that the
    picture is current for its sources). A command the test above did not run here (this test
    alone) is run now."""
    from PIL import Image

    made = docs_figures()
    for f in made.FIGURES:
        out = reader_folder / f.output
        if not out.is_file():
            for c in f.commands:
                r = reader_run(c, reader_folder)
                assert r.returncode == 0, f"{c}\n{r.stderr[-2000:]}"
        assert out.is_file(), f"{' && '.join(f.commands)} wrote no {f.output}"
        with Image.open(out) as ran, Image.open(made.GUIDES / f.file) as shown:
            assert ran.size == shown.size, (f.file, ran.size, shown.size)
            assert ran.format == shown.format == "PNG"
