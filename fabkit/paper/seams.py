"""The glued edges between pieces: chains of mesh edges, numbered, as each piece's boundary runs.

Two pieces are glued where they share mesh edges. The shared edges of a pair
of pieces form chains from a vertex where a third piece (or the surface's
boundary) meets them to the next; each chain is one seam with one number,
printed on both pieces. On each piece a seam is listed in the order the
piece's boundary runs counter-clockwise (interior on the left), so on the
other piece the same seam runs the other way: two pieces laid printed side
up are glued with their seams running against each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def boundary_halfedges(faces: np.ndarray) -> np.ndarray:
    """Halfedges ``(u, v)`` of the faces (``u -> v`` as the face runs) that no other face has as ``(v, u)``.

    Returns
    -------
    (b, 2) int64
    """
    he = np.stack([faces, np.roll(faces, -1, axis=1)], -1).reshape(-1, 2)
    fwd = {(int(u), int(v)) for u, v in he}
    keep = [i for i, (u, v) in enumerate(he) if (int(v), int(u)) not in fwd]
    return he[keep]


def boundary_loops(faces: np.ndarray) -> list[list[int]]:
    """The boundary of a set of faces as closed loops of vertices, each in the faces' running direction.

    A vertex where the boundary touches itself is left on the first way out (loops are still separated).
    """
    he = boundary_halfedges(faces)
    nxt: dict[int, list[int]] = {}
    for u, v in he:
        nxt.setdefault(int(u), []).append(int(v))
    loops = []
    unused = {(int(u), int(v)) for u, v in he}
    for u0, v0 in sorted(unused):
        if (u0, v0) not in unused:
            continue
        loop = [u0]
        u, v = u0, v0
        while True:
            unused.discard((u, v))
            if v == u0:
                break
            loop.append(v)
            cands = [w for w in nxt[v] if (v, w) in unused]
            if not cands:
                break
            u, v = v, cands[0]
        loops.append(loop)
    return loops


@dataclass(frozen=True)
class Seam:
    """One glued edge between two pieces.

    Attributes
    ----------
    number : int
        The label printed on both sides (1, 2, ...).
    pieces : (int, int)
        The two pieces (indices); the tab is on ``pieces[1]``.
    chains : (list of int, list of int)
        Mesh vertex ids along the seam as each piece's boundary runs; ``chains[1]`` is ``chains[0]`` reversed.
    """

    number: int
    pieces: tuple[int, int]
    chains: tuple[list[int], list[int]]


def find_seams(faces: np.ndarray, piece_of_face: np.ndarray) -> list[Seam]:
    """Every seam of a mesh cut into pieces.

    Parameters
    ----------
    faces : (m, 3) int64, consistently oriented
    piece_of_face : (m,) int64

    Returns
    -------
    list of Seam, numbered 1.. by (lower piece, higher piece, first vertex); the tab goes on the higher piece
    """
    he = np.stack([faces, np.roll(faces, -1, axis=1)], -1).reshape(-1, 2)
    owner = np.repeat(piece_of_face, 3)
    where = {(int(u), int(v)): int(p) for (u, v), p in zip(he, owner)}
    # halfedge (u, v) of piece a whose twin (v, u) belongs to piece b != a
    by_pair: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for (u, v), a in where.items():
        b = where.get((v, u))
        if b is not None and a < b:
            by_pair.setdefault((a, b), []).append((u, v))
    # a chain ends where a vertex has boundary edges of more than these two pieces, or of the surface
    counts: dict[int, int] = {}
    for (u, v), a in where.items():
        if where.get((v, u)) != a:
            counts[u] = counts.get(u, 0) + 1
    seams: list[tuple[int, int, list[int]]] = []
    for (a, b), hes in sorted(by_pair.items()):
        nxt = {u: v for u, v in hes}
        prev = {v: u for u, v in hes}
        starts = [u for u in nxt if u not in prev or counts.get(u, 0) > 2]
        seen: set[int] = set()
        for s in sorted(starts) + sorted(nxt):
            if s in seen or s not in nxt:
                continue
            chain = [s]
            u = s
            while u in nxt and u not in seen:
                seen.add(u)
                u = nxt[u]
                chain.append(u)
                if counts.get(u, 0) > 2 or u == s:
                    break
            seams.append((a, b, chain))
    seams.sort(key=lambda t: (t[0], t[1], t[2][0]))
    return [Seam(i + 1, (a, b), (chain, chain[::-1])) for i, (a, b, chain) in enumerate(seams)]
