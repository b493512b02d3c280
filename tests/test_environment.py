"""A folder fabkit cannot write, a full disk, a name too long, a damaged cache record: one line, exit 2, and early.

These are the user's environment, not bugs in fabkit: each names the path and
the reason, is found before any stage runs wherever it can be, and a build
with nothing to do does not need to write at all. Read-only folders are
simulated (the tests may run as root, whom chmod does not stop).
"""

import errno
import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from fabkit.pipeline.runner import build

THICKER = ["thicken.thickness_mm=2.0"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    from tests.conftest import TINY_PSEUDOSPHERE

    tmp = tmp_path_factory.mktemp("env")
    recipe = tmp / "tiny.yaml"
    recipe.write_text(TINY_PSEUDOSPHERE)
    first = build(recipe, cache_dir=tmp / "cache", prints_dir=tmp / "prints")
    assert first.exit_code == 0, first.error
    return tmp, recipe


@pytest.fixture
def copy(built, tmp_path):
    """This test's own copy of the built cache and prints folder."""
    tmp, recipe = built
    shutil.copytree(tmp / "cache", tmp_path / "cache")
    shutil.copytree(tmp / "prints", tmp_path / "prints")
    return tmp_path / "cache", tmp_path / "prints", recipe


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def read_only(monkeypatch, folder: Path) -> None:
    """Writes under ``folder`` fail with EROFS, as on a read-only file system."""
    root = os.path.realpath(folder)

    def under(path) -> bool:
        p = os.path.realpath(os.fspath(path))
        return p == root or p.startswith(root + os.sep)

    def refuse(path):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), os.fspath(path))

    real = {name: getattr(os, name) for name in ("open", "mkdir", "replace", "rename", "unlink", "rmdir", "link")}

    def fake_open(path, flags, mode=0o777, *, dir_fd=None):
        if dir_fd is None and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT) and under(path):
            refuse(path)
        return real["open"](path, flags, mode, dir_fd=dir_fd)

    def guard(name, nargs):
        def call(*args, **kwargs):
            if kwargs.get("dir_fd") is None and any(under(a) for a in args[:nargs]):
                refuse(args[0])
            return real[name](*args, **kwargs)

        return call

    monkeypatch.setattr(os, "open", fake_open)
    for name, nargs in (("mkdir", 1), ("replace", 2), ("rename", 2), ("unlink", 1), ("rmdir", 1), ("link", 2)):
        monkeypatch.setattr(os, name, guard(name, nargs))


def one_line(error: str) -> str:
    assert error and "\n" not in error and "Traceback" not in error, error
    return error


def test_a_read_only_cache_serves_a_build_with_nothing_to_do(copy, monkeypatch):
    cache, prints, recipe = copy
    read_only(monkeypatch, cache)
    res = build(recipe, cache_dir=cache, prints_dir=prints)
    assert res.exit_code == 0, res.error
    assert res.ran == [] and not res.published


def test_a_read_only_cache_is_named_before_any_stage_runs(copy, monkeypatch):
    cache, prints, recipe = copy
    stl = sha(prints / "tiny" / "tiny.stl")
    read_only(monkeypatch, cache)
    res = build(recipe, overrides=THICKER, cache_dir=cache, prints_dir=prints)
    assert res.exit_code == 2
    line = one_line(res.error)
    assert f"{cache}: cannot write (Read-only file system)" in line and "nothing was built" in line
    assert all(p.status == "pending" for p in res.stages), [(p.name, p.status) for p in res.stages]
    assert sha(prints / "tiny" / "tiny.stl") == stl


def test_a_read_only_prints_folder_is_named_before_any_stage_runs(copy, monkeypatch):
    cache, prints, recipe = copy
    read_only(monkeypatch, prints)
    res = build(recipe, overrides=THICKER, cache_dir=cache, prints_dir=prints)
    assert res.exit_code == 2
    assert f"{prints}: cannot write (Read-only file system)" in one_line(res.error)
    assert all(p.status == "pending" for p in res.stages)


def test_a_read_only_prints_folder_found_when_publishing_is_one_line(copy, monkeypatch):
    """Every stage cached but the print not published (a new prints folder): the refusal comes at the publish."""
    cache, prints, recipe = copy
    fresh = prints.parent / "fresh"
    fresh.mkdir()
    read_only(monkeypatch, fresh)
    res = build(recipe, cache_dir=cache, prints_dir=fresh)
    assert res.exit_code == 2
    assert "cannot write (Read-only file system)" in one_line(res.error)
    assert not list(fresh.iterdir())


def test_a_full_disk_is_one_line_naming_the_file(copy, monkeypatch):
    cache, prints, recipe = copy
    stl = sha(prints / "tiny" / "tiny.stl")

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    res = build(recipe, overrides=THICKER, cache_dir=cache, prints_dir=prints)
    assert res.exit_code == 2
    line = one_line(res.error)
    assert f"{cache}{os.sep}thicken{os.sep}" in line and "cannot write (No space left on device)" in line, line
    assert sha(prints / "tiny" / "tiny.stl") == stl
    assert not list(cache.rglob("*.tmp"))


