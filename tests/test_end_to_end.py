"""One real build of a ready recipe, checked by the tools a user's slicer chain would use."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent

pytestmark = pytest.mark.slow  # the one real build and slice; CI runs it after the fast set


@pytest.fixture(scope="module")
def pseudosphere(tmp_path_factory):
    """recipes/pseudosphere.yaml at a coarser edge, built with the CLI as a user would."""
    tmp = tmp_path_factory.mktemp("e2e")
    proc = subprocess.run(
        [sys.executable, "-m", "fabkit", "build", str(REPO / "recipes" / "pseudosphere.yaml"), "--set", "surface.edge_length=0.12"],
        cwd=tmp,
        capture_output=True,
        encoding="utf-8", errors="replace",
        timeout=900,
    )
    return tmp, proc


def test_build_succeeds_and_passes_its_checks(pseudosphere):
    tmp, proc = pseudosphere
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    report = json.loads((tmp / "prints" / "pseudosphere" / "report.json").read_text())
    assert report["ok"] is True
    assert {c["name"] for c in report["checks"]} >= {"solid", "intersections", "thickness", "fit"}
    assert report["embed"]["residual_rms"] <= 1e-3 * 1.0001


def test_stl_is_a_volume_on_the_bed(pseudosphere):
    import trimesh

    from fabkit.meshops.intersect import intersecting_pairs

    tmp, _ = pseudosphere
    mesh = trimesh.load(tmp / "prints" / "pseudosphere" / "pseudosphere.stl", process=False)
    mesh.merge_vertices()
    assert mesh.is_volume
    assert mesh.volume > 0
    assert abs(mesh.bounds[0, 2]) < 1e-6
    assert len(intersecting_pairs(np.asarray(mesh.vertices), np.asarray(mesh.faces))) == 0


@pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer is not installed")
def test_prusaslicer_accepts_and_slices_it(pseudosphere):
    tmp, _ = pseudosphere
    stl = tmp / "prints" / "pseudosphere" / "pseudosphere.stl"
    info = subprocess.run(["prusa-slicer", "--info", str(stl)], capture_output=True, encoding="utf-8", errors="replace", timeout=300)
    assert info.returncode == 0, info.stderr
    assert re.search(r"manifold\s*=\s*yes", info.stdout), info.stdout
    assert re.search(r"number_of_parts\s*=\s*1\b", info.stdout), info.stdout
    gcode = tmp / "out.gcode"
    sliced = subprocess.run(
        ["prusa-slicer", "--export-gcode", "--output", str(gcode), str(stl)], capture_output=True, encoding="utf-8", errors="replace", timeout=600
    )
    assert sliced.returncode == 0, sliced.stdout + sliced.stderr
    text = gcode.read_text(errors="replace")
    assert "estimated printing time" in text
    assert text.count("\nG1 ") > 1000


@pytest.mark.skipif(shutil.which("admesh") is None, reason="admesh is not installed")
def test_admesh_repairs_nothing(pseudosphere):
    tmp, _ = pseudosphere
    out = subprocess.run(
        ["admesh", str(tmp / "prints" / "pseudosphere" / "pseudosphere.stl")], capture_output=True, encoding="utf-8", errors="replace", timeout=300
    ).stdout
    for field in ("Edges fixed", "Facets reversed", "Backwards edges"):
        m = re.search(rf"{field}\s*:\s*(\d+)", out)
        assert m and int(m.group(1)) == 0, f"{field}: {out}"
