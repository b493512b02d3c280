"""support.supports: slicer: the bare model, and a 3MF whose PrusaSlicer settings switch the slicer's supports on."""

from __future__ import annotations

import json
import shutil
from types import SimpleNamespace

import numpy as np
import pytest

from fabkit.errors import RecipeError
from fabkit.io.slicer_config import handoff_settings
from fabkit.mesh import Solid
from fabkit.progress import NullProgress
import specimens as S
from fabkit.report.limits import resolve_material, resolve_printer

slicer = pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer not installed")


def settings_for(layer_mm=0.15, overhang_deg=35.0, bed=(220.0, 200.0, 180.0)):
    printer = resolve_printer("fdm", {"layer_mm": layer_mm, "bed_mm": list(bed)})
    return printer, handoff_settings(printer, resolve_material(None), overhang_deg)


def test_recipe_accepts_slicer_and_refuses_a_bad_value_in_one_line(tmp_path):
    from fabkit.recipe import load_recipe

    path = tmp_path / "r.yaml"
    path.write_text("surface: {kind: disk, radius: 1.0}\nsupport: {supports: slicer}\n")
    assert load_recipe(path).support.supports == "slicer"
    with pytest.raises(RecipeError) as info:
        load_recipe(path, ["support.supports=slicr"])
    line = str(info.value)
    assert "\n" not in line and line.startswith(str(path))
    assert "support.supports" in line and "'slicer'" in line


def test_the_support_stage_adds_nothing_and_says_so():
    from fabkit.fab.support.stand import StandOptions, stand

    V, F = S.mushroom()
    bare = stand(Solid(V, F), StandOptions(base="plate", supports="slicer", orient="none"))
    none = stand(Solid(V, F), StandOptions(base="plate", supports="none", orient="none"))
    assert bare.info["supports_kind"] == "slicer" and bare.info["supports"] == 0
    assert "supports" not in bare.info["label_names"]
    np.testing.assert_allclose(bare.vertices, none.vertices)


def validate_params(supports: str, overhang_deg: float = 40.0, slicer: str = "none"):
    from fabkit.stages import validate as stage

    recipe = SimpleNamespace(
        validate=stage.Section(slicer=slicer, renders=False),
        support=SimpleNamespace(spacing_mm=6.0, supports=supports, overhang_deg=overhang_deg, orient="none", base="plate"),
    )
    return stage.params(recipe)


def test_validate_params_name_the_hand_off():
    p = validate_params("slicer", overhang_deg=40.0)
    assert p["supports_in_slicer"] is True and p["handoff_overhang_deg"] == 40.0
    assert json.loads(json.dumps(p)) == p
    q = validate_params("none")
    assert q["supports_in_slicer"] is True and q["handoff_overhang_deg"] is None
    assert validate_params("auto")["supports_in_slicer"] is False


def mushroom_inputs():
    from fabkit.fab.support.stand import StandOptions, stand

    V, F = S.mushroom()
    bare = stand(Solid(V, F), StandOptions(base="plate", supports="slicer", orient="none"))
    return {"support": bare.to_artifact()}


def test_validate_warns_that_the_3mf_switches_supports_on():
    from fabkit.stages import validate as stage

    art = stage.run(validate_params("slicer", overhang_deg=40.0), mushroom_inputs(), NullProgress())
    over = {c["name"]: c for c in art.info["checks"]}["overhang"]
    assert over["status"] == "warn" and "the 3MF's PrusaSlicer settings switch them on" in over["message"]
    assert "STL carries no settings" in over["message"]
    # the recipe already hands supports to the slicer: no hint proposes fabkit's own or their spacing
    assert "support.supports" not in over.get("hint", "") and "spacing_mm" not in over.get("hint", "")
    assert art.info["ok"] is True
    assert int(art.info["handoff"]["settings"]["support_material_threshold"]) == 50
    bed = art.info["printer"]["bed_mm"]
    np.testing.assert_allclose(art.info["handoff"]["offset_mm"], [bed[0] / 2, bed[1] / 2, 0])


def test_the_verdict_says_who_adds_the_supports():
    from fabkit.report.summary import verdict

    _, settings = settings_for(layer_mm=0.15, overhang_deg=35.0)
    report = {
        "checks": [{"name": "overhang", "status": "warn"}],
        "ok": True,
        "support": {"supports_kind": "slicer", "supports": 0},
        "validate": {"handoff": {"settings": settings}},
    }
    line = verdict(report)
    assert "supports left to the slicer: the 3MF switches PrusaSlicer's on (organic, threshold 55 deg" in line
    assert "layer 0.15 mm" in line and "the STL carries no settings" in line


@pytest.mark.slow
@slicer
def test_validate_slices_the_hand_off_with_supports_on():
    """validate.slicer: prusaslicer with supports: slicer reports the slicer's figures with its own supports."""
    from fabkit.stages import validate as stage

    ins = mushroom_inputs()
    handed = stage.run(validate_params("slicer", slicer="prusaslicer"), ins, NullProgress())
    bare = stage.run(validate_params("none", slicer="prusaslicer"), ins, NullProgress())
    sl = {c["name"]: c for c in handed.info["checks"]}["slicer"]
    sl0 = {c["name"]: c for c in bare.info["checks"]}["slicer"]
    assert sl["status"] == "pass" and sl["slicer"]["support_layers"] > 0
    assert "its own supports on" in sl["message"]
    assert sl0["slicer"]["support_layers"] == 0
    assert sl["slicer"]["filament_mm"] > sl0["slicer"]["filament_mm"]


def test_a_build_publishes_the_bare_model_and_a_3mf_that_switches_supports_on(tiny_recipe, tmp_path):
    import io
    import zipfile

    from fabkit.io.slicer_config import CONFIG_PATH, read_config
    from fabkit.io.stl import read_stl
    from fabkit.io.threemf import read_threemf
    from fabkit.pipeline.runner import build

    sets = ["support.supports=slicer", "support.overhang_deg=30", "validate.printer.layer_mm=0.25"]
    res = build(tiny_recipe, overrides=sets, cache_dir=tmp_path / "cache", prints_dir=tmp_path / "prints")
    assert res.exit_code == 0, res.error
    out = tmp_path / "prints" / "tiny"
    data = (out / "tiny.3mf").read_bytes()
    cfg = read_config(zipfile.ZipFile(io.BytesIO(data)).read(CONFIG_PATH).decode())
    assert cfg["support_material"] == "1" and cfg["support_material_threshold"] == "60"
    assert cfg["layer_height"] == "0.25"
    report = json.loads((out / "report.json").read_text())
    assert report["support"]["supports_kind"] == "slicer" and report["support"]["supports"] == 0
    assert "supports" not in report["support"]["label_names"]
    assert report["validate"]["handoff"]["settings"] == cfg
    V, F = read_stl(out / "tiny.stl")
    V3, F3, _, _ = read_threemf(out / "tiny.3mf")
    assert len(F) == len(F3)  # the same bare model in both; only the 3MF carries settings
    html = (out / "report.html").read_text()
    assert "supports left to the slicer" in html and "the STL carries no settings" in html
