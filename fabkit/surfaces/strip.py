"""``strip``: the points within ``width`` of a geodesic segment of ``length`` (the sea slug).

The region is the Fermi rectangle ``|s| <= length/2``, ``|r| <= width`` about
the imaginary axis of the upper half-plane (``z = e^s (tanh r + i sech r)``,
a model whose rounding is relative, so even a long strip keeps exact
targets): its long sides are the two
hypercycles at distance ``width`` (each ``length cosh width`` long), its ends
the geodesics perpendicular to the segment at its endpoints (each ``2 width``
long). Rows are the hypercycles ``r = const``, ``edge * sqrt(3)/2`` apart.
Area ``2 length sinh width``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from fabkit.surfaces._common import CommonSection

KIND = "strip"
DEFAULT_EDGE = 0.04


class Section(CommonSection):
    kind: Literal["strip"] = Field(default="strip", description="equidistant band about a geodesic segment")
    length: float = Field(default=8.0, gt=0, description="length of the core geodesic segment, hyperbolic units")
    width: float = Field(default=1.5, gt=0, description="distance from the core to each long side (half the strip's width), hyperbolic units")
    edge_length: float | None = Field(
        default=None, gt=0, description=f"target edge length, hyperbolic units; null: {DEFAULT_EDGE} (about 50 000 faces at the defaults)"
    )


def exact_area(section: Section) -> float:
    from fabkit.hyperbolic import band_area

    return float(band_area(section.length, section.width))


def generate(section: Section):
    from fabkit.hyperbolic import fermi_to_halfplane
    from fabkit.surfaces._common import finish, require_curvature, resolved_edge
    from fabkit.surfaces._rows import mesh_open_rows, row_counts, row_positions

    require_curvature(section, KIND, (-1,))
    e = resolved_edge(section, DEFAULT_EDGE)
    L, w = section.length, section.width
    if section.mesh == "quad":
        return _quads(section, e)
    r = row_positions([-w, w], e)
    counts = row_counts(L * np.cosh(r), e, minimum=1, stagger=True)
    params = [np.linspace(0.0, 1.0, n + 1) for n in counts]
    row_of_vertex, faces, _ = mesh_open_rows(params)
    z = fermi_to_halfplane(L * (np.concatenate(params) - 0.5), r[row_of_vertex])
    return finish(
        z,
        faces,
        model="upper_half_plane",
        curvature=-1,
        edge_length=e,
        area=exact_area(section),
        boundary_length=float(2 * L * np.cosh(w) + 4 * w),
        extra_info={"kind": KIND},
    )


def _quads(section: Section, e: float):
    """Grid in Fermi coordinates: rows ``e`` apart, ``round(L sqrt(cosh w) / e)`` cells along,
    so the sides along the rows run from ``e / sqrt(cosh w)`` (core) to ``e sqrt(cosh w)`` (rim)."""
    from fabkit.hyperbolic import fermi_to_halfplane
    from fabkit.surfaces._common import finish_quads
    from fabkit.surfaces._rows import check_size, grid_bends, grid_quads

    L, w = section.length, section.width
    n_rows = max(2, int(round(2 * w / e)) + 1)
    n_cols = max(2, int(round(L * np.sqrt(np.cosh(w)) / e)) + 1)
    check_size(float(n_rows) * n_cols, e)
    s, r = np.meshgrid(np.linspace(-L / 2, L / 2, n_cols), np.linspace(-w, w, n_rows))
    z = fermi_to_halfplane(s.ravel(), r.ravel())
    return finish_quads(
        z,
        grid_quads(n_rows, n_cols, closed=False),
        grid_bends(n_rows, n_cols, closed=False),
        model="upper_half_plane",
        curvature=-1,
        edge_length=e,
        area=exact_area(section),
        boundary_length=float(2 * L * np.cosh(w) + 4 * w),
        extra_info={"kind": KIND},
    )
