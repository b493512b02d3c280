"""The tilings of the ``tiling`` surface kind, as prototype tiles and the group that moves them.

A pattern is a registry entry: a function of (space, pattern arguments) that
returns a :class:`Pattern`, i.e. the (p, q, r) triangle group of
:mod:`~fabkit.surfaces.tiling.group` and, per tile type, one prototype tile
(a convex geodesic polygon, counter-clockwise) with its exact area.

* ``"p,q,r"``: the triangle tiling itself. Tile types are the two classes of
  triangles (images of the fundamental one by an even or an odd number of
  reflections), the classic two-colouring of the (2,3,7) picture. Area of a
  triangle: pi (1 - 1/p - 1/q - 1/r) for curvature -1, pi (1/p + 1/q + 1/r - 1)
  for +1 (Gauss-Bonnet).
* ``soccer``: the truncation of the triangle tiling {3, n}, n = 7, 6, 5 for
  curvature -1, 0, +1, with regular faces (Wythoff construction in the
  (2, 3, n) group): hexagons and heptagons (the hyperbolic soccer ball, vertex
  figure 7.6.6; edge 0.33440), hexagons alone in the plane (6.6.6; those
  centred on the 6-fold points keep their own label so that the two-colour
  pattern of the ball carries over), and the truncated icosahedron on the
  unit sphere (5.6.6: 12 pentagons, 20 hexagons; edge 0.40634 rad). The vertex
  ``W`` lies on the side ``RP`` at the distance ``x`` from the n-gon's centre
  ``R`` for which the n-gon's edge ``2 arsinh(sinh x sin(pi/n))`` equals the
  hexagon-hexagon edge ``2 (|RP| - x)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from fabkit.surfaces.tiling.group import curvature_of, fundamental_triangle, triangle_sides
from fabkit.surfaces.tiling.space import Space

#: the soccer ball's n-gon per curvature
SOCCER_N = {-1: 7, 0: 6, 1: 5}
_POLYGON_NAMES = {3: "triangle", 4: "square", 5: "pentagon", 6: "hexagon", 7: "heptagon", 8: "octagon"}


@dataclass
class TileType:
    """One kind of tile.

    Attributes
    ----------
    name : str, the label name of its faces
    corners : (n, 3) float64, the prototype's vertices, counter-clockwise
    centre : (3,) float64, the prototype's centre (a point of the tile)
    area : float, exact area (intrinsic units squared)
    """

    name: str
    corners: np.ndarray
    centre: np.ndarray
    area: float


@dataclass
class Pattern:
    """A tiling: its group, its tile types, and where each type's copies come from.

    Attributes
    ----------
    space : Space
    triangle : (3, 3) float64, the fundamental triangle ``P, Q, R`` (rows)
    types : list of TileType
    per_triangle : list of (type index, (3, 3) matrix h)
        Each group element ``g`` contributes the tiles ``g @ h @ types[i]``
        (duplicates, from the several triangles a tile covers, are merged).
    edge_length : float or None
        The common length of all tile edges when there is one.
    description : str
    centres : dict of name -> (3,) float64
        Points a patch may be centred on (the first is the default).
    by_parity : bool
        Tile type 0 for the images by an even number of reflections, 1 for odd
        (instead of the type of ``per_triangle``).
    """

    space: Space
    triangle: np.ndarray
    types: list[TileType]
    per_triangle: list[tuple[int, np.ndarray]]
    edge_length: float | None
    description: str
    centres: dict
    by_parity: bool = False


#: the centres a patch of each pattern family may have, the default first
SOCCER_CENTRES = ("ngon", "hexagon", "vertex", "edge")
TRIANGLE_CENTRES = ("vertex_r", "vertex_q", "vertex_p", "triangle")


def _polygon_name(n: int) -> str:
    return _POLYGON_NAMES.get(n, f"{n}-gon")


def regular_polygon_angle(K: int, n: int, edge: float) -> float:
    """Interior angle of the regular n-gon of side ``edge`` in curvature ``K``.

    ``cos(pi/n) = cosh(edge/2) sin(angle/2)`` (K = -1; ``cos(edge/2)`` for +1);
    ``(n - 2) pi / n`` for K = 0.
    """
    if K == 0:
        return (n - 2) * np.pi / n
    c = np.cosh(edge / 2) if K < 0 else np.cos(edge / 2)
    return float(2.0 * np.arcsin(np.cos(np.pi / n) / c))


def regular_polygon_area(K: int, n: int, edge: float) -> float:
    """Area of the regular n-gon of side ``edge``: Gauss-Bonnet for K = +-1, ``n e^2 / (4 tan(pi/n))`` for 0."""
    if K == 0:
        return n * edge**2 / (4.0 * np.tan(np.pi / n))
    defect = (n - 2) * np.pi - n * regular_polygon_angle(K, n, edge)
    return float(defect if K < 0 else -defect)


def soccer_geometry(K: int, flat_edge: float = 0.3344) -> tuple[int, float, float]:
    """``(n, x, edge)``: the n-gon, the distance of the tiling's vertex from the n-gon's centre, the edge."""
    n = SOCCER_N[K]
    if K == 0:
        return n, flat_edge, flat_edge  # regular hexagons: circumradius = edge
    _, b, _ = triangle_sides(K, 2, 3, n)
    f = np.sinh if K < 0 else np.sin
    finv = np.arcsinh if K < 0 else np.arcsin
    lo, hi = 0.0, b  # f(b - x) - f(x) sin(pi/n) falls from + to - on [0, b]: bisect
    for _ in range(200):
        x = 0.5 * (lo + hi)
        if f(b - x) - f(x) * np.sin(np.pi / n) > 0:
            lo = x
        else:
            hi = x
        if hi - lo < 1e-16:
            break
    x = 0.5 * (lo + hi)
    return n, float(x), float(2.0 * finv(f(x) * np.sin(np.pi / n)))


def triangle_pattern(space: Space, p: int, q: int, r: int, flat_scale: float | None = None) -> Pattern:
    """The (p, q, r) triangle tiling; ``flat_scale`` (K = 0) is its longest side (default 0.62067)."""
    if curvature_of(p, q, r) != space.K:
        want = {-1: "1/p + 1/q + 1/r < 1", 0: "1/p + 1/q + 1/r = 1", 1: "1/p + 1/q + 1/r > 1"}[space.K]
        raise ValueError(f"the ({p},{q},{r}) triangle does not exist in curvature {space.K}: it needs {want}")
    b = 1.0
    if space.K == 0:
        sides = np.sin(np.pi / np.array([p, q, r]))
        b = (0.62067 if flat_scale is None else flat_scale) * sides[1] / sides.max()
    tri = fundamental_triangle(space, p, q, r, b)
    if space.K == 0:
        a, b, _ = triangle_sides(0, p, q, r, b)
        area = 0.5 * a * b * np.sin(np.pi / r)
    else:
        area = abs(np.pi * (1.0 - 1.0 / p - 1.0 / q - 1.0 / r))
    centre = tri.sum(axis=0)
    centre = centre / centre[2] if space.K == 0 else centre / np.sqrt(abs(space.dot(centre, centre)))
    even = TileType("triangle_even", tri.copy(), centre, float(area))
    odd = TileType("triangle_odd", tri.copy(), centre, float(area))
    sides = triangle_sides(space.K, p, q, r, b)
    return Pattern(
        space,
        tri,
        [even, odd],
        [(0, np.eye(3))],  # the odd class is told apart by the sign of det g
        sides[0] if len(set(np.round(sides, 12))) == 1 else None,
        f"({p},{q},{r}) triangle tiling",
        dict(zip(TRIANGLE_CENTRES, (tri[2], tri[1], tri[0], centre))),
        by_parity=True,
    )


def soccer_pattern(space: Space, flat_edge: float | None = None) -> Pattern:
    """The truncated {3, n} tiling with regular faces (see the module docstring)."""
    K = space.K
    n, x, edge = soccer_geometry(K, 0.3344 if flat_edge is None else flat_edge)
    b = 1.5 * edge if K == 0 else 1.0  # flat: |RP| = x + edge / 2 with x = edge
    tri = fundamental_triangle(space, 2, 3, n, b)
    P, Q, R = tri
    W = space.polar(x, 0.0)
    ngon = np.stack([space.rotation(2 * np.pi * k / n) @ W for k in range(n)])
    # the hexagon about Q: the orbit of W under the dihedral group of Q
    s1 = space.reflection(R, Q)
    s2 = space.reflection(P, Q)
    words = [np.eye(3), s1, s2, s1 @ s2, s2 @ s1, s1 @ s2 @ s1]
    hexa = np.stack([w @ W for w in words])
    toq = space.to_origin(Q)
    local = space.chart(hexa @ toq.T)
    hexa = hexa[np.argsort(np.arctan2(local[:, 1], local[:, 0]))]
    hex_area = regular_polygon_area(K, 6, edge)
    ngon_area = regular_polygon_area(K, n, edge)
    ngon_name = _polygon_name(n) if n != 6 else "hexagon_6fold"
    types = [TileType("hexagon", hexa, Q.copy(), hex_area), TileType(ngon_name, ngon, R.copy(), ngon_area)]
    name = {-1: "truncated order-7 triangular tiling (hexagons and heptagons)", 0: "hexagonal tiling", 1: "truncated icosahedron"}[K]
    centres = dict(zip(SOCCER_CENTRES, (R.copy(), Q.copy(), W, P.copy())))  # P: midpoint of a hexagon-hexagon edge
    return Pattern(space, tri, types, [(0, np.eye(3)), (1, np.eye(3))], edge, name, centres)


def parse_triangle(pattern: str) -> tuple[int, int, int] | None:
    """``"2,3,7"`` -> (2, 3, 7); None if the text is not three integers >= 2."""
    parts = [s.strip() for s in pattern.split(",")]
    if len(parts) != 3 or not all(s.isdigit() for s in parts):
        return None
    p, q, r = (int(s) for s in parts)
    if min(p, q, r) < 2:
        return None
    return p, q, r


#: named patterns: name -> builder(space, tile_edge)
PATTERNS: dict[str, Callable[[Space, float | None], Pattern]] = {
    "soccer": soccer_pattern,
}


def build_pattern(name: str, K: int, tile_edge: float | None = None) -> Pattern:
    """The pattern ``name`` (a key of :data:`PATTERNS` or ``"p,q,r"``) in curvature ``K``."""
    space = Space(K)
    if name in PATTERNS:
        return PATTERNS[name](space, tile_edge)
    pqr = parse_triangle(name)
    if pqr is None:
        raise ValueError(f"unknown pattern {name!r}; expected one of {sorted(PATTERNS)} or 'p,q,r' such as '2,3,7'")
    return triangle_pattern(space, *pqr, flat_scale=tile_edge)
