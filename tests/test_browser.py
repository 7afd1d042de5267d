"""report.html and each FMU's documentation/index.html in a real browser (headless Chromium):
every image loads and no text overflows its box, at a laptop's width. The screenshots land in
the test's temp dir. `.ci/run` installs Debian's chromium when it is missing and sets
TETHERSAT_REQUIRE_BROWSER, so that there a missing browser fails instead of skipping."""

import html
import json
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tethersat.fmu.tables import FMU_NAMES

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None)
pytestmark = pytest.mark.skipif(
    CHROMIUM is None and not os.environ.get("TETHERSAT_REQUIRE_BROWSER"),
    reason="no chromium on PATH (.ci/run installs it)",
)
ROOT = Path(__file__).resolve().parents[1]
WIDTH = 900  # a laptop window beside another: narrower than the report's 60em column

# runs in the page once everything has loaded; its verdict is read back from the DOM. Every
# image must have loaded and the page be no wider than the window; /*BOXES*/ is the rule for
# the boxes' contents
_FRAME = """<script>
window.addEventListener('load', () => {
  const bad = [];
  for (const img of document.images)
    if (!(img.complete && img.naturalWidth > 0)) bad.push('image not loaded: ' + img.src);
/*BOXES*/
  if (document.documentElement.scrollWidth > window.innerWidth + 1)
    bad.push('page wider than the window');
  const out = document.createElement('pre');
  out.id = 'tethersat-check';
  out.textContent = JSON.stringify({images: document.images.length, problems: bad});
  document.body.appendChild(out);
});
</script>"""

# our pages (the reports, the FMUs' documentation): no box's text overflows it
CHECK = _FRAME.replace(
    "/*BOXES*/",
    """  for (const el of document.body.querySelectorAll('*')) {
    const cs = getComputedStyle(el);
    if (cs.display === 'inline' || ['auto', 'scroll'].includes(cs.overflowX)) continue;
    if (el.scrollWidth > el.clientWidth + 1)
      bad.push('overflow: <' + el.tagName.toLowerCase() + '> ' + el.textContent.slice(0, 60));
  }""",
)

# the documentation site's pages: Material lays out its own navigation off-screen and lets tables
# scroll within the column, so there the rule is what our content does: nothing past the text
# column unless a box scrolls it
SITE_CHECK = _FRAME.replace(
    "/*BOXES*/",
    """  const scrolled = el => {
    for (let a = el.parentElement; a; a = a.parentElement)
      if (['auto', 'scroll', 'hidden'].includes(getComputedStyle(a).overflowX)) return true;
    return false;
  };
  const column = document.querySelector('article').getBoundingClientRect().right;
  for (const el of document.querySelectorAll('article *')) {
    const r = el.getBoundingClientRect();
    const spills = getComputedStyle(el).overflowX === 'visible' &&
      el.scrollWidth > el.clientWidth + 20;
    if (r.width > 0 && (r.right > column + 20 || spills) && !scrolled(el))
      bad.push('past the column: <' + el.tagName.toLowerCase() + '> ' +
        el.textContent.slice(0, 60));
  }
  // a command block that scrolls hides the end of the command: it must wrap instead
  for (const box of document.querySelectorAll('article pre, article pre > code'))
    if (getComputedStyle(box).display !== 'inline' && box.scrollWidth > box.clientWidth + 1)
      bad.push('cut off: <pre> ' + box.textContent.slice(0, 60));
  for (const img of document.querySelectorAll('article img'))
    if (!img.alt) bad.push('no alt text: ' + img.src);""",
)


def render(page: Path, shot: Path | None, check: str = CHECK, width: int = WIDTH) -> dict:
    """The page's check result, and its screenshot at ``shot`` (none when None: half the
    time), in a window ``width`` pixels wide."""
    assert CHROMIUM is not None, "TETHERSAT_REQUIRE_BROWSER is set but chromium is not on PATH"
    probe = page.with_name(f"_check_{page.name}")
    probe.write_text(page.read_text().replace("</body>", check + "</body>"))
    common = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",  # CI runs as root
        "--disable-gpu",
        f"--window-size={width},1200",
        "--virtual-time-budget=10000",
    ]
    url = probe.as_uri()
    dom = subprocess.run(
        [*common, "--dump-dom", url], capture_output=True, text=True, timeout=120
    ).stdout
    if shot is not None:
        subprocess.run(
            [*common, "--hide-scrollbars", f"--screenshot={shot}", url],
            capture_output=True,
            timeout=120,
        )
    probe.unlink()
    m = re.search(r'<pre id="tethersat-check">(.*?)</pre>', dom, re.S)
    assert m, f"the check did not run in {page}: {dom[:300]!r}"
    return json.loads(html.unescape(m.group(1)))


def test_the_check_sees_a_missing_image_and_an_overflow(tmp_path):
    page = tmp_path / "broken.html"
    page.write_text(
        '<!DOCTYPE html><html><body><img src="nothere.png">'
        f'<div style="width:300px;white-space:nowrap">{"x" * 400}</div></body></html>'
    )
    got = render(page, tmp_path / "broken.png")
    assert got["images"] == 1
    assert any(p.startswith("image not loaded") for p in got["problems"])
    assert any(p.startswith("overflow: <div>") for p in got["problems"])


