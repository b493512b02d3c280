"""check: find self-intersections of the embedded surface and measure its clearance at print scale.

A surface that crosses itself cannot print as intended: the stage fails
with the recipe key that helps, unless ``check.allow: true`` (the figures
are then still reported). The clearance (how close parts far apart on the
surface come in space) is measured up to ``clearance_search_mm``; the
thicken stage compares it with the wall (see
:func:`fabkit.fab.check.surface.require_clearance`), so a new wall does not
rerun this stage. The work is :func:`fabkit.fab.check.surface.check_surface`.
"""

from __future__ import annotations

from pydantic import Field

from fabkit.artifact import Artifact
from fabkit.schema import SectionModel

VERSION = 1


class Section(SectionModel):
    """The ``check`` section of a recipe."""

    allow: bool = Field(False, description="report self-intersections and thin clearance but do not fail the build")
    geodesic_edges: int = Field(
        8,
        ge=1,
        le=1000,
        description=(
            "two vertices are far apart when the path along the mesh's edges between them is longer than "
            "this many median edge lengths and than twice their distance in space (edge lengths)"
        ),
    )
    max_examples: int = Field(20, ge=0, le=10000, description="how many intersections the report lists (count)")
    clearance_search_mm: float = Field(
        5.0,
        gt=0,
        le=100,
        description="clearance is measured up to this distance, mm; the thicken stage refuses a wall thicker than the "
        "clearance found (or than this distance, when nothing came closer)",
    )


def params(recipe) -> dict:
    """The check section plus the print scale read from ``thicken``.

    The wall thickness is not read here: the clearance is measured up to
    ``clearance_search_mm`` whatever the wall, and the thicken stage compares
    it with ``thicken.thickness_mm``, so a new wall reruns thicken and what
    follows, not this stage.
    """
    out = recipe.check.model_dump(mode="json")
    th = recipe.thicken
    out["size_mm"] = None if th.size_mm is None else float(th.size_mm)
    out["scale_mm"] = None if th.scale_mm is None else float(th.scale_mm)
    return out


def run(params: dict, inputs: dict[str, Artifact], progress) -> Artifact:
    """Check the embedded surface; see :func:`fabkit.fab.check.surface.check_surface`."""
    from fabkit.fab.check.surface import check_surface
    from fabkit.mesh import Embedding, IntrinsicMesh

    surface = IntrinsicMesh.from_artifact(inputs["surface"])
    embedding = Embedding.from_artifact(inputs["embed"])
    return check_surface(
        surface,
        embedding,
        search_mm=float(params["clearance_search_mm"]),
        size_mm=params.get("size_mm"),
        scale_mm=params.get("scale_mm"),
        geodesic_edges=int(params.get("geodesic_edges", 8)),
        max_examples=int(params.get("max_examples", 20)),
        allow=bool(params.get("allow", False)),
        progress=progress,
    )
