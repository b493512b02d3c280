"""Surface kind ``mesh``: a user's own triangle mesh, with target lengths from the metric or the file."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from fabkit.stages._section import SectionModel


class Section(SectionModel):
    """Recipe section of ``surface: {kind: mesh}``."""

    kind: Literal["mesh"] = Field("mesh", description="a user's own mesh file")
    path: str | None = Field(None, description="OBJ, PLY or OFF file; a relative path is read from the recipe's folder")
    model: Literal["poincare_disk", "upper_half_plane", "euclidean_plane", "sphere_stereographic"] | None = Field(
        None, description="model of the file's x, y coordinates; None: the curvature's usual model"
    )
    lengths: Literal["metric", "file"] = Field("metric", description="target lengths from the metric at the vertices, or from the file")
    edge_length: float | None = Field(None, description="split triangles until no edge is longer (intrinsic units); None: use the file's mesh as it is")
    mesh: Literal["triangle", "quad"] = Field("triangle", description="cell type of the mesh")
    curvature: Literal[-1, 0, 1] = Field(-1, description="-1 hyperbolic plane, 0 Euclidean plane, +1 unit sphere")


def exact_area(section: Section) -> float:
    raise NotImplementedError("mesh: exact_area is being written")


def generate(section: Section, base_dir=None):
    raise NotImplementedError("mesh: generate is being written")
