"""Intrinsic geometry the embed stage needs: distances, geodesic polar coordinates, boundary loops.

The surface stage gives exact spring lengths; the embedding also needs, for
the repulsion and the start, the intrinsic distance between arbitrary pairs of
vertices and geodesic polar coordinates about a point. Both come from lifting
the model coordinates to the ambient quadric of the plane of constant
curvature (hyperboloid, plane, unit sphere), where distances and the log map
have closed forms.

Conventions
-----------
* ``poincare_disk``: ``uv`` in the unit disk, curvature -1.
* ``upper_half_plane``: ``uv = (x, y)``, ``y > 0``, curvature -1; mapped to the
  disk by the Cayley transform ``w = (z - i) / (z + i)``.
* ``euclidean_plane``: curvature 0.
* ``sphere_stereographic``: stereographic coordinates of the unit sphere,
  ``uv = 0`` at the pole ``(0, 0, 1)``, curvature +1.
"""

from __future__ import annotations

import numpy as np

#: Minkowski signature of the hyperboloid model: <x, y> = x1 y1 + x2 y2 - x3 y3.
_MINK = np.array([1.0, 1.0, -1.0])


def to_disk(uv: np.ndarray, model: str) -> np.ndarray:
    """Poincaré-disk coordinates of hyperbolic points.

    Parameters
    ----------
    uv : (n, 2) float64
        Coordinates in ``model`` (``poincare_disk`` or ``upper_half_plane``).
    model : str

    Returns
    -------
    (n, 2) float64, inside the unit disk.
    """
    uv = np.asarray(uv, dtype=np.float64)
    if model == "poincare_disk":
        return uv
    if model == "upper_half_plane":
        z = uv[:, 0] + 1j * uv[:, 1]
        w = (z - 1j) / (z + 1j)
        return np.column_stack([w.real, w.imag])
    raise ValueError(f"model {model!r} is not a model of the hyperbolic plane")


def ambient(uv: np.ndarray, model: str) -> np.ndarray:
    """Lift model coordinates to the ambient quadric of the constant-curvature plane.

    Returns
    -------
    (n, 3) float64
        Hyperboloid points (``<p, p> = -1``, ``p3 > 0``) for the hyperbolic
        models, ``(u, v, 0)`` for the Euclidean plane, unit-sphere points for
        the stereographic model.
    """
    uv = np.asarray(uv, dtype=np.float64)
    if model in ("poincare_disk", "upper_half_plane"):
        w = to_disk(uv, model)
        s = np.einsum("ij,ij->i", w, w)
        return np.column_stack([2 * w[:, 0], 2 * w[:, 1], 1 + s]) / (1 - s)[:, None]
    if model == "euclidean_plane":
        return np.column_stack([uv, np.zeros(len(uv))])
    if model == "sphere_stereographic":
        s = np.einsum("ij,ij->i", uv, uv)
        return np.column_stack([2 * uv[:, 0], 2 * uv[:, 1], 1 - s]) / (1 + s)[:, None]
    raise ValueError(f"unknown model {model!r}; expected one of poincare_disk, upper_half_plane, euclidean_plane, sphere_stereographic")


def curvature_of(model: str) -> float:
    """Curvature (-1, 0, +1) of the plane a model represents."""
    return {"poincare_disk": -1.0, "upper_half_plane": -1.0, "euclidean_plane": 0.0, "sphere_stereographic": 1.0}[model]


def _ambient_distance(p: np.ndarray, q: np.ndarray, curvature: float) -> np.ndarray:
    if curvature < 0:
        c = -np.einsum("ij,ij->i", p * _MINK, q)
        return np.arccosh(np.maximum(c, 1.0))
    if curvature > 0:
        c = np.einsum("ij,ij->i", p, q)
        return np.arccos(np.clip(c, -1.0, 1.0))
    return np.linalg.norm(p - q, axis=1)


def shift_by_period(uv: np.ndarray, period: dict | None, k: int) -> np.ndarray:
    """Apply the quotient's period ``k`` times (translation in x, or dilation about 0)."""
    if period is None or k == 0:
        return uv
    out = np.array(uv, dtype=np.float64, copy=True)
    if period["type"] == "translation_x":
        out[:, 0] += k * float(period["value"])
    elif period["type"] == "dilation":
        out *= float(period["value"]) ** k
    else:
        raise ValueError(f"unknown period type {period['type']!r}; expected translation_x or dilation")
    return out


