"""Publishing prints/NAME/ as a whole: a kill at any step, two builds at once and damaged outputs never leave a mixed or wrong print."""

import json
import os
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from fabkit.pipeline.runner import build

RECORD = ".fabkit-build.json"
B = ["thicken.thickness_mm=2.0"]


def contents(folder: Path) -> dict[str, bytes]:
    """The print's files (not fabkit's hidden ones: its build record, a killed write's temporary)."""
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file() and not p.name.startswith(".")}


@pytest.fixture(scope="module")
def variants(tmp_path_factory):
    """The tiny print at 1.6 mm (A) and 2.0 mm (B), both in one cache, each published in its own prints folder."""
    from tests.conftest import TINY_PSEUDOSPHERE

    tmp = tmp_path_factory.mktemp("variants")
    recipe = tmp / "tiny.yaml"
    recipe.write_text(TINY_PSEUDOSPHERE)
    a = build(recipe, cache_dir=tmp / "cache", prints_dir=tmp / "prints-a")
    b = build(recipe, overrides=B, cache_dir=tmp / "cache", prints_dir=tmp / "prints-b")
    assert a.outputs and b.outputs, (a.error, b.error)
    files_a, files_b = contents(tmp / "prints-a" / "tiny"), contents(tmp / "prints-b" / "tiny")
    assert files_a["tiny.stl"] != files_b["tiny.stl"]
    return tmp, recipe, files_a, files_b


def with_print_a(variants, where: Path) -> Path:
    """A prints folder holding print A as published."""
    tmp = variants[0]
    shutil.copytree(tmp / "prints-a", where)
    return where


def run(variants, prints: Path, overrides=()):
    tmp, recipe = variants[0], variants[1]
    return build(recipe, overrides=list(overrides), cache_dir=tmp / "cache", prints_dir=prints)


class Killed(BaseException):
    """Stands for SIGKILL: no `except Exception` and no cleanup of ours catches it."""


STEPS = ("replace", "rename", "fsync", "mkdir", "link", "unlink")


def test_a_kill_at_any_step_of_publishing_leaves_one_whole_print(variants, tmp_path, monkeypatch):
    _, _, files_a, files_b = variants
    real = {name: getattr(os, name) for name in STEPS}
    step = 0
    while True:
        step += 1
        prints = with_print_a(variants, tmp_path / f"prints-{step}")
        calls = [0]

        def kill_at(name, step=step, calls=calls):
            def call(*args, **kwargs):
                calls[0] += 1
                if calls[0] == step:
                    raise Killed(f"{name} #{step}")
                return real[name](*args, **kwargs)

            return call

        for name in STEPS:
            monkeypatch.setattr(os, name, kill_at(name))
        try:
            run(variants, prints, B)
            finished = True
        except Killed:
            finished = False
        finally:
            for name in STEPS:
                monkeypatch.setattr(os, name, real[name])
        left = contents(prints / "tiny") if (prints / "tiny").is_dir() else {}
        assert left in (files_a, files_b) or not finished and not left, f"killed at step {step}: a mixed folder {sorted(left)}"
        # whatever the kill left, building A again gives exactly A
        again = run(variants, prints)
        assert again.exit_code == 0, again.error
        assert contents(prints / "tiny") == files_a, f"killed at step {step}: build of A left another print"
        assert not list(prints.glob(".tiny.fabkit-*")), f"killed at step {step}: a temporary folder is left"
        if finished:
            break
    assert step > 5, "the kills landed at several steps of publishing"


def test_a_truncated_output_is_republished(variants, tmp_path):
    _, _, files_a, _ = variants
    prints = with_print_a(variants, tmp_path / "prints")
    stl = prints / "tiny" / "tiny.stl"
    stl.write_bytes(files_a["tiny.stl"][:200])
    res = run(variants, prints)
    assert res.exit_code == 0 and res.published
    assert contents(prints / "tiny") == files_a
    assert any("tiny.stl is 200 bytes" in n for n in res.notes), res.notes


def test_an_edited_or_deleted_output_is_republished(variants, tmp_path):
    _, _, files_a, _ = variants
    prints = with_print_a(variants, tmp_path / "prints")
    report = prints / "tiny" / "report.json"
    report.write_bytes(report.read_bytes().replace(b'"ok": true', b'"ok": false'))
    (prints / "tiny" / "tiny.3mf").unlink()
    res = run(variants, prints)
    assert res.published
    assert contents(prints / "tiny") == files_a
    assert run(variants, prints).published is False


@pytest.mark.parametrize("record", ["[1]", '{"keys": [1], "files": 3}', '{"keys": {}, "files": ["tiny.stl"]}', "{not json"])
def test_a_build_record_of_the_wrong_shape_is_rebuilt(variants, tmp_path, record):
    _, _, files_a, _ = variants
    prints = with_print_a(variants, tmp_path / "prints")
    (prints / "tiny" / RECORD).write_text(record)
    res = run(variants, prints)
    assert res.exit_code == 0, res.error
    assert res.published
    assert contents(prints / "tiny") == files_a
    assert json.loads((prints / "tiny" / RECORD).read_text())["files"]["tiny.stl"]["size"] == len(files_a["tiny.stl"])


