"""``tiling``: a patch of a tiling, every tile meshed to ``edge_length``, faces labelled by tile type.

Patterns (``pattern``):

* ``soccer``: the truncated triangular tiling with regular faces in the
  section's curvature: hexagons and heptagons for -1 (the truncated order-7
  triangular tiling, the hyperbolic soccer ball, edge 0.33440), hexagons alone
  for 0 (the hexagonal tiling; the hexagons where the other two have their
  heptagons / pentagons are labelled ``hexagon_6fold``, so the two-colour
  pattern carries over), hexagons and pentagons for +1 (the truncated
  icosahedron on the unit sphere, the real soccer ball, edge 0.40634).
* ``"p,q,r"``: the tiling by the triangle of angles pi/p, pi/q, pi/r, e.g.
  ``"2,3,7"`` (curvature -1; sides 0.62067, 0.54527, 0.28313, area pi/42),
  ``"2,3,6"`` (0) or ``"2,3,5"`` (+1). Faces are labelled ``triangle_even`` /
  ``triangle_odd``, the two classes of the tiling's chessboard colouring.

The patch is centred (``centre``) on the n-gon (soccer) or on the pi/r
vertex (triangles) at the model's origin, or on another point of the tiling; ``radius`` keeps the tiles whose centre lies within
that distance, ``depth`` that many layers (layer 1: the tiles containing the
centre; each further layer: the tiles sharing a corner with the previous
ones). On the sphere, with neither key, the patch is the whole sphere, a
closed surface (Euler characteristic 2). Patches are made surfaces: enclosed
holes are filled, and tiles touching the patch only at a corner bring that
corner's ring.

Models: ``poincare_disk`` (-1), ``euclidean_plane`` (0), ``sphere_stereographic``
(+1; projection from ``(0, 0, -1)`` of the unit sphere). The whole sphere
cannot be projected without one face covering the pole of projection: the
ball is turned (an isometry) so that the pole is the centroid of one face,
``info["pole_face"]``. Faces are counter-clockwise seen from outside the
sphere; in ``uv`` the pole face and a few of its neighbours, whose images are
far from straight triangles, are not.

Meshing (:mod:`~fabkit.surfaces.tiling.mesh`): each tile type is meshed
once and moved onto its tiles by the group, so tiles sharing an edge share
its vertices; every tile edge is a chain of mesh edges. The automatic
``edge_length`` is the shortest tile edge / 8, longer if the patch would pass
40 000 faces. At a tile corner of angle a the mesh cannot do better than an
edge ratio of 2 sin(a/2) and a smallest angle of a: the (2,3,7) tiling's
pi/7 corners bound them by 0.445 and 25.7 degrees. With ``mesh: quad`` each
triangle (of side 2.5 ``edge_length``) is split into three quads
(:mod:`~fabkit.surfaces.tiling.quads`), with shear springs on both diagonals
and bending springs two cells apart; ``face_tile`` and the labels then follow
the faces, two triangles per quad (all first halves, then all second halves).

Besides the common figures, ``info`` holds ``tile_counts`` (tiles per type),
``n_tiles``, ``tile_edge_length``, ``face_tile`` (the tile index of each face,
a list of m ints), ``tile_edges`` (the mesh edges that lie on tile edges, a
list of sorted ``[i, j]`` vertex pairs: the lines to emboss), ``tile_corners``
(the vertices at tile corners) and ``tile_edge_paths`` (each tile edge once,
as the list of its vertices from corner to corner: the struts of a wire
model).
"""

from __future__ import annotations

from functools import lru_cache
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from fabkit.surfaces._common import CommonSection

KIND = "tiling"
#: faces the automatic edge length aims at, at most
TARGET_FACES = 40_000
#: the automatic edge length is at most the shortest tile edge over this
MIN_SEGMENTS = 8
#: layers of tiles when neither radius nor depth is given (curvature -1 and 0)
DEFAULT_DEPTH = 4


