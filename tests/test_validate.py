"""The validate stage on upstream artifacts made here: a Poincare disk mesh, a flat embedding, a box print."""

from __future__ import annotations

import io

import numpy as np
import pytest

from fabkit.artifact import Artifact, from_bytes, to_bytes
from fabkit.constants import TOL
from fabkit.mesh import EDGE, Embedding, IntrinsicMesh, Solid
from fabkit.progress import NullProgress
import specimens as S
from fabkit.report.render import images_from_arrays
from fabkit.stages import validate as stage

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def disk_mesh(n: int = 150, radius: float = 0.8, seed: int = 0) -> IntrinsicMesh:
    """A Delaunay mesh of a Euclidean disk of ``radius`` inside the Poincare disk, exact hyperbolic edge lengths."""
    from scipy.spatial import Delaunay

    from fabkit.hyperbolic.models import poincare_distance

    rng = np.random.default_rng(seed)
    r = radius * np.sqrt(rng.random(n))
    t = 2 * np.pi * rng.random(n)
    ring = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    uv = np.vstack([np.c_[r * np.cos(t), r * np.sin(t)], radius * np.c_[np.cos(ring), np.sin(ring)]])
    faces = Delaunay(uv).simplices.astype(np.int64)
    edges = np.unique(np.sort(np.r_[faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1), axis=0)
    z = uv[:, 0] + 1j * uv[:, 1]
    rest = np.asarray(poincare_distance(z[edges[:, 0]], z[edges[:, 1]]), dtype=np.float64)
    return IntrinsicMesh(uv=uv, faces=faces, springs=edges, rest=rest, spring_kind=np.full(len(edges), EDGE), model="poincare_disk")


def flat_embedding(mesh: IntrinsicMesh, scale: float = 2.0) -> Embedding:
    """The disk scaled by ``scale`` in the plane z = 0; residuals computed exactly."""
    pos = np.c_[scale * mesh.uv, np.zeros(len(mesh.uv))]
    length = np.linalg.norm(pos[mesh.springs[:, 0]] - pos[mesh.springs[:, 1]], axis=1)
    res = (length - mesh.rest) / mesh.rest
    info = {"residual_rms": float(np.sqrt(np.mean(res**2))), "residual_max": float(np.abs(res).max())}
    return Embedding(positions=pos, residual=res, info=info)


def inputs_for(solid: Solid, mesh: IntrinsicMesh | None = None):
    mesh = mesh or disk_mesh()
    emb = flat_embedding(mesh)
    empty = Artifact(info={})
    return {
        "surface": mesh.to_artifact(),
        "embed": emb.to_artifact(),
        "check": empty,
        "thicken": Artifact(info={"scale_mm": 25.0, "thickness_mm": 1.6}),
        "simplify": empty,
        "support": solid.to_artifact(),
    }, emb


def params(**section):
    p = stage.Section(**section).model_dump(mode="json")
    p["support_reach_mm"] = 4.0
    return p


def test_section_defaults_and_strictness():
    p = stage.Section().model_dump(mode="json")
    assert p == {
        "printer": {"profile": "fdm", "bed_mm": None, "nozzle_mm": None, "layer_mm": None, "min_wall_mm": None, "overhang_deg": None},
        "material": None,
        "slicer": "none",
        "renders": True,
    }
    from pydantic import ValidationError

    with pytest.raises(ValidationError):
        stage.Section(printer={"nozzle": 0.4})
    with pytest.raises(ValidationError):
        stage.Section(material="wood")
    with pytest.raises(ValidationError):
        stage.Section(printer={"bed_mm": [200.0, 200.0]})


def test_stage_on_a_good_print_passes_with_fidelity_and_pictures():
    v, f = S.box((20.0, 20.0, 10.0))
    ins, emb = inputs_for(Solid(v, f, info={"label_names": ["surface"]}))
    art = stage.run(params(), ins, NullProgress())
    art = from_bytes(to_bytes(art))  # the artifact round-trips through the cache format
    info = art.info
    assert info["ok"] is True
    names = [c["name"] for c in info["checks"]]
    assert names[:8] == ["solid", "intersections", "degenerate", "thickness", "overhang", "islands", "fit", "stability"]
    assert "material" in names and names[-1] == "fidelity"
    fid = info["checks"][-1]
    np.testing.assert_allclose(fid["residual_rms"], emb.info["residual_rms"])
    assert fid["scale_mm"] == 25.0
    # a flat disk scaled by 2 is far from isometric: the fidelity check warns, it does not fail
    assert fid["residual_rms"] > TOL.residual_rms and fid["status"] == "warn"
    assert info["printer"]["layer_mm"] == 0.2 and info["material"]["name"] == "pla"
    np.testing.assert_allclose(info["material"]["estimate"]["volume_mm3"], 4000.0)
    images = images_from_arrays(art.arrays)
    assert set(images) == {"residual", "poincare", "print"}
    for name, png in images.items():
        assert png.startswith(PNG_MAGIC), name
    assert "render_errors" not in info


def test_printer_overrides_reach_the_limits():
    v, f = S.thin_wall(wall=0.6)
    ins, _ = inputs_for(Solid(v, f))
    art = stage.run(params(printer={"profile": "fdm", "min_wall_mm": 0.5, "nozzle_mm": 0.25}, renders=False), ins, NullProgress())
    by = {c["name"]: c for c in art.info["checks"]}
    assert by["thickness"]["status"] == "pass" and by["thickness"]["limit"] == 0.5
    assert art.info["printer"]["nozzle_mm"] == 0.25 and art.info["printer"]["overhang_deg"] == 45.0
    assert art.info["material"]["name"] == "pla"
    art = stage.run(params(printer={"profile": "resin"}, renders=False), ins, NullProgress())
    assert art.info["material"]["name"] == "resin" and art.info["printer"]["layer_mm"] == 0.05
    assert art.arrays == {}
    art = stage.run(params(renders=False), ins, NullProgress())
    assert {c["name"]: c for c in art.info["checks"]}["thickness"]["status"] == "fail"
    assert art.info["ok"] is False


def strutted_mushroom(struts: bool, strut_radius: float = 0.5):
    """Stem r 4, cap r 7 at z 20, and (optionally) 8 struts at r 6 under the cap, labelled 'supports'."""
    from fabkit.meshops import manifold as m3

    stem = m3.cylinder(20.5, 4.0, 4.0, 48)
    cap = m3.cylinder(3.0, 7.0, 7.0, 96).translate((0.0, 0.0, 20.0))
    model = m3.union([stem, cap])
    parts = [model]
    if struts:
        for a in np.linspace(0, 2 * np.pi, 8, endpoint=False):
            parts.append(m3.cylinder(20.2, strut_radius, strut_radius, 12).translate((6.0 * np.cos(a), 6.0 * np.sin(a), 0.0)))
    united = m3.union(parts)
    v, f = m3.to_arrays(united, precision="float32")
    labels = np.zeros(len(f), dtype=np.int32)
    if struts:
        # strut faces: those within 0.6 mm of a strut axis (cap and stem faces are farther)
        c = v[f].mean(axis=1)
        axes = np.array([[6.0 * np.cos(a), 6.0 * np.sin(a)] for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)])
        d = np.min(np.linalg.norm(c[:, None, :2] - axes[None], axis=2), axis=1)
        labels[(d < strut_radius + 0.1) & (c[:, 2] < 20.0)] = 1
    return Solid(v, f, face_labels=labels, info={"label_names": ["surface", "supports"] if struts else ["surface"]})


