"""The printability checks as a registry, and :func:`run_checks` that runs them on a print.

Each mesh check is ``check(pm: PrintMesh, printer: dict) -> Finding``; the
registry :data:`MESH_CHECKS` keeps them in report order. Material (and the
slicer, when asked) follow; surface fidelity is added by the validate stage
for prints made from a recipe.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

from fabkit.report.checks.layers import check_islands
from fabkit.report.checks.material import check_material, check_slicer
from fabkit.report.checks.placement import check_fit, check_stability
from fabkit.report.checks.topology import check_degenerate, check_intersections, check_solid
from fabkit.report.checks.walls import check_overhang, check_thickness
from fabkit.report.meshdata import PrintMesh
from fabkit.report.result import Finding

#: name -> check(pm, printer) -> Finding, in report order (the SLICER_STANDS also take slicer_supports=).
MESH_CHECKS: dict[str, Callable[..., Finding]] = {
    "solid": check_solid,
    "intersections": check_intersections,
    "degenerate": check_degenerate,
    "thickness": check_thickness,
    "overhang": check_overhang,
    "islands": check_islands,
    "fit": check_fit,
    "stability": check_stability,
}

#: Slicers the material check can ask for their own figures.
SLICERS: dict[str, Callable[..., Finding]] = {"prusaslicer": check_slicer}


@dataclass
class CheckRun:
    """The checks' entries, in order, and the marks the renders use."""

    checks: list[dict[str, Any]]
    marks: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when no check fails (warnings do not)."""
        return all(c["status"] != "fail" for c in self.checks)


#: Checks a slicer's own supports answer: with ``supports_in_slicer`` they warn instead of failing.
SLICER_SUPPORTED = ("overhang", "islands")

#: What those warnings add, by the recipe's ``support.supports`` ("handoff": "slicer" with the 3MF's settings).
SLICER_NOTES = {
    "handoff": "; the slicer adds supports here: the 3MF's PrusaSlicer settings switch them on "
    "(support.supports is 'slicer'; the STL carries no settings, switch them on by hand there)",
    "slicer": "; switch supports on in the slicer (support.supports is 'slicer'; "
    "the 3MF carries PrusaSlicer settings for FDM printers only)",
    "none": "; switch supports on in the slicer (support.supports is 'none')",
}

#: Checks that, with ``supports_in_slicer``, count what the slicer's supports stand on (``slicer_supports=True``).
SLICER_STANDS = ("stability",)


def run_checks(
    pm: PrintMesh,
    printer: dict,
    material: dict,
    slicer: str = "none",
    progress=None,
    supports_in_slicer: bool | str = False,
    handoff: dict | None = None,
) -> CheckRun:
    """Run every mesh check, then material (and the slicer when ``slicer`` is not ``"none"``).

    Parameters
    ----------
    pm : PrintMesh, mm
    printer : dict
        From :func:`fabkit.report.limits.resolve_printer`.
    material : dict
        From :func:`fabkit.report.limits.resolve_material`.
    slicer : str
        ``"none"`` or a key of :data:`SLICERS`.
    progress : fabkit.progress.Progress, optional
    supports_in_slicer : bool or str
        The print leaves supports to the slicer: overhangs and islands then
        warn, naming the slicer setting, and stability counts the footprint
        of the slicer's supports. A str is the recipe's ``support.supports``
        (``"slicer"`` or ``"none"``); True is ``"none"``.
    handoff : dict, optional
        ``support.supports: slicer``: the PrusaSlicer settings the 3MF carries
        (:func:`fabkit.io.slicer_config.handoff_settings`). The warnings say
        the 3MF switches the slicer's supports on, and the slicer slices the
        print as that 3MF, supports on.
    """
    mode = supports_in_slicer if isinstance(supports_in_slicer, str) else "none"
    note = SLICER_NOTES["handoff" if handoff is not None else mode]
    checks, marks = [], {}
    steps = list(MESH_CHECKS.items())
    for i, (name, fn) in enumerate(steps):
        if progress is not None:
            progress.update(f"check {name}", fraction=i / (len(steps) + 1))
        found = fn(pm, printer, slicer_supports=True) if supports_in_slicer and name in SLICER_STANDS else fn(pm, printer)
        if supports_in_slicer and name in SLICER_SUPPORTED and found.entry["status"] == "fail":
            found.entry["status"] = "warn"
            found.entry["message"] += note
        checks.append(found.entry)
        marks.update(found.marks)
    region_layers, layers = marks.get("region_layers"), marks.get("layers")
    checks.append(check_material(pm, printer, material, region_layers, layers).entry)
    if slicer != "none":
        if slicer not in SLICERS:
            raise ValueError(f"unknown slicer {slicer!r}; expected 'none' or one of {sorted(SLICERS)}")
        if progress is not None:
            progress.update(f"slicing with {slicer}", fraction=len(steps) / (len(steps) + 1))
        checks.append(SLICERS[slicer](pm, printer, material, region_layers, layers, handoff=handoff).entry)
    return CheckRun(checks=checks, marks=marks)
