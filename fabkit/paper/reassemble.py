"""Glue the pieces back together from their printed labels alone, and measure what comes out.

Each piece is known only by its own faces (local vertex ids) and, for each
seam number printed on it, the run of its boundary vertices that carries the
number, counter-clockwise. Gluing two pieces printed side up joins the
first vertex of one run to the last of the other, and so on. What the gluing
gives is compared with the mesh: vertices, edges, faces, boundary loops,
Euler characteristic, orientability.
"""

from __future__ import annotations

import numpy as np


def glue(pieces_faces: list[np.ndarray], labels: dict[int, list[tuple[int, list[int]]]]) -> np.ndarray:
    """The glued surface's faces.

    Parameters
    ----------
    pieces_faces : list of (t_i, 3) int64, each piece's faces in its local ids, counter-clockwise
    labels : seam number -> [(piece, local ids along the seam as the piece's boundary runs), ... two entries]

    Returns
    -------
    (sum t_i, 3) int64: the faces over the glued vertices (0 .. V-1)
    """
    offset = np.cumsum([0] + [int(f.max()) + 1 for f in pieces_faces])
    parent = np.arange(int(offset[-1]))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = int(parent[x])
        return x

    for number, sides in sorted(labels.items()):
        if len(sides) != 2:
            raise ValueError(f"seam {number} is printed on {len(sides)} pieces, not 2")
        (pa, ca), (pb, cb) = sides
        if len(ca) != len(cb):
            raise ValueError(f"seam {number} has {len(ca)} vertices on piece {pa + 1} and {len(cb)} on piece {pb + 1}")
        for u, v in zip(ca, cb[::-1]):
            ru, rv = find(int(offset[pa] + u)), find(int(offset[pb] + v))
            parent[max(ru, rv)] = min(ru, rv)
    roots = np.array([find(i) for i in range(len(parent))])
    _, glued = np.unique(roots, return_inverse=True)
    return np.concatenate([glued[offset[i] + f] for i, f in enumerate(pieces_faces)])


def topology(faces: np.ndarray) -> dict:
    """Counts of a triangle mesh: vertices, edges, faces, boundary edges and loops, Euler characteristic,
    the most faces at an edge, and whether every shared edge is run both ways (orientable, consistently)."""
    from fabkit.paper.seams import boundary_loops

    he = np.stack([faces, np.roll(faces, -1, axis=1)], -1).reshape(-1, 2)
    und, counts = np.unique(np.sort(he, axis=1), axis=0, return_counts=True)
    directed = {(int(u), int(v)) for u, v in he}
    twins = sum((v, u) in directed for u, v in directed)
    shared = int(np.sum(counts == 2))
    oriented = len(directed) == len(he) and twins == 2 * shared
    v = len(np.unique(faces))
    return {
        "vertices": int(v),
        "edges": int(len(und)),
        "faces": int(len(faces)),
        "boundary_edges": int(np.sum(counts == 1)),
        "boundary_loops": len(boundary_loops(faces)) if np.any(counts == 1) else 0,
        "euler_characteristic": int(v - len(und) + len(faces)),
        "max_faces_at_edge": int(counts.max()),
        "oriented": bool(oriented),
    }


def reassemble(pieces, seams) -> dict:
    """:func:`topology` of the surface glued from the pieces by their seam labels (:func:`glue`)."""
    labels: dict[int, list] = {}
    for s in seams:
        for side in (0, 1):
            p = pieces[s.pieces[side]]
            labels.setdefault(s.number, []).append((s.pieces[side], p.local_ids(s.chains[side])))
    return topology(glue([p.faces for p in pieces], labels))