def test_struts_hold_up_the_overhang_they_reach():
    bare = strutted_mushroom(struts=False)
    ins, _ = inputs_for(bare)
    art = stage.run(params(renders=False), ins, NullProgress())
    by = {c["name"]: c for c in art.info["checks"]}
    assert by["overhang"]["status"] == "fail"
    held = strutted_mushroom(struts=True)
    assert held.face_labels.sum() > 0
    ins, _ = inputs_for(held)
    art = stage.run(params(renders=False), ins, NullProgress())
    by = {c["name"]: c for c in art.info["checks"]}
    assert by["overhang"]["status"] == "pass", by["overhang"]["message"]
    # without the reach the same struts hold only what lies right on them
    p = params(renders=False)
    p["support_reach_mm"] = None
    art = stage.run(p, ins, NullProgress())
    assert {c["name"]: c for c in art.info["checks"]}["overhang"]["status"] == "fail"


def test_stage_module_imports_only_numpy_and_pydantic():
    import subprocess
    import sys

    code = (
        "import sys; import fabkit.stages.validate; "
        "bad = [m for m in ('scipy', 'trimesh', 'manifold3d', 'pyvista', 'vtk') if m in sys.modules]; "
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, encoding="utf-8", errors="replace", check=True).stdout.strip()
    assert out == ""