class Section(CommonSection):
    """Recipe section of ``surface: {kind: tiling}``."""

    kind: Literal["tiling"] = Field(default="tiling", description="a patch of a tiling (soccer ball, (2,3,7) triangles, ...)")
    pattern: str = Field(
        default="soccer",
        description="'soccer' (hexagons with heptagons / hexagons / pentagons for curvature -1 / 0 / +1) "
        "or 'p,q,r', the triangle tiling of angles pi/p, pi/q, pi/r (e.g. '2,3,7')",
    )
    radius: float | None = Field(
        default=None, gt=0, description="keep the tiles whose centre lies within this distance of the centre (intrinsic units)"
    )
    depth: int | None = Field(
        default=None,
        ge=1,
        description=f"keep this many layers of tiles about the centre (1: the tiles at the centre); "
        f"with neither radius nor depth: {DEFAULT_DEPTH} layers, or the whole sphere for curvature +1",
    )
    centre: str | None = Field(
        default=None,
        description="the point the patch is centred on, at the model's origin: for soccer 'ngon' (the heptagon / "
        "pentagon / 6-fold hexagon; default), 'hexagon', 'vertex' or 'edge' (midpoint of a hexagon-hexagon edge); "
        "for p,q,r 'vertex_r' (the pi/r corner; default), 'vertex_q', 'vertex_p' or 'triangle' (a triangle's centre)",
    )
    tile_edge: float | None = Field(
        default=None,
        gt=0,
        description="curvature 0 only, where the tiling has no natural size: the tile edge (soccer, default 0.3344 "
        "like the hyperbolic ball) or the longest triangle side (p,q,r; default 0.62067 like (2,3,7)), intrinsic units",
    )
    edge_length: float | None = Field(
        default=None,
        gt=0,
        description=f"target edge length of the mesh, intrinsic units; null: the shortest tile edge / {MIN_SEGMENTS}, "
        f"or longer to stay under {TARGET_FACES:,} faces",
    )

    @field_validator("pattern")
    @classmethod
    def _known_pattern(cls, v: str) -> str:
        from fabkit.surfaces.tiling.patterns import PATTERNS, parse_triangle

        if v not in PATTERNS and parse_triangle(v) is None:
            raise ValueError(f"expected one of {sorted(PATTERNS)} or 'p,q,r' with integers >= 2, such as '2,3,7'")
        return v

    @model_validator(mode="after")
    def _consistent(self):
        from fabkit.surfaces.tiling.group import curvature_of
        from fabkit.surfaces.tiling.patterns import parse_triangle

        if self.radius is not None and self.depth is not None:
            raise ValueError(f"give radius or depth, not both (radius {self.radius}, depth {self.depth})")
        pqr = parse_triangle(self.pattern)
        if pqr is not None and curvature_of(*pqr) != self.curvature:
            k = curvature_of(*pqr)
            raise ValueError(f"the ({self.pattern}) triangle tiling has curvature {k}, not {self.curvature}; set curvature: {k}")
        if self.centre is not None:
            from fabkit.surfaces.tiling.patterns import SOCCER_CENTRES, TRIANGLE_CENTRES

            allowed = TRIANGLE_CENTRES if pqr is not None else SOCCER_CENTRES
            if self.centre not in allowed:
                raise ValueError(f"centre {self.centre!r} is not a point of the {self.pattern} tiling; expected one of {', '.join(allowed)}")
        if self.tile_edge is not None and self.curvature != 0:
            raise ValueError("tile_edge sets the size of a flat tiling only (curvature 0); curved tilings have their own")
        return self


@lru_cache(maxsize=16)
def _patch(pattern: str, curvature: int, tile_edge: float | None, radius: float | None, depth: int | None, centre: str | None):
    from fabkit.surfaces.tiling.patches import build_patch
    from fabkit.surfaces.tiling.patterns import build_pattern

    pat = build_pattern(pattern, curvature, tile_edge)
    if radius is None and depth is None and curvature != 1:
        depth = DEFAULT_DEPTH
    if curvature == 1 and radius is not None and radius >= np.pi:
        radius = None
    return build_patch(pat, radius=radius, depth=depth, centre=centre)


def patch(section: Section):
    """The :class:`~fabkit.surfaces.tiling.patches.Patch` of tiles the section asks for (cached).

    Raises
    ------
    RecipeError
        The region holds no tile, or more than the group enumeration allows.
    """
    from fabkit.errors import RecipeError

    try:
        return _patch(section.pattern, int(section.curvature), section.tile_edge, section.radius, section.depth, section.centre)
    except ValueError as exc:
        key = "surface.radius" if section.radius is not None else "surface.depth"
        raise RecipeError("recipe", key, str(exc)) from None


def exact_area(section: Section) -> float:
    """Exact area of the patch: the tiles' areas by Gauss–Bonnet, summed (intrinsic units squared)."""
    return float(patch(section).area)


def _shortest_tile_edge(p) -> float:
    space = p.pattern.space
    return float(min(np.min(space.distance(t.corners, np.roll(t.corners, -1, axis=0))) for t in p.pattern.types))


