"""``pseudosphere``: the horocyclic band ``y_min <= y <= y_max`` of the half-plane modulo ``x -> x + 2π``.

With ``y_min >= 1`` this is Beltrami's tractricoid exactly (the horocycle at
height ``y`` is its circle of radius ``1/y``); with ``y_min < 1`` the band
reaches past the rim and must ruffle. Rows are the horocycles, spaced
``edge * sqrt(3)/2`` apart in ``log y`` (their distance), each holding
``round(2π / (y edge))`` vertices; the seam ``x = 0 ~ 2π`` is glued (no vertex
is repeated), and springs across it are measured with one end moved by 2π
(``period: {"type": "translation_x", "value": 2π}``). Area ``2π(1/y_min − 1/y_max)``.

When the band crosses the rim (``y_min < 1 < y_max``) the horocycle ``y = 1``
is a row (unless it lies within 0.8 row spacings of a boundary), and faces
are labelled ``tractricoid (y>=1)`` (0) and ``past the rim (y<1)`` (1).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from fabkit.surfaces._common import CommonSection

KIND = "pseudosphere"
DEFAULT_EDGE = 0.021
PERIOD_X = 2 * np.pi


class Section(CommonSection):
    """The horocyclic band y_min <= y <= y_max of the half-plane modulo x -> x + 2 pi: Beltrami's pseudosphere, ruffled past its rim when y_min < 1."""

    kind: Literal["pseudosphere"] = Field(default="pseudosphere", description="horocyclic band of the half-plane modulo x -> x + 2 pi")
    y_min: float = Field(default=0.6, gt=0, description="lower horocycle, height in the upper half-plane (y >= 1 stays on Beltrami's tractricoid)")
    y_max: float = Field(default=8.0, gt=0, description="upper horocycle, height in the upper half-plane (the narrow end, of length 2 pi / y_max)")
    edge_length: float | None = Field(
        default=None, gt=0, description=f"target edge length, hyperbolic units; null: {DEFAULT_EDGE} (about 50 000 faces for y 0.6 to 8)"
    )

    @model_validator(mode="after")
    def _order(self):
        if self.y_max <= self.y_min:
            raise ValueError(f"y_max ({self.y_max}) must exceed y_min ({self.y_min})")
        return self


def exact_area(section: Section) -> float:
    from fabkit.hyperbolic import horocyclic_band_area

    return float(horocyclic_band_area(PERIOD_X, section.y_min, section.y_max))


def generate(section: Section):
    from fabkit.errors import StageFailed
    from fabkit.surfaces._common import finish, require_curvature, resolved_edge
    from fabkit.surfaces._rows import SQRT3_2, closed_row_params, mesh_closed_rows, row_counts, row_positions

    require_curvature(section, KIND, (-1,))
    e = resolved_edge(section, DEFAULT_EDGE)
    top = PERIOD_X / section.y_max
    if top < 6 * e:
        raise StageFailed(
            f"the top horocycle (y_max {section.y_max:g}) is {top:.4g} long, under 6 edges of {e:g}",
            hint="surface.y_max (lower) or surface.edge_length (smaller)",
        )
    if section.mesh == "quad":
        return _quads(section, e)
    a, b = section.y_min, section.y_max
    past_rim = a < 1.0 < b
    # the rim is a row unless it lies within 0.8 of a row of a boundary (that would make slivers)
    rim_row = past_rim and min(-np.log(a), np.log(b)) >= 0.8 * SQRT3_2 * e
    breaks = [np.log(a), 0.0, np.log(b)] if rim_row else [np.log(a), np.log(b)]
    heights = np.exp(row_positions(breaks, e))
    heights[0], heights[-1] = a, b
    counts = row_counts(PERIOD_X / heights, e, minimum=6, stagger=False)
    params = closed_row_params(counts)
    row_of_vertex, faces, _ = mesh_closed_rows(params)
    z = PERIOD_X * np.concatenate(params) + 1j * heights[row_of_vertex]
    labels, names = None, None
    if past_rim:
        # the rim y = 1 is a row: faces below it lie past Beltrami's rim (else: the mean height decides)
        y = heights[row_of_vertex][faces]
        labels = ((y.min(axis=1) < 1.0 - 1e-12) if rim_row else (y.mean(axis=1) < 1.0)).astype(np.int32)
        names = ["tractricoid (y>=1)", "past the rim (y<1)"]
    return finish(
        z,
        faces,
        model="upper_half_plane",
        curvature=-1,
        edge_length=e,
        area=exact_area(section),
        boundary_length=float(PERIOD_X / section.y_min + PERIOD_X / section.y_max),
        period={"type": "translation_x", "value": float(PERIOD_X)},
        face_labels=labels,
        label_names=names,
        extra_info={"kind": KIND},
    )


def _quads(section: Section, e: float):
    """Grid in horocyclic coordinates: rows ``e`` apart in ``log y``, ``round(2π / (sqrt(y_min y_max) e))``
    cells around, so the sides along the horocycles run from ``e sqrt(y_max / y_min)`` (bottom)
    to ``e sqrt(y_min / y_max)`` (top)."""
    from fabkit.surfaces._common import finish_quads
    from fabkit.surfaces._rows import check_size, grid_bends, grid_quads

    a, b = section.y_min, section.y_max
    n_rows = max(2, int(round(np.log(b / a) / e)) + 1)
    n_cols = max(6, int(round(PERIOD_X / (np.sqrt(a * b) * e))))
    check_size(float(n_rows) * n_cols, e)
    heights = np.exp(np.linspace(np.log(a), np.log(b), n_rows))
    heights[0], heights[-1] = a, b
    x, y = np.meshgrid(PERIOD_X * np.arange(n_cols) / n_cols, heights)
    return finish_quads(
        x.ravel() + 1j * y.ravel(),
        grid_quads(n_rows, n_cols, closed=True),
        grid_bends(n_rows, n_cols, closed=True),
        model="upper_half_plane",
        curvature=-1,
        edge_length=e,
        area=exact_area(section),
        boundary_length=float(PERIOD_X / a + PERIOD_X / b),
        period={"type": "translation_x", "value": float(PERIOD_X)},
        extra_info={"kind": KIND},
    )