def distance(uv_a: np.ndarray, uv_b: np.ndarray, model: str, period: dict | None = None) -> np.ndarray:
    """Intrinsic distance between paired points, in hyperbolic units.

    On a quotient surface the shortest of the distances to the images of
    ``uv_b`` shifted by -1, 0, +1 periods is returned (exact for points less
    than one period apart, which is all the embed stage asks).

    Parameters
    ----------
    uv_a, uv_b : (k, 2) float64
    model : str
    period : dict or None

    Returns
    -------
    (k,) float64
    """
    curv = curvature_of(model)
    pa = ambient(uv_a, model)
    best = _ambient_distance(pa, ambient(uv_b, model), curv)
    if period is not None:
        for k in (-1, 1):
            best = np.minimum(best, _ambient_distance(pa, ambient(shift_by_period(uv_b, period, k), model), curv))
    return best


def log_map(uv: np.ndarray, centre_uv: np.ndarray, model: str) -> tuple[np.ndarray, np.ndarray]:
    """Geodesic polar coordinates about a point.

    Parameters
    ----------
    uv : (n, 2) float64
        Points in ``model``.
    centre_uv : (2,) float64
    model : str

    Returns
    -------
    r : (n,) float64, hyperbolic units
        Intrinsic distance from the centre.
    theta : (n,) float64, radians
        Angle of the initial direction of the geodesic from the centre,
        counter-clockwise in the model's orientation.
    """
    p = ambient(uv, model)
    c = ambient(np.asarray(centre_uv, dtype=np.float64).reshape(1, 2), model)[0]
    curv = curvature_of(model)
    if curv < 0:
        dot = lambda a, b: np.sum(a * _MINK * b, axis=-1)  # noqa: E731
        sign = 1.0
    else:
        dot = lambda a, b: np.sum(a * b, axis=-1)  # noqa: E731
        sign = -1.0
    if curv == 0:
        d = p - c
        return np.hypot(d[:, 0], d[:, 1]), np.arctan2(d[:, 1], d[:, 0])
    # Tangent frame at c, from the ambient x and y axes, Gram-Schmidt in the quadric's metric.
    e1 = np.array([1.0, 0.0, 0.0]) + sign * dot(np.array([1.0, 0.0, 0.0]), c) * c
    e1 /= np.sqrt(dot(e1, e1))
    e2 = np.array([0.0, 1.0, 0.0]) + sign * dot(np.array([0.0, 1.0, 0.0]), c) * c
    e2 -= dot(e2, e1) * e1
    e2 /= np.sqrt(dot(e2, e2))
    r = _ambient_distance(p, np.broadcast_to(c, p.shape), curv)
    # Tangent component of p at c (the direction of the geodesic c -> p).
    v = p + sign * dot(p, c)[:, None] * c[None, :]
    return r, np.arctan2(dot(v, e2), dot(v, e1))


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Boundary loops of a triangle mesh, each as vertex indices in order.

    Parameters
    ----------
    faces : (m, 3) int64, consistently oriented

    Returns
    -------
    list of (b,) int64 arrays, one per loop, in order of their first vertex.
    """
    f = np.asarray(faces, dtype=np.int64)
    half = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(f.max()) + 1 if len(f) else 0
    key = half[:, 0] * n + half[:, 1]
    rkey = half[:, 1] * n + half[:, 0]
    boundary = half[~np.isin(key, rkey)]
    if len(boundary) == 0:
        return []
    nxt = dict(zip(boundary[:, 0].tolist(), boundary[:, 1].tolist()))
    loops = []
    seen: set[int] = set()
    for start in sorted(nxt):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        v = nxt[start]
        while v != start and v not in seen:
            loop.append(v)
            seen.add(v)
            v = nxt.get(v, start)
        loops.append(np.array(loop, dtype=np.int64))
    return loops


def graph_distance(n: int, edges: np.ndarray, lengths: np.ndarray, sources: np.ndarray) -> np.ndarray:
    """Shortest-path distance along mesh edges from a set of source vertices.

    Parameters
    ----------
    n : int
        Number of vertices.
    edges : (e, 2) int64
    lengths : (e,) float64, hyperbolic units
    sources : (s,) int64

    Returns
    -------
    (n,) float64; ``inf`` for vertices not connected to a source.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    g = coo_matrix((lengths, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    return dijkstra(g, directed=False, indices=np.asarray(sources, dtype=np.int64), min_only=True)


class PairTable:
    """Values of unordered vertex pairs, looked up by the key ``min(a, b) * n + max(a, b)``.

    Parameters
    ----------
    n : int
        Number of vertices.
    a, b : (k,) int64
    values : (k,) float64
        Of the pairs (a, b); of a pair given twice, the first is kept.
    """

    def __init__(self, n: int, a: np.ndarray, b: np.ndarray, values: np.ndarray):
        self.n = int(n)
        key = self._key(np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64))
        order = np.argsort(key, kind="stable")
        key, values = key[order], np.asarray(values, dtype=np.float64)[order]
        first = np.ones(len(key), dtype=bool)
        first[1:] = key[1:] != key[:-1]
        self.keys, self.values = key[first], values[first]

    def _key(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.minimum(a, b) * self.n + np.maximum(a, b)

    def __call__(self, a: np.ndarray, b: np.ndarray, missing: float = np.inf) -> np.ndarray:
        """(k,) values of the pairs (a, b); ``missing`` where a pair is not in the table."""
        key = self._key(np.asarray(a, dtype=np.int64), np.asarray(b, dtype=np.int64))
        if not len(self.keys):
            return np.full(len(key), missing)
        pos = np.minimum(np.searchsorted(self.keys, key), len(self.keys) - 1)
        return np.where(self.keys[pos] == key, self.values[pos], missing)


class SurfaceDistance:
    """Distances measured on the mesh itself: shortest paths along its springs, for a ``uv`` that is only a picture.

    A user's mesh with its lengths from the file (``surface.lengths: file``)
    draws its vertices anywhere: the model's distance between two of them is
    not the surface's, and a repulsion that took it for the surface's would
    hold neighbours apart (a picture drawn larger than the surface) or let
    far parts cross (drawn smaller). The springs (edges and bending
    diagonals, at their exact lengths) give the surface's own: paths along
    them measure a regular mesh's geodesic distances about 1 % long (median),
    under 10 % at most.

    Pairs farther apart than ``reach`` are not kept and measure ``inf``;
    :meth:`extend` widens the reach. Every spring's own pair measures its
    length, however long.

    Parameters
    ----------
    n : int
    springs : (s, 2) int64
    rest : (s,) float64
        The springs' intrinsic lengths.
    reach : float
    """

    #: sources per shortest-path call (each returns a dense row of n distances)
    CHUNK = 512

    def __init__(self, n: int, springs: np.ndarray, rest: np.ndarray, reach: float):
        from scipy.sparse import coo_matrix

        self.n = int(n)
        self.springs = np.asarray(springs, dtype=np.int64)
        self.rest = np.asarray(rest, dtype=np.float64)
        self.graph = coo_matrix((self.rest, (self.springs[:, 0], self.springs[:, 1])), shape=(self.n, self.n)).tocsr()
        self.reach = 0.0
        self.extend(reach)

    def extend(self, reach: float) -> None:
        """Keep every pair up to ``reach`` apart (the paths are found again, half as far again, when it grows)."""
        from scipy.sparse.csgraph import dijkstra

        if reach <= self.reach:
            return
        reach = max(float(reach), 1.5 * self.reach)
        n = self.n
        # a spring's own length first, then the path's: the table keeps the first of each pair
        firsts, seconds, values = [self.springs[:, 0]], [self.springs[:, 1]], [self.rest]
        for first in range(0, n, self.CHUNK):
            rows = np.arange(first, min(n, first + self.CHUNK))
            d = dijkstra(self.graph, directed=False, indices=rows, limit=reach)
            r, c = np.nonzero(np.isfinite(d))
            keep = rows[r] < c
            firsts.append(rows[r[keep]])
            seconds.append(c[keep])
            values.append(d[r[keep], c[keep]])
        self.table = PairTable(n, np.concatenate(firsts), np.concatenate(seconds), np.concatenate(values))
        self.reach = reach

    def __call__(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(k,) distances of the pairs (a, b); ``inf`` beyond the reach, 0 for a vertex and itself."""
        out = self.table(a, b)
        out[np.asarray(a) == np.asarray(b)] = 0.0
        return out
