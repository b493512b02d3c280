"""``annulus``: the points between ``inner_radius`` and ``outer_radius`` of a centre (the dress).

Meshed like the disk, in rows on the circles about the centre, from the inner
circle (the waist) to the outer one (the hem); Euler characteristic 0.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from fabkit.surfaces._common import CommonSection

KIND = "annulus"
DEFAULT_EDGE = 0.05


class Section(CommonSection):
    """The points between `inner_radius` and `outer_radius` of a centre: the dress, with a waist and a ruffled hem."""

    kind: Literal["annulus"] = Field(default="annulus", description="the annulus between two circles about one centre")
    inner_radius: float = Field(default=1.0, gt=0, description="radius of the inner circle (the waist), hyperbolic units")
    outer_radius: float = Field(default=3.0, gt=0, description="radius of the outer circle (the hem), hyperbolic units")
    edge_length: float | None = Field(
        default=None, gt=0, description=f"target edge length, hyperbolic units; null: {DEFAULT_EDGE} (about 50 000 faces for radii 1 to 3)"
    )

    @model_validator(mode="after")
    def _order(self):
        if self.outer_radius <= self.inner_radius:
            raise ValueError(f"outer_radius ({self.outer_radius}) must exceed inner_radius ({self.inner_radius})")
        if self.curvature == 1 and self.outer_radius >= np.pi:
            raise ValueError(f"on the unit sphere outer_radius must be below pi, got {self.outer_radius}")
        return self


def exact_area(section: Section) -> float:
    from fabkit.hyperbolic import disk_area

    k = section.curvature
    return float(disk_area(section.outer_radius, k) - disk_area(section.inner_radius, k))


def generate(section: Section):
    from fabkit.hyperbolic import circle_length
    from fabkit.surfaces._common import MODEL_OF_CURVATURE, finish, require_triangle, resolved_edge
    from fabkit.surfaces._rows import closed_row_params, mesh_closed_rows, row_counts, row_positions
    from fabkit.surfaces.disk import _to_model

    require_triangle(section, KIND)
    e = resolved_edge(section, DEFAULT_EDGE)
    k = section.curvature
    radii = row_positions([section.inner_radius, section.outer_radius], e)
    counts = row_counts(circle_length(radii, k), e, minimum=3, stagger=False)
    params = closed_row_params(counts)
    row_of_vertex, faces, _ = mesh_closed_rows(params)
    z = _to_model(radii[row_of_vertex], 2 * np.pi * np.concatenate(params), k)
    return finish(
        z,
        faces,
        model=MODEL_OF_CURVATURE[k],
        curvature=k,
        edge_length=e,
        area=exact_area(section),
        boundary_length=float(circle_length(section.inner_radius, k) + circle_length(section.outer_radius, k)),
        extra_info={"kind": KIND},
    )
