"""Any YAML at all gives a recipe or one clear RecipeError, never another exception."""

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fabkit.errors import RecipeError
from fabkit.recipe import load_recipe
from fabkit.stages import STAGE_NAMES

KEYS = ["name", "face_budget", *STAGE_NAMES, "kind", "radius", "edge_length", "thickness_mm", "size_mm", "seed",
        "tolerance", "rms", "printer", "bed_mm", "base", "pins", "y_min", "y_max", "pattern", "depth", "curvature", "mesh", "x"]
KINDS = ["disk", "strip", "pseudosphere", "annulus", "cylinder", "geodesics", "tiling", "mesh", "teapot"]

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(KINDS),
    st.text(max_size=12),
)
values = st.recursive(
    scalars,
    lambda children: st.one_of(
        st.lists(children, max_size=4),
        st.dictionaries(st.one_of(st.sampled_from(KEYS), st.integers(0, 3), st.text(max_size=6)), children, max_size=5),
    ),
    max_leaves=20,
)
recipes = st.one_of(
    values,
    st.fixed_dictionaries(
        {"surface": st.fixed_dictionaries({"kind": st.sampled_from(KINDS)}, optional={k: values for k in KEYS if k != "kind"})},
        optional={k: values for k in KEYS if k != "surface"},
    ),
)


def _load(tmp_path, text):
    path = tmp_path / "fuzz.yaml"
    path.write_text(text, encoding="utf-8")
    try:
        recipe = load_recipe(path)
    except RecipeError as exc:
        line = str(exc)
        assert line.startswith(str(path)) and "\n" not in line, line
        return None
    assert recipe.surface.kind in KINDS
    return recipe


@pytest.mark.slow  # 150 random recipes, about 5 s
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=recipes)
def test_structured_yaml(tmp_path, data):
    _load(tmp_path, yaml.safe_dump(data, allow_unicode=True))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=200))
def test_any_text(tmp_path, text):
    _load(tmp_path, text)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.text(max_size=20), value=st.text(max_size=20))
def test_any_override(tmp_path, key, value):
    path = tmp_path / "ok.yaml"
    path.write_text("surface: {kind: disk, radius: 1}\n")
    try:
        load_recipe(path, [f"{key}={value}"])
    except RecipeError as exc:
        assert "\n" not in str(exc)
