"""thicken: scale the embedded surface to millimetres and make one closed solid of the wall thickness.

The work is :func:`fabkit.fab.thicken_stage.thicken_surface`: offset sheets on
both sides, the wall moved to one side where the surface bends tighter than
half the wall (see :mod:`fabkit.fab.thicken`), a flat or half-round rim, the
result checked by manifold3d (status, one body, genus) and by the
self-intersection test before it is returned.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from fabkit.artifact import Artifact
from fabkit.stages._section import SectionModel

VERSION = 1


class Section(SectionModel):
    """The ``thicken`` section of a recipe."""

    size_mm: float | None = Field(
        90.0,
        gt=0,
        le=2000,
        description="largest extent of the embedded surface's bounding box after scaling, mm (ignored when scale_mm is given)",
    )
    scale_mm: float | None = Field(
        None, gt=0, description="mm per hyperbolic unit; when given it wins over size_mm"
    )
    thickness_mm: float = Field(1.6, gt=0, le=50, description="wall thickness of the print, mm")
    rim: Literal["round", "flat"] = Field(
        "round", description="boundary rim: 'round' (half-round, half a wall beyond the boundary) or 'flat' (cut square)"
    )
    mode: Literal["solid", "lattice"] = Field(
        "solid",
        description="'solid': the whole surface as a wall; 'lattice' (only the tiling's edges as struts) is not available yet",
    )


def params(recipe) -> dict:
    """The thicken section as the cache key and :func:`run` read it."""
    return recipe.thicken.model_dump(mode="json")



def run(params: dict, inputs: dict[str, Artifact], progress) -> Artifact:
    """Thicken the embedded surface; see :func:`fabkit.fab.thicken_stage.thicken_surface`."""
    from fabkit.errors import StageFailed
    from fabkit.fab.thicken_stage import thicken_surface
    from fabkit.mesh import Embedding, IntrinsicMesh

    p = Section(**params)
    if p.mode != "solid":
        raise StageFailed(
            "thicken.mode 'lattice' is not implemented yet: only whole-surface walls can be printed",
            hint="thicken.mode: solid",
        )
    from fabkit.fab.check_surface import require_clearance

    require_clearance(inputs["check"].info, p.thickness_mm)
    surface = IntrinsicMesh.from_artifact(inputs["surface"])
    embedding = Embedding.from_artifact(inputs["embed"])
    solid = thicken_surface(
        surface,
        embedding,
        thickness_mm=p.thickness_mm,
        size_mm=p.size_mm,
        scale_mm=p.scale_mm,
        rim=p.rim,
        progress=progress,
    )
    return solid.to_artifact()