@pytest.mark.parametrize("where", ["cache", "prints"])
def test_a_file_in_place_of_a_folder_is_named_before_any_stage_runs(tmp_path, tiny_recipe, where):
    blocker = tmp_path / ("in-the-way" if where == "prints" else ".fabkit-cache")
    blocker.write_text("a file\n")
    extra = ["--prints", str(blocker / "prints")] if where == "prints" else []
    proc = subprocess.run(
        [sys.executable, "-m", "fabkit", "build", str(tiny_recipe), *extra],
        cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace", timeout=300,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "is a file, not a folder" in lines[0] and "nothing was built" in lines[0], proc.stderr
    assert "ran" not in proc.stdout  # no stage ran
    assert blocker.read_text() == "a file\n"


def test_a_name_too_long_for_a_file_system_is_refused_when_the_recipe_loads(tmp_path, tiny_recipe):
    path = tmp_path / "long.yaml"
    path.write_text(tiny_recipe.read_text().replace("name: tiny", "name: " + "n" * 300))
    proc = subprocess.run(
        [sys.executable, "-m", "fabkit", "build", str(path)], cwd=tmp_path, capture_output=True, encoding="utf-8", errors="replace", timeout=300
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "(300 characters): expected at most 100" in lines[0], proc.stderr
    assert not (tmp_path / ".fabkit-cache").exists()


def test_the_longest_name_allowed_publishes(copy):
    from fabkit.recipe import MAX_NAME

    cache, prints, recipe = copy
    name = "n" * MAX_NAME
    res = build(recipe, overrides=[f"name={name}"], cache_dir=cache, prints_dir=prints)
    assert res.exit_code == 0, res.error
    assert (prints / name / f"{name}.3mf").is_file()


@pytest.mark.parametrize(
    "which, content",
    [
        ("record", "[1]"),
        ("record", '{"embed": [1], "thicken": {"params": 3}}'),
        ("meta", "[1]"),
        ("meta", "SIZE_ONLY"),
        ("meta", '{"digest": 5, "size": "big"}'),
    ],
)
def test_a_cache_record_of_the_wrong_shape_is_rebuilt(copy, which, content):
    cache, prints, recipe = copy
    first = build(recipe, cache_dir=cache, prints_dir=prints, explain=True)
    key = {p.name: p.key for p in first.stages}["thicken"]
    if which == "record":
        target = cache / "recipes" / "tiny.json"
    else:
        target = cache / "thicken" / f"{key}.json"
        if content == "SIZE_ONLY":
            content = json.dumps({"size": (cache / "thicken" / f"{key}.art").stat().st_size})
    target.write_text(content)
    res = build(recipe, cache_dir=cache, prints_dir=prints)
    assert res.exit_code == 0, res.error
    if which == "meta":
        assert "thicken" in res.ran
    again = build(recipe, cache_dir=cache, prints_dir=prints)
    assert again.exit_code == 0 and again.ran == []


@pytest.mark.parametrize("what", ["file", "link", "user's folder"])
def test_a_print_folder_fabkit_cannot_replace_is_named_before_any_stage_runs(copy, what):
    """prints/NAME as a file, a link, or a folder of the user's holding a file named like the print's:
    refused in one line before the stages (with a thicker wall, thicken and after would run), the user's files untouched."""
    cache, prints, recipe = copy
    shutil.rmtree(prints / "tiny")
    target = prints / "tiny"
    if what == "file":
        target.write_text("mine\n")
    elif what == "link":
        (prints / "elsewhere").mkdir()
        os.symlink(prints / "elsewhere", target)
    else:
        target.mkdir()
        (target / "tiny.stl").write_text("solid mine\n")
        (target / "notes.txt").write_text("notes\n")
    before = {str(p): p.read_bytes() for p in prints.rglob("*") if p.is_file()}
    res = build(recipe, overrides=THICKER, cache_dir=cache, prints_dir=prints)
    assert res.exit_code == 2
    line = one_line(res.error)
    assert f"{target}: cannot write (" in line and "nothing was built" in line, line
    assert {"file": "is a file, not a folder", "link": "symbolic link", "user's folder": "it holds tiny.stl, which fabkit did not publish"}[what] in line
    assert all(p.status == "pending" for p in res.stages)
    assert {str(p): p.read_bytes() for p in prints.rglob("*") if p.is_file()} == before


def test_a_users_folder_without_clashing_files_gets_the_print_beside_them(copy):
    cache, prints, recipe = copy
    shutil.rmtree(prints / "tiny")
    (prints / "tiny").mkdir()
    (prints / "tiny" / "photo.jpg").write_bytes(b"\xff\xd8")
    res = build(recipe, cache_dir=cache, prints_dir=prints)
    assert res.exit_code == 0, res.error
    assert (prints / "tiny" / "tiny.stl").is_file() and (prints / "tiny" / "photo.jpg").read_bytes() == b"\xff\xd8"