def test_render_errors_do_not_lose_the_checks(monkeypatch):
    from fabkit.report import render

    def broken(*a, **k):
        raise RuntimeError("no OpenGL")

    monkeypatch.setattr(render, "render_residual", broken)
    v, f = S.box()
    ins, _ = inputs_for(Solid(v, f))
    art = stage.run(params(), ins, NullProgress())
    assert art.info["ok"] is True
    assert "no OpenGL" in art.info["render_errors"]["residual"]
    assert set(images_from_arrays(art.arrays)) == {"poincare", "print"}
    from PIL import Image

    img = Image.open(io.BytesIO(images_from_arrays(art.arrays)["poincare"]))
    assert img.size == (800, 600)


def test_supports_left_to_the_slicer_turn_overhang_failures_into_warnings():
    ins, _ = inputs_for(strutted_mushroom(struts=False))
    p = params(renders=False)
    p["supports_in_slicer"] = True
    art = stage.run(p, ins, NullProgress())
    over = {c["name"]: c for c in art.info["checks"]}["overhang"]
    assert over["status"] == "warn" and "switch supports on in the slicer" in over["message"]
    assert art.info["ok"] is True


def test_params_take_the_section_and_the_support_plan():
    from types import SimpleNamespace

    recipe = SimpleNamespace(
        validate=stage.Section(printer={"profile": "resin"}, slicer="prusaslicer"),
        support=SimpleNamespace(spacing_mm=3.5, supports="auto"),
    )
    p = stage.params(recipe)
    assert p["printer"]["profile"] == "resin" and p["slicer"] == "prusaslicer"
    assert p["support_reach_mm"] == 3.5 and p["supports_in_slicer"] is False
    import json

    assert json.loads(json.dumps(p)) == p  # JSON-able: it is the cache key


def test_thin_struts_are_not_held_to_the_wall_limit():
    held = strutted_mushroom(struts=True, strut_radius=0.3)  # 0.6 mm struts, under the 0.8 mm wall limit
    ins, _ = inputs_for(held)
    art = stage.run(params(renders=False), ins, NullProgress())
    assert {c["name"]: c for c in art.info["checks"]}["thickness"]["status"] == "pass"
    unlabelled = Solid(held.vertices, held.faces, info={"label_names": ["surface"]})
    ins, _ = inputs_for(unlabelled)
    art = stage.run(params(renders=False), ins, NullProgress())
    th = {c["name"]: c for c in art.info["checks"]}["thickness"]
    assert th["status"] == "fail"
    # across a 12-gon of circumradius 0.3 the wall is between the flat-to-flat 0.6 cos(15 deg) and 0.6 mm
    assert 0.6 * np.cos(np.radians(15.0)) - 1e-4 <= th["value"] <= 0.6 + 1e-4


def test_checks_that_do_not_pass_name_the_recipe_key_that_helps():
    v, f = S.thin_wall(wall=0.3)
    ins, _ = inputs_for(Solid(v, f))
    art = stage.run(params(renders=False), ins, NullProgress())
    by = {c["name"]: c for c in art.info["checks"]}
    assert "thicken.thickness_mm" in by["thickness"]["hint"]
    assert "hint" not in by["solid"]
    from fabkit.report.html import render_html
    from fabkit.report.summary import summary_rows

    page = render_html({"checks": art.info["checks"], "ok": art.info["ok"]}, {})
    assert "hint: raise thicken.thickness_mm" in page
    assert any("hint: raise thicken.thickness_mm" in r[3] for r in summary_rows(art.info))


