"""Quad meshes of a tiling: every triangle of the tile mesh split into three quads.

Each triangle ``(v0, v1, v2)`` gets the geodesic midpoints ``m_k`` of its
sides and its centre ``c`` (the normalised sum of its corners); the quads
``(v_k, m_k, c, m_{k-1})`` are counter-clockwise when the triangle is, and
tile the triangle exactly, so the patch, its area and its tile edges (now
chains of half-segments) are unchanged. A triangle of side ``t`` gives quad
sides ``t/2`` and about ``0.29 t`` and angles 60, 90, 120, 90 degrees, so the
triangle mesh is made with ``t = 2.5 * edge_length`` for quad sides near
``edge_length``.

Bending springs, as in a grid two cells apart: for each interior quad side
``(a, b)``, the neighbours of ``a`` across the side in the two quads, and the
same for ``b``.
"""

from __future__ import annotations

import numpy as np

from fabkit.surfaces.tiling.group import _normalise
from fabkit.surfaces.tiling.mesh import PatchMesh
from fabkit.surfaces.tiling.space import Space

#: triangle edge per quad edge
TRIANGLE_PER_QUAD = 2.5


def split_into_quads(space: Space, pm: PatchMesh) -> tuple[np.ndarray, np.ndarray, PatchMesh]:
    """Split the triangle mesh ``pm`` into quads.

    Returns
    -------
    points : (n', 3) float64, ambient: the old points, then the midpoints, then the centres
    quads : (3m, 4) int64, counter-clockwise
    out : PatchMesh
        ``faces`` unused (empty), ``face_type`` / ``face_tile`` per quad,
        ``tile_edge_segments`` and ``tile_edge_paths`` through the midpoints.
    """
    P, F = pm.points, pm.faces
    n, m = len(P), len(F)
    he = np.stack([F, np.roll(F, -1, axis=1)], -1).reshape(-1, 2)
    edges, inv = np.unique(np.sort(he, axis=1), axis=0, return_inverse=True)
    inv = inv.ravel().reshape(m, 3)  # edge of side k (vertex k -> k + 1)
    mids = _normalise(space, P[edges[:, 0]] + P[edges[:, 1]]) if space.K else 0.5 * (P[edges[:, 0]] + P[edges[:, 1]])
    centres = _normalise(space, P[F].sum(axis=1)) if space.K else P[F].sum(axis=1) / 3.0
    mid_id = n + inv
    c_id = n + len(edges) + np.arange(m)
    quads = np.concatenate([np.stack([F[:, k], mid_id[:, k], c_id, mid_id[:, (k - 1) % 3]], -1) for k in range(3)])
    points = np.concatenate([P, mids, centres])
    key = {tuple(e): i for i, e in enumerate(edges.tolist())}
    segs = []
    for a, b in pm.tile_edge_segments.tolist():
        mid = n + key[(a, b)]
        segs += [(min(a, mid), max(a, mid)), (min(b, mid), max(b, mid))]
    paths = []
    for q in pm.tile_edge_paths:
        out = [int(q[0])]
        for a, b in zip(q[:-1].tolist(), q[1:].tolist()):
            out += [n + key[(min(a, b), max(a, b))], b]
        paths.append(np.asarray(out, np.int64))
    res = PatchMesh(
        points=points,
        faces=np.zeros((0, 3), np.int64),
        face_type=np.tile(pm.face_type, 3),
        face_tile=np.tile(pm.face_tile, 3),
        tile_edge_segments=np.unique(np.asarray(segs, np.int64).reshape(-1, 2), axis=0),
        tile_corners=pm.tile_corners,
        tile_edge_paths=paths,
    )
    return points, quads, res


def quad_bends(quads: np.ndarray) -> np.ndarray:
    """Bending pairs two cells apart (see the module docstring): (b, 2) int64, sorted, unique."""
    a = quads.reshape(-1)
    b = np.roll(quads, -1, axis=1).reshape(-1)
    prev_a = np.roll(quads, 1, axis=1).reshape(-1)  # the other neighbour of a in its quad
    next_b = np.roll(quads, -2, axis=1).reshape(-1)  # the other neighbour of b in its quad
    key = np.sort(np.stack([a, b], -1), axis=1)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    order = np.argsort(inv, kind="stable")
    inner = np.flatnonzero(counts == 2)
    starts = np.searchsorted(inv[order], inner)
    h1, h2 = order[starts], order[starts + 1]  # h2 runs b -> a when oriented consistently
    # at vertex a of h1 (= the end of h2): across the side, prev_a[h1] and next_b[h2]
    pairs = np.concatenate([np.stack([prev_a[h1], next_b[h2]], -1), np.stack([next_b[h1], prev_a[h2]], -1)])
    pairs = np.sort(pairs, axis=1)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    return np.unique(pairs, axis=0)
