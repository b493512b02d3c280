"""`fabkit clean` removes only what fabkit published; everything else is refused with one line, exit 2."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

RECORD = ".fabkit-build.json"


def published(prints: Path, name: str, extra: dict | None = None) -> Path:
    """A folder as fabkit publishes it: its outputs and its build record."""
    folder = prints / name
    folder.mkdir(parents=True)
    files = {f"{name}.stl": b"solid", "report.json": b"{}"}
    for fname, data in files.items():
        (folder / fname).write_bytes(data)
    record = {"keys": {"surface": "k"}, "files": {f: {"size": len(d), "sha256": "0" * 64} for f, d in files.items()}}
    (folder / RECORD).write_text(json.dumps(record))
    for fname, data in (extra or {}).items():
        (folder / fname).write_bytes(data)
    return folder


def clean(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "fabkit", "clean", *args], cwd=cwd, capture_output=True, encoding="utf-8", errors="replace", timeout=120
    )


@pytest.fixture
def project(tmp_path) -> Path:
    """A project folder whose prints/ holds its committed README, a user's folder, a published print and a cache."""
    prints = tmp_path / "prints"
    prints.mkdir()
    (prints / "README.md").write_text("# prints\n")
    (prints / "mine").mkdir()
    (prints / "mine" / "notes.txt").write_text("my own notes\n")
    published(prints, "tiny")
    (tmp_path / ".fabkit-cache" / "recipes").mkdir(parents=True)
    (tmp_path / ".fabkit-cache" / "recipes" / "tiny.json").write_text("{}")
    return tmp_path


def snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("name", [".", "", "README.md", "mine", "..", "../prints", "prints/tiny", "tiny/report.json", "a\nb"])
def test_clean_refuses_what_fabkit_did_not_publish(project, name):
    before = snapshot(project)
    proc = clean(project, name)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fabkit: fabkit clean: "), proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    assert snapshot(project) == before


def test_clean_refuses_a_symlink_to_a_published_print(project):
    os.symlink(project / "prints" / "tiny", project / "prints" / "link")
    before = snapshot(project)
    proc = clean(project, "link")
    assert proc.returncode == 2
    assert "symbolic link" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert snapshot(project) == before


def test_clean_removes_a_published_print_and_its_record_only(project):
    proc = clean(project, "tiny")
    assert proc.returncode == 0, proc.stderr
    assert not (project / "prints" / "tiny").exists()
    assert not (project / ".fabkit-cache" / "recipes" / "tiny.json").exists()
    assert (project / "prints" / "README.md").read_text() == "# prints\n"
    assert (project / "prints" / "mine" / "notes.txt").exists()
    assert not list((project / "prints").glob(".tiny*")), "no lock or temporary folder is left"


def test_clean_keeps_the_files_a_user_put_in_a_print_folder(tmp_path):
    folder = published(tmp_path / "prints", "tiny", {"tiny.gcode": b"G28\n"})
    proc = clean(tmp_path, "tiny")
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["tiny.gcode"]
    assert "kept" in proc.stdout and "tiny.gcode" in proc.stdout


def test_clean_of_an_absent_print_removes_nothing(project):
    proc = clean(project, "absent")
    assert proc.returncode == 0
    assert "nothing to remove" in proc.stdout


def test_clean_without_name_refuses_a_folder_that_is_not_a_cache(project):
    before = snapshot(project)
    proc = clean(project, "--cache", ".")
    assert proc.returncode == 2 and "not a fabkit cache" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert snapshot(project) == before
    proc = clean(project)
    assert proc.returncode == 0, proc.stderr
    assert not (project / ".fabkit-cache").exists()
    assert (project / "prints" / "README.md").exists()


def test_clean_of_a_print_folder_that_holds_no_print_keeps_the_recipes_build_record(project):
    """The build record is the recipe's: `clean --prints elsewhere NAME` finds no print there and leaves it."""
    proc = clean(project, "--prints", str(project / "elsewhere"), "tiny")
    assert proc.returncode == 0 and "nothing to remove" in proc.stdout, proc.stderr
    assert (project / ".fabkit-cache" / "recipes" / "tiny.json").exists()
    assert (project / "prints" / "tiny" / "tiny.stl").exists()
