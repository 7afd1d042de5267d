"""Output folders under random contents: a user's files, symlinks, earlier runs' manifests good
and forged (tethersat.files.outdir; the CLI's refusals and signals: tests/test_hostile.py)."""

import json
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tethersat.files.outdir import LOCK, MANIFEST, OutputFolderError, claim

NAMES = st.text(alphabet="abcdefg_", min_size=1, max_size=6)
# entries no manifest may list: each must make the earlier run's removal refused whole
UNTRUSTED = st.sampled_from(["..", ".", LOCK, MANIFEST, "sub", "../escape", "/etc/passwd", "", 7])


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    foreign=st.lists(NAMES, max_size=4, unique=True),
    earlier=st.lists(NAMES.map(lambda n: "run_" + n), max_size=3, unique=True),
    untrusted=st.lists(UNTRUSTED, max_size=2),
    links=st.integers(0, 2),
    force=st.booleans(),
)
def test_a_users_files_survive_any_folder_and_any_manifest(
    tmp_path_factory, foreign, earlier, untrusted, links, force
):
    d = tmp_path_factory.mktemp("o")
    outside = d.parent / f"{d.name}_outside.txt"
    outside.write_text("outside")
    (d / "sub").mkdir()
    mine = {}
    for n in foreign:
        (d / n).write_text(f"user {n}")
        mine[n] = f"user {n}"
    for k in range(links):  # symlinks of the user's, to a file outside the folder
        (d / f"link{k}").symlink_to(outside)
    if earlier or untrusted:  # an earlier run: its files, and what its manifest says
        for n in earlier:
            (d / n).write_text("earlier run")
        manifest = {"files": [*earlier, *untrusted], "foreign": [*foreign], "complete": True}
        (d / MANIFEST).write_text(json.dumps(manifest))
    before = sorted(os.listdir(d))
    try:
        with claim(d, force=force) as c:
            (d / "results.csv").write_text("this run")
            assert set(mine) <= set(c.foreign)
        outcome = "ran"
    except OutputFolderError as exc:
        outcome = str(exc)
        assert str(d) in outcome  # the message names the folder as given
    # whatever happened: the user's files, links and the file outside are as they were
    for n, text in mine.items():
        assert (d / n).read_text() == text
    for k in range(links):
        assert (d / f"link{k}").is_symlink() and (d / f"link{k}").resolve() == outside.resolve()
    assert outside.read_text() == "outside" and (d / "sub").is_dir()
    assert not (d / LOCK).exists()
    if untrusted:  # a manifest it cannot trust: refused, and nothing was removed
        assert "nothing was removed" in outcome and sorted(os.listdir(d)) == before
    elif earlier and not force:  # another run's results: refused without --force
        assert "holds the results of another run" in outcome and sorted(os.listdir(d)) == before
    else:
        assert outcome == "ran"
        assert not any((d / n).exists() for n in earlier)  # the earlier run's files, only those
        m = json.loads((d / MANIFEST).read_text())
        assert m["files"] == ["results.csv"] and m["complete"] is True
        assert set(m["foreign"]) == set(mine) | {f"link{k}" for k in range(links)} | {"sub"}


def test_an_interrupted_run_leaves_a_manifest_a_forced_run_cleans_exactly(tmp_path):
    d = tmp_path / "o"
    d.mkdir()
    (d / "notes.txt").write_text("mine")
    with pytest.raises(KeyboardInterrupt):
        with claim(d):
            (d / "results.csv").write_text("half")
            raise KeyboardInterrupt
    m = json.loads((d / MANIFEST).read_text())
    assert m["complete"] is False and m["foreign"] == ["notes.txt"]
    assert (d / "INCOMPLETE").exists() and not (d / LOCK).exists()
    with claim(d, force=True):
        assert not (d / "results.csv").exists()  # the interrupted run's file, removed
    assert (d / "notes.txt").read_text() == "mine"
