"""Thicken and simplify a real recipe end to end (the tiny pseudosphere of conftest)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fabkit.artifact import load
from fabkit.meshops.solidify import inspect_solid
from fabkit.meshops.walls import inward_thickness
from fabkit.mesh import Solid


def _artifact(cache: Path, stage: str) -> Solid:
    arts = sorted((cache / stage).glob("*.art"))
    assert len(arts) == 1, arts
    return Solid.from_artifact(load(arts[0]))


@pytest.mark.slow
def test_tiny_pseudosphere_thickens_to_a_valid_solid(tiny_recipe, tmp_path):
    from fabkit.pipeline.runner import build

    cache = tmp_path / "cache"
    result = build(tiny_recipe, until="simplify", cache_dir=cache, prints_dir=tmp_path / "prints")
    assert result.exit_code == 0, result.error
    solid = _artifact(cache, "thicken")
    t = solid.info["thickness_mm"]
    rep = inspect_solid(solid.vertices, solid.faces)
    assert rep.ok, rep
    assert rep.genus == 1  # a band rolled up: the solid is a thick tube
    assert max(solid.info["size_mm"]) == pytest.approx(40.0, abs=2 * t)
    walls, _ = inward_thickness(solid.vertices, solid.faces, samples=1500)
    assert walls.min() >= 0.9 * t
    # Volume: about mid-surface area x wall, plus the two round rims.
    assert 0.95 < solid.info["volume_over_area_thickness"] < 1.5
    simplified = _artifact(cache, "simplify")
    assert inspect_solid(simplified.vertices, simplified.faces).ok
    assert simplified.info["faces"] <= 20000
    assert np.all(np.isin(np.unique(simplified.face_labels), np.unique(solid.face_labels)))


def test_a_solid_print_of_the_whole_sphere_is_refused_when_the_recipe_is_loaded():
    """Tiles covering the sphere thicken into a hollow ball of two bodies: said at once, not after the embedding."""
    from fabkit.errors import RecipeError
    from fabkit.recipe import load_recipe

    ball = {"surface": {"kind": "tiling", "pattern": "soccer", "curvature": 1}}
    with pytest.raises(RecipeError, match=r"surface.depth: null \(and no radius\): the tiles cover the whole sphere"):
        load_recipe(None, data=ball)
    dihedral = {"surface": {"kind": "tiling", "pattern": "2,2,5", "curvature": 1, "depth": 2}}
    with pytest.raises(RecipeError, match="surface.depth: 2: the tiles cover the whole sphere"):
        load_recipe(None, data=dihedral)
    # what a closed surface can make: a cap, its wire model, its paper template
    load_recipe(None, data={"surface": {**ball["surface"], "depth": 3}})
    load_recipe(None, data={**ball, "thicken": {"mode": "lattice"}})
    load_recipe(None, data={**ball, "make": ["paper"]})


def test_a_print_without_a_scale_is_refused_when_the_recipe_is_loaded():
    from fabkit.errors import RecipeError
    from fabkit.recipe import load_recipe

    data = {"surface": {"kind": "disk", "radius": 1, "edge_length": 0.2}, "thicken": {"size_mm": None}}
    with pytest.raises(RecipeError, match="thicken.size_mm: null: expected the print's size in mm, or a thicken.scale_mm"):
        load_recipe(None, data=data)
    load_recipe(None, data={**data, "thicken": {"size_mm": None, "scale_mm": 20}})