def test_files_a_user_added_survive_republishing(variants, tmp_path):
    _, _, _, files_b = variants
    prints = with_print_a(variants, tmp_path / "prints")
    (prints / "tiny" / "tiny.gcode").write_bytes(b"G28\n")
    (prints / "tiny" / "photos").mkdir()
    (prints / "tiny" / "photos" / "front.jpg").write_bytes(b"jpeg")
    res = run(variants, prints, B)
    assert res.published
    left = contents(prints / "tiny")
    assert left.pop("tiny.gcode") == b"G28\n"
    assert left == files_b
    assert (prints / "tiny" / "photos" / "front.jpg").read_bytes() == b"jpeg"


def test_a_failing_print_that_replaces_a_passing_one_says_where_the_passing_one_is(variants, tmp_path):
    prints = with_print_a(variants, tmp_path / "prints")
    res = run(variants, prints, ["validate.printer.bed_mm=[20,20,20]"])  # the same solid, checked against a bed it overflows
    assert res.exit_code == 1 and res.published
    assert any("held a print that passed its checks" in n and "build the recipe as it was" in n for n in res.notes), res.notes
    again = run(variants, prints, ["validate.printer.bed_mm=[21,20,20]"])  # failing replaces failing: nothing to say
    assert again.published and not any("held a print that passed" in n for n in again.notes)
    back = run(variants, prints)
    assert back.exit_code == 0 and contents(prints / "tiny") == variants[2]  # the cache gives it back


def test_a_second_build_waits_for_the_print_lock(variants, tmp_path, monkeypatch):
    """While one build replaces the folder, the print's lock is held; the other build publishes after it, whole."""
    import fcntl

    from fabkit.pipeline import printfolder

    _, _, files_a, _ = variants
    prints = with_print_a(variants, tmp_path / "prints")
    inside, go_on = threading.Event(), threading.Event()
    real_replace = printfolder.replace

    def paused(*args, **kwargs):
        if threading.current_thread().name == "b":
            inside.set()
            assert go_on.wait(60)
        return real_replace(*args, **kwargs)

    monkeypatch.setattr(printfolder, "replace", paused)
    results = {}
    tb = threading.Thread(target=lambda: results.update(b=run(variants, prints, B)), name="b")
    tb.start()
    assert inside.wait(60)
    fd = os.open(prints / ".tiny.lock", os.O_RDWR)
    try:
        with pytest.raises(BlockingIOError):
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    finally:
        os.close(fd)
    ta = threading.Thread(target=lambda: results.update(a=run(variants, prints)), name="a")
    ta.start()
    go_on.set()
    tb.join(120)
    ta.join(120)
    assert results["a"].published and results["b"].published
    assert contents(prints / "tiny") == files_a  # A waited for B's lock, then replaced B's print


KILL_DRIVER = """
import os, signal, sys
step, calls = int(sys.argv[1]), [0]
for name in {steps!r}:
    real = getattr(os, name)
    def call(*a, _real=real, **k):
        calls[0] += 1
        if calls[0] == step:
            os.kill(os.getpid(), signal.SIGKILL)
        return _real(*a, **k)
    setattr(os, name, call)
from fabkit.pipeline.runner import build
build(sys.argv[2], overrides=sys.argv[5:], cache_dir=sys.argv[3], prints_dir=sys.argv[4])
"""


@pytest.mark.slow
def test_sigkill_at_every_step_of_publishing_a_variant(variants, tmp_path):
    """The issue's case with real kills: B published over A, killed at each step in turn; then A builds back to A."""
    tmp, recipe, files_a, files_b = variants
    driver = tmp_path / "driver.py"
    driver.write_text(KILL_DRIVER.format(steps=STEPS))
    for step in range(1, 200):
        prints = with_print_a(variants, tmp_path / f"prints-{step}")
        proc = subprocess.run(
            [sys.executable, str(driver), str(step), str(recipe), str(tmp / "cache"), str(prints), *B],
            capture_output=True, encoding="utf-8", errors="replace", timeout=300,
        )
        left = contents(prints / "tiny") if (prints / "tiny").is_dir() else {}
        assert left in (files_a, files_b) or not left, f"killed at step {step}: a mixed folder"
        again = run(variants, prints)
        assert again.exit_code == 0 and contents(prints / "tiny") == files_a, f"killed at step {step}"
        assert not list(prints.glob(".tiny.fabkit-*")) and not list((prints / "tiny").glob(".*.tmp")), f"killed at step {step}"
        if proc.returncode != -9:
            assert proc.returncode == 0, proc.stderr
            break
    assert step > 5


@pytest.mark.slow
def test_two_builds_of_different_variants_at_once(variants, tmp_path):
    """Started together in one folder, they publish one after the other: the folder holds one of them whole."""
    tmp, recipe, files_a, files_b = variants
    for attempt in range(4):
        prints = tmp_path / f"prints-{attempt}"
        procs = [
            subprocess.Popen(
                [sys.executable, "-m", "fabkit", "build", str(recipe), "-q", "--cache", str(tmp / "cache"), "--prints", str(prints), *extra],
                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
            )
            for extra in ([], ["--set", B[0]])
        ]
        for p in procs:
            _, err = p.communicate(timeout=300)
            assert p.returncode == 0, err
        assert contents(prints / "tiny") in (files_a, files_b), f"attempt {attempt}: a mixed folder"
        assert not list(prints.glob(".tiny.fabkit-*"))
