"""support: orient the solid, add a base and struts, stand it on z = 0.

The work is :func:`fabkit.fab.support.stand.stand`; this module declares the recipe
section and turns it into the options.

Supports default to ``auto``, tree supports (:mod:`fabkit.fab.support.trees`): the STL
then carries its own thin-tipped branches, so the print stands whatever the
slicer's settings. ``struts`` puts a straight strut under every support
point instead; ``slicer`` hands them to the slicer: the bare model, and a
3MF whose PrusaSlicer settings switch the slicer's own supports on
(:mod:`fabkit.io.slicer_config`); ``none`` leaves supports to the slicer
too, with nothing switched on (switch them on there).
"""

from __future__ import annotations

from typing import Annotated, Literal, Optional, Union

from pydantic import Field

from fabkit.artifact import Artifact
from fabkit.constants import PRINTER_PROFILES
from fabkit.schema import SectionModel, derive

VERSION = 19


class Section(SectionModel):
    """The ``support`` section of a recipe."""

    orient: Union[Literal["auto", "flat", "none"], Annotated[list[float], Field(min_length=3, max_length=3)]] = Field(
        "auto",
        description=(
            "how the print lies on the bed: 'auto' (least overhang area, most bed contact, among the "
            "convex hull's large faces and 200 directions; on a pedestal or a rim only up or upside down; "
            "with embed.printable, upright as embedded: its walls were grown to print that way up), "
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
    base_sink_mm: float = Field(
        0.4,
        ge=0,
        le=25,
        description="how deep the model sinks into its base, mm (at most half the base's height): a thicker plate and a "
        "deeper sink hold the lowest folds of a surface that rests on the plate, which would otherwise hang just above it",
    )
    supports: Literal["auto", "tree", "struts", "slicer", "none"] = Field(
        "auto",
        description="'auto' or 'tree': tree supports as part of the print, thin tips under overhangs and low points "
        "on branches that merge on their way down to a few trunks on the bed or the base; 'struts': a straight "
        "strut under every support point; 'slicer': the bare model, and a 3MF whose PrusaSlicer settings switch "
        "the slicer's own supports on (organic, threshold 90 - overhang_deg from the horizontal, validate.printer's "
        "layer height; the STL carries no settings); 'none': the bare model, supports left to the slicer",
    )
    overhang_deg: Optional[float] = Field(
        None,
        ge=0,
        lt=90,
        description="faces leaning further than this from the vertical, facing down, need support, degrees; default: "
        "the overhang limit validate checks against (validate.printer: 45 for fdm, 30 for resin)",
    )
    tip_mm: float = Field(0.6, gt=0, le=5, description="diameter of a support's tip where it touches the model, mm")
    branch_mm: float = Field(
        1.0, gt=0, le=10, description="tree supports: branch diameter below a tip's head, mm (branches thicken as they descend and merge)"
    )
    trunk_mm: float = Field(3.5, gt=0, le=20, description="tree supports: largest branch diameter, mm")
    branch_angle_deg: float = Field(
        44.0, ge=0, lt=80, description="tree supports: steepest lean of a branch from the vertical, degrees"
    )
    pillar_mm: float = Field(
        2.0, gt=0, le=10, description="struts: pillar diameter, mm; at least the wall so the pillar prints as solid as the model (1 mm pillars wobble on FDM)"
    )
    spacing_mm: float = Field(
        6.0,
        gt=0.5,
        le=100,
        description="how far apart support tips stand under an overhang, mm: every overhanging point gets a tip within "
        "0.9 of this, horizontally and below it, from as few tips as a greedy cover finds; validate counts an overhang "
        "within this reach of a tip as held",
    )
    max_struts: int = Field(3000, ge=0, le=20000, description="most struts added (the lowest points first)")


def overhang_limit(support, printer=None) -> float:
    """Degrees from the vertical beyond which the supports hold a downward face.

    The support section's ``overhang_deg``, or else the limit the validate
    stage checks the print against: ``printer`` (the recipe's
    ``validate.printer``) overrides it or names its profile; with no printer,
    the fdm profile's. So the supports hold what validate calls an overhang.
    """
    own = getattr(support, "overhang_deg", None)
    if own is not None:
        return float(own)
    if printer is not None and printer.overhang_deg is not None:
        return float(printer.overhang_deg)
    profile = printer.profile if printer is not None else "fdm"
    return float(PRINTER_PROFILES[profile]["overhang_deg"])


def params(recipe) -> dict:
    """The support section, as the cache key and :func:`run` read it.

    A printable embedding (``embed.printable``) was grown upright, its walls
    within the overhang limit that way up: ``orient: auto`` keeps it so. The
    overhang limit is resolved (:func:`overhang_limit`).
    """
    out = recipe.support.model_dump(mode="json")
    out["overhang_deg"] = overhang_limit(recipe.support, getattr(getattr(recipe, "validate", None), "printer", None))
    embed = getattr(recipe, "embed", None)
    if out["orient"] == "auto" and float(getattr(embed, "printable", 0.0) or 0.0) > 0:
        out["orient"] = "none"
    return out


def run(params: dict, inputs: dict[str, Artifact], progress) -> Artifact:
    """Stand the simplified solid on the bed; see :func:`fabkit.fab.support.stand.stand`."""
    from fabkit.fab.support.base import BaseOptions
    from fabkit.fab.support.struts import StrutOptions
    from fabkit.fab.support.stand import StandOptions, stand
    from fabkit.fab.support.trees import TreeOptions
    from fabkit.mesh import Solid

    p = Section(**params) if not isinstance(params, Section) else params
    if p.overhang_deg is None:  # a section that did not come through params(): no printer named
        p = p.model_copy(update={"overhang_deg": overhang_limit(p)})
    orient = p.orient if isinstance(p.orient, str) else tuple(float(a) for a in p.orient)
    options = derive(
        StandOptions,
        p,
        orient=orient,
        base_options=derive(BaseOptions, p, overlap_mm=p.base_sink_mm),
        strut_options=derive(StrutOptions, p),
        tree_options=derive(TreeOptions, p, trunk_mm=max(p.trunk_mm, p.branch_mm), angle_deg=p.branch_angle_deg),
    )
    solid = Solid.from_artifact(inputs["simplify"])
    return stand(solid, options, progress).to_artifact()
