"""``cylinder``: the points within ``width`` of a closed geodesic of length ``core_length``.

Curvature -1: the quotient of the half-plane by the dilation
``z -> e^core_length z`` (the paper lantern). The core is the imaginary axis,
and points are placed in Fermi coordinates ``z = e^s (tanh r + i sech r)``,
``0 <= s < core_length``, ``|r| <= width``. Rows are the hypercycles
``r = const`` (each of length ``core_length cosh r``), ``edge * sqrt(3)/2``
apart; the seam ``s = 0 ~ core_length`` is glued, and springs across it are
measured with one end dilated (``period: {"type": "dilation", "value":
e^core_length}``). Area ``2 core_length sinh width``; boundary
``2 core_length cosh width``.

Curvature 0: the flat cylinder, the plane's band ``|y| <= width`` modulo
``x -> x + core_length`` (``period: {"type": "translation_x", ...}``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from fabkit.surfaces._common import CommonSection

KIND = "cylinder"
DEFAULT_EDGE = 0.0345


class Section(CommonSection):
    """The points within `width` of a closed geodesic of length `core_length`: the paper lantern (also the flat cylinder)."""

    kind: Literal["cylinder"] = Field(default="cylinder", description="collar of a closed geodesic (quotient by a dilation)")
    core_length: float = Field(default=6.0, gt=0, description="length of the closed core geodesic, hyperbolic units")
    width: float = Field(default=1.5, gt=0, description="distance from the core to each boundary curve (half the collar's width), hyperbolic units")
    edge_length: float | None = Field(
        default=None, gt=0, description=f"target edge length, hyperbolic units; null: {DEFAULT_EDGE} (about 50 000 faces at the defaults)"
    )


def exact_area(section: Section) -> float:
    from fabkit.hyperbolic import band_area

    return float(band_area(section.core_length, section.width, section.curvature))


def boundary_length(section: Section) -> float:
    from fabkit.hyperbolic import equidistant_factor

    return float(2 * section.core_length * equidistant_factor(section.width, section.curvature))


def _place(section: Section, s: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, str, dict]:
    """Vertex coordinates, model and period for Fermi coordinates ``(s, r)``."""
    from fabkit.hyperbolic import fermi_to_halfplane

    L = section.core_length
    if section.curvature == -1:
        return fermi_to_halfplane(s, r), "upper_half_plane", {"type": "dilation", "value": float(np.exp(L))}
    return s + 1j * r, "euclidean_plane", {"type": "translation_x", "value": float(L)}


def generate(section: Section):
    from fabkit.errors import StageFailed
    from fabkit.hyperbolic import equidistant_factor
    from fabkit.surfaces._common import finish, require_curvature, resolved_edge
    from fabkit.surfaces._rows import closed_row_params, mesh_closed_rows, row_counts, row_positions

    require_curvature(section, KIND, (-1, 0))
    e = resolved_edge(section, DEFAULT_EDGE)
    L, w = section.core_length, section.width
    if L < 6 * e:
        raise StageFailed(f"core_length {L:g} is under 6 edges of {e:g}", hint="surface.core_length or surface.edge_length")
    if section.mesh == "quad":
        return _quads(section, e)
    r = row_positions([-w, w], e)
    counts = row_counts(L * equidistant_factor(r, section.curvature), e, minimum=6, stagger=False)
    params = closed_row_params(counts)
    row_of_vertex, faces, _ = mesh_closed_rows(params)
    z, model, period = _place(section, L * np.concatenate(params), r[row_of_vertex])
    return finish(
        z,
        faces,
        model=model,
        curvature=section.curvature,
        edge_length=e,
        area=exact_area(section),
        boundary_length=boundary_length(section),
        period=period,
        extra_info={"kind": KIND},
    )


def _quads(section: Section, e: float):
    """Grid in Fermi coordinates: rows ``e`` apart, ``round(L sqrt(cosh w) / e)`` cells around."""
    from fabkit.hyperbolic import equidistant_factor
    from fabkit.surfaces._common import finish_quads
    from fabkit.surfaces._rows import check_size, grid_bends, grid_quads

    L, w = section.core_length, section.width
    n_rows = max(2, int(round(2 * w / e)) + 1)
    n_cols = max(6, int(round(L * np.sqrt(equidistant_factor(w, section.curvature)) / e)))
    check_size(float(n_rows) * n_cols, e)
    s, r = np.meshgrid(L * np.arange(n_cols) / n_cols, np.linspace(-w, w, n_rows))
    z, model, period = _place(section, s.ravel(), r.ravel())
    return finish_quads(
        z,
        grid_quads(n_rows, n_cols, closed=True),
        grid_bends(n_rows, n_cols, closed=True),
        model=model,
        curvature=section.curvature,
        edge_length=e,
        area=exact_area(section),
        boundary_length=boundary_length(section),
        period=period,
        extra_info={"kind": KIND},
    )
