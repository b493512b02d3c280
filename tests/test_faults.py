"""Builds killed at random moments leave no truncated file, and the next build gives the same bytes."""

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fabkit.io.stl import parse_stl


def sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cli(recipe: Path, cwd: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "fabkit", "build", str(recipe), "-q", *extra],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )


def assert_no_partial_outputs(prints: Path) -> None:
    if not prints.exists():
        return
    for path in prints.rglob("*"):
        if path.is_file() and not path.name.startswith("."):
            if path.suffix == ".stl":
                parse_stl(path.read_bytes())  # raises on a truncated STL
            assert path.stat().st_size > 0, path


@pytest.mark.slow
def test_sigkill_at_random_moments_then_rebuild_is_identical(tmp_path, tiny_recipe):
    reference = tmp_path / "reference"
    reference.mkdir()
    subprocess.run([sys.executable, "-m", "fabkit", "build", str(tiny_recipe), "-q"], cwd=reference, check=False)
    want = sha(reference / "prints" / "tiny" / "tiny.stl")

    work = tmp_path / "work"
    work.mkdir()
    # Kill points spread over the build (surface, embed, thicken ... validate, publishing), then
    # once more with --force so that an existing print is being replaced when the kill lands.
    for delay, extra in [(0.8, ()), (2.0, ()), (3.5, ()), (5.0, ()), (2.5, ("--force",)), (4.5, ("--force",))]:
        proc = cli(tiny_recipe, work, *extra)
        time.sleep(delay)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        assert_no_partial_outputs(work / "prints")
    done = subprocess.run([sys.executable, "-m", "fabkit", "build", str(tiny_recipe), "-q"], cwd=work, capture_output=True, encoding="utf-8", errors="replace")
    assert done.returncode == 0, done.stderr
    assert sha(work / "prints" / "tiny" / "tiny.stl") == want
    assert not list((work / "prints").rglob(".*.tmp"))
