"""check_file on mesh files written by trimesh: exit codes, unusable input, the slicer's figures."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import trimesh

from fabkit.checkfile import check_file, exit_code, load_mesh
from fabkit.errors import InputError, RecipeError
import specimens as S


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
    report = check_file(path, printer={"min_wall_mm": 0.25, "nozzle_mm": 0.1, "layer_mm": 0.05})
    th = {c["name"]: c for c in report["checks"]}["thickness"]
    assert th["status"] == "pass" and report["printer"]["min_wall_mm"] == 0.25
    with pytest.raises(RecipeError, match="--set: wall: unknown printer setting"):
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


def _stl_with(tmp_path, name, edit):
    """The box as binary STL, its records edited by ``edit(records)`` (a (12, 3, 3) float32 view)."""
    from fabkit.io.stl import stl_bytes

    v, f = S.box()
    data = bytearray(stl_bytes(np.asarray(v, float), f))
    rec = np.frombuffer(data, dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")], offset=84)
    edit(rec["v"])
    path = tmp_path / name
    path.write_bytes(bytes(data))
    return path


def _cli(*args, timeout=120):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "fabkit", *args], capture_output=True, encoding="utf-8", errors="replace", timeout=timeout)


def _one_line(proc) -> str:
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "Warning" not in proc.stderr
    return lines[0]


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_a_triangle_with_nan_or_infinite_coordinates_is_named(tmp_path, value):
    """trimesh drops such a triangle, so the file was reported as failing the solid check (exit 1)."""

    def poison(v):
        v[3, 1, 0] = value

    proc = _cli("check", str(_stl_with(tmp_path, "bad.stl", poison)))
    assert proc.returncode == 2, proc.stdout
    assert "triangle 3 has NaN or infinite coordinates" in _one_line(proc)


@pytest.mark.parametrize("suffix", [".obj", ".ply"])
def test_nan_coordinates_in_other_formats_are_named(tmp_path, suffix):
    v, f = S.box()
    v = np.asarray(v, float).copy()
    v[int(f[5][0])] = [np.nan, 0.0, 0.0]
    path = tmp_path / f"bad{suffix}"
    trimesh.Trimesh(v, f, process=False).export(path)
    with pytest.raises(InputError, match=r"triangle \d+ has NaN or infinite coordinates") as info:
        load_mesh(path)
    assert info.value.exit_code == 2


def test_coordinates_of_1e31_are_unusable_not_an_internal_error(tmp_path):
    """manifold3d 3.5 raised "Values exceed permitted range" in the island check: exit 3."""

    def scale(v):
        v *= np.float32(1e30)

    proc = _cli("check", str(_stl_with(tmp_path, "huge.stl", scale)))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "coordinates reach 2e+31" in _one_line(proc)


def test_a_header_promising_more_triangles_than_the_file_holds_says_both(tmp_path):
    path = _stl_with(tmp_path, "cut.stl", lambda v: None)
    path.write_bytes(path.read_bytes()[: 84 + 50 * 5 + 20])
    with pytest.raises(InputError) as info:
        load_mesh(path)
    message = str(info.value)
    assert "header promises 12 triangles (684 bytes)" in message and "354 bytes, 5 whole triangles" in message, message


@pytest.mark.parametrize(
    "setting, words",
    [
        ("bed_mm=[1,", "not a valid value"),
        ("bed_mm=abc", "bed_mm: expected 3 finite positive sizes"),
        ("bed_mm=[200, 200, .nan]", "bed_mm: expected 3 finite positive sizes"),
        ("bed_mm=[200, 200]", "bed_mm: expected 3 finite positive sizes"),
        ("min_wall_mm=.inf", "min_wall_mm: expected a finite positive length"),
        ("nozzle_mm=.nan", "nozzle_mm: expected a finite positive length"),
        ("layer_mm=thin", "layer_mm: expected a finite positive length"),
        ("overhang_deg=.nan", "overhang_deg: expected an angle"),
    ],
)
def test_bad_check_settings_are_usage_errors(tmp_path, setting, words):
    from click.testing import CliRunner

    from fabkit.cli import cli

    path = write(tmp_path, "box.stl", S.box())
    res = CliRunner().invoke(cli, ["check", str(path), "--set", setting])
    assert res.exit_code == 2, (res.output, res.exception)
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], res.output


def test_settings_in_scientific_notation_are_numbers(tmp_path):
    report = check_file(write(tmp_path, "box.stl", S.box()), printer={"min_wall_mm": 5e-1})
    assert report["printer"]["min_wall_mm"] == 0.5
    from click.testing import CliRunner

    from fabkit.cli import cli

    res = CliRunner().invoke(cli, ["check", str(tmp_path / "box.stl"), "--set", "bed_mm=[2e2, 2e2, 2e2]", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["printer"]["bed_mm"] == [200.0, 200.0, 200.0]


def test_a_fifo_is_refused_not_waited_on(tmp_path):
    """Opening a FIFO for reading blocks until a writer comes: the check blocked forever. The timeout only guards the test."""
    import os

    fifo = tmp_path / "model.stl"
    os.mkfifo(fifo)
    proc = _cli("check", str(fifo), timeout=60)
    assert proc.returncode == 2
    assert "not a regular file" in _one_line(proc)


def _ascii_box(name="box"):
    """The 20 mm box as ASCII STL text, its solid called ``name``."""
    v, f = S.box()
    text = trimesh.exchange.stl.export_stl_ascii(trimesh.Trimesh(v, f, process=False))
    return text.replace("solid", f"solid {name}", 1).replace("endsolid", f"endsolid {name}", 1)


@pytest.mark.parametrize(
    "prefix, name",
    [(b"", "W\u00fcrfel"), (b"\xef\xbb\xbf", "box"), (b"\xef\xbb\xbf  \n", "\u7acb\u65b9\u4f53")],
    ids=["utf8-name", "bom", "bom-space-cjk"],
)
def test_ascii_stl_with_a_utf8_name_or_bom_is_read(tmp_path, prefix, name):
    """Such a file was taken for a binary STL whose header promised 825 million triangles (exit 2)."""
    path = tmp_path / "box.stl"
    path.write_bytes(prefix + _ascii_box(name).encode("utf-8"))
    report = check_file(path)
    assert report["mesh"]["faces"] == 12
    np.testing.assert_allclose(report["mesh"]["bounds_mm"], [[0, 0, 0], [20, 20, 20]])


def test_a_binary_stl_whose_header_starts_with_solid_is_read_as_binary(tmp_path):
    from fabkit.io.stl import stl_bytes

    v, f = S.box()
    data = stl_bytes(np.asarray(v, float), f)
    path = tmp_path / "sw.stl"
    path.write_bytes(b"solid part exported by a CAD program".ljust(80, b" ") + data[80:])
    assert check_file(path)["mesh"]["faces"] == 12


def test_a_text_file_named_stl_is_neither_binary_nor_ascii(tmp_path):
    path = tmp_path / "notes.stl"
    text = "Some notes about the print, long enough to pass for an 84-byte binary header and more.\n" * 3
    path.write_text(text)
    count = int.from_bytes(text.encode()[80:84], "little")
    with pytest.raises(InputError) as info:
        load_mesh(path)
    message = str(info.value)
    assert f"neither a binary STL (size {len(text):,} does not match the {count:,} triangles" in message, message
    assert "nor an ASCII STL (it does not start with 'solid')" in message, message
    assert "truncated" not in message


def test_trailing_bytes_after_a_binary_stl_are_named(tmp_path):
    """A valid binary STL with 3 bytes appended was 'not a mesh (no triangles in the file)'."""
    path = _stl_with(tmp_path, "trail.stl", lambda v: None)
    path.write_bytes(path.read_bytes() + b"\n\n\0")
    proc = _cli("check", str(path))
    assert proc.returncode == 2
    line = _one_line(proc)
    assert "binary STL with 3 bytes after its 12 triangles: expected 684 bytes" in line and "the file has 687" in line, line


def test_a_header_count_of_zero_reads_the_triangles_the_size_holds(tmp_path):
    """As admesh does; the file was 'not a mesh (no triangles in the file)'."""
    path = _stl_with(tmp_path, "zero.stl", lambda v: None)
    data = bytearray(path.read_bytes())
    data[80:84] = bytes(4)
    path.write_bytes(bytes(data))
    report = check_file(path)
    assert report["ok"] and report["mesh"]["faces"] == 12
    assert report["notes"] == ["the binary STL's header gives 0 triangles, its size 684 bytes holds 12: read those (as admesh does)"]
    solid = {c["name"]: c for c in report["checks"]}["solid"]
    np.testing.assert_allclose(solid["volume_mm3"], 20.0**3)


def test_a_half_truncated_ascii_stl_says_where_it_ends(tmp_path):
    """It was 'not a mesh (no triangles in the file)'."""
    lines = _ascii_box().splitlines()
    cut = next(i for i, ln in enumerate(lines) if ln.strip().startswith("vertex") and i > len(lines) // 2)
    path = tmp_path / "cut.stl"
    path.write_text("\n".join(lines[: cut + 1]) + "\n")
    begun = sum(ln.strip().startswith("facet") for ln in lines[: cut + 1])
    with pytest.raises(InputError) as info:
        load_mesh(path)
    assert f"ASCII STL cut short: it ends at line {cut + 1}, inside facet {begun}, without 'endsolid'" in str(info.value), str(info.value)


def test_an_ascii_facet_with_two_vertices_is_named_by_line(tmp_path):
    lines = _ascii_box().splitlines()
    third = [i for i, ln in enumerate(lines) if ln.strip().startswith("vertex")][14]  # facet 5's third vertex
    path = tmp_path / "two.stl"
    path.write_text("\n".join(lines[:third] + lines[third + 1 :]) + "\n")
    facet_line = max(i for i, ln in enumerate(lines[:third]) if ln.strip().startswith("facet")) + 1
    with pytest.raises(InputError, match=f"line {facet_line}: facet 5 has 2 vertices; expected 3"):
        load_mesh(path)


def _threemf_in(tmp_path, unit, size=(2.0, 3.0, 4.0)):
    """fabkit's own 3MF of a box ``size`` (in the file's unit), its <model unit> set to ``unit`` (None: fabkit's own)."""
    from fabkit.io.threemf import threemf_bytes

    v, f = S.box(size)
    data = threemf_bytes(np.asarray(v, float), np.asarray(f))
    path = tmp_path / f"box-{unit}.3mf"
    if unit is None:
        path.write_bytes(data)
        return path
    import io
    import zipfile

    src, out = zipfile.ZipFile(io.BytesIO(data)), io.BytesIO()
    with zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            part = src.read(name)
            if name.endswith(".model"):
                assert part.count(b'unit="millimeter"') == 1
                part = part.replace(b'unit="millimeter"', f'unit="{unit}"'.encode())
            dst.writestr(name, part)
    path.write_bytes(out.getvalue())
    return path


@pytest.mark.parametrize("unit, mm", [("micron", 1e-3), ("millimeter", 1.0), ("centimeter", 10.0), ("inch", 25.4), ("foot", 304.8), ("meter", 1000.0)])
def test_a_3mf_unit_is_converted_to_mm(tmp_path, unit, mm):
    """A 3MF in inches was checked as if its numbers were mm (a 2 x 3 x 4 inch box as 2 x 3 x 4 mm)."""
    from fabkit.checkfile import read_mesh_file

    loaded = read_mesh_file(_threemf_in(tmp_path, unit))
    extents = loaded.vertices.max(axis=0) - loaded.vertices.min(axis=0)
    np.testing.assert_allclose(extents, np.array([2.0, 3.0, 4.0]) * mm, rtol=1e-6)
    assert bool(loaded.notes) == (unit != "millimeter")


def test_an_inch_3mf_is_reported_in_mm(tmp_path):
    report = check_file(_threemf_in(tmp_path, "inch", size=(1.0, 1.0, 1.0)))
    np.testing.assert_allclose(np.ptp(np.array(report["mesh"]["bounds_mm"]), axis=0), [25.4, 25.4, 25.4], rtol=1e-6)
    assert report["notes"] == ["the 3MF's unit is inch: read as 25.4 mm per unit, as slicers do"]
    solid = {c["name"]: c for c in report["checks"]}["solid"]
    np.testing.assert_allclose(solid["volume_mm3"], 25.4**3, rtol=1e-6)


def test_fabkits_own_3mf_reads_as_its_stl(tmp_path):
    """fabkit writes unit="millimeter": the numbers stay as they are."""
    a = check_file(_threemf_in(tmp_path, None, size=(20.0, 20.0, 20.0)))
    b = check_file(write(tmp_path, "box.stl", S.box((20.0, 20.0, 20.0))))
    assert a["notes"] == [] and a["mesh"]["faces"] == b["mesh"]["faces"]
    np.testing.assert_allclose(a["mesh"]["bounds_mm"], b["mesh"]["bounds_mm"])
    assert [c["status"] for c in a["checks"]] == [c["status"] for c in b["checks"]]


def test_an_unknown_3mf_unit_is_named(tmp_path):
    with pytest.raises(InputError, match="the 3MF's unit is 'parsec'; expected one of micron, millimeter"):
        load_mesh(_threemf_in(tmp_path, "parsec"))


@pytest.mark.parametrize("shift, words", [((0.0, 0.0, -10.0), "lifted 10.0 mm onto the bed"), ((-300.0, 40.0, 50.0), "dropped 50.0 mm onto the bed")])
def test_a_part_off_the_bed_is_placed_as_a_slicer_places_it(tmp_path, shift, words):
    """An OpenSCAD center=true cube failed fit ('lowest point at z -10.000 mm: the bed cuts the part'), so did one at z 50."""
    v, f = S.box((20.0, 20.0, 20.0))
    moved = write(tmp_path, "moved.stl", (np.asarray(v, float) + shift, f))
    report = check_file(moved)
    fit = {c["name"]: c for c in report["checks"]}["fit"]
    assert fit["status"] == "pass" and fit["message"].endswith(f"standing on z = 0; {words}, as a slicer places it"), fit["message"]
    np.testing.assert_allclose(report["mesh"]["bounds_mm"], [np.add([0, 0, 0], shift), np.add([20, 20, 20], shift)])
    bed = np.array(report["printer"]["bed_mm"])
    np.testing.assert_allclose(report["placement"]["bounds_mm"], [[bed[0] / 2 - 10, bed[1] / 2 - 10, 0], [bed[0] / 2 + 10, bed[1] / 2 + 10, 20]])
    np.testing.assert_allclose(np.add(report["placement"]["offset_mm"], shift), [bed[0] / 2 - 10, bed[1] / 2 - 10, 0])
    # wherever the file puts it, the checks see the same print
    at_origin = check_file(write(tmp_path, "origin.stl", (v, f)))
    assert "onto the bed" not in {c["name"]: c for c in at_origin["checks"]}["fit"]["message"]
    for a, b in zip(report["checks"], at_origin["checks"]):
        assert (a["name"], a["status"]) == (b["name"], b["status"])
        if isinstance(a["value"], (int, float)):
            np.testing.assert_allclose(a["value"], b["value"], rtol=1e-9, atol=1e-9)


def test_the_validate_stage_does_not_place_its_print(tmp_path):
    """The placement is check's alone: the checks the build's validate stage runs still fail a print below the bed."""
    from fabkit.constants import MATERIALS
    from fabkit.report.checks import run_checks
    from fabkit.report.limits import resolve_printer
    from fabkit.report.meshdata import PrintMesh

    v, f = S.box((20.0, 20.0, 20.0))
    run = run_checks(PrintMesh(np.asarray(v, float) - [0, 0, 10], f), resolve_printer(), {"name": "pla", **MATERIALS["pla"]})
    fit = {c["name"]: c for c in run.checks}["fit"]
    assert fit["status"] == "fail" and "lowest point at z -10.000 mm" in fit["message"]


@pytest.mark.parametrize(
    "profile, setting, value",
    [
        ("fdm", "layer_mm", "1e-9"),
        ("resin", "layer_mm", "0.001"),
        ("resin", "layer_mm", "50"),
        ("fdm", "min_wall_mm", "1e308"),
        ("fdm", "nozzle_mm", "6"),
        ("fdm", "bed_mm", "[20000, 200, 200]"),
    ],
)
def test_check_settings_are_held_to_the_recipes_bounds(tmp_path, profile, setting, value):
    """check --set layer_mm=1e-9 died with MemoryError (596 GiB), and took layer_mm=50 on resin, min_wall_mm=1e308, ...
    that a recipe's validate.printer refuses (or, for the thinnest layers, accepted too)."""
    from click.testing import CliRunner

    from fabkit.cli import cli
    from fabkit.recipe import load_recipe

    recipe = tmp_path / "r.yaml"
    recipe.write_text(f"surface: {{kind: disk, radius: 1.0}}\nvalidate: {{printer: {{profile: {profile}}}}}\n")
    with pytest.raises(RecipeError) as info:
        load_recipe(recipe, [f"validate.printer.{setting}={value}"])
    expected = str(info.value).split(": expected ", 1)[1]
    path = write(tmp_path, "box.stl", S.box())
    res = CliRunner().invoke(cli, ["check", str(path), "--printer", profile, "--set", f"{setting}={value}"])
    assert res.exit_code == 2, (res.output, res.exception)
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"fabkit: --set: {setting}") and lines[0].endswith(f": expected {expected}"), (lines, expected)


