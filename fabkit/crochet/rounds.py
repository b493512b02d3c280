"""How many stitches each round of a crocheted surface has, from the exact lengths of its curves.

A crocheted model grows from a start curve (a disk's centre, an annulus's
inner circle, the pseudosphere's short horocycle, a strip's or a cylinder's
core geodesic) one round of height ``row_mm`` at a time. Round ``k`` spans
the distances ``(k-1) D / n`` to ``k D / n`` from the start, where ``D`` is
the distance to the far boundary and ``n = round(D scale_mm / row_mm)``.
Its stitch count is the exact length, at print scale, of the curve through
the middle of the round, at ``d_k = (k - 1/2) D / n``, over the stitch
width, rounded:

* disk of radius R: circles, length ``2π sinh d`` (curvature -1; ``2π d``
  flat, ``2π sin d`` on the unit sphere);
* annulus: circles of radius ``inner_radius + d``;
* pseudosphere: horocycles ``y = y_max e^-d``, length ``2π e^d / y_max``;
* strip and cylinder: the equidistant curves at distance ``d`` on each side
  of the core, ``cosh d`` times its length (1, ``cos d`` in curvature 0, +1).

Why the middle: a stitch is ``stitch_mm`` wide where a gauge swatch
measures it, half-way up, and its top loops stretch and its base gathers
to meet the rounds beside it. Then every stitch covers one stitch area,
``stitch_mm x row_mm``, the stitch count times that area is the region's
area (the midpoint rule; :attr:`Pattern.fabric_area_mm2`), and the last
round is half a row short of the edge: ``2π sinh(R - row/2)``, not
``2π sinh R``. A disk starts with ``2π (row/2) / stitch`` stitches in a
magic ring, 3 when stitches are as wide as they are tall (a flat circle
then goes 3, 9, 16, 22, ...: 6 more each round, as the usual 6, 12, 18).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

#: surface kinds that have a crochet pattern
KINDS = ("disk", "annulus", "pseudosphere", "strip", "cylinder")

#: a pattern with more stitches than this is refused (about 1 000 hours of crochet)
MAX_STITCHES = 1_000_000


@dataclass(frozen=True)
class Geometry:
    """The start curve and the family of curves a surface is crocheted along.

    Attributes
    ----------
    kind : str
        The surface kind.
    curvature : int
        -1, 0 or +1.
    start : str
        ``magic_ring`` (a point), ``chain_ring`` (a closed curve) or ``chain`` (an open curve).
    start_length : float, hyperbolic units
        Length of the start curve (0 for a point).
    distance : float, hyperbolic units
        From the start to the far boundary (``D``).
    sides : int
        1, or 2 when the rounds are worked on both sides of the start (strip, cylinder).
    closed : bool
        Rounds close on themselves (worked in the round) or not (rows, turned).
    description : str
        What the model is, for people.
    marks : tuple of (float, str)
        Distances from the start (hyperbolic units) where the pattern says something (colour changes at a disk's rings).
    """

    kind: str
    curvature: int
    start: str
    start_length: float
    distance: float
    sides: int
    closed: bool
    description: str
    length_at: Callable[[np.ndarray], np.ndarray]  # (d: ndarray, hyperbolic units) -> length, hyperbolic units
    marks: tuple = ()


def _curvature_words(k: int) -> str:
    return {-1: "in the hyperbolic plane", 0: "in the flat plane", 1: "on the unit sphere"}[int(k)]


def geometry(surface) -> Geometry:
    """The crochet geometry of a surface section (one of :data:`KINDS`).

    Raises
    ------
    ValueError
        The kind has no crochet pattern, or not in this curvature.
    """
    from fabkit.hyperbolic import circle_length, equidistant_factor

    kind, k = surface.kind, int(getattr(surface, "curvature", -1))
    if kind == "disk":
        marks = tuple((float(r), f"radius {r:g}") for r in (surface.rings or []) if r < surface.radius)
        return Geometry(
            kind, k, "magic_ring", 0.0, float(surface.radius), 1, True,
            f"a disk of radius {surface.radius:g} {_curvature_words(k)}",
            lambda d: circle_length(d, k), marks,
        )
    if kind == "annulus":
        r0 = float(surface.inner_radius)
        return Geometry(
            kind, k, "chain_ring", float(circle_length(r0, k)), float(surface.outer_radius) - r0, 1, True,
            f"an annulus between radii {r0:g} and {surface.outer_radius:g} {_curvature_words(k)}",
            lambda d: circle_length(r0 + d, k),
        )
    if kind == "pseudosphere":
        if k != -1:
            raise ValueError(f"the pseudosphere exists in curvature -1 only (curvature: {k})")
        top = float(surface.y_max)
        return Geometry(
            kind, k, "chain_ring", 2 * np.pi / top, float(np.log(surface.y_max / surface.y_min)), 1, True,
            f"the pseudosphere: the horocyclic band {surface.y_min:g} <= y <= {surface.y_max:g} of the half-plane, rolled up",
            lambda d: 2 * np.pi * np.exp(d) / top,
        )
    if kind in ("strip", "cylinder"):
        if kind == "cylinder" and k == 1:
            raise ValueError("the cylinder exists in curvature -1 and 0 only (curvature: 1)")
        core = float(surface.length if kind == "strip" else surface.core_length)
        what = "a strip" if kind == "strip" else "a collar (cylinder)"
        return Geometry(
            kind, k, "chain" if kind == "strip" else "chain_ring", core, float(surface.width), 2, kind == "cylinder",
            f"{what} of half-width {surface.width:g} about a {'closed ' if kind == 'cylinder' else ''}geodesic "
            f"of length {core:g} {_curvature_words(k)}",
            lambda d: core * equidistant_factor(d, k),
        )
    raise ValueError(f"surface kind {kind!r} has no crochet pattern; expected one of {', '.join(KINDS)}")


@dataclass(frozen=True)
class Pattern:
    """The stitch counts of a crocheted surface.

    Attributes
    ----------
    geometry : Geometry
    scale_mm, stitch_mm, row_mm : float, mm
        Print scale (mm per hyperbolic unit), stitch width and the requested row height.
    row_height_mm : float, mm
        The row height used: ``D scale_mm / n``, within half a row of ``row_mm`` so that the last round ends on the boundary.
    foundation : int
        Chains of the start (0 for a magic ring).
    distances : (n,) float64, hyperbolic units
        Distance of the middle of each round from the start (one side).
    lengths_mm : (n,) float64, mm
        Exact length of the curve at each distance, at print scale.
    counts : (n,) int64
        Stitches of each round, one side: ``round(lengths_mm / stitch_mm)``.
    """

    geometry: Geometry
    scale_mm: float
    stitch_mm: float
    row_mm: float
    row_height_mm: float
    foundation: int
    distances: np.ndarray = field(repr=False)
    lengths_mm: np.ndarray = field(repr=False)
    counts: np.ndarray = field(repr=False)

    @property
    def rounds(self) -> list[int]:
        """Stitches of every round in the order they are worked (side A, then side B)."""
        return [int(c) for c in self.counts] * self.geometry.sides

    @property
    def total_stitches(self) -> int:
        """Every stitch made, the foundation chains included."""
        return int(self.foundation + sum(self.rounds))

    @property
    def fabric_area_mm2(self) -> float:
        """Area of the fabric, every stitch one stitch width by one round's height, mm^2."""
        return float(self.geometry.sides * np.sum(self.counts) * self.stitch_mm * self.row_height_mm)

    @property
    def size_mm(self) -> float:
        """Distance from the start to the far edge along the fabric, mm."""
        return float(self.geometry.distance * self.scale_mm)


def stitch_count(length_mm, stitch_mm: float, minimum: int = 1) -> np.ndarray:
    """``round(length_mm / stitch_mm)``, at least ``minimum``; (n,) int64."""
    return np.maximum(minimum, np.rint(np.asarray(length_mm, np.float64) / stitch_mm)).astype(np.int64)


def plan(surface, *, scale_mm: float, stitch_mm: float, row_mm: float) -> Pattern:
    """The stitch counts of the surface section at print scale.

    Parameters
    ----------
    surface : a surface Section of one of :data:`KINDS`
    scale_mm : float, mm per hyperbolic unit
    stitch_mm, row_mm : float, mm
        Stitch width along a round and height of a round.

    Raises
    ------
    ValueError
        The kind has no pattern, or the pattern would pass :data:`MAX_STITCHES`.
    """
    geo = geometry(surface)
    n = max(1, int(round(geo.distance * scale_mm / row_mm)))
    distances = geo.distance * (np.arange(1, n + 1) - 0.5) / n  # the middle of each round
    lengths = np.asarray(geo.length_at(distances), np.float64) * scale_mm
    # a round of a flat sheet never closes on fewer than 3 stitches; an open row keeps at least 1
    counts = stitch_count(lengths, stitch_mm, minimum=3 if geo.closed else 1)
    foundation = 0 if geo.start == "magic_ring" else int(stitch_count(geo.start_length * scale_mm, stitch_mm, 3 if geo.closed else 1))
    total = foundation + geo.sides * int(counts.sum())
    if total > MAX_STITCHES:
        raise ValueError(f"the pattern would have {total:,} stitches (more than {MAX_STITCHES:,})")
    return Pattern(geo, float(scale_mm), float(stitch_mm), float(row_mm), geo.distance * scale_mm / n, foundation, distances, lengths, counts)
