"""Clearance: how close parts of a surface come that are far apart on the surface.

Two vertices count as *far apart* when the shortest path between them along
the mesh's edges is longer than both ``geodesic_edges`` median edge lengths
and twice their distance in space. The second condition keeps neighbours on
a smooth sheet (where the path is about as long as the straight line) out,
whatever the wall; the first keeps the vertices of one small crease out.
The clearance is the smallest distance in space between far-apart vertices.

Candidates come from a k-d tree: the vertices inside the two balls of
diameter ``search`` tangent to the surface at each vertex (two sheets meet
their closest along the normal, and a sheet curving less than the balls
stays outside its own). Only they are tested with a Dijkstra search along
the edges, limited to the longest path that could still count as near.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Sources per Dijkstra batch (memory: batch x the vertices near them, floats).
_DIJKSTRA_BATCH = 128


@dataclass
class Clearance:
    """The result of :func:`clearance` (all lengths in the unit of the positions, mm in the check stage)."""

    min_distance: float | None  #: smallest distance between far-apart vertices, None if none within search
    pair: tuple[int, int] | None  #: the vertices that realise it
    point: tuple[float, float, float] | None  #: their midpoint
    close_vertices: int  #: vertices with a far-apart vertex closer than ``threshold``
    threshold: float
    search: float
    sources_tested: int
    sources_capped: bool


def _edge_graph(P: np.ndarray, F: np.ndarray):
    from scipy.sparse import coo_matrix

    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    E = np.unique(E, axis=0)
    w = np.linalg.norm(P[E[:, 0]] - P[E[:, 1]], axis=1)
    n = len(P)
    G = coo_matrix((w, (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
    return G, float(np.median(w)) if len(w) else 0.0


def clearance(
    positions: np.ndarray,
    faces: np.ndarray,
    threshold: float,
    *,
    geodesic_edges: int = 8,
    search: float | None = None,
    max_sources: int = 20000,
) -> Clearance:
    """Smallest distance in space between vertices far apart on the surface.

    Parameters
    ----------
    positions : (n, 3) float64
        Vertex positions (mm in the check stage).
    faces : (m, 3) int64
    threshold : float
        Distance below which a far-apart pair is too close (the wall thickness).
    geodesic_edges : int
        A path along the edges must be longer than this many median edge
        lengths (and than twice the distance) for two vertices to be far apart.
    search : float, optional
        Largest distance looked at; default 1.25 ``threshold`` (closer than that, a
        sheet has to bend tighter than search/2 to meet its own search balls).
    max_sources : int
        Most vertices searched from (the closest pairs first).

    Returns
    -------
    Clearance
    """
    from scipy.sparse.csgraph import dijkstra
    from scipy.spatial import cKDTree

    from fabkit.fab.thicken import geometry as geo

    P = np.asarray(positions, np.float64).reshape(-1, 3)
    F = np.asarray(faces, np.int64).reshape(-1, 3)
    search = 1.25 * float(threshold) if search is None else float(search)
    empty = Clearance(None, None, None, 0, float(threshold), search, 0, False)
    if len(F) == 0:
        return empty
    G, edge = _edge_graph(P, F)
    fn, _ = geo.face_normals(P, F)
    vn = geo.vertex_normals(P, F, fn)
    # Candidates: vertices inside the two balls of diameter ``search`` that
    # touch the surface at each vertex, one on either side. A sheet of
    # curvature radius above search/2 stays outside its own balls, so what
    # falls inside is another sheet (or a bend tighter than that).
    tree = cKDTree(P)
    ri = search / 2.0
    parts = []
    for side in (1.0, -1.0):
        hits = tree.query_ball_point(P + side * ri * vn, ri, return_sorted=False)
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if counts.sum():
            src = np.repeat(np.arange(len(P)), counts)
            dst = np.fromiter((x for h in hits for x in h), dtype=np.int64, count=int(counts.sum()))
            parts.append(np.stack([src, dst], axis=1))
    if not parts:
        return empty
    pairs = np.concatenate(parts)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    pairs = np.sort(pairs, axis=1)
    nv = np.int64(len(P))
    key = np.sort(pairs[:, 0] * nv + pairs[:, 1])
    key = key[np.r_[True, key[1:] != key[:-1]]] if len(key) else key
    if len(key) == 0:
        return empty
    i, j = key // nv, key % nv
    d = np.linalg.norm(P[j] - P[i], axis=1)
    order = np.argsort(d, kind="stable")
    i, j, d = i[order], j[order], d[order]
    need = np.maximum(geodesic_edges * edge, 2.0 * d)  # far iff path > need
    limit = float(max(geodesic_edges * edge, 2.0 * search))

    # Sources: the closest pairs' first (when capped), then in space order so
    # that each batch searches a small region.
    by_i = np.argsort(i, kind="stable")
    si = i[by_i]
    first = by_i[np.r_[True, si[1:] != si[:-1]]]  # each vertex's closest pair
    sources = i[np.sort(first)]
    capped = len(sources) > max_sources
    sources = sources[:max_sources]
    cell = np.floor((P[sources] - P.min(axis=0)) / max(limit, 1e-12)).astype(np.int64)
    sources = sources[np.lexsort((cell[:, 2], cell[:, 1], cell[:, 0]))]
    rank = np.full(len(P), len(sources), np.int64)
    rank[sources] = np.arange(len(sources))
    by_rank = np.argsort(rank[i], kind="stable")  # pairs grouped by their source's batch
    sorted_rank = rank[i][by_rank]
    far = np.zeros(len(i), bool)
    best = None
    lut = np.full(len(P), -1, np.int64)
    for s in range(0, len(sources), _DIJKSTRA_BATCH):
        chunk = sources[s : s + _DIJKSTRA_BATCH]
        sel = by_rank[np.searchsorted(sorted_rank, s) : np.searchsorted(sorted_rank, s + len(chunk))]
        if best is not None:
            sel = sel[d[sel] < max(best, threshold)]
        if len(sel) == 0:
            continue
        # A path no longer than lim stays within lim of its source in space:
        # search only the vertices in the chunk's box grown by lim.
        lim = float(need[sel].max())
        lo_box = P[chunk].min(axis=0) - lim
        hi_box = P[chunk].max(axis=0) + lim
        sub = np.flatnonzero(np.all((P >= lo_box) & (P <= hi_box), axis=1))
        lut[sub] = np.arange(len(sub))
        dist = dijkstra(G[sub][:, sub], directed=False, indices=lut[chunk], limit=lim)
        path = dist[rank[i[sel]] - s, lut[j[sel]]]
        lut[sub] = -1
        far[sel] = path > need[sel]
        hits = sel[far[sel]]
        if len(hits):
            k = hits[np.argmin(d[hits])]
            best = float(d[k]) if best is None else min(best, float(d[k]))
    if best is None:
        return Clearance(None, None, None, 0, float(threshold), search, len(sources), capped)
    k = int(np.flatnonzero(far & (d == best))[0])
    close = far & (d < threshold)
    close_vertices = len(np.unique(np.concatenate([i[close], j[close]])))
    mid = 0.5 * (P[i[k]] + P[j[k]])
    return Clearance(
        float(best),
        (int(i[k]), int(j[k])),
        (float(mid[0]), float(mid[1]), float(mid[2])),
        int(close_vertices),
        float(threshold),
        search,
        len(sources),
        capped,
    )
