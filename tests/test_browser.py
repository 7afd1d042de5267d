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

# runs in the page once everything has loaded; its verdict is read back from the DOM
CHECK = """<script>
window.addEventListener('load', () => {
  const bad = [];
  for (const img of document.images)
    if (!(img.complete && img.naturalWidth > 0)) bad.push('image not loaded: ' + img.src);
  for (const el of document.body.querySelectorAll('*')) {
    const cs = getComputedStyle(el);
    if (cs.display === 'inline' || ['auto', 'scroll'].includes(cs.overflowX)) continue;
    if (el.scrollWidth > el.clientWidth + 1)
      bad.push('overflow: <' + el.tagName.toLowerCase() + '> ' + el.textContent.slice(0, 60));
  }
  if (document.documentElement.scrollWidth > window.innerWidth + 1)
    bad.push('page wider than the window');
  const out = document.createElement('pre');
  out.id = 'tethersat-check';
  out.textContent = JSON.stringify({images: document.images.length, problems: bad});
  document.body.appendChild(out);
});
</script>"""


def render(page: Path, shot: Path) -> dict:
    """The page's check result, and its screenshot at ``shot``."""
    assert CHROMIUM is not None, "TETHERSAT_REQUIRE_BROWSER is set but chromium is not on PATH"
    probe = page.with_name(f"_check_{page.name}")
    probe.write_text(page.read_text().replace("</body>", CHECK + "</body>"))
    common = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",  # CI runs as root
        "--disable-gpu",
        f"--window-size={WIDTH},1200",
        "--virtual-time-budget=10000",
    ]
    url = probe.as_uri()
    dom = subprocess.run(
        [*common, "--dump-dom", url], capture_output=True, text=True, timeout=120
    ).stdout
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
    assert got == {"images": 3, "problems": []}
    assert (tmp_path / "report.png").stat().st_size > 10_000


@pytest.mark.parametrize("name", FMU_NAMES)
def test_each_fmu_documentation_renders_whole(fmus, tmp_path, name):
    with zipfile.ZipFile(fmus[name]) as z:
        z.extractall(tmp_path / name)
    got = render(tmp_path / name / "documentation" / "index.html", tmp_path / f"{name}.png")
    assert got["problems"] == []