@pytest.mark.parametrize("profile, layer", [("resin", 0.01), ("resin", 0.025), ("fdm", 0.05)])
def test_the_thinnest_layers_printers_use_are_accepted(tmp_path, profile, layer):
    from fabkit.recipe import load_recipe

    recipe = tmp_path / "r.yaml"
    recipe.write_text(f"surface: {{kind: disk, radius: 1.0}}\nvalidate: {{printer: {{profile: {profile}, layer_mm: {layer}}}}}\n")
    assert load_recipe(recipe).validate.printer.layer_mm == layer
    report = check_file(write(tmp_path, "box.stl", S.box((10.0, 10.0, 10.0))), profile=profile, printer={"layer_mm": layer})
    assert {c["name"]: c for c in report["checks"]}["material"]["estimate"]["layers"] == round(10.0 / layer)


def test_a_printer_profile_in_set_is_refused_naming_the_settings(tmp_path):
    """check --set profile=banana was ignored, exit 0."""
    from fabkit.report.limits import PRINTER_KEYS

    proc = _cli("check", str(write(tmp_path, "box.stl", S.box())), "--set", "profile=banana")
    assert proc.returncode == 2
    line = _one_line(proc)
    assert "--set: profile: chosen with --printer (fdm or resin), not --set" in line and str(list(PRINTER_KEYS)) in line, line


