"""validate: check the final print's printability and render the report's pictures.

The work is :func:`fabkit.report.validate.validate`; this module declares the
recipe section and hands it the upstream artifacts. A print that fails a
check is a result, not an error: the artifact's ``info["ok"]`` is False and
the runner reports it.
"""

from __future__ import annotations

from typing import Annotated, Literal, Optional

from pydantic import Field

from fabkit.artifact import Artifact
from fabkit.constants import MATERIALS
from fabkit.schema import SectionModel
from fabkit.stages.support import overhang_limit

VERSION = 9

MaterialName = Literal.__getitem__(tuple(MATERIALS))

#: The thinnest layer accepted, mm: no FDM or resin printer goes below (PrusaSlicer's SL1 profiles stop at 0.025 mm,
#: the finest resin printers at 0.01); a thinner one only makes the island check slice without end (1e-9 mm asked 596 GiB).
LAYER_MIN_MM = 0.01


class Printer(SectionModel):
    """The printer the print is checked against: a profile, any value overridden."""

    profile: Literal["fdm", "resin"] = Field(
        "fdm",
        description="printer profile whose limits apply: 'fdm' (nozzle 0.4, layer 0.2, min wall 0.8 mm, overhang 45 deg) "
        "or 'resin' (layer 0.05, min wall 0.4 mm, overhang 30 deg)",
    )
    bed_mm: Optional[Annotated[list[Annotated[float, Field(gt=0, le=10_000)]], Field(min_length=3, max_length=3)]] = Field(
        None, description="build volume x, y, z, mm (default: the profile's)"
    )
    nozzle_mm: Optional[float] = Field(None, gt=0, le=5, description="nozzle diameter, mm; walls under two widths warn")
    layer_mm: Optional[float] = Field(
        None,
        ge=LAYER_MIN_MM,
        le=2,
        description=f"layer height, mm, {LAYER_MIN_MM:g} to 2 (resin printers go down to 0.01-0.025, FDM to about 0.05); islands are found per layer",
    )
    min_wall_mm: Optional[float] = Field(None, gt=0, le=50, description="thinnest wall that prints, mm")
    overhang_deg: Optional[float] = Field(
        None, gt=0, lt=90, description="steepest overhang that prints without support, degrees from vertical"
    )


class Section(SectionModel):
    """The ``validate`` section of a recipe."""

    printer: Printer = Field(default_factory=Printer, description="printer profile and overrides of its limits")  # type: ignore[arg-type]  # mypy sees no default in Field("fdm")
    material: Optional[MaterialName] = Field(  # type: ignore[valid-type]  # a Literal of the materials, built at run time
        None, description="material for mass and filament figures (density in g/cm^3); default 'pla' for fdm, 'resin' for resin"
    )
    slicer: Literal["none", "prusaslicer"] = Field(
        "none",
        description="also slice with PrusaSlicer (on PATH; its default settings at the printer's layer height) and report its "
        "time and filament beside fabkit's estimate for the same layers",
    )
    renders: bool = Field(True, description="render the report's pictures (off-screen, no display needed)")


def params(recipe) -> dict:
    """The validate section, the strut reach the support stage planned with (mm), and whether supports are left to the slicer.

    ``supports_in_slicer``: the recipe's ``support.supports`` is ``slicer`` or
    ``none``; ``handoff_overhang_deg``: with ``slicer``, the support section's
    overhang limit (degrees from the vertical) that the hand-off 3MF's
    settings carry, else None.
    """
    out = recipe.validate.model_dump(mode="json")
    support = getattr(recipe, "support", None)
    reach = getattr(support, "spacing_mm", None) if support is not None else None
    out["support_reach_mm"] = float(reach) if reach is not None else None
    supports = getattr(support, "supports", None)
    out["supports_in_slicer"] = supports in ("slicer", "none")
    out["handoff_overhang_deg"] = overhang_limit(support, recipe.validate.printer) if supports == "slicer" else None
    if support is not None:  # so that a hint never proposes what the recipe already says
        out["support_settings"] = {k: getattr(support, k, None) for k in ("supports", "orient", "spacing_mm", "base")}
        own = getattr(support, "overhang_deg", None)
        if own is not None:  # the recipe's own limit, which may lean beyond the printer's
            out["support_settings"]["overhang_deg"] = float(own)
    tolerance = getattr(getattr(recipe, "simplify", None), "tolerance_mm", None)
    if tolerance is not None:  # a merge that may have thinned the walls, for the thickness check's hint
        out["simplify_tolerance_mm"] = float(tolerance)
    return out


def check_recipe(recipe, source: str) -> None:
    """Refuse, when the recipe is loaded, printer limits that contradict each other (an FDM layer thicker than its
    nozzle allows) and a material the printer does not print (a resin on an FDM printer, a filament on a resin one).

    Raises
    ------
    fabkit.errors.RecipeError
        One line naming the file and ``validate.printer.KEY``.
    """
    from fabkit.errors import RecipeError
    from fabkit.report.limits import resolve_material, resolve_printer

    if "print" not in recipe.make:
        return
    printer = recipe.validate.printer
    try:
        resolve_printer(printer.profile, printer.model_dump(exclude={"profile"}))
    except RecipeError as exc:
        raise RecipeError(source, f"validate.printer.{exc.key}" if exc.key else "validate.printer", exc.message) from None
    try:
        resolve_material(recipe.validate.material, profile=printer.profile)
    except RecipeError as exc:
        raise RecipeError(source, "validate.material", exc.message) from None


def run(params: dict, inputs: dict[str, Artifact], progress) -> Artifact:
    """Check the support stage's print; see :func:`fabkit.report.validate.validate`."""
    from fabkit.report.validate import validate

    p = dict(params)
    extras = {
        "reach_mm": p.pop("support_reach_mm", None),
        "supports_in_slicer": bool(p.pop("supports_in_slicer", False)),
        "handoff_overhang_deg": p.pop("handoff_overhang_deg", None),
        "support_settings": p.pop("support_settings", None),
    }
    tolerance = p.pop("simplify_tolerance_mm", None)
    if tolerance is not None:
        extras["support_settings"] = {**(extras["support_settings"] or {}), "simplify_tolerance_mm": tolerance}
    return validate(Section(**p), inputs, progress, **extras)
