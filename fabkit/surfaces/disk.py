"""``disk``: the geodesic disk of ``radius`` about a point (curvature -1, 0 or +1).

Meshed in rows on the circles about the centre, ``edge * sqrt(3)/2`` apart,
each circle holding ``round(circumference / edge)`` vertices. With ``rings``,
each ring radius is a row, and faces are labelled by the ring they lie in.
Models: ``poincare_disk`` (-1), ``euclidean_plane`` (0) and
``sphere_stereographic`` (+1, the cap on the unit sphere, ``radius`` its
geodesic radius, below π).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from fabkit.surfaces._common import CommonSection

KIND = "disk"
DEFAULT_EDGE = 0.087


class Section(CommonSection):
    """The geodesic disk of `radius` about a point (in curvature -1, 0 or +1), optionally labelled in concentric rings."""

    kind: Literal["disk"] = Field(default="disk", description="the geodesic disk of `radius`")
    radius: float = Field(default=4.0, gt=0, description="geodesic radius, in hyperbolic units (radians of the unit sphere for curvature +1)")
    rings: list[float] | None = Field(
        default=None,
        description="radii of concentric disks (hyperbolic units, strictly increasing, at most `radius`), "
        "e.g. [1, 2, 3, 4]; each is a row of vertices and faces are labelled r<=1, 1<r<=2, ... for colouring",
    )
    edge_length: float | None = Field(
        default=None, gt=0, description=f"target edge length, hyperbolic units; null: {DEFAULT_EDGE} (about 50 000 faces at radius 4)"
    )

    @field_validator("rings")
    @classmethod
    def _increasing(cls, v):
        if v is not None and (len(v) == 0 or any(b <= a for a, b in zip(v, v[1:])) or v[0] <= 0):
            raise ValueError(f"rings must be positive and strictly increasing, got {v}")
        return v

    @model_validator(mode="after")
    def _within(self):
        if self.rings and self.rings[-1] > self.radius:
            raise ValueError(f"rings must not exceed radius {self.radius}, got {self.rings[-1]}")
        if self.curvature == 1 and self.radius >= np.pi:
            raise ValueError(f"a spherical cap needs radius < pi (3.14159), got {self.radius}")
        return self


def exact_area(section: Section) -> float:
    from fabkit.hyperbolic import disk_area

    return float(disk_area(section.radius, section.curvature))


def _to_model(r: np.ndarray, theta: np.ndarray, curvature: int) -> np.ndarray:
    scale = {-1: lambda x: np.tanh(x / 2), 0: lambda x: x, 1: lambda x: np.tan(x / 2)}[curvature]
    return scale(r) * np.exp(1j * theta)


def generate(section: Section):
    from fabkit.hyperbolic import circle_length
    from fabkit.surfaces._common import MODEL_OF_CURVATURE, finish, require_triangle, resolved_edge
    from fabkit.surfaces._rows import closed_row_params, mesh_closed_rows, row_counts, row_positions

    require_triangle(section, KIND)
    e = resolved_edge(section, DEFAULT_EDGE)
    rings = [r for r in (section.rings or []) if r < section.radius]
    radii = row_positions([0.0, *rings, section.radius], e)
    counts = row_counts(circle_length(radii, section.curvature), e, minimum=3, stagger=False)
    counts[0] = 1
    counts[1] = max(counts[1], 6)  # a hexagonal fan about the centre
    params = closed_row_params(counts)
    row_of_vertex, faces, _ = mesh_closed_rows(params)
    t = np.concatenate(params)
    z = _to_model(radii[row_of_vertex], 2 * np.pi * t, section.curvature)

    labels, names = None, None
    if section.rings:
        edges_r = np.array(section.rings, dtype=np.float64)
        names = [f"r<={edges_r[0]:g}"] + [f"{a:g}<r<={b:g}" for a, b in zip(edges_r[:-1], edges_r[1:])]
        if section.radius > edges_r[-1]:
            names.append(f"r>{edges_r[-1]:g}")
        outer = radii[row_of_vertex][faces].max(axis=1)  # a face lies between two rows
        labels = np.searchsorted(edges_r, outer - 1e-12 * section.radius, side="left").astype(np.int32)

    return finish(
        z,
        faces,
        model=MODEL_OF_CURVATURE[section.curvature],
        curvature=section.curvature,
        edge_length=e,
        area=exact_area(section),
        boundary_length=float(circle_length(section.radius, section.curvature)),
        face_labels=labels,
        label_names=names,
        extra_info={"kind": KIND},
    )
