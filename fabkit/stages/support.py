"""support: orient the solid, add a base and struts, stand it on z = 0.

The work is :func:`fabkit.fab.support.stand`; this module declares the recipe
section and turns it into the options.

Supports default to ``auto``: the STL then carries its own thin-tipped struts,
so the print stands whatever the slicer's settings. Set ``supports: none`` to
leave supports to the slicer (and switch them on there).
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field

from fabkit.artifact import Artifact
from fabkit.stages._section import SectionModel

VERSION = 9


class Section(SectionModel):
    """The ``support`` section of a recipe."""

    orient: Union[Literal["auto", "flat", "none"], Annotated[list[float], Field(min_length=3, max_length=3)]] = Field(
        "auto",
        description=(
            "how the print lies on the bed: 'auto' (least overhang area, most bed contact, among the "
            "convex hull's large faces and 200 directions; on a pedestal or a rim only up or upside down), "
            "'flat' (lying on its thinnest width, the better side down: disks and other sheets), "
            "'none' (as thickened), or [rx, ry, rz] in degrees (about the fixed x, then y, then z axis)"
        ),
    )
    base: Literal["plate", "pedestal", "rim", "none"] = Field(
        "plate",
        description=(
            "what the print stands on: 'plate' (flat plate under the model's shadow), 'pedestal' (foot and "
            "column, for disks and corals), 'rim' (flat ring under the lowest boundary, for the pseudosphere "
            "and lantern), 'none' (the bed)"
        ),
    )
    base_height_mm: float = Field(2.0, gt=0, le=50, description="thickness of the plate, ring or pedestal foot, mm")
    base_margin_mm: float = Field(
        3.0, ge=0, le=100, description="how far the plate or ring reaches beyond the model's outline, mm"
    )
    column_diameter_mm: float = Field(6.0, gt=0, le=100, description="pedestal column diameter, mm")
    foot_diameter_mm: float = Field(30.0, gt=0, le=500, description="pedestal foot diameter, mm")
    column_height_mm: float = Field(
        10.0, ge=0, le=500, description="pedestal: gap between the foot's top and the model's lowest point, mm"
    )
    supports: Literal["auto", "none"] = Field(
        "auto",
        description="'auto': thin-tipped struts as part of the print under overhangs and low points; "
        "'none': leave supports to the slicer",
    )
    overhang_deg: float = Field(
        45.0, ge=0, lt=90, description="faces leaning further than this from the vertical, facing down, need support, degrees"
    )
    tip_mm: float = Field(0.4, gt=0, le=5, description="strut tip diameter where it touches the model, mm")
    pillar_mm: float = Field(
        2.0, gt=0, le=10, description="strut pillar diameter, mm; at least the wall so the pillar prints as solid as the model (1 mm pillars wobble on FDM)"
    )
    spacing_mm: float = Field(
        4.0,
        gt=0.5,
        le=100,
        description="distance between struts under an overhang (one per cube of this side), mm; "
        "validate counts an overhang within this reach of a strut as held",
    )
    max_struts: int = Field(3000, ge=0, le=20000, description="most struts added (the lowest points first)")


def params(recipe) -> dict:
    """The support section, as the cache key and :func:`run` read it."""
    return recipe.support.model_dump(mode="json")


def run(params: dict, inputs: dict[str, Artifact], progress) -> Artifact:
    """Stand the simplified solid on the bed; see :func:`fabkit.fab.support.stand`."""
    from fabkit.fab.base import BaseOptions
    from fabkit.fab.struts import StrutOptions
    from fabkit.fab.support import StandOptions, stand
    from fabkit.mesh import Solid

    p = Section(**params) if not isinstance(params, Section) else params
    orient = p.orient if isinstance(p.orient, str) else tuple(float(a) for a in p.orient)
    options = StandOptions(
        base=p.base,
        supports=p.supports,
        orient=orient,
        base_options=BaseOptions(
            base_height_mm=p.base_height_mm,
            base_margin_mm=p.base_margin_mm,
            column_diameter_mm=p.column_diameter_mm,
            foot_diameter_mm=p.foot_diameter_mm,
            column_height_mm=p.column_height_mm,
        ),
        strut_options=StrutOptions(
            overhang_deg=p.overhang_deg,
            tip_mm=p.tip_mm,
            pillar_mm=p.pillar_mm,
            spacing_mm=p.spacing_mm,
            max_struts=p.max_struts,
        ),
    )
    solid = Solid.from_artifact(inputs["simplify"])
    return stand(solid, options, progress).to_artifact()