def _faces_for(section: Section, h: float) -> float:
    """About how many faces the patch gets at edge length ``h`` (quads: 6 faces per triangle of side 2.5 h)."""
    from fabkit.hyperbolic import equilateral_triangle_area

    area = patch(section).area
    if section.mesh == "quad":
        from fabkit.surfaces.tiling.quads import TRIANGLE_PER_QUAD

        return 6.0 * area / float(equilateral_triangle_area(TRIANGLE_PER_QUAD * h, section.curvature))
    return area / float(equilateral_triangle_area(h, section.curvature))


def effective_edge_length(section: Section) -> float:
    """The mesh's target edge length: ``edge_length``, or the automatic one (see the key's description)."""
    if section.edge_length is not None:
        return float(section.edge_length)
    h = _shortest_tile_edge(patch(section)) / MIN_SEGMENTS
    while _faces_for(section, h) > TARGET_FACES:
        h *= 1.05
    return h


def estimate_faces(section: Section) -> int:
    """Faces the mesh will have, about: the patch's area over an equilateral triangle's of the edge length."""
    return int(round(_faces_for(section, effective_edge_length(section))))


def _pole_rotation(points: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, int]:
    """Rotation of the unit sphere taking the centroid of the face nearest (0, 0, -1) there."""
    c = points[faces].sum(axis=1)
    c /= np.linalg.norm(c, axis=1)[:, None]
    f = int(np.argmin(c[:, 2]))
    a, b = c[f], np.array([0.0, 0.0, -1.0])
    v = np.cross(a, b)
    s, co = np.linalg.norm(v), float(a @ b)
    if s < 1e-15:
        return np.eye(3), f
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx * ((1 - co) / s**2), f


def generate(section: Section, base_dir=None):
    """Mesh the patch.

    Parameters
    ----------
    section : Section
    base_dir : ignored (the signature of every kind)

    Returns
    -------
    IntrinsicMesh
        ``face_labels`` the tile type (``label_names`` the types' names),
        ``info`` as in the module docstring.
    """
    from fabkit.surfaces.tiling.mesh import mesh_patch

    p = patch(section)
    h = effective_edge_length(section)
    quad = section.mesh == "quad"
    if quad:
        from fabkit.surfaces.tiling.quads import TRIANGLE_PER_QUAD, quad_bends, split_into_quads

        pm = mesh_patch(p, TRIANGLE_PER_QUAD * h)
        points, quads, pm = split_into_quads(p.pattern.space, pm)
    else:
        pm = mesh_patch(p, h)
        points = pm.points
    space = p.pattern.space
    pole_face = None
    if p.closed:
        R, pole_face = _pole_rotation(points, quads[:, :3] if quad else pm.faces)
        points = points @ R.T
    uv = space.to_model(points)
    z = uv[:, 0] + 1j * uv[:, 1]
    names = [t.name for t in p.pattern.types]
    face_tile = np.concatenate([pm.face_tile, pm.face_tile]) if quad else pm.face_tile
    extra = {
        "kind": KIND,
        "pattern": section.pattern,
        "pattern_name": p.pattern.description,
        "tile_counts": p.counts(),
        "n_tiles": int(len(p.tile_type)),
        "tile_edge_length": p.pattern.edge_length,
        "tile_euler_characteristic": p.euler_characteristic,
        "closed": bool(p.closed),
        "pole_face": pole_face,
        "face_tile": face_tile.tolist(),
        "tile_edges": pm.tile_edge_segments.tolist(),
        "tile_corners": pm.tile_corners.tolist(),
        "tile_edge_paths": [q.tolist() for q in pm.tile_edge_paths],
    }
    common = dict(model=space.model, curvature=space.K, edge_length=h, area=p.area, boundary_length=p.boundary_length, extra_info=extra)
    if quad:
        from fabkit.surfaces._common import finish_quads

        mesh = finish_quads(z, quads, quad_bends(quads), **common)
        mesh.face_labels = np.concatenate([pm.face_type, pm.face_type]).astype(np.int32)
        mesh.label_names = names
        own_faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    else:
        from fabkit.surfaces._common import finish

        mesh = finish(z, pm.faces, face_labels=pm.face_type, label_names=names, **common)
        own_faces = pm.faces
    if pole_face is not None:
        # finish() turned every face counter-clockwise in uv; on the whole sphere
        # the faces next to the pole of projection cannot all be, so keep the
        # orientation of the construction: counter-clockwise seen from outside
        mesh.faces = np.ascontiguousarray(own_faces, dtype=np.int64)
    return mesh
