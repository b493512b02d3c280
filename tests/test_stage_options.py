"""The options an implementation gets are derived from its recipe section by field name (fabkit.schema.derive).

The names a Section shares with an options dataclass pass without being
written out, so a new key that happens to share a name with an option
would pass too: these tests name every shared field, and fail when the set
changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from fabkit.embedding.driver import EmbedOptions
from fabkit.fab.support.base import BaseOptions
from fabkit.fab.support.stand import StandOptions
from fabkit.fab.support.struts import StrutOptions
from fabkit.fab.support.trees import TreeOptions
from fabkit.schema import derive, shared_fields
from fabkit.stages import embed, support


def test_the_fields_each_implementation_takes_from_its_section_by_name():
    assert shared_fields(support.Section, BaseOptions) == {"base_height_mm", "base_margin_mm", "column_diameter_mm", "foot_diameter_mm", "column_height_mm"}
    assert shared_fields(support.Section, StrutOptions) == {"overhang_deg", "tip_mm", "pillar_mm", "spacing_mm", "max_struts"}
    assert shared_fields(support.Section, TreeOptions) == {"tip_mm", "branch_mm", "trunk_mm"}
    assert shared_fields(support.Section, StandOptions) == {"base", "supports", "orient"}
    named = {"solver", "bending", "hinge", "shear", "seed", "max_iterations", "time_limit_s", "repulsion", "repulsion_kind", "fold",
             "gap_mm", "gravity", "pins", "floor", "start", "schedule", "ring_width", "window", "settle"}
    assert shared_fields(embed.Section, EmbedOptions) == named
    # the params dict adds the print scale and size, which pass by name too
    assert shared_fields({**embed.Section().model_dump(), "scale_mm": 1.0, "size_mm": None}, EmbedOptions) == named | {"scale_mm", "size_mm"}


def test_derive_takes_names_then_given_then_defaults():
    @dataclass
    class Options:
        a: float = 1.0
        b: str = "x"
        c: int = 3

    assert derive(Options, {"a": 2.0, "z": 9}) == Options(a=2.0)
    assert derive(Options, {"a": 2.0}, a=5.0, c=4) == Options(a=5.0, c=4)
    with pytest.raises(TypeError, match="no field d"):
        derive(Options, {}, d=1)


def test_support_options_carry_the_section():
    sec = support.Section(tip_mm=0.5, trunk_mm=1.0, branch_mm=2.0, branch_angle_deg=30.0, base_height_mm=1.5)
    opts = derive(StandOptions, sec, base_options=derive(BaseOptions, sec), tree_options=derive(TreeOptions, sec, angle_deg=sec.branch_angle_deg))
    assert opts.base_options.base_height_mm == 1.5 and opts.tree_options.tip_mm == 0.5 and opts.tree_options.angle_deg == 30.0
    assert opts.strut_options == StrutOptions() and opts.supports == sec.supports


def test_the_recipe_model_has_every_stage_section_in_pipeline_order():
    from fabkit.recipe import RecipeModel
    from fabkit.stages import STAGES

    fields = [(f.alias or name) for name, f in RecipeModel.model_fields.items()]
    assert fields == ["name", "make", "face_budget", *(s.name for s in STAGES)]
    for spec in STAGES[1:]:
        field = RecipeModel.model_fields["validate_" if spec.name == "validate" else spec.name]
        assert field.annotation is spec.module.Section and field.description == spec.summary
