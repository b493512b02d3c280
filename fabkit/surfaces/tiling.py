"""Surface kind ``tiling``: a patch of a tiling, each tile meshed to ``edge_length``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from fabkit.stages._section import SectionModel


class Section(SectionModel):
    """Recipe section of ``surface: {kind: tiling}``."""

    kind: Literal["tiling"] = Field("tiling", description="a patch of a tiling")
    pattern: str = Field(
        "soccer",
        description="'soccer' (truncated triangular tiling: hexagons with heptagons / hexagons / pentagons "
        "for curvature -1 / 0 / +1) or 'p,q,r' (the triangle tiling of angles pi/p, pi/q, pi/r, e.g. '2,3,7')",
    )
    radius: float | None = Field(None, description="keep the tiles whose centre lies within this distance of the centre (intrinsic units)")
    depth: int | None = Field(None, description="keep this many layers of tiles around the centre (1: the tiles at the centre)")
    edge_length: float | None = Field(None, description="target edge length of the mesh (intrinsic units); None: chosen from the area")
    mesh: Literal["triangle", "quad"] = Field("triangle", description="cell type of the mesh")
    curvature: Literal[-1, 0, 1] = Field(-1, description="-1 hyperbolic plane, 0 Euclidean plane, +1 unit sphere")
    tile_edge: float | None = Field(None, description="curvature 0 only: the tiling's scale, the length of a tile edge (intrinsic units)")


def exact_area(section: Section) -> float:
    raise NotImplementedError("tiling: exact_area is being written")


def generate(section: Section, base_dir=None):
    raise NotImplementedError("tiling: generate is being written")
