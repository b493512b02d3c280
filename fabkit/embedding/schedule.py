"""The growth schedule: embed a small core, then add the surface ring by ring.

The intrinsic distance from a source (the centre vertex, the inner boundary,
or the pinned vertices) orders the vertices. The core (distance <= ``core``)
is laid flat in geodesic polar coordinates and relaxed; then each ring of
width ``ring_width`` is added: its vertices, layer by layer along the edges,
are extrapolated outward from their placed neighbours (along the surface's
outward direction there), and the band of the last ``window`` units of
distance is relaxed with the others held. The outer rim of the hyperbolic disk
is then never compressed: every ring starts almost isometric, and its ruffles
form at the scale the surface wants, on top of the ones already there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

#: relax(x, placed (n,) bool, free (f,) int64, final: bool) -> SolveResult
Relax = Callable[..., object]


@dataclass
class Growth:
    """Geometry of the schedule, hyperbolic units."""

    ring_width: float = 0.1
    window: float = 0.6
    core: float = 0.5


def _directed(edges: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    src = np.concatenate([edges[:, 0], edges[:, 1]])
    dst = np.concatenate([edges[:, 1], edges[:, 0]])
    return src, dst, np.concatenate([lengths, lengths])


def outward_directions(x: np.ndarray, dist: np.ndarray, placed: np.ndarray, src, dst) -> np.ndarray:
    """Unit outward direction at every placed vertex: away from its placed neighbours nearer the source.

    Where a placed vertex has no placed neighbour nearer the source, all its
    placed neighbours are used.

    Returns
    -------
    (n, 3) float64; zero rows where no placed neighbour exists.
    """
    n = len(x)
    both = placed[src] & placed[dst]
    out = np.zeros((n, 3))
    for sel in (both & (dist[dst] < dist[src]), both):
        s, d = src[sel], dst[sel]
        cnt = np.bincount(s, minlength=n).astype(float)
        mean = np.empty((n, 3))
        for c in range(3):
            mean[:, c] = np.bincount(s, weights=x[d, c], minlength=n)
        todo = (cnt > 0) & ~np.any(out != 0, axis=1)
        out[todo] = x[todo] - mean[todo] / cnt[todo, None]
        norm = np.linalg.norm(out, axis=1)
        ok = norm > 0
        out[ok] /= norm[ok, None]
        out[~ok] = 0.0
    return out


class HalfEdges:
    """The faces' directed edges ``(a, b) -> c`` (``c`` opposite, counter-clockwise), searchable by key."""

    def __init__(self, faces: np.ndarray, n: int):
        f = np.asarray(faces, dtype=np.int64)
        self.n = n
        self.a = np.concatenate([f[:, 0], f[:, 1], f[:, 2]])
        self.b = np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
        self.c = np.concatenate([f[:, 2], f[:, 0], f[:, 1]])
        key = self.a * n + self.b
        self.order = np.argsort(key, kind="stable")
        self.sorted_key = key[self.order]

    def opposite(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Vertex opposite the directed edge (a, b), or -1 where (a, b) is not a half-edge."""
        key = a * self.n + b
        pos = np.searchsorted(self.sorted_key, key)
        pos = np.minimum(pos, len(self.sorted_key) - 1)
        hit = self.sorted_key[pos] == key
        return np.where(hit, self.c[self.order[pos]], -1)


def _unfold(x, he: HalfEdges, todo, placed, rest_of):
    """Guesses for unplaced vertices from faces (p, q, v) with p, q placed: unfold across edge pq
    into the plane of the placed face (q, p, r) on its other side, at the exact distances from p and q."""
    a, b, c = he.a, he.b, he.c
    sel = placed[a] & placed[b] & todo[c]
    p, q, v = a[sel], b[sel], c[sel]
    r = he.opposite(q, p)
    ok = r >= 0
    ok[ok] &= placed[r[ok]]
    p, q, v, r = p[ok], q[ok], v[ok], r[ok]
    if len(v) == 0:
        return v, np.zeros((0, 3))
    lp, lq = rest_of(p, v), rest_of(q, v)
    e = x[q] - x[p]
    le = np.linalg.norm(e, axis=1)
    eh = e / np.maximum(le, 1e-300)[:, None]
    w = x[r] - x[p]
    w -= np.einsum("ij,ij->i", w, eh)[:, None] * eh
    wn = np.linalg.norm(w, axis=1)
    good = (le > 0) & (wn > 0)
    wh = w / np.maximum(wn, 1e-300)[:, None]
    along = (lp**2 - lq**2 + le**2) / (2 * np.maximum(le, 1e-300))
    across = np.sqrt(np.maximum(lp**2 - along**2, 0.0))
    guess = x[p] + along[:, None] * eh - across[:, None] * wh
    return v[good], guess[good]


def extrapolate(x: np.ndarray, dist: np.ndarray, placed: np.ndarray, target: np.ndarray, src, dst, length, floor_z=None, he: HalfEdges | None = None, rest_of=None) -> int:
    """Place the ``target`` vertices layer by layer from their placed neighbours (in place).

    A new vertex in a face with two placed vertices p, q goes where the face
    unfolds flat across pq from the placed face on pq's other side, at its
    exact distances from p and q (the mean over such faces). Only when no
    such face exists, the new vertices go to the mean over their placed
    neighbours p of ``x_p + l_vp * outward(p)``.

    Returns
    -------
    int: the number of layers added.
    """
    n = len(x)
    layers = 0
    todo = target & ~placed
    while np.any(todo):
        acc = np.zeros((n, 3))
        cnt = np.zeros(n)
        if he is not None:
            v, guess = _unfold(x, he, todo, placed, rest_of)
            for c in range(3):
                acc[:, c] = np.bincount(v, weights=guess[:, c], minlength=n)
            cnt = np.bincount(v, minlength=n).astype(float)
        # The outward fallback only when no face can be unfolded: a vertex with one placed
        # neighbour waits for the next layer, where its unfolded neighbours place it.
        e = todo[src] & placed[dst]
        if not np.any(cnt > 0) and np.any(e):
            direction = outward_directions(x, dist, placed, src, dst)
            v, p, ell = src[e], dst[e], length[e]
            guess = x[p] + ell[:, None] * direction[p]
            cnt += np.bincount(v, minlength=n)
            for c in range(3):
                acc[:, c] += np.bincount(v, weights=guess[:, c], minlength=n)
        new = cnt > 0
        if not np.any(new):
            break
        x[new] = acc[new] / cnt[new, None]
        if floor_z is not None:
            x[new, 2] = np.maximum(x[new, 2], floor_z)
        placed |= new
        todo &= ~new
        layers += 1
    return layers


def grow(
    x: np.ndarray,
    dist: np.ndarray,
    edges: np.ndarray,
    lengths: np.ndarray,
    faces: np.ndarray,
    rest_of: Callable[[np.ndarray, np.ndarray], np.ndarray],
    relax: Relax,
    movable: np.ndarray,
    growth: Growth = Growth(),
    floor_z: float | None = None,
    out_of_time: Callable[[], bool] = lambda: False,
    on_ring: Callable[[float, int], None] = lambda radius, placed: None,
) -> tuple[np.ndarray, list]:
    """Run the growth schedule.

    Parameters
    ----------
    x : (n, 3) float64
        Start positions; rows of the core (``dist <= growth.core``) are used as
        they are, the others are overwritten.
    dist : (n,) float64, hyperbolic units
        Distance of every vertex from the source.
    edges : (e, 2) int64 and lengths : (e,) float64
        The mesh edges and their intrinsic lengths (the extrapolation's steps).
    faces : (m, 3) int64
    rest_of : callable
        ``rest_of(a, b)``: intrinsic length of the edges (a, b), (k,) int64 each.
    relax : Relax
        ``relax(x, placed, free)`` relaxes the springs among placed vertices,
        moving only ``free``, and returns a SolveResult.
    movable : (n,) bool
        False for pinned vertices.

    Returns
    -------
    x : (n, 3) float64
    results : list of SolveResult, one per relaxation.
    """
    x = np.array(x, dtype=np.float64, copy=True)
    src, dst, length = _directed(edges, lengths)
    he = HalfEdges(faces, len(x))
    finite = np.isfinite(dist)
    placed = finite & (dist <= growth.core)
    results = [relax(x, placed, np.nonzero(placed & movable)[0])]
    radius = growth.core
    top = float(dist[finite].max())
    on_ring(radius, int(placed.sum()))
    while radius < top and not out_of_time():
        radius = min(radius + growth.ring_width, top)
        target = finite & (dist <= radius + 1e-12)
        extrapolate(x, dist, placed, target, src, dst, length, floor_z, he, rest_of)
        free = np.nonzero(placed & movable & (dist > radius - growth.window))[0]
        results.append(relax(x, placed, free))
        on_ring(radius, int(placed.sum()))
    # Vertices out of reach of the source, or left when time ran out: extrapolate them too.
    if not np.all(placed):
        extrapolate(x, np.where(finite, dist, np.inf), placed, np.ones(len(x), bool), src, dst, length, floor_z)
    return x, results
