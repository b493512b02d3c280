"""The surface stage: params round-trip through JSON, run returns the kind's mesh as an artifact;
and every kind at its defaults (about 50 000 faces) against the closed forms."""

from types import SimpleNamespace

import numpy as np
import pytest

import fabkit.hyperbolic as hb
from fabkit import artifact as art_mod
from fabkit.mesh import EDGE, IntrinsicMesh
from fabkit.progress import NullProgress
from fabkit.stages import surface as stage
from fabkit.surfaces import annulus, cylinder, disk, geodesics, pseudosphere, strip


def test_section_union_discriminates_kinds():
    from pydantic import TypeAdapter

    ta = TypeAdapter(stage.Section)
    assert isinstance(ta.validate_python({"kind": "disk", "radius": 1.5}), disk.Section)
    assert isinstance(ta.validate_python({"kind": "pseudosphere"}), pseudosphere.Section)
    with pytest.raises(Exception):
        ta.validate_python({"kind": "disk", "y_min": 0.5})


@pytest.mark.parametrize(
    "section",
    [
        disk.Section(radius=1.5, edge_length=0.2, rings=[1.0]),
        pseudosphere.Section(y_min=0.8, y_max=2.0, edge_length=0.15),
        cylinder.Section(core_length=2.0, width=0.5, edge_length=0.15),
    ],
)
def test_run_round_trips_through_an_artifact(section, tmp_path):
    recipe = SimpleNamespace(surface=section)
    params = stage.params(recipe)
    assert params["kind"] == section.kind and "edge_length" in params
    art = stage.run(params, {}, NullProgress())
    path = tmp_path / "surface.art"
    art_mod.save(art, path)
    mesh = IntrinsicMesh.from_artifact(art_mod.load(path))
    for key in ("area", "boundary_length", "euler_characteristic", "edge_ratio_min", "edge_ratio_max", "min_angle_deg", "mesh_area"):
        assert key in mesh.info
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    e = mesh.springs[mesh.spring_kind == EDGE]
    d = hb.quotient_distance(mesh.model, z[e[:, 0]], z[e[:, 1]], mesh.period, mesh.curvature)
    np.testing.assert_allclose(d, mesh.rest[mesh.spring_kind == EDGE], rtol=1e-9)
    # the same params give the same artifact, byte for byte
    assert art_mod.to_bytes(stage.run(params, {}, NullProgress())) == art_mod.to_bytes(art)


# Each default mesh (about 50 000 faces) takes well under a second: not marked slow.
@pytest.mark.parametrize("mod", [disk, annulus, strip, pseudosphere, cylinder, geodesics], ids=lambda m: m.KIND)
def test_defaults_against_closed_forms(mod):
    sec = mod.Section()
    mesh = mod.generate(sec)
    info = mesh.info
    assert 40_000 < len(mesh.faces) < 60_000
    np.testing.assert_allclose(info["mesh_area"], mod.exact_area(sec), rtol=0.01)
    np.testing.assert_allclose(info["mesh_boundary_length"], info["boundary_length"], rtol=0.01)
    assert info["euler_characteristic"] == (0 if mod in (annulus, pseudosphere, cylinder) else 1)
    assert 0.8 < info["edge_ratio_min"] and info["edge_ratio_max"] < 1.4
    assert info["min_angle_deg"] > 35
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    s = mesh.springs
    d = hb.quotient_distance(mesh.model, z[s[:, 0]], z[s[:, 1]], mesh.period, mesh.curvature)
    np.testing.assert_allclose(d, mesh.rest, rtol=1e-9)


def test_file_kind_params_carry_the_folder_and_digest(tmp_path):
    """A user mesh in the recipe's folder: params name the folder and the file's digest; run reads it."""
    import hashlib

    from fabkit.surfaces import usermesh

    (tmp_path / "tri.off").write_text("OFF\n4 2 0\n0 0 0\n0.3 0 0\n0.3 0.3 0\n0 0.3 0\n3 0 1 2\n3 0 2 3\n")
    section = usermesh.Section(path="tri.off")
    recipe = SimpleNamespace(surface=section, base_dir=tmp_path)
    params = stage.params(recipe)
    assert params["_base_dir"] == str(tmp_path)
    assert params["_source_sha256"] == hashlib.sha256((tmp_path / "tri.off").read_bytes()).hexdigest()
    mesh = IntrinsicMesh.from_artifact(stage.run(params, {}, NullProgress()))
    assert len(mesh.faces) == 2 and mesh.model == "poincare_disk"


def _need_all_stages():
    """The recipe schema is made of every stage's section."""
    import importlib

    from fabkit.stages import STAGE_NAMES

    for name in STAGE_NAMES:
        try:
            importlib.import_module(f"fabkit.stages.{name}")
        except ModuleNotFoundError:
            pytest.skip(f"stage {name!r} is not in the package yet")


@pytest.mark.parametrize(
    "surface",
    [
        {"kind": "disk", "radius": 2, "rings": [1, 2], "edge_length": 0.2},
        {"kind": "strip", "length": 3, "width": 0.5, "edge_length": 0.1, "curvature": 0},
        {"kind": "pseudosphere", "y_min": 1, "y_max": 2, "edge_length": 0.2, "mesh": "quad"},
        {"kind": "geodesics", "count": 2, "edge_length": 0.1},
    ],
    ids=lambda s: s["kind"],
)
def test_through_the_recipe_loader(surface):
    from fabkit.recipe import load_recipe

    _need_all_stages()
    recipe = load_recipe(None, data={"name": "t", "surface": surface})
    params = stage.params(recipe)
    mesh = IntrinsicMesh.from_artifact(stage.run(params, {}, NullProgress()))
    assert mesh.info["kind"] == surface["kind"]
    np.testing.assert_allclose(mesh.info["mesh_area"], mesh.info["area"], rtol=0.02)


def test_recipe_loader_refuses_oversized_meshes():
    from fabkit.errors import RecipeError
    from fabkit.recipe import load_recipe

    _need_all_stages()
    with pytest.raises(RecipeError, match="edge_length"):
        load_recipe(None, data={"name": "t", "surface": {"kind": "disk", "radius": 8, "edge_length": 0.02}})