def test_no_hint_proposes_what_the_recipe_already_says():
    from fabkit.report.validate import hint_for

    bare = {"supports": "none", "orient": "none", "spacing_mm": 6.0, "base": "pedestal"}
    held = {"supports": "auto", "orient": "auto", "spacing_mm": 6.0, "base": "plate"}
    assert "support.supports: auto" in hint_for("overhang", bare) and "support.orient: auto" in hint_for("overhang", bare)
    assert "spacing" not in hint_for("overhang", bare)
    overhang = hint_for("overhang", held)
    assert "support.supports" not in overhang and "support.orient" not in overhang
    assert "support.spacing_mm (now 6 mm)" in overhang
    assert hint_for("islands", held) == "a smaller support.spacing_mm (now 6 mm)"  # the one thing left to try
    assert "spacing" not in hint_for("islands", bare)
    assert "support.base: plate" not in (hint_for("stability", held) or "")
    assert "support.base: plate" in hint_for("stability", bare) and "foot_diameter" in hint_for("stability", bare)
    # a check that named its own hint keeps it; the others get the table's
    from fabkit.report.validate import add_hints

    checks = [
        {"name": "slicer", "status": "warn", "message": "did not finish", "hint": "raise support.spacing_mm"},
        {"name": "slicer", "status": "fail", "message": "refused"},
    ]
    add_hints(checks, held)
    assert [c["hint"] for c in checks] == ["raise support.spacing_mm", hint_for("slicer", held)]


def test_every_recipe_key_a_hint_names_exists():
    import re

    from fabkit.report.validate import RECIPE_HINTS
    from fabkit.stages import BY_NAME

    keys = {k for hints in RECIPE_HINTS.values() for _, text in hints for k in re.findall(r"\b([a-z]+(?:\.[a-z_]+)+)\b", text)}
    keys |= {key for hints in RECIPE_HINTS.values() for key, _ in hints}
    assert len(keys) >= 10
    for key in keys:
        stage_name, *path = key.split(".")
        model = BY_NAME[stage_name].module.Section
        for part in path:
            assert part in model.model_fields, f"{key}: no {part!r} in {model.__name__}"
            model = model.model_fields[part].annotation


def test_printer_limits_that_contradict_each_other_are_refused_when_the_recipe_is_loaded():
    from fabkit.errors import RecipeError
    from fabkit.recipe import load_recipe

    data = {"surface": {"kind": "disk", "radius": 1, "edge_length": 0.2}, "validate": {"printer": {"layer_mm": 1.0}}}
    with pytest.raises(RecipeError, match=r"^<recipe>: validate.printer.layer_mm: 1: expected at most 0.8 of the nozzle's 0.4 mm"):
        load_recipe(None, data=data)
    load_recipe(None, data={**data, "validate": {"printer": {"layer_mm": 1.0, "nozzle_mm": 1.4}}})
    load_recipe(None, data={**data, "make": ["paper"]})  # no print, no printer


def test_the_overhang_hint_names_a_support_limit_beyond_the_printers():
    from fabkit.recipe import load_recipe
    from fabkit.report.validate import hint_for
    from fabkit.stages import validate

    data = {"surface": {"kind": "disk", "radius": 1, "edge_length": 0.2}, "support": {"overhang_deg": 80}}
    settings = validate.params(load_recipe(None, data=data))["support_settings"]
    hint = hint_for("overhang", settings, printer_overhang_deg=45.0)
    assert hint.startswith("support.overhang_deg is 80, beyond the printer's 45 deg")
    assert "support.spacing_mm" in hint  # the other ways stay
    assert not hint_for("overhang", settings, printer_overhang_deg=85.0).startswith("support.overhang_deg")
    default = validate.params(load_recipe(None, data={"surface": data["surface"]}))["support_settings"]
    assert "overhang_deg" not in default  # a recipe that follows the printer: the same settings as before


def test_thin_walls_after_a_simplify_merge_name_its_tolerance_first():
    from fabkit.recipe import load_recipe
    from fabkit.report.validate import hint_for
    from fabkit.stages import validate

    surface = {"kind": "disk", "radius": 1, "edge_length": 0.2}
    p = validate.params(load_recipe(None, data={"surface": surface, "simplify": {"tolerance_mm": 2}}))
    assert p["simplify_tolerance_mm"] == 2.0
    hint = hint_for("thickness", {**p["support_settings"], "simplify_tolerance_mm": 2.0})
    assert hint.startswith("a smaller simplify.tolerance_mm or none (now 2 mm") and "thicken.thickness_mm" in hint
    assert "simplify_tolerance_mm" not in validate.params(load_recipe(None, data={"surface": surface}))
    assert hint_for("thickness", p["support_settings"]).startswith("raise thicken.thickness_mm")
