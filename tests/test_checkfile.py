"""check_file on mesh files written by trimesh: exit codes, unusable input, the slicer's figures."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import trimesh

from fabkit.checkfile import check_file, exit_code, load_mesh
from fabkit.errors import InputError, RecipeError
from fabkit.report import specimens as S


def write(tmp_path, name, mesh, ascii=False):
    v, f = mesh
    path = tmp_path / name
    tm = trimesh.Trimesh(v, f, process=False)
    if ascii:
        path.write_text(trimesh.exchange.stl.export_stl_ascii(tm))
    else:
        tm.export(path)
    return path


EXPECTED_FAILS = {
    "box": set(),
    "cylinder": set(),
    "open_box": {"solid"},
    "overlapping": {"intersections"},
    "thin_wall": {"thickness"},
    "floating_part": {"overhang", "islands"},
    "mushroom": {"overhang"},
}


@pytest.mark.parametrize("name", sorted(EXPECTED_FAILS))
def test_known_prints_fail_exactly_what_they_should(tmp_path, name):
    path = write(tmp_path, f"{name}.stl", getattr(S, name)())
    report = check_file(path)
    fails = {c["name"] for c in report["checks"] if c["status"] == "fail"}
    assert fails == EXPECTED_FAILS[name]
    assert report["ok"] == (not fails)
    assert exit_code(report) == (1 if fails else 0)
    for c in report["checks"]:
        assert set(c) >= {"name", "status", "value", "limit", "unit", "message"}
        assert c["message"]


@pytest.mark.parametrize("name", ["box.obj", "box.3mf", "box.ply"])
def test_ascii_stl_obj_3mf_and_ply_read_the_same(tmp_path, name):
    a = check_file(write(tmp_path, "box.stl", S.box(), ascii=True))
    b = check_file(write(tmp_path, name, S.box()))
    assert a["ok"] and b["ok"]
    assert a["mesh"]["faces"] == b["mesh"]["faces"] == 12
    np.testing.assert_allclose(a["mesh"]["bounds_mm"], [[0, 0, 0], [20, 20, 20]])
    np.testing.assert_allclose(b["mesh"]["bounds_mm"], a["mesh"]["bounds_mm"])


@pytest.mark.parametrize(
    "name, content",
    [("notes.txt", "just some words\n"), ("notes.stl", "just some words\n"), ("empty.stl", "")],
)
def test_unusable_input_raises_input_error(tmp_path, name, content):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(InputError, match="not a mesh") as info:
        check_file(path)
    assert info.value.exit_code == 2
    assert "\n" not in str(info.value)


def test_missing_file_raises_input_error(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_mesh(tmp_path / "absent.stl")


def test_printer_overrides_reach_the_checks(tmp_path):
    path = write(tmp_path, "wall.stl", S.thin_wall(wall=0.3))
    report = check_file(path, printer={"min_wall_mm": 0.25, "nozzle_mm": 0.1})
    th = {c["name"]: c for c in report["checks"]}["thickness"]
    assert th["status"] == "pass" and report["printer"]["min_wall_mm"] == 0.25
    with pytest.raises(RecipeError, match="--printer"):
        check_file(path, printer={"wall": 1.0})


def test_resin_profile_uses_resin_layers(tmp_path):
    path = write(tmp_path, "box.stl", S.box((10.0, 10.0, 10.0)))
    report = check_file(path, profile="resin")  # resin is the resin profile's default material
    mat = {c["name"]: c for c in report["checks"]}["material"]
    assert mat["estimate"]["layers"] == 200  # 10 mm / 0.05 mm
    assert mat["estimate"]["filament_m"] is None
    np.testing.assert_allclose(mat["value"], 1.0 * 1.10)  # 1 cm^3 of resin at 1.10 g/cm^3


@pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer not on PATH")
def test_prusaslicer_figures_beside_the_estimate(tmp_path):
    path = write(tmp_path, "cube.stl", S.box())
    report = check_file(path, slicer="prusaslicer")
    by = {c["name"]: c for c in report["checks"]}
    sl = by["slicer"]
    assert sl["status"] == "pass", sl["message"]
    est = by["material"]["estimate"]
    # the estimate is calibrated on PrusaSlicer's defaults: within 30 % of its time and filament
    np.testing.assert_allclose(est["time_s"], sl["slicer"]["time_s"], rtol=0.3)
    np.testing.assert_allclose(est["filament_m"], sl["slicer"]["filament_mm"] / 1000, rtol=0.3)
    np.testing.assert_allclose(sl["slicer"]["filament_g"], sl["slicer"]["filament_cm3"] * 1.24, rtol=0.02)


def test_a_model_in_metres_gets_a_units_hint(tmp_path):
    v, f = S.box((0.02, 0.02, 0.02))  # a 20 mm box written in metres
    report = check_file(write(tmp_path, "metres.stl", (v, f)))
    fit = {c["name"]: c for c in report["checks"]}["fit"]
    assert fit["status"] == "warn" and "metres or inches" in fit["message"]


@pytest.mark.parametrize("name, code", [("box.stl", 0), ("mushroom.stl", 1), ("notes.txt", 2)])
def test_fabkit_check_exit_codes(tmp_path, name, code):
    import subprocess
    import sys

    if name == "notes.txt":
        path = tmp_path / name
        path.write_text("not a mesh\n")
    else:
        path = write(tmp_path, name, getattr(S, name[:-4])())
    out = subprocess.run([sys.executable, "-m", "fabkit", "check", str(path)], capture_output=True, encoding="utf-8", errors="replace", timeout=300)
    assert out.returncode == code, out.stdout + out.stderr
    if code == 2:
        lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and "not a mesh" in lines[0]
    else:
        assert ("not printable" in out.stdout) == (code == 1)
