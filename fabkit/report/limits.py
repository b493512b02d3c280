"""Printer limits and material figures the checks compare against.

A printer is a profile from :data:`fabkit.constants.PRINTER_PROFILES` (``fdm``
or ``resin``) with any of its values overridden; a material is an entry of
:data:`fabkit.constants.MATERIALS`. Thresholds that are not printer settings
(how much thin wall or overhang is tolerated, the bed tolerance) live here as
module constants, each documented with its unit.
"""

from __future__ import annotations

import math
from typing import Any

from fabkit.constants import MATERIALS, PRINTER_PROFILES
from fabkit.errors import RecipeError

#: |min z| above this (mm) means the print does not stand on the bed.
BED_Z_TOL_MM = 1e-3

#: A part smaller than this (mm, largest extent) warns: its file is probably in metres or inches.
SMALL_PART_MM = 3.0

#: Faces whose vertices all lie within this fraction of a layer above the
#: lowest point rest on the bed (the first layer prints them).
CONTACT_LAYER_FRACTION = 0.5

#: Around a support's contact (mm, horizontally and downwards) the model's skin
#: rests on the support's head: the tip sinks into the model and the head is
#: about a millimetre wide beneath it (``fabkit.fab.support.trees.TreeOptions.branch_mm``).
CONTACT_HOLD_MM = 1.0

#: Thin-wall samples covering more than this fraction of the surface fail the
#: thickness check; fewer thin samples only warn (sharp edges, tips).
THIN_AREA_FRACTION_FAIL = 0.01

#: An unsupported overhang region (mm^2, connected faces) larger than this
#: fails: about a 3 x 3 mm patch with nothing under it. Smaller ones warn
#: (a printer droops a little there but carries on).
OVERHANG_REGION_FAIL_MM2 = 10.0

#: Regions smaller than this (mm^2) in a layer are ignored by the island check
#: (slicing noise at a tangent plane).
ISLAND_MIN_AREA_MM2 = 1e-4

#: Most layers the island check slices; taller prints are sliced at a multiple
#: of the layer height (reported in the message).
ISLAND_MAX_LAYERS = 4000

#: Surface points sampled for the thickness check.
THICKNESS_SAMPLES = 4000

#: The centre of mass closer than this (mm) to the edge of the bed contact warns.
STABILITY_MARGIN_MM = 1.0

#: An FDM layer thicker than this fraction of the nozzle diameter is refused (slicers stop at
#: about three quarters: the nozzle must press each line onto the one below).
MAX_LAYER_OF_NOZZLE = 0.8

PRINTER_KEYS = ("bed_mm", "nozzle_mm", "layer_mm", "min_wall_mm", "overhang_deg")


def resolve_printer(profile: str = "fdm", overrides: dict | None = None, source: str = "validate.printer") -> dict[str, Any]:
    """The printer limits: a profile's values with ``overrides`` applied.

    Parameters
    ----------
    profile : str
        A key of :data:`fabkit.constants.PRINTER_PROFILES`.
    overrides : dict, optional
        Any of ``bed_mm`` (3 floats, mm), ``nozzle_mm``, ``layer_mm``,
        ``min_wall_mm`` (mm) and ``overhang_deg`` (degrees from vertical);
        None values are ignored.
    source : str
        Named in errors (the recipe key or the command-line option).

    Returns
    -------
    dict
        ``profile`` plus every key of :data:`PRINTER_KEYS`, floats.

    Raises
    ------
    RecipeError
        Unknown profile or key, or a value out of range.
    """
    if profile not in PRINTER_PROFILES:
        raise RecipeError(source, "profile", f"unknown printer profile {profile!r}; expected one of {sorted(PRINTER_PROFILES)}")
    out: dict[str, Any] = {"profile": profile, **{k: v for k, v in PRINTER_PROFILES[profile].items()}}
    for key, value in (overrides or {}).items():
        if value is None or key == "profile":
            continue
        if key not in PRINTER_KEYS:
            raise RecipeError(source, key, f"unknown printer setting; expected one of {list(PRINTER_KEYS)}")
        out[key] = value
    bed = out["bed_mm"]
    if not isinstance(bed, (list, tuple)) or len(bed) != 3 or not all(_finite(x) and x > 0 for x in bed):
        raise RecipeError(source, "bed_mm", f"expected 3 finite positive sizes in mm, e.g. [250, 210, 210], got {_shown(bed)}")
    out["bed_mm"] = [float(x) for x in bed]
    for key in ("nozzle_mm", "layer_mm", "min_wall_mm"):
        if not (_finite(out[key]) and out[key] > 0):
            raise RecipeError(source, key, f"expected a finite positive length in mm, got {_shown(out[key])}")
        out[key] = float(out[key])
    if profile == "fdm" and out["layer_mm"] > MAX_LAYER_OF_NOZZLE * out["nozzle_mm"]:
        raise RecipeError(
            source,
            "layer_mm",
            f"{out['layer_mm']:g}: expected at most {MAX_LAYER_OF_NOZZLE:g} of the nozzle's {out['nozzle_mm']:g} mm "
            f"({MAX_LAYER_OF_NOZZLE * out['nozzle_mm']:.3g} mm): a thicker layer is not pressed onto the one below",
        )
    if not (_finite(out["overhang_deg"]) and 0 < out["overhang_deg"] < 90):
        raise RecipeError(source, "overhang_deg", f"expected an angle from vertical in (0, 90) degrees, got {_shown(out['overhang_deg'])}")
    out["overhang_deg"] = float(out["overhang_deg"])
    return out


def _finite(value: Any) -> bool:
    """A real number (not a bool, not a string) that is finite."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


#: The material assumed for each printer profile when none is named.
DEFAULT_MATERIAL = {"fdm": "pla", "resin": "resin"}


def resolve_material(name: str | None = "pla", source: str = "validate.material", profile: str = "fdm") -> dict[str, Any]:
    """The material's figures: ``name``, ``density_g_cm3``, ``filament_mm`` (None for resin).

    ``name`` None takes the profile's :data:`DEFAULT_MATERIAL`.
    """
    key = (name if name is not None else DEFAULT_MATERIAL.get(profile, "pla")).lower()
    if key not in MATERIALS:
        raise RecipeError(source, None, f"unknown material {key!r}; expected one of {sorted(MATERIALS)}")
    # a filament for a filament printer, a resin for a resin one
    fits = sorted(m for m, v in MATERIALS.items() if (v["filament_mm"] is not None) == (profile == "fdm"))
    if key not in fits:
        raise RecipeError(source, None, f"{key!r} does not print on the {profile!r} printer profile; expected one of {fits}")
    return {"name": key, **MATERIALS[key]}
