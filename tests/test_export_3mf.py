"""3MF: a valid package that trimesh and PrusaSlicer read, with regions as materials and paint."""

from __future__ import annotations

import io
import re
import shutil
import subprocess
import zipfile
from collections import Counter

import numpy as np
import pytest

from fabkit.io.threemf import PALETTE, read_threemf, threemf_bytes

slicer = pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer not installed")


@pytest.fixture(scope="module")
def labelled():
    """A block with a peg on top: label 0 the block's faces, 1 the peg's."""
    from fabkit.meshops import manifold as m3

    man = m3.cube((20, 20, 10)) + m3.cylinder(10, 5, 5, 32).translate((10, 10, 10))
    V, F = m3.to_arrays(man, precision="float32")
    labels = (V[F].mean(axis=1)[:, 2] > 10).astype(np.int32)
    return V, F, labels, man.volume()


def test_package_layout(labelled):
    V, F, labels, _ = labelled
    data = threemf_bytes(V, F, labels, ["block", "peg"])
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        names = zf.namelist()
        assert names == ["[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"]
        assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in zf.infolist())
        assert b'Extension="model"' in zf.read("[Content_Types].xml")
        assert b'Target="/3D/3dmodel.model"' in zf.read("_rels/.rels")
        model = zf.read("3D/3dmodel.model").decode("utf-8", "replace")
    assert 'unit="millimeter"' in model
    assert model.count("<triangle ") == len(F) and model.count("<vertex ") == len(V)
    assert '<base name="block" displaycolor="%sFF"/>' % PALETTE[0] in model
    assert '<base name="peg" displaycolor="%sFF"/>' % PALETTE[1] in model


def test_bytes_are_deterministic(labelled):
    V, F, labels, _ = labelled
    assert threemf_bytes(V, F, labels, ["a", "b"]) == threemf_bytes(V.copy(), F.copy(), labels.copy(), ["a", "b"])
    assert threemf_bytes(V, F, labels, ["a", "b"]) != threemf_bytes(V, F, labels, ["a", "c"])


def test_read_back_keeps_geometry_and_labels(labelled, tmp_path):
    V, F, labels, _ = labelled
    path = tmp_path / "m.3mf"
    path.write_bytes(threemf_bytes(V, F, labels, ["block", "peg"], colors=["#ff0000", (0, 0, 1)]))
    V2, F2, L2, names = read_threemf(path)
    np.testing.assert_allclose(V2, V, rtol=1e-8, atol=1e-7)
    np.testing.assert_array_equal(F2, F)
    np.testing.assert_array_equal(L2, labels)
    assert names == ["block", "peg"]
    assert "#0000FFFF" in zipfile.ZipFile(path).read("3D/3dmodel.model").decode("utf-8", "replace")


def test_trimesh_reads_a_volume(labelled, tmp_path):
    pytest.importorskip("lxml", reason="trimesh's 3MF reader needs lxml")
    import trimesh

    V, F, labels, volume = labelled
    path = tmp_path / "m.3mf"
    path.write_bytes(threemf_bytes(V, F, labels, ["block", "peg"]))
    scene = trimesh.load(path)
    meshes = list(scene.geometry.values()) if hasattr(scene, "geometry") else [scene]
    assert len(meshes) == 1
    assert meshes[0].is_volume
    np.testing.assert_allclose(meshes[0].volume, volume, rtol=1e-6)


def test_bad_input_is_refused(labelled):
    V, F, labels, _ = labelled
    with pytest.raises(ValueError, match="face labels"):
        threemf_bytes(V, F, labels[:-1])
    with pytest.raises(ValueError, match="colours"):
        threemf_bytes(V, F, labels, colors=["#fff"])
    with pytest.raises(ValueError, match="colour"):
        threemf_bytes(V, F, labels, colors=["#ff", "#00f"])


