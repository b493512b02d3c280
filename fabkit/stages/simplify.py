"""simplify: reduce the solid's face count, keeping it one valid closed body.

The work is :func:`fabkit.fab.simplify.simplify_solid`: fast-simplification
when the solid has more than ``max_faces``, every result re-checked by
manifold3d and the self-intersection test, milder reductions and
manifold3d's own simplify as fall-backs. A solid already small enough
passes through unchanged.
"""

from __future__ import annotations

from pydantic import Field

from fabkit.artifact import Artifact
from fabkit.schema import SectionModel

VERSION = 3


class Section(SectionModel):
    """The ``simplify`` section of a recipe."""

    max_faces: int = Field(200000, ge=100, le=20_000_000, description="most faces in the printed mesh (count)")
    tolerance_mm: float | None = Field(
        None,
        gt=0,
        le=10,
        description="if given, first merge what moves no surface by more than this (manifold3d simplify), mm",
    )


def params(recipe) -> dict:
    """The simplify section as the cache key and :func:`run` read it."""
    return recipe.simplify.model_dump(mode="json")


def run(params: dict, inputs: dict[str, Artifact], progress) -> Artifact:
    """Simplify the thickened solid; see :func:`fabkit.fab.simplify.simplify_solid`."""
    from fabkit.artifact import take_timings
    from fabkit.fab.simplify import simplify_solid
    from fabkit.mesh import Solid

    p = Section(**params)
    solid = Solid.from_artifact(inputs["thicken"])
    out = simplify_solid(solid, max_faces=p.max_faces, tolerance_mm=p.tolerance_mm, progress=progress)
    return take_timings(out.to_artifact(), "simplify_seconds")
