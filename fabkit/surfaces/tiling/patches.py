"""Which tiles make the patch: a disk of tile centres, layers of tiles, or (sphere) all of them.

The tiles are the images of the pattern's prototypes under the triangle group,
listed out to a distance safely beyond the patch so that every corner of a
chosen tile has its full ring of tiles. The chosen set is then made a surface
(a disk, or the whole sphere): enclosed holes are filled, and where the chosen
tiles around a corner do not form one run (two tiles touching only at a
corner) the corner's whole ring is added. Topology is read at tile level:
corners, tile edges and tiles give ``V - E + F``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fabkit.surfaces.tiling.group import _normalise, cluster, enumerate_triangles
from fabkit.surfaces.tiling.patterns import Pattern


@dataclass
class Patch:
    """A patch of a tiling.

    Attributes
    ----------
    pattern : Pattern
    matrices : (t, 3, 3) float64
        Tile ``i`` is ``matrices[i] @ pattern.types[tile_type[i]]`` (its corners, its mesh).
    tile_type : (t,) int64
    centres : (t, 3) float64, ambient points of the tiles' centres
    corner_ids : list of (n_i,) int64 arrays, each tile's corners, counter-clockwise
    corner_points : (c, 3) float64, ambient points of the corners
    tile_edges : (e, 2) int64, corner pairs of the tile edges, with ``edge_tiles`` (e, 2) int64 (-1: none)
    closed : bool, the patch is the whole sphere
    area, boundary_length : float, exact (intrinsic units)
    euler_characteristic : int
    """

    pattern: Pattern
    matrices: np.ndarray
    tile_type: np.ndarray
    centres: np.ndarray
    corner_ids: list[np.ndarray]
    corner_points: np.ndarray
    tile_edges: np.ndarray
    edge_tiles: np.ndarray
    closed: bool
    area: float
    boundary_length: float
    euler_characteristic: int

    def counts(self) -> dict[str, int]:
        """Number of tiles per type name."""
        names = [t.name for t in self.pattern.types]
        return {names[i]: int(np.sum(self.tile_type == i)) for i in range(len(names))}


@dataclass
class _Tiles:
    matrices: np.ndarray
    tile_type: np.ndarray
    centres: np.ndarray
    corners: list[np.ndarray]  # ambient, counter-clockwise


def _all_tiles(pattern: Pattern, max_distance: float) -> _Tiles:
    space = pattern.space
    groups = enumerate_triangles(space, pattern.triangle, max_distance)
    mats, types, cents = [], [], []
    for ti, h in pattern.per_triangle:
        M = groups @ h
        mats.append(M)
        if pattern.by_parity:
            types.append(np.where(np.linalg.det(M) > 0, 0, 1))
        else:
            types.append(np.full(len(M), ti))
        cents.append(M @ pattern.types[ti].centre)
    mats = np.concatenate(mats)
    types = np.concatenate(types).astype(np.int64)
    cents = _normalise(space, np.concatenate(cents))
    _, first = cluster(cents, 1e-7 * max(1.0, float(np.abs(cents).max())))  # distinct centres: 0.1 or more apart
    first = np.sort(first)
    mats, types, cents = mats[first], types[first], cents[first]
    corners: list = [None] * len(mats)
    det = np.linalg.det(mats)
    for t, tt in enumerate(pattern.types):
        idx = np.flatnonzero(types == t)
        c = _normalise(space, np.einsum("tij,nj->tni", mats[idx], tt.corners))
        c[det[idx] < 0] = c[det[idx] < 0][:, ::-1]
        for i, ci in zip(idx, c):
            corners[i] = ci
    return _Tiles(mats, types, cents, corners)


def _topology(tiles: _Tiles):
    """Corner ids per tile, corner points, tile edges and the tiles on each side."""
    sizes = np.array([len(c) for c in tiles.corners])
    flat = np.concatenate(tiles.corners)
    labels, first = cluster(flat, 1e-7 * max(1.0, float(np.abs(flat).max())))
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    corner_ids = np.split(labels, offsets[1:-1])
    nxt = np.arange(1, len(flat) + 1)
    nxt[offsets[1:] - 1] = offsets[:-1]  # the last corner of a tile is followed by its first
    pairs = np.stack([labels, labels[nxt]], -1)
    owner = np.repeat(np.arange(len(sizes)), sizes)
    key = np.sort(pairs, axis=1)
    edges, inverse = np.unique(key, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    edge_tiles = -np.ones((len(edges), 2), np.int64)
    order = np.argsort(inverse, kind="stable")
    slot = np.zeros(len(inverse), np.int64)
    sorted_inv = inverse[order]
    starts = np.searchsorted(sorted_inv, sorted_inv, side="left")
    slot[order] = np.arange(len(order)) - starts
    if slot.max(initial=0) > 1:
        raise RuntimeError("a tile edge is shared by more than two tiles: the tiles overlap")
    edge_tiles[inverse, slot] = owner
    return corner_ids, flat[first], edges, edge_tiles


def _incidence(corner_ids: list[np.ndarray], n_corners: int):
    from scipy.sparse import csr_matrix

    rows = np.repeat(np.arange(len(corner_ids)), [len(c) for c in corner_ids])
    cols = np.concatenate(corner_ids)
    return csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(corner_ids), n_corners))


def _fill_holes(selected: np.ndarray, edge_tiles: np.ndarray, far_tile: np.ndarray) -> np.ndarray:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(selected)
    free = ~selected
    if not free.any():
        return selected
    both = (edge_tiles >= 0).all(axis=1)
    e = edge_tiles[both]
    e = e[free[e[:, 0]] & free[e[:, 1]]]
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, comp = connected_components(g, directed=False)
    outside_tile = far_tile[free[far_tile]][0]
    out = selected.copy()
    out[free & (comp != comp[outside_tile])] = True
    return out


def _fix_pinches(selected: np.ndarray, inc, edges: np.ndarray, edge_tiles: np.ndarray) -> np.ndarray:
    """Add the ring of tiles of every corner where the chosen tiles do not form one run."""
    ring = np.asarray(inc.sum(axis=0)).ravel()
    chosen = np.asarray(inc[selected].sum(axis=0)).ravel()
    both = (edge_tiles >= 0).all(axis=1)
    inner = np.zeros(len(edges), bool)
    inner[both] = selected[edge_tiles[both, 0]] & selected[edge_tiles[both, 1]]
    adj = np.bincount(edges[inner].ravel(), minlength=len(ring))
    pinch = (chosen > 0) & (chosen < ring) & (chosen - adj >= 2)
    if not pinch.any():
        return selected
    out = selected.copy()
    out[np.asarray(inc[:, pinch].sum(axis=1)).ravel() > 0] = True
    return out


def _move(space, tiles: _Tiles, M: np.ndarray) -> _Tiles:
    """The tiles moved by the isometry ``M``."""
    corners = [_normalise(space, c @ M.T) for c in tiles.corners]
    return _Tiles(M @ tiles.matrices, tiles.tile_type, _normalise(space, tiles.centres @ M.T), corners)


def _containing(space, tiles: _Tiles, diam: float) -> np.ndarray:
    """Tiles whose closed polygon contains the origin."""
    near = np.flatnonzero(space.distance(space.origin, tiles.centres) <= diam)
    out = np.zeros(len(tiles.centres), bool)
    for i in near:
        c = tiles.corners[i]
        lines = [space.line(c[k], c[(k + 1) % len(c)]) for k in range(len(c))]
        out[i] = all(float(l @ space.origin) >= -1e-9 for l in lines)
    return out


def build_patch(pattern: Pattern, radius: float | None = None, depth: int | None = None, centre: str | None = None) -> Patch:
    """The patch of ``pattern`` of tile centres within ``radius``, or ``depth`` layers, or (both None) all.

    Parameters
    ----------
    pattern : Pattern
    radius : float or None, intrinsic units
        Keep the tiles whose centre lies within ``radius`` of the origin.
    depth : int >= 1 or None
        Layer 1: the tiles that contain the origin; layer k + 1: the tiles that
        share a corner with layers 1..k.
    Both None: the whole sphere (curvature +1 only).
    centre : str or None
        A key of ``pattern.centres``: the point the patch is centred on,
        moved to the origin (None: the first).

    Returns
    -------
    Patch
    """
    space = pattern.space
    if radius is None and depth is None and space.K != 1:
        raise ValueError("the whole tiling is infinite: give radius or depth")
    diam = max(2.0 * float(np.max(space.distance(t.centre, t.corners))) for t in pattern.types)
    reach = radius if radius is not None else (depth * diam if depth is not None else np.pi)
    c = pattern.centres[centre if centre is not None else next(iter(pattern.centres))]
    offset = float(space.distance(space.origin, c))
    while True:
        limit = reach + 3.0 * diam
        tiles = _move(space, _all_tiles(pattern, limit + offset if space.K != 1 else 4.0), space.to_origin(c))
        corner_ids, corner_points, edges, edge_tiles = _topology(tiles)
        inc = _incidence(corner_ids, len(corner_points))
        dist = space.distance(space.origin, tiles.centres)
        if radius is not None:
            selected = dist <= radius + 1e-9
        elif depth is not None:
            selected = _containing(space, tiles, diam)
            for _ in range(depth - 1):
                touched = np.asarray(inc[selected].sum(axis=0)).ravel() > 0
                selected = np.asarray(inc[:, touched].sum(axis=1)).ravel() > 0
        else:
            selected = np.ones(len(dist), bool)
        far_tile = np.argsort(-dist, kind="stable")
        for _ in range(100):
            before = selected.sum()
            selected = _fill_holes(selected, edge_tiles, far_tile)
            selected = _fix_pinches(selected, inc, edges, edge_tiles)
            if selected.sum() == before:
                break
        if not selected.any():
            raise ValueError(f"no tile centre lies within radius {radius:g}; the nearest is at {dist.min():.5g}")
        if space.K == 1 or dist[selected].max() + 2.0 * diam <= limit:
            break
        reach = dist[selected].max() + diam
    return _make_patch(pattern, tiles, selected, corner_ids, corner_points, edges, edge_tiles)


def _make_patch(pattern, tiles: _Tiles, selected, corner_ids, corner_points, edges, edge_tiles) -> Patch:
    space = pattern.space
    idx = np.flatnonzero(selected)
    renum = -np.ones(len(selected), np.int64)
    renum[idx] = np.arange(len(idx))
    et = np.where(edge_tiles >= 0, renum[np.maximum(edge_tiles, 0)], -1)
    used = (et >= 0).any(axis=1)
    edges, et = edges[used], et[used]
    et = np.sort(et, axis=1)[:, ::-1]  # the chosen tile first, -1 last
    corner_used = np.unique(edges)
    cmap = -np.ones(len(corner_points), np.int64)
    cmap[corner_used] = np.arange(len(corner_used))
    corners = [cmap[corner_ids[i]] for i in idx]
    edges = cmap[edges]
    boundary = et[:, 1] < 0
    b_len = float(np.sum(space.distance(corner_points[corner_used][edges[boundary, 0]], corner_points[corner_used][edges[boundary, 1]])))
    area = float(sum(pattern.types[t].area for t in tiles.tile_type[idx]))
    chi = len(corner_used) - len(edges) + len(idx)
    return Patch(
        pattern=pattern,
        matrices=tiles.matrices[idx],
        tile_type=tiles.tile_type[idx],
        centres=tiles.centres[idx],
        corner_ids=corners,
        corner_points=corner_points[corner_used],
        tile_edges=edges,
        edge_tiles=et,
        closed=not boundary.any(),
        area=area,
        boundary_length=b_len,
        euler_characteristic=int(chi),
    )
