"""thicken: scale the embedded surface to millimetres and make one closed solid of the wall thickness.

The work is :func:`fabkit.fab.thicken.stage.thicken_surface`: offset sheets on
both sides, the wall moved to one side where the surface bends tighter than
half the wall (see :mod:`fabkit.fab.thicken.offset`), a flat or half-round rim, on a
tiling ridges raised along the lines between tiles (``emboss``, see
:mod:`fabkit.fab.thicken.emboss`), the result checked by manifold3d (status, one
body, genus) and by the self-intersection test before it is returned.

``mode: lattice`` prints a tiling's edges alone, as round struts
(:func:`fabkit.fab.thicken.lattice.lattice_solid`); it needs ``surface.kind:
tiling``, which :func:`check_recipe` asks when the recipe is loaded.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from fabkit.artifact import Artifact
from fabkit.schema import SectionModel

VERSION = 7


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
    thickness_mm: float = Field(1.6, gt=0, le=50, description="wall thickness of the print, mm (mode solid; a lattice's struts are strut_mm)")
    rim: Literal["round", "flat"] = Field(
        "round", description="boundary rim: 'round' (half-round, half a wall beyond the boundary) or 'flat' (cut square); mode solid"
    )
    mode: Literal["solid", "lattice"] = Field(
        "solid",
        description="'solid': the whole surface as a wall; 'lattice': only the tiling's edges, as round struts of "
        "strut_mm joined at the tiling's vertices (a wire model; needs surface.kind: tiling)",
    )
    strut_mm: float = Field(2.0, gt=0, le=50, description="mode lattice: strut diameter, mm")
    emboss: bool | None = Field(
        None,
        description="raise the tiling's edges (the lines between tiles) above the wall on both faces (on a closed "
        "surface, the outside), so one colour shows the pattern; null: on for surface.kind tiling, off otherwise",
    )
    emboss_sides: Literal["both", "outer"] = Field(
        "both",
        description="which faces of the wall get the ridges: 'both', or 'outer' only (the side the surface's normals "
        "point to; a closed surface always has only its outside embossed): for a sheet lying on the bed, whose face "
        "on the bed would otherwise stand on its ridges",
    )
    emboss_height_mm: float = Field(
        0.8, gt=0, le=10, description="how far the embossed ridges stand above the wall, mm"
    )
    emboss_width_mm: float = Field(
        1.6,
        gt=0,
        le=20,
        description="width of an embossed ridge where it meets the wall, mm; at least twice the height keeps it "
        "round-topped, so that inward rays from it measure the wall beneath",
    )


def _is_tiling(recipe) -> bool:
    return getattr(recipe.surface, "kind", None) == "tiling"


def params(recipe) -> dict:
    """The thicken section as the cache key and :func:`run` read it, ``emboss`` resolved (null: on for tilings)."""
    out = recipe.thicken.model_dump(mode="json")
    if out["emboss"] is None:
        out["emboss"] = _is_tiling(recipe) and out["mode"] == "solid"
    return out


def check_recipe(recipe, source: str) -> None:
    """Refuse, when the recipe is loaded, a print with no scale; what only a tiling can do: ``mode: lattice``
    and ``emboss: true``; and a solid print of tiles that cover the whole sphere, before minutes of embedding.

    A closed surface thickens into two walls around a sealed void, which is
    not one printable body; its wire model (``mode: lattice``) and its paper
    template are.

    Raises
    ------
    fabkit.errors.RecipeError
        One line naming the key.
    """
    from fabkit.errors import RecipeError

    if "print" in recipe.make and recipe.thicken.size_mm is None and recipe.thicken.scale_mm is None:
        raise RecipeError(source, "thicken.size_mm", "null: expected the print's size in mm, or a thicken.scale_mm (mm per unit)")
    if _is_tiling(recipe):
        section = recipe.surface
        if "print" in recipe.make and recipe.thicken.mode == "solid" and int(section.curvature) == 1:
            from fabkit.surfaces.tiling import patch

            if patch(section).closed:
                given = f"{section.depth}" if section.depth is not None else "null (and no radius)"
                raise RecipeError(
                    source,
                    "surface.depth",
                    f"{given}: the tiles cover the whole sphere, whose solid print would be a hollow ball (two walls around "
                    "a sealed void), not one body; expected a cap: fewer layers or a surface.radius (recipes/soccer-spherical.yaml: "
                    "depth 3, the upper half), or thicken.mode: lattice, or make: [paper]",
                )
        return
    kind = getattr(recipe.surface, "kind", None)
    if recipe.thicken.mode == "lattice":
        raise RecipeError(
            source,
            "thicken.mode",
            f"'lattice' prints a tiling's edges as struts and needs surface.kind: tiling, not {kind!r}; "
            "use thicken.mode: solid",
        )
    if recipe.thicken.emboss:
        raise RecipeError(
            source,
            "thicken.emboss",
            f"true raises a tiling's edges and needs surface.kind: tiling, not {kind!r}; use thicken.emboss: false",
        )


def run(params: dict, inputs: dict[str, Artifact], progress) -> Artifact:
    """Thicken the embedded surface (see :func:`fabkit.fab.thicken.stage.thicken_surface`) or, in mode
    lattice, build its tiling's wire model (see :func:`fabkit.fab.thicken.lattice.lattice_solid`)."""
    from fabkit.artifact import take_timings
    from fabkit.fab.check.surface import require_clearance
    from fabkit.mesh import Embedding, IntrinsicMesh

    p = Section(**params)
    surface = IntrinsicMesh.from_artifact(inputs["surface"])
    embedding = Embedding.from_artifact(inputs["embed"])
    if p.mode == "lattice":
        from fabkit.fab.thicken.lattice import lattice_solid

        require_clearance(inputs["check"].info, p.strut_mm, what="strut", key="thicken.strut_mm (thinner struts)")
        solid = lattice_solid(
            surface, embedding, strut_mm=p.strut_mm, size_mm=p.size_mm, scale_mm=p.scale_mm, progress=progress
        )
        return take_timings(solid.to_artifact(), "seconds")
    from fabkit.fab.thicken.stage import thicken_surface

    emboss = bool(p.emboss)
    if emboss:
        # Ridges on two facing walls may cross: keep air between them too.
        require_clearance(
            inputs["check"].info,
            p.thickness_mm + 2.0 * p.emboss_height_mm,
            what="wall with its embossed ridges on both faces",
            key="thicken.emboss_height_mm or thicken.thickness_mm (lower ridges, a thinner wall), thicken.emboss: false",
        )
    else:
        require_clearance(inputs["check"].info, p.thickness_mm)
    solid = thicken_surface(
        surface,
        embedding,
        thickness_mm=p.thickness_mm,
        size_mm=p.size_mm,
        scale_mm=p.scale_mm,
        rim=p.rim,
        emboss_height_mm=p.emboss_height_mm if emboss else None,
        emboss_width_mm=p.emboss_width_mm,
        emboss_sides=p.emboss_sides,
        progress=progress,
    )
    return take_timings(solid.to_artifact(), "seconds")
