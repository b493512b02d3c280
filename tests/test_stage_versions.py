"""A stage whose code changes must get a new VERSION, or the cache serves its old output as current.

``tests/stage_code.json`` records, per stage, its VERSION and the code it
runs: its module and every fabkit module that reaches through imports
(:mod:`codegraph`). Comments and docstrings do not count.
"""

from __future__ import annotations

import json
import shutil

import pytest

from codegraph import PACKAGE, RECORD, code_text, current, stale

FIX = "bump their VERSION if their output can change; then record the code: python tests/codegraph.py --update"


def test_no_stage_code_changed_under_the_same_version():
    recorded = json.loads(RECORD.read_text())
    now = current()
    changed = stale(recorded, now)
    assert not changed, "code changed, VERSION did not: " + "; ".join(f"{s} ({', '.join(m)})" for s, m in changed.items()) + f". {FIX}"
    moved = {s: (recorded["stages"].get(s, {}).get("version"), e["version"]) for s, e in now["stages"].items()
             if recorded["stages"].get(s, {}).get("version") != e["version"]}
    assert not moved, f"VERSION changed since the record (recorded, now): {moved}; record the code: python tests/codegraph.py --update"


@pytest.fixture(scope="module")
def copy(tmp_path_factory):
    """A copy of the package to edit, and its code as recorded before any edit."""
    root = tmp_path_factory.mktemp("code") / "fabkit"
    shutil.copytree(PACKAGE, root, ignore=shutil.ignore_patterns("__pycache__"))
    return root, current(root)


def _edit(path, old, new):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_a_change_in_shared_code_marks_every_stage_that_runs_it(copy):
    root, before = copy
    walls = root / "meshops" / "repair.py"
    saved = walls.read_text()
    try:
        _edit(walls, "def ", "def _unused_helper():\n    return 1\n\n\ndef ")
        changed = stale(before, current(root))
        assert "fabkit.meshops.repair" in changed["support"] and "fabkit.meshops.repair" in changed["thicken"]
        assert "surface" not in changed and "crochet" not in changed
        # the same stage with a new VERSION is no longer stale
        stand = root / "stages" / "support.py"
        stand_saved = stand.read_text()
        try:
            version = before["stages"]["support"]["version"]
            _edit(stand, f"VERSION = {version}", f"VERSION = {version + 1}")
            assert "support" not in stale(before, current(root))
        finally:
            stand.write_text(stand_saved)
    finally:
        walls.write_text(saved)


def test_comments_and_docstrings_are_not_code(copy):
    root, before = copy
    path = root / "surfaces" / "disk.py"
    saved = path.read_text()
    try:
        text = saved.replace('"""', '"""Said otherwise. ', 1)
        path.write_text(text + "\n# a comment at the end\n")
        assert stale(before, current(root)) == {}
        path.write_text(saved + "\nRADIUS_NOTE = 1\n")
        assert "fabkit.surfaces.disk" in stale(before, current(root)).get("surface", [])
    finally:
        path.write_text(saved)


def test_code_text_keeps_code_and_drops_the_rest():
    src = 'def f(x):  # doubles\n    """Twice x."""\n    return 2 * x  # here\n\n\ns = "# not a comment"\n'
    assert code_text(src) == 'def f(x):\n    return 2 * x\ns = "# not a comment"'
