"""Stage ``embed``: find positions in R^3 whose spring lengths match the intrinsic targets.

The energy is the paper's: Hookean springs (stretch, bending, shear), a
dihedral bending term, repulsion between parts far apart on the surface,
gravity, pins and a floor. The default solver grows the surface ring by ring
from its centre (or inner boundary) with L-BFGS relaxations; the paper's
``gradient_descent`` and ``dynamics`` are kept as choices. The repulsion keeps
parts of the surface far apart on it at least ``gap_mm_effective`` apart in
the print, with the default solver at every step of the solve (a barrier and
collision-free steps: :class:`fabkit.embedding.repulsion.BarrierRepulsion`),
with the fixed-step solvers as a soft penalty: ``max(gap_mm, wall + clearance_mm)``, the wall being
``thicken.thickness_mm`` plus the embossed ridges on each face that has
them (``thicken.strut_mm`` in mode lattice).

Pins (``pins``): a list of vertex selections, each a vertex index or one of
``boundary`` (every boundary vertex), ``boundary_inner`` / ``boundary_outer``
(the boundary loop of least / greatest intrinsic length) and ``centre`` (the
vertex farthest from the boundary). Pinned vertices stay where the start puts
them; the growth schedule then grows the surface from them.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

import numpy as np  # noqa: F401  (stage modules import only numpy and pydantic at top level)
from pydantic import Field

from fabkit.schema import SectionModel, derive

VERSION = 11

PinSelection = Union[Literal["boundary", "boundary_inner", "boundary_outer", "centre"], int]


class Tolerance(SectionModel):
    rms: float = Field(default=1e-3, gt=0, description="stop when the rms relative edge-length error is at most this (dimensionless)")
    max: float = Field(default=2e-2, gt=0, description="... and the largest relative edge-length error at most this (dimensionless)")


class Section(SectionModel):
    solver: Literal["default", "lbfgs", "gradient_descent", "dynamics"] = Field(
        default="default",
        description="default: grow ring by ring from the centre with L-BFGS relaxations; lbfgs: L-BFGS on the whole "
        "mesh from the start; gradient_descent / dynamics: the paper's fixed-step descent / damped second-order dynamics",
    )
    bending: float = Field(default=0.01, ge=0, description="stiffness of the bending springs relative to the edge springs (dimensionless)")
    hinge: float = Field(
        default=1e-3, ge=0, description="weight of the dihedral bending energy sum(1 - cos angle) over interior edges (relative spring-energy units)"
    )
    shear: float = Field(default=1.0, ge=0, description="stiffness of quad diagonal springs relative to the edge springs (dimensionless)")
    seed: int = Field(
        default=0,
        description="seed of the start's noise: the same seed gives the same embedding bit for bit; "
        "every seed should print (with the barrier repulsion, parts far apart on the surface keep the gap): a seed whose "
        "embedding crosses itself or fails the wall's clearance is a bug, please report it with the recipe",
    )
    tolerance: Tolerance = Field(default_factory=Tolerance, description="stop tolerances on the relative edge-length error")
    max_iterations: int = Field(default=100_000, gt=0, description="solver iterations allowed, summed over the schedule")
    time_limit_s: float = Field(default=600.0, gt=0, description="wall-clock limit of the solve, in seconds")
    repulsion: float = Field(default=1.0, ge=0, description="weight of the repulsion between parts far apart on the surface (0: off)")
    repulsion_kind: Literal["auto", "barrier", "cutoff", "coulomb"] = Field(
        default="auto",
        description="barrier: parts far apart on the surface never come closer than the gap (a barrier and collision-free "
        "steps; needs the default solver); cutoff: a soft short-range penalty; coulomb: the paper's all-pairs 1/r, O(n^2); "
        "auto: barrier with the default solver, cutoff with gradient_descent and dynamics",
    )
    fold: Union[Literal["auto"], Annotated[float, Field(ge=0, le=0.9)]] = Field(
        default=0.0,
        description="barrier: also keep points of the sheet two or more edges apart on it at least this fraction of that distance "
        "apart in space, so that a tight fold cannot pass through itself (0.5 is the check stage's rule for far apart); "
        "auto: off until a ring of the growth ends with such a pair closer than half its distance on the sheet, then 0.5 from "
        "the next ring on; 0: off. For large radii, whose rims fold tighter than the far pairs' floor reaches (a radius-4.5 disk)",
    )
    clearance_mm: float = Field(default=0.4, ge=0, description="air between thickened walls, in mm: the gap is at least the wall (thicken.thickness_mm, plus embossed ridges) + this")
    gap_mm: float = Field(
        default=2.4, ge=0, description="smallest distance in the print between surface parts far apart on the surface, in mm"
    )
    gravity: float = Field(default=0.0, description="m g per unit of intrinsic area (energy per hyperbolic unit of height); > 0 pulls down (-z)")
    pins: list[PinSelection] = Field(
        default_factory=list,
        description="pinned vertices: indices or boundary / boundary_inner / boundary_outer / centre (of a surface with one boundary); they keep their start positions (a pinned boundary keeps the length the start gives it)",
    )
    floor: float | None = Field(default=None, description="z of a floor plane the surface may not go below, in hyperbolic units; null: none")
    start: Literal["auto", "poincare", "flat", "revolution"] = Field(
        default="auto",
        description="auto: revolution for quotient surfaces, flat for the growth schedule, else poincare (2 x Poincare disk + noise)",
    )
    schedule: Literal["auto", "grow", "none"] = Field(
        default="auto", description="auto: grow for the default solver on surfaces without a period, else none (solve all at once)"
    )
    ring_width: float = Field(default=0.1, gt=0, description="growth schedule: width of each ring added, hyperbolic units")
    window: float = Field(default=0.6, gt=0, description="growth schedule: width of the band relaxed after each ring, hyperbolic units")
    printable: float = Field(
        default=0.0,
        ge=0,
        description="weight of the printable-walls term (0: off): every face above the floor is pushed to within "
        "printable_deg of vertical, so that the print grows upward like coral and needs few supports or none; "
        "with it the floor is at z = 0 unless embed.floor says otherwise",
    )
    printable_deg: float = Field(
        default=40.0, gt=0, lt=90, description="overhang limit the printable walls keep to, degrees from vertical (a margin under the printer's)"
    )
    settle: Literal["auto", "on", "off"] = Field(
        default="auto",
        description="on: once the edge lengths meet the tolerance, keep minimising until the energy falls by less than 1e-7 "
        "of its size in 100 iterations, so that gravity and a floor, which the lengths do not show, have acted in full; "
        "auto: on when gravity or a floor acts; off: stop at the tolerance",
    )


def params(recipe) -> dict:
    """The embed section, plus the print scale and effective gap read from ``thicken``.

    ``thicken`` enters only through ``gap_mm_effective``, so a thicker wall
    that still fits in ``gap_mm`` leaves the cache key alone.
    """
    section = recipe.embed
    out = section.model_dump(mode="json")
    thicken = getattr(recipe, "thicken", None)
    size_mm = getattr(thicken, "size_mm", None)
    scale_mm = getattr(thicken, "scale_mm", None)
    out["size_mm"] = None if size_mm is None else float(size_mm)
    out["scale_mm"] = None if scale_mm is None else float(scale_mm)
    gap = float(section.gap_mm)
    wall = _wall_mm(recipe)
    if wall is not None:
        gap = max(gap, wall + float(section.clearance_mm))
    out["gap_mm_effective"] = gap
    return out


def _wall_mm(recipe) -> float | None:
    """How much room, in mm, the thickened print takes across the surface: None without a thicken section.

    The wall's thickness, plus the embossed ridges' height on each face
    that carries them (two walls facing each other can meet ridge to
    ridge); in mode lattice, the struts' diameter.
    """
    thicken = getattr(recipe, "thicken", None)
    if thicken is None or getattr(thicken, "thickness_mm", None) is None:
        return None
    from fabkit.stages import thicken as thicken_stage

    t = thicken_stage.params(recipe)
    if t["mode"] == "lattice":
        return float(t["strut_mm"])
    wall = float(t["thickness_mm"])
    if t["emboss"]:
        wall += (2 if t["emboss_sides"] == "both" else 1) * float(t["emboss_height_mm"])
    return wall


def options_from_params(p: dict):
    """The :class:`fabkit.embedding.driver.EmbedOptions` of a params dict: the keys of the same name, and these."""
    from fabkit.embedding.driver import EmbedOptions

    gap_units = None
    if p.get("scale_mm"):
        gap_units = float(p["gap_mm_effective"]) / float(p["scale_mm"])
    return derive(
        EmbedOptions,
        p,
        rms=float(p["tolerance"]["rms"]),
        max=float(p["tolerance"]["max"]),
        gap=gap_units,
        gap_mm=float(p["gap_mm_effective"]),
        pins=list(p["pins"]),
        steep=float(p.get("printable", 0.0)),
        steep_deg=float(p.get("printable_deg", 40.0)),
    )


def _unusable_hint(params: dict) -> str:
    """What to change when the lengths are far from their targets; pins that hold a whole boundary first.

    A pinned boundary keeps its start positions; where its length there is
    not the surface's (a hyperbolic disk's rim is far longer than the flat
    start's circle), no iteration count reaches the lengths.
    """
    loops = [p for p in params.get("pins") or [] if p in ("boundary", "boundary_inner", "boundary_outer")]
    more = "embed.time_limit_s / embed.max_iterations (raise), or surface.edge_length (coarser)"
    if loops:
        return (
            f"embed.pins: {', '.join(loops)} holds a whole boundary where the start put it: unless its length there is "
            f"the surface's, no iteration reaches the lengths; pin a vertex or the centre instead (or {more})"
        )
    return more


def run(params: dict, inputs: dict, progress):
    """Embed the surface artifact; fail only when the result is unusable."""
    from fabkit.embedding.driver import embed
    from fabkit.errors import StageFailed
    from fabkit.mesh import IntrinsicMesh

    mesh = IntrinsicMesh.from_artifact(inputs["surface"])
    try:
        emb = embed(mesh, options_from_params(params), progress)
    except ValueError as exc:
        raise StageFailed(f"embed: {exc}", hint="embed.pins / embed.start / embed.solver") from None
    info = emb.info
    rms, mx = info["residual_rms"], info["residual_max"]
    if not (np.isfinite(rms) and np.isfinite(mx)) or rms > 10 * params["tolerance"]["rms"] or mx > 0.25:
        raise StageFailed(
            f"embedding is unusable: edge lengths off by rms {rms:.3g}, max {mx:.3g} (tolerance rms "
            f"{params['tolerance']['rms']:g}, max {params['tolerance']['max']:g}) after {info['iterations']} iterations, "
            f"{info['seconds']:.1f} s ({info['stop_reason']})",
            hint=_unusable_hint(params),
        )
    progress.update(f"embedded: rms {rms:.2e}  max {mx:.2e}  {info['stop_reason']}", fraction=1.0)
    from fabkit.artifact import take_timings

    return take_timings(emb.to_artifact(), "seconds")