def test_the_default_report_renders_whole(build_dir, tmp_path):
    from tethersat.cosim.run import run_scenario
    from tethersat.cosim.scenario import load

    sc = load(ROOT / "scenarios" / "default.toml", build_dir)
    out = tmp_path / "default"
    run_scenario(sc, out, progress=False, command="tethersat run scenarios/default.toml")
    got = render(out / "report.html", tmp_path / "report.png")
    assert got == {"images": 4, "problems": []}  # three plots and the coupling diagram
    assert (tmp_path / "report.png").stat().st_size > 10_000


@pytest.mark.parametrize("name", FMU_NAMES)
def test_each_fmu_documentation_renders_whole(fmus, tmp_path, name):
    with zipfile.ZipFile(fmus[name]) as z:
        z.extractall(tmp_path / name)
    got = render(tmp_path / name / "documentation" / "index.html", tmp_path / f"{name}.png")
    assert got["problems"] == []


def test_the_site_check_sees_text_past_the_column(tmp_path):
    page = tmp_path / "wide.html"
    page.write_text(
        '<!DOCTYPE html><html><body><article style="width:300px">'
        f'<p style="white-space:nowrap">{"x " * 400}</p></article></body></html>'
    )
    got = render(page, tmp_path / "wide.png", SITE_CHECK)
    assert any(p.startswith("past the column: <p>") for p in got["problems"])


def test_the_site_check_sees_a_command_cut_off_and_an_image_without_alt_text(tmp_path):
    """A command block that scrolls (Material's default before docs/stylesheets/extra.css)
    hides the end of the command; an image needs its alt text."""
    png = tmp_path / "dot.png"
    png.write_bytes((ROOT / "docs" / "figures" / "fig5.png").read_bytes())
    page = tmp_path / "cut.html"
    page.write_text(
        '<!DOCTYPE html><html><body><article style="width:300px">'
        f'<pre style="overflow-x:auto"><code>tethersat {"--x " * 100}</code></pre>'
        f'<img src="{png.name}" style="max-width:100%"></article></body></html>'
    )
    got = render(page, tmp_path / "cut.png", SITE_CHECK)
    assert any(p.startswith("cut off: <pre> tethersat --x") for p in got["problems"])
    assert any(p.startswith("no alt text: ") for p in got["problems"])


SITE_PAGES = [
    "index.html",
    "getting-started/index.html",
    "fmus/index.html",
    "receiving/index.html",
    "sweeps/index.html",
    "model/index.html",
    "api/params/index.html",
    "api/analysis/index.html",
    "api/cosim/index.html",
    "examples/stability/index.html",
]


def test_the_documentation_site_builds_strictly_and_renders_whole(tmp_path):
    """mkdocs build --strict (warnings are errors), the notebooks not executed here (the
    notebook tests run them; .ci/run builds the site with them executed), then each kind of
    page in the browser: the guides with their generated tables, the API reference, a
    notebook."""
    site = tmp_path / "site"
    r = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(site)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "TETHERSAT_DOCS_EXECUTE": "false", "NO_MKDOCS_2_WARNING": "1"},
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    for name in SITE_PAGES:
        got = render(site / name, tmp_path / (name.replace("/", "_") + ".png"), SITE_CHECK)
        assert got["problems"] == [], name
        md = ROOT / "docs" / f"{name.removesuffix('index.html').rstrip('/') or 'index'}.md"
        shows = md.read_text().count("](figures/") if md.is_file() else 0  # not a notebook
        assert got["images"] >= shows, (name, got)  # every guide's picture loaded
    # the pages with the widest commands and the paper's figures, at a wide and a narrow window
    for name in ("reproduction/index.html", "deployment/index.html"):
        for width in (1300, 800):
            got = render(site / name, None, SITE_CHECK, width)
            assert got["problems"] == [], (name, width, got["problems"])
        # Figs. 2-9; the deployment's and the two retrievals' plots; each loaded
        # (naturalWidth > 0)
        assert got["images"] >= (8 if name.startswith("reproduction") else 3)
    api = (site / "api" / "params" / "index.html").read_text()
    assert "mass_kg" in api and "Pi_s" in api and "_Groups" not in api  # no private name
    # no builtin type's docstring as an attribute's (Run.lam read "Convert a string or number
    # to a floating point number"): tools/griffe_builtins.py, anywhere in the site
    builtin = ("Convert a string or number", "int([x])", "str(object=", "Built-in immutable")
    shown = [(f.name, b) for f in site.rglob("*") if f.suffix in (".html", ".json")
             for b in builtin if b in f.read_text(errors="replace")]  # fmt: skip
    assert shown == []
    guide = (site / "fmus" / "index.html").read_text()
    assert guide.count("every variable, its unit, start and range") == len(FMU_NAMES)
