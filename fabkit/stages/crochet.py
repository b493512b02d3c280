"""Stage ``crochet``: a round-by-round crochet pattern from the exact lengths of the surface's curves.

The work is :func:`fabkit.crochet.make_pattern`: round ``k``'s top is the
curve at ``k`` row heights from the start (circles of a disk, horocycles of
the pseudosphere, equidistant curves of a strip), and its stitch count is
that curve's exact length at ``scale_mm`` over ``stitch_mm``. The stage needs
no mesh and no embedding: the lengths are closed forms of the recipe's
``surface`` section, which is part of the parameters. The artifact carries
the PDF, the text and a picture of the first page as bytes.

``make: [crochet]`` needs ``surface.kind`` disk, annulus, pseudosphere,
strip or cylinder; :func:`check_recipe` says so when the recipe is loaded.
"""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field

from fabkit.schema import SectionModel

VERSION = 2


class Section(SectionModel):
    """The ``crochet`` section of a recipe (used when ``make`` lists crochet)."""

    scale_mm: float = Field(30.0, gt=0, le=10_000, description="mm per hyperbolic unit of the crocheted model")
    stitch_mm: float = Field(
        5.0, gt=0, le=100, description="width of one stitch along its round, mm (10 cm over the stitches in 10 cm of your swatch)"
    )
    row_mm: float = Field(
        5.0, gt=0, le=100,
        description="height of one round (row), mm; the rounds are spaced evenly, within half a row of it, so the last ends on the boundary",
    )
    terms: Literal["US", "UK"] = Field("US", description="crochet terms of the pattern: US (sc, single crochet) or UK (dc, double crochet)")
    yarn_per_stitch_mm: Optional[float] = Field(
        None, gt=0, le=1000, description="yarn one stitch takes, mm, for the yarn estimate; null: 2 row_mm + 3 stitch_mm"
    )
    page: Literal["A4", "Letter"] = Field("A4", description="page size of the pattern's PDF")


def params(recipe) -> dict:
    """The crochet section, the surface section (the lengths come from it) and the recipe's name (the pattern's title)."""
    out = recipe.crochet.model_dump(mode="json")
    out["surface"] = recipe.surface.model_dump(mode="json")
    out["title"] = recipe.name
    return out


def check_recipe(recipe, source: str) -> None:
    """With ``make: [crochet]``, refuse surfaces that have no pattern, and patterns too large to crochet."""
    if "crochet" not in recipe.make:
        return
    from fabkit.crochet.rounds import plan
    from fabkit.errors import RecipeError

    c = recipe.crochet
    try:
        plan(recipe.surface, scale_mm=c.scale_mm, stitch_mm=c.stitch_mm, row_mm=c.row_mm)
    except ValueError as exc:
        key = "surface.kind" if "kind" in str(exc) or "curvature" in str(exc) else "crochet.scale_mm"
        raise RecipeError(source, key, f"make: crochet: {exc}") from None


def run(params: dict, inputs: dict, progress):
    """Write the pattern; see :func:`fabkit.crochet.make_pattern`."""
    from fabkit.crochet import make_pattern
    from fabkit.stages.surface import section_from_params
    from fabkit.artifact import files_artifact

    surface = section_from_params(params["surface"])
    progress.update(f"crochet pattern of the {surface.kind}")
    files, report = make_pattern(
        surface,
        title=params["title"],
        scale_mm=params["scale_mm"],
        stitch_mm=params["stitch_mm"],
        row_mm=params["row_mm"],
        terms=params["terms"],
        yarn_per_stitch_mm=params["yarn_per_stitch_mm"],
        page=params["page"],
    )
    return files_artifact(files, report)
