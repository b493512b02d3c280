"""PrusaSlicer settings in a 3MF (fabkit.io.slicer_config): the values, the format its reader needs, and a real slice."""

from __future__ import annotations

import io
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from fabkit.io.slicer_config import CONFIG_PATH, HEADER, config_text, handoff_settings, read_config, threshold_deg
from fabkit.io.threemf import read_threemf, threemf_bytes
import specimens as S
from fabkit.report.limits import resolve_material, resolve_printer

slicer = pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer not installed")

SUPPORT_LINE = ";TYPE:Support material"


def settings_for(layer_mm=0.15, overhang_deg=35.0, bed=(220.0, 200.0, 180.0)):
    printer = resolve_printer("fdm", {"layer_mm": layer_mm, "bed_mm": list(bed)})
    return printer, handoff_settings(printer, resolve_material(None), overhang_deg)


def config_of(data: bytes) -> str:
    return zipfile.ZipFile(io.BytesIO(data)).read(CONFIG_PATH).decode("utf-8")


@pytest.mark.parametrize("overhang_deg", [0.0, 20.0, 45.0, 52.4, 89.9])
def test_threshold_is_measured_from_the_horizontal_and_never_zero(overhang_deg):
    t = threshold_deg(overhang_deg)
    assert 1 <= t <= 90
    assert t == max(1, round(90 - overhang_deg))  # 0 would be PrusaSlicer's "detect"


def test_the_3mf_carries_the_recipes_values():
    printer, settings = settings_for(layer_mm=0.15, overhang_deg=35.0)
    V, F = S.mushroom()
    cfg = read_config(config_of(threemf_bytes(V, F, slicer_config=settings)))
    assert cfg["support_material"] == "1" and cfg["support_material_auto"] == "1"
    assert cfg["support_material_style"] == "organic"
    assert int(cfg["support_material_threshold"]) == round(90 - 35.0)
    assert float(cfg["layer_height"]) == pytest.approx(printer["layer_mm"])
    assert float(cfg["nozzle_diameter"]) == pytest.approx(printer["nozzle_mm"])
    assert cfg["bed_shape"] == "0x0,220x0,220x200,0x200"
    assert cfg == settings  # every setting reads back, as PrusaSlicer's reader walks the text


def test_the_config_text_reads_back_only_below_its_first_line():
    _, settings = settings_for()
    text = config_text(settings)
    lines = text.splitlines()
    assert lines[0] == HEADER  # PrusaSlicer never reads a config's first line as a setting
    assert all(len(line) >= 10 for line in lines)  # a shorter line stops its reader
    assert read_config(text) == settings
    assert read_config("\n".join(lines[1:])) != settings  # without the header, the first setting is lost
    with pytest.raises(ValueError, match="one-line value"):
        config_text({"layer_height": "0.2\n; support_material = 0"})


def test_without_settings_the_3mf_is_unchanged_and_the_offset_moves_only_the_item():
    V, F = S.mushroom()
    plain = threemf_bytes(V, F)
    assert CONFIG_PATH not in zipfile.ZipFile(io.BytesIO(plain)).namelist()
    _, settings = settings_for()
    handoff = threemf_bytes(V, F, slicer_config=settings, offset_mm=(110, 100, 0))
    model = zipfile.ZipFile(io.BytesIO(handoff)).read("3D/3dmodel.model").decode()
    assert 'transform="1 0 0 0 1 0 0 0 1 110 100 0"' in model
    assert b'Extension="config"' in zipfile.ZipFile(io.BytesIO(handoff)).read("[Content_Types].xml")
    V2, F2, _, _ = read_threemf(io.BytesIO(handoff))
    np.testing.assert_allclose(V2, V, atol=1e-6)
    np.testing.assert_array_equal(F2, F)


def prusa_slice(path, tmp_path, *args):
    gcode = tmp_path / (path.stem + ".gcode")
    out = subprocess.run(
        ["nice", "-n", "10", "prusa-slicer", "--export-gcode", "--output", str(gcode), *args, str(path)],
        capture_output=True, encoding="utf-8", errors="replace", timeout=600,
    )
    assert out.returncode == 0 and gcode.exists(), (out.stdout + out.stderr)[-2000:]
    return gcode.read_text(errors="replace"), out.stdout + out.stderr


@pytest.mark.slow
@slicer
def test_prusaslicer_slices_the_3mf_with_its_supports_and_the_stl_without(tmp_path):
    """The same model: the hand-off 3MF slices with support extrusions, the plain STL with defaults has none."""
    from fabkit.io.stl import write_stl

    V, F = S.mushroom()
    V = V - np.array([0.0, 0.0, V[:, 2].min()])
    _, settings = settings_for(layer_mm=0.3, overhang_deg=45.0)
    handoff, stl = tmp_path / "handoff.3mf", tmp_path / "plain.stl"
    handoff.write_bytes(threemf_bytes(V, F, slicer_config=settings, offset_mm=(110, 100, 0)))
    write_stl(stl, V, F)
    with_supports, log = prusa_slice(handoff, tmp_path)
    without, _ = prusa_slice(stl, tmp_path)
    assert SUPPORT_LINE in with_supports
    assert SUPPORT_LINE not in without
    assert "; layer_height = 0.3" in with_supports  # the 3MF's layer height, not PrusaSlicer's default
    assert "; support_material_threshold = 45" in with_supports
    # PrusaSlicer 2.6+ grows organic supports; 2.5 knows no 'organic', substitutes grid and says so
    style = next(ln for ln in with_supports.splitlines() if ln.startswith("; support_material_style = "))
    assert style.split(" = ")[1] in ("organic", "grid")
    if style.endswith("grid"):
        assert "substituted" in log


@pytest.mark.slow
@slicer
def test_prusaslicer_keeps_the_print_in_the_middle_of_the_bed(tmp_path):
    """Loaded without arranging, as a project opens, the print stands where the 3MF's item puts it: the bed's middle."""
    V, F = S.mushroom()
    V = V - np.array([0.0, 0.0, V[:, 2].min()])
    _, settings = settings_for(bed=(220.0, 200.0, 180.0))
    src, dst = tmp_path / "handoff.3mf", tmp_path / "rt.3mf"
    src.write_bytes(threemf_bytes(V, F, slicer_config=settings, offset_mm=(110, 100, 0)))
    out = subprocess.run(
        ["nice", "-n", "10", "prusa-slicer", "--export-3mf", "--dont-arrange", "--output", str(dst), str(src)],
        capture_output=True, encoding="utf-8", errors="replace", timeout=300,
    )
    assert out.returncode == 0 and dst.exists(), (out.stdout + out.stderr)[-2000:]
    placed, _, _, _ = read_threemf(dst)  # PrusaSlicer writes the placed mesh
    lo, hi = placed.min(axis=0), placed.max(axis=0)
    np.testing.assert_allclose(0.5 * (lo[:2] + hi[:2]), [110, 100], atol=0.01)
    assert lo[0] >= 0 and lo[1] >= 0 and hi[0] <= 220 and hi[1] <= 200
