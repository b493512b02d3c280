"""Stage ``paper``: a paper template cut from the intrinsic mesh, laid out on pages with glue tabs.

The work is :func:`fabkit.paper.make_template`: the surface stage's mesh is
cut into pieces that lie flat with little distortion (annular strips of a
disk, as in Thurston's and Taimina's paper models; strips of a strip,
cylinder or pseudosphere, between rows of the mesh; the tiles of a tiling),
each piece is laid flat by least squares on its exact hyperbolic edge
lengths, and the pieces are drawn on pages with glue tabs, matching numbers
on glued edges and an assembly sketch. The stage needs no embedding. The
artifact carries the PDF, the SVG and a picture of page 1 as bytes.

``make: [paper]`` needs ``surface.kind`` disk, annulus, strip, cylinder,
pseudosphere or tiling; :func:`check_recipe` says so when the recipe is loaded.
"""

from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field

from fabkit.schema import SectionModel

VERSION = 2

#: surface kinds a template is made for (fabkit.paper.coords.KINDS, kept here so loading a recipe imports no scipy)
KINDS = ("disk", "annulus", "strip", "cylinder", "pseudosphere", "tiling")


class Section(SectionModel):
    """The ``paper`` section of a recipe (used when ``make`` lists paper)."""

    scale_mm: float = Field(30.0, gt=0, le=2000, description="mm per hyperbolic unit of the paper model")
    page: Literal["A4", "Letter"] = Field("A4", description="page size the template is printed on (at 100 %)")
    strip_width: float = Field(
        0.3, gt=0, le=5,
        description="widest strip across its rows (annular strips of a disk, bands of a strip, cylinder or pseudosphere), "
        "hyperbolic units; the edge-length error grows about as its square (0.3: under 1 %); tilings are cut into their tiles",
    )
    piece_length_mm: Optional[float] = Field(
        None, gt=10, description="longest piece along its strip, mm; null: as long as fits the page (a piece larger than a page is always cut smaller)"
    )
    tab_mm: float = Field(6.0, gt=0, le=30, description="width of the glue tabs, mm")
    tolerance: float = Field(
        0.02, gt=0, le=0.5,
        description="largest relative error of a piece's edge against its hyperbolic length; strips are cut narrower until every edge is within it",
    )


def params(recipe) -> dict:
    """The paper section, the surface kind (how to cut) and the recipe's name (the template's title)."""
    out = recipe.paper.model_dump(mode="json")
    out["kind"] = recipe.surface.kind
    out["title"] = recipe.name
    return out


def check_recipe(recipe, source: str) -> None:
    """With ``make: [paper]``, refuse surfaces that have no template."""
    if "paper" not in recipe.make or recipe.surface.kind in KINDS:
        return
    from fabkit.errors import RecipeError

    raise RecipeError(source, "surface.kind", f"{recipe.surface.kind!r}: make: paper cuts the kinds {', '.join(KINDS)}")


def run(params: dict, inputs: dict, progress):
    """Cut, flatten and draw; see :func:`fabkit.paper.make_template`."""
    from fabkit.mesh import IntrinsicMesh
    from fabkit.paper import make_template
    from fabkit.artifact import files_artifact

    mesh = IntrinsicMesh.from_artifact(inputs["surface"])
    files, report = make_template(
        mesh,
        kind=params["kind"],
        title=params["title"],
        scale_mm=params["scale_mm"],
        page=params["page"],
        strip_width=params["strip_width"],
        piece_length_mm=params["piece_length_mm"],
        tab_mm=params["tab_mm"],
        tolerance=params["tolerance"],
        progress=progress,
    )
    return files_artifact(files, report)