def test_a_folder_gets_one_line_not_the_usage_block(tmp_path):
    """click printed its usage block ('Invalid value for 'MESH': File ... is a directory.')."""
    proc = _cli("check", str(tmp_path))
    assert proc.returncode == 2
    assert _one_line(proc) == f"fabkit: {tmp_path}: is a folder, not a mesh file"


@pytest.mark.parametrize("args", [["notes.stl"], ["box.stl", "--set", "profile=banana"], ["box.stl", "--set", "layer_mm=1e-9"]])
def test_json_of_unusable_input_is_an_error_object(tmp_path, args):
    """With --json an unusable input printed nothing on stdout: a script reading it got no JSON at all."""
    (tmp_path / "notes.stl").write_text("Some notes about the print, long enough to pass for an 84-byte STL header, or not.\n")
    write(tmp_path, "box.stl", S.box())
    proc = _cli("check", str(tmp_path / args[0]), *args[1:], "--json")
    assert proc.returncode == 2
    line = _one_line(proc)
    out = json.loads(proc.stdout)
    assert out == {"file": str(tmp_path / args[0]), "error": line.removeprefix("fabkit: "), "exit_code": 2}


def test_ctrl_c_during_check_says_interrupted_and_exits_130(tmp_path, monkeypatch):
    """click printed 'Aborted!' and exited 1, which the command documents as 'a check fails'."""
    from click.testing import CliRunner

    import fabkit.checkfile
    from fabkit.cli import cli

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(fabkit.checkfile, "check_file", interrupted)
    res = CliRunner().invoke(cli, ["check", str(write(tmp_path, "box.stl", S.box()))])
    assert res.exit_code == 130, (res.output, res.exception)
    assert res.output.strip() == "fabkit: interrupted"