@slicer
def test_prusaslicer_accepts_it_as_one_manifold_part(labelled, tmp_path):
    V, F, labels, volume = labelled
    path = tmp_path / "m.3mf"
    path.write_bytes(threemf_bytes(V, F, labels, ["block", "peg"]))
    out = subprocess.run(["prusa-slicer", "--info", str(path)], capture_output=True, encoding="utf-8", errors="replace", timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    info = dict(re.findall(r"^(\w+) = +(.*)$", out.stdout, flags=re.M))
    assert info["manifold"] == "yes"
    assert int(info["number_of_parts"]) == 1
    np.testing.assert_allclose(float(info["volume"]), volume, rtol=1e-4)


@slicer
def test_prusaslicer_reads_the_painting(labelled, tmp_path):
    """PrusaSlicer re-exports what it read: each region painted with its own extruder."""
    V, F, labels, _ = labelled
    src, dst = tmp_path / "m.3mf", tmp_path / "rt.3mf"
    src.write_bytes(threemf_bytes(V, F, labels, ["block", "peg"]))
    out = subprocess.run(
        ["prusa-slicer", "--export-3mf", "--output", str(dst), str(src)], capture_output=True, encoding="utf-8", errors="replace", timeout=120
    )
    assert out.returncode == 0 and dst.exists(), out.stderr[-2000:]
    model = zipfile.ZipFile(dst).read("3D/3dmodel.model").decode("utf-8", "replace")
    painted = Counter(re.findall(r'mmu_segmentation="([0-9A-F]+)"', model))
    # extruder 1 is code "4", extruder 2 is code "8"
    assert painted == {"4": int((labels == 0).sum()), "8": int((labels == 1).sum())}


def test_one_label_is_not_painted(labelled):
    V, F, _, _ = labelled
    model = zipfile.ZipFile(io.BytesIO(threemf_bytes(V, F))).read("3D/3dmodel.model").decode("utf-8", "replace")
    assert "mmu_segmentation=" not in model and 'p1="0"' in model


def test_paint_codes_of_many_extruders():
    """The codes of extruders 1-15: the table Bambu Studio and OrcaSlicer write for painted filaments, PrusaSlicer's states."""
    from fabkit.io.threemf import _paint_code

    table = ["4", "8", "0C", "1C", "2C", "3C", "4C", "5C", "6C", "7C", "8C", "9C", "AC", "BC", "CC"]
    assert [_paint_code(k) for k in range(1, 16)] == table


@pytest.fixture(scope="module")
def supported():
    """The support stage's output (model regions stem and cap, base, struts): labels 0, 1, 2, 3."""
    from fabkit.meshops import manifold as m3

    from fabkit.fab.support.stand import StandOptions, stand
    from fabkit.mesh import Solid

    cap = m3.cylinder(2, 8, 8, 32).translate((0, 0, 6))
    stem = m3.cylinder(7, 2.5, 2.5, 24)
    V, F = m3.to_arrays(cap + stem, precision="float32")
    labels = (V[F].mean(axis=1)[:, 2] > 6.5).astype(np.int32)
    s = stand(Solid(V, F, labels, {"label_names": ["stem", "cap"]}), StandOptions(base="plate", orient="none"))
    assert s.info["label_names"] == ["stem", "cap", "base", "supports"]
    return s


def _codes(model: str, attribute: str) -> list[str]:
    """Each triangle's value of ``attribute`` ('' where it has none), in order."""
    return [dict(re.findall(r'([\w:]+)="([^"]*)"', t)).get(attribute, "") for t in re.findall(r"<triangle [^>]*>", model)]


def test_only_the_model_regions_are_painted(supported):
    """Base and supports get no paint (extruder 1, as the first region); both slicers' attributes agree."""
    s = supported
    model = zipfile.ZipFile(io.BytesIO(threemf_bytes(s.vertices, s.faces, s.face_labels, s.info["label_names"], regions=[0, 1]))).read(
        "3D/3dmodel.model"
    ).decode("utf-8", "replace")
    prusa, bambu = _codes(model, "slic3rpe:mmu_segmentation"), _codes(model, "paint_color")
    assert prusa == bambu
    counts = np.bincount(s.face_labels, minlength=4)
    assert Counter(prusa) == {"4": counts[0], "8": counts[1], "": counts[2] + counts[3]}
    assert [prusa[i] for i in np.flatnonzero(s.face_labels >= 2)] == [""] * (counts[2] + counts[3])
    # the base and the supports show in the colour of the filament they print in, the first region's
    cols = re.findall(r'<base name="[^"]*" displaycolor="(#[0-9A-F]{8})"/>', model)
    assert cols == [PALETTE[0] + "FF", PALETTE[1] + "FF", PALETTE[0] + "FF", PALETTE[0] + "FF"]


def test_extruders_count_the_regions_in_use():
    from fabkit.io.threemf import region_extruders

    labels = np.array([0, 0, 2, 3, 4, 5, 5])  # label 1 unused; 4, 5 are base and supports
    np.testing.assert_array_equal(region_extruders(labels, 6, [0, 1, 2, 3]), [1, 0, 2, 3, 0, 0])
    np.testing.assert_array_equal(region_extruders(labels, 6), [1, 0, 2, 3, 4, 5])
    # one region in use (a plain disk with its base and supports): nothing painted, one filament
    np.testing.assert_array_equal(region_extruders(np.array([0, 0, 1, 2]), 3, [0]), [0, 0, 0])
    model = zipfile.ZipFile(io.BytesIO(threemf_bytes(np.eye(3), np.array([[0, 1, 2]] * 4), [0, 0, 1, 2], regions=[0]))).read(
        "3D/3dmodel.model"
    ).decode("utf-8", "replace")
    assert "mmu_segmentation" not in model and "paint_color" not in model and "MmPaintingVersion" not in model


@slicer
def test_supported_print_keeps_its_regions(supported, tmp_path):
    """PrusaSlicer reads the supported print as one manifold part, painted in the model's two regions only."""
    s = supported
    names = s.info["label_names"]
    src, dst = tmp_path / "p.3mf", tmp_path / "rt.3mf"
    src.write_bytes(threemf_bytes(s.vertices, s.faces, s.face_labels, names, regions=[0, 1]))
    out = subprocess.run(["prusa-slicer", "--info", str(src)], capture_output=True, encoding="utf-8", errors="replace", timeout=120)
    info = dict(re.findall(r"^(\w+) = +(.*)$", out.stdout, flags=re.M))
    assert info["manifold"] == "yes" and int(info["number_of_parts"]) == 1
    out = subprocess.run(
        ["prusa-slicer", "--export-3mf", "--output", str(dst), str(src)], capture_output=True, encoding="utf-8", errors="replace", timeout=120
    )
    assert out.returncode == 0, out.stderr[-2000:]
    painted = Counter(re.findall(r'mmu_segmentation="([0-9A-F]+)"', zipfile.ZipFile(dst).read("3D/3dmodel.model").decode("utf-8", "replace")))
    counts = np.bincount(s.face_labels, minlength=4)
    assert painted == {"4": counts[0], "8": counts[1]}


@pytest.mark.slow
@slicer
def test_painted_print_uses_one_extruder_per_region(supported, tmp_path):
    """Sliced on three extruders, the two-region print with base and supports changes between two tools only."""
    s = supported
    src, gcode = tmp_path / "p.3mf", tmp_path / "p.gcode"
    src.write_bytes(threemf_bytes(s.vertices, s.faces, s.face_labels, s.info["label_names"], regions=[0, 1]))
    out = subprocess.run(
        ["prusa-slicer", "--export-gcode", "--nozzle-diameter", "0.4,0.4,0.4", "--output", str(gcode), str(src)],
        capture_output=True, encoding="utf-8", errors="replace", timeout=600,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    tools = set(re.findall(r"^T(\d+)", gcode.read_text(errors="replace"), flags=re.M))
    assert tools == {"0", "1"}


@slicer
def test_painted_3mf_slices_on_a_single_extruder(labelled, tmp_path):
    """The painting does not stop a one-extruder printer: PrusaSlicer slices it without tool changes."""
    V, F, labels, _ = labelled
    src, gcode = tmp_path / "m.3mf", tmp_path / "m.gcode"
    src.write_bytes(threemf_bytes(V, F, labels, ["block", "peg"]))
    out = subprocess.run(
        ["prusa-slicer", "--export-gcode", "--output", str(gcode), str(src)], capture_output=True, encoding="utf-8", errors="replace", timeout=300
    )
    assert out.returncode == 0, out.stderr[-2000:]
    text = gcode.read_text(errors="replace")
    assert "; estimated printing time" in text
    assert not re.search(r"^T[1-9]", text, flags=re.M)


def test_a_painted_3mf_carries_the_slicer_settings_too(supported):
    """support.supports: slicer on a print of two regions: the same painting, plus the settings and the bed's middle."""
    from fabkit.io.slicer_config import CONFIG_PATH, handoff_settings, read_config
    from fabkit.report.limits import resolve_material, resolve_printer

    s = supported
    settings = handoff_settings(resolve_printer("fdm", {}), resolve_material(None), 45.0)
    args = (s.vertices, s.faces, s.face_labels, s.info["label_names"])
    plain = zipfile.ZipFile(io.BytesIO(threemf_bytes(*args, regions=[0, 1])))
    both = zipfile.ZipFile(io.BytesIO(threemf_bytes(*args, regions=[0, 1], slicer_config=settings, offset_mm=(110, 100, 0))))
    model, before = both.read("3D/3dmodel.model").decode(), plain.read("3D/3dmodel.model").decode()
    for attribute in ("slic3rpe:mmu_segmentation", "paint_color"):
        assert _codes(model, attribute) == _codes(before, attribute)
    assert "MmPaintingVersion" in model and 'transform="1 0 0 0 1 0 0 0 1 110 100 0"' in model
    assert model.replace(' transform="1 0 0 0 1 0 0 0 1 110 100 0"', "") == before  # only the item moves
    assert read_config(both.read(CONFIG_PATH).decode()) == settings


@slicer
def test_prusaslicer_reads_the_painting_and_the_settings_of_one_3mf(supported, tmp_path):
    """PrusaSlicer loads the painted hand-off as one part with its two painted regions, and slices it with the 3MF's supports on."""
    from fabkit.io.slicer_config import handoff_settings
    from fabkit.report.limits import resolve_material, resolve_printer

    s = supported
    settings = handoff_settings(resolve_printer("fdm", {}), resolve_material(None), 45.0)
    src, dst, gcode = tmp_path / "p.3mf", tmp_path / "rt.3mf", tmp_path / "p.gcode"
    src.write_bytes(
        threemf_bytes(s.vertices, s.faces, s.face_labels, s.info["label_names"], regions=[0, 1], slicer_config=settings, offset_mm=(110, 100, 0))
    )
    for cmd in (["--export-3mf", "--dont-arrange", "--output", str(dst)], ["--export-gcode", "--output", str(gcode)]):
        out = subprocess.run(
            ["nice", "-n", "10", "prusa-slicer", *cmd, str(src)], capture_output=True, encoding="utf-8", errors="replace", timeout=300
        )
        assert out.returncode == 0, (out.stdout + out.stderr)[-2000:]
    painted = Counter(re.findall(r'mmu_segmentation="([0-9A-F]+)"', zipfile.ZipFile(dst).read("3D/3dmodel.model").decode("utf-8", "replace")))
    counts = np.bincount(s.face_labels, minlength=4)
    assert painted == {"4": counts[0], "8": counts[1]}
    text = gcode.read_text(errors="replace")
    assert "; support_material = 1" in text and f"; layer_height = {settings['layer_height']}" in text
