"""The tiling's edges on its mesh, as the thicken stage embosses them or prints them as struts.

The ``tiling`` surface kind records its tile edges in the intrinsic mesh's
``info`` (see :mod:`fabkit.surfaces.tiling`): ``tile_edge_paths`` (each tile
edge once, as its vertices from corner to corner), ``tile_corners`` and
``face_tile`` (the tile of each face). This module turns them into vertex
paths and segments of the mesh; it knows nothing of millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class TileEdges:
    """The tiling's edges as paths of mesh vertices.

    Attributes
    ----------
    paths : list of (k,) int64
        Vertex chains along the tile edges (each tile edge, corner to
        corner, or the stretches of it that are kept).
    segments : (s, 2) int64
        Vertex pairs: consecutive vertices of the paths.
    corners : (c,) int64
        Vertices at tile corners.
    n_paths : int
        Tile edges (paths from corner to corner) of the whole tiling's mesh.
    """

    paths: list
    segments: np.ndarray
    corners: np.ndarray
    n_paths: int

    @property
    def ends(self) -> np.ndarray:
        """(e,) int64: the vertices where paths end, once each."""
        return np.unique(np.concatenate([[p[0], p[-1]] for p in self.paths])) if self.paths else np.zeros(0, np.int64)


def tile_edges(surface, *, between_tiles_only: bool = False) -> TileEdges:
    """The tile edges of a tiling's mesh.

    Parameters
    ----------
    surface : fabkit.mesh.IntrinsicMesh
        Made by the ``tiling`` kind (``info`` has ``tile_edge_paths``, ``tile_corners``, ``face_tile``).
    between_tiles_only : bool
        Keep only the segments with faces of two different tiles on their two
        sides: the lines between tiles, not the patch's outline.

    Raises
    ------
    ValueError
        The mesh has no tile edges.
    """
    info_paths = surface.info.get("tile_edge_paths")
    if not info_paths:
        raise ValueError("the surface has no tile edges (only surface.kind: tiling has them)")
    paths = [np.asarray(p, np.int64) for p in info_paths if len(p) > 1]
    if between_tiles_only:
        keep = _between_tiles(surface, np.concatenate([np.column_stack([p[:-1], p[1:]]) for p in paths]))
        runs, at = [], 0
        for p in paths:
            k = keep[at : at + len(p) - 1]
            at += len(p) - 1
            # split the path where a segment is dropped: runs of kept segments
            edges = np.flatnonzero(np.diff(np.r_[False, k, False].astype(np.int8)))
            runs += [p[lo : hi + 1] for lo, hi in zip(edges[::2], edges[1::2])]
        paths = runs
    segs = (
        np.concatenate([np.column_stack([p[:-1], p[1:]]) for p in paths]).astype(np.int64)
        if paths
        else np.zeros((0, 2), np.int64)
    )
    corners = np.asarray(surface.info.get("tile_corners", []), np.int64)
    return TileEdges(paths=paths, segments=segs, corners=corners, n_paths=len(info_paths))


def _between_tiles(surface, segs: np.ndarray) -> np.ndarray:
    """(s,) bool: segments whose two sides lie in different tiles (a boundary segment has one side)."""
    F = np.asarray(surface.faces, np.int64)
    face_tile = np.asarray(surface.info.get("face_tile", surface.face_labels), np.int64)
    n = int(max(F.max(), segs.max())) + 1
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    key = E[:, 0] * n + E[:, 1]
    tile = np.tile(face_tile, 3)
    order = np.argsort(key, kind="stable")
    key, tile = key[order], tile[order]
    s = np.sort(segs, axis=1)
    skey = s[:, 0] * n + s[:, 1]
    lo = np.searchsorted(key, skey, side="left")
    hi = np.searchsorted(key, skey, side="right")
    two = (hi - lo) == 2
    out = np.zeros(len(segs), bool)
    out[two] = tile[lo[two]] != tile[np.minimum(lo[two] + 1, len(tile) - 1)]
    return out


def chains(paths: list) -> list:
    """The paths joined end to end where exactly two of them meet: [(vertices, closed, joins), ...].

    ``vertices`` (k,) int64; ``closed``: the chain comes back to its start
    (a loop, its first vertex not repeated at the end); ``joins`` (j,) int64:
    the positions in ``vertices`` where two paths were joined (a corner of
    the tiling, where the chain may turn sharply). What is left ends where
    one path ends alone (at the rim) or three or more meet (a tile corner).
    """
    from collections import defaultdict

    at = defaultdict(list)
    for i, p in enumerate(paths):
        at[int(p[0])].append(i)
        at[int(p[-1])].append(i)
    used = [False] * len(paths)

    def other(v: int):
        free = [j for j in at[v] if not used[j]]
        return free[0] if len(at[v]) == 2 and free else None

    out = []
    for i, p in enumerate(paths):
        if used[i]:
            continue
        used[i] = True
        chain = [int(v) for v in p]
        joined: set[int] = set()
        for forward in (True, False):
            while True:
                v = chain[-1] if forward else chain[0]
                j = other(v)
                if j is None:
                    break
                used[j] = True
                joined.add(v)
                q = [int(x) for x in paths[j]]
                q = q if q[0] == v else q[::-1]
                chain = chain + q[1:] if forward else q[::-1][:-1] + chain
        closed = len(chain) > 2 and chain[0] == chain[-1]
        if closed:
            chain = chain[:-1]
            joined.add(chain[0])
        verts = np.array(chain, np.int64)
        out.append((verts, closed, np.flatnonzero(np.isin(verts, list(joined))).astype(np.int64)))
    return out