def test_a_print_fabkit_published_with_supports_says_where_its_own_report_is(tmp_path):
    """Checked as one solid, a print's built-in supports read as thin walls and its held overhangs as unheld:
    the report says so, and names the build's own, only for the file as fabkit published it."""
    import hashlib
    import json

    import trimesh

    from fabkit.checkfile import check_file

    folder = tmp_path / "prints" / "box"
    folder.mkdir(parents=True)
    stl = folder / "box.stl"
    trimesh.creation.box(extents=(20, 20, 10)).export(stl)
    data = stl.read_bytes()
    record = {"keys": {"surface": "k"}, "files": {"box.stl": {"size": len(data), "sha256": hashlib.sha256(data).hexdigest()}}}
    (folder / ".fabkit-build.json").write_text(json.dumps(record))

    def notes(supports: int) -> list[str]:
        (folder / "report.json").write_text(json.dumps({"ok": True, "support": {"supports": supports}}))
        return check_file(stl)["notes"]

    said = notes(12)
    assert len(said) == 1 and "with its 12 supports built in" in said[0] and "found it printable" in said[0]
    assert notes(0) == []  # no supports of fabkit's in it: the file is the whole print
    trimesh.creation.box(extents=(20, 20, 11)).export(stl)  # edited since: the user's now
    assert notes(3) == []
