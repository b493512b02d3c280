"""The README's recipe reference is the one the code generates, and every ready recipe is valid."""

from pathlib import Path

import pytest

from fabkit.docs import readme_reference, reference
from fabkit.recipe import load_recipe

REPO = Path(__file__).resolve().parent.parent


def test_readme_reference_is_current():
    assert readme_reference(str(REPO / "README.md")) == reference(), "run: python -m fabkit.docs --write"


def test_every_section_key_is_documented():
    text = reference()
    for line in text.splitlines():
        if line.startswith("| `") and not line.startswith("| `name`"):
            meaning = line.rstrip("|").rsplit("|", 1)[-1].strip()
            assert meaning, f"undocumented key: {line}"


@pytest.mark.parametrize("path", sorted((REPO / "recipes").glob("*.yaml")), ids=lambda p: p.name)
def test_ready_recipes_validate(path):
    recipe = load_recipe(path)
    assert recipe.name == path.stem
    first = path.read_text().splitlines()[0]
    assert first.startswith("# "), "a ready recipe starts with a one-line comment for `fabkit recipes`"
