"""``strip``: the points within ``width`` of a geodesic segment of ``length`` (the sea slug).

The region is the Fermi rectangle ``|s| <= length/2``, ``|r| <= width`` about
a geodesic: its long sides are the two equidistant curves at distance
``width`` (hypercycles, each ``length cosh width`` long, in curvature -1), its
ends the geodesics perpendicular to the segment at its endpoints (each
``2 width`` long). Rows are the equidistant curves ``r = const``,
``edge * sqrt(3)/2`` apart. Area ``2 length sinh width`` (-1), ``2 length
width`` (0), ``2 length sin width`` (+1).

Models: the half-plane about its imaginary axis (-1; rounding there is
relative, so even a long strip keeps exact targets), the plane about its
real axis (0), the sphere about a great circle through the pole (+1; needs
``width < π/2`` and ``length <= 3π/2``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from fabkit.surfaces._common import CommonSection

KIND = "strip"
DEFAULT_EDGE = 0.04


class Section(CommonSection):
    """The points within `width` of a geodesic segment of `length`: the sea slug (also flat and spherical)."""

    kind: Literal["strip"] = Field(default="strip", description="equidistant band about a geodesic segment")
    length: float = Field(default=8.0, gt=0, description="length of the core geodesic segment, hyperbolic units")
    width: float = Field(default=1.5, gt=0, description="distance from the core to each long side (half the strip's width), hyperbolic units")
    edge_length: float | None = Field(
        default=None, gt=0, description=f"target edge length, hyperbolic units; null: {DEFAULT_EDGE} (about 50 000 faces at the defaults)"
    )

    @model_validator(mode="after")
    def _on_the_sphere(self):
        if self.curvature == 1 and (self.width >= np.pi / 2 or self.length > 1.5 * np.pi):
            raise ValueError(f"on the unit sphere a strip needs width < pi/2 and length <= 3 pi/2; got width {self.width}, length {self.length}")
        return self


def exact_area(section: Section) -> float:
    from fabkit.hyperbolic import band_area

    return float(band_area(section.length, section.width, section.curvature))


def boundary_length(section: Section) -> float:
    from fabkit.hyperbolic import equidistant_factor

    return float(2 * section.length * equidistant_factor(section.width, section.curvature) + 4 * section.width)


def generate(section: Section):
    from fabkit.hyperbolic import FERMI_MODEL, equidistant_factor, fermi_point
    from fabkit.surfaces._common import finish
    from fabkit.surfaces._common import resolved_edge
    from fabkit.surfaces._rows import mesh_open_rows, row_counts, row_positions

    e = resolved_edge(section, DEFAULT_EDGE)
    L, w, k = section.length, section.width, section.curvature
    if k == 1 and L * np.cos(w) < 2 * e:
        from fabkit.errors import StageFailed

        raise StageFailed(
            f"on the sphere the strip's long sides are {L * np.cos(w):.3g} long (length cos width), under two edges of {e:g}: "
            "the strip is nearly a lune",
            hint="surface.width (smaller than pi/2), surface.length (longer) or surface.edge_length (smaller)",
        )
    if section.mesh == "quad":
        return _quads(section, e)
    r = row_positions([-w, w], e)
    counts = row_counts(L * equidistant_factor(r, k), e, minimum=1, stagger=True)
    params = [np.linspace(0.0, 1.0, n + 1) for n in counts]
    row_of_vertex, faces, _ = mesh_open_rows(params)
    z = fermi_point(L * (np.concatenate(params) - 0.5), r[row_of_vertex], k)
    return finish(
        z,
        faces,
        model=FERMI_MODEL[k],
        curvature=k,
        edge_length=e,
        area=exact_area(section),
        boundary_length=boundary_length(section),
        extra_info={"kind": KIND},
    )


def _quads(section: Section, e: float):
    """Grid in Fermi coordinates: rows ``e`` apart, ``round(L sqrt(c(w)) / e)`` cells along
    (``c = cosh, 1, cos``), so the sides along the rows run from ``e / sqrt(c(w))`` (core) to
    ``e sqrt(c(w))`` (rim)."""
    from fabkit.hyperbolic import FERMI_MODEL, equidistant_factor, fermi_point
    from fabkit.surfaces._common import finish_quads
    from fabkit.surfaces._rows import check_size, grid_bends, grid_quads

    L, w, k = section.length, section.width, section.curvature
    n_rows = max(2, int(round(2 * w / e)) + 1)
    n_cols = max(2, int(round(L * np.sqrt(equidistant_factor(w, k)) / e)) + 1)
    check_size(float(n_rows) * n_cols, e)
    s, r = np.meshgrid(np.linspace(-L / 2, L / 2, n_cols), np.linspace(-w, w, n_rows))
    z = fermi_point(s.ravel(), r.ravel(), k)
    return finish_quads(
        z,
        grid_quads(n_rows, n_cols, closed=False),
        grid_bends(n_rows, n_cols, closed=False),
        model=FERMI_MODEL[k],
        curvature=k,
        edge_length=e,
        area=exact_area(section),
        boundary_length=boundary_length(section),
        extra_info={"kind": KIND},
    )
