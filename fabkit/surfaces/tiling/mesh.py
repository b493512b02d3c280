"""Meshing a patch of a tiling: one prototype mesh per tile type, moved onto every tile.

A prototype tile (a convex geodesic polygon) is meshed in the chart of its
centre (Klein / gnomonic / flat, where its edges are straight):

* each edge gets ``round(length / edge_length)`` segments, equally spaced
  along the geodesic (a set that is the same read from either end, so two
  tiles sharing an edge get the same points);
* the interior gets a triangular lattice of spacing ``edge_length`` laid in
  the tangent plane at the centre and carried by the exponential map, keeping
  the points at least half a spacing inside;
* the points are Delaunay-triangulated in the chart and the interior points
  are relaxed (in normal coordinates about the centre, re-triangulating after
  each step): Laplacian steps, then steps along the edges towards the edge
  length; between rounds, interior points with an edge under 0.7 of the
  length are dropped and edges over 1.4 of it get their midpoint.

The edge points are moved outward by a hair (1e-7 of the chart's size) before
triangulating, which makes the polygon strictly convex: every hull edge is a
Delaunay edge, so every tile edge segment is a mesh edge, whatever the tile's
angles. The hair changes only the combinatorics; the points stay exactly on
the geodesics. All tiles of a type are congruent, so the prototype mesh is
moved onto each by the tile's group element (faces reversed for the
orientation-reversing ones) and the points on shared edges are merged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fabkit.surfaces.tiling.group import _normalise, cluster
from fabkit.surfaces.tiling.patches import Patch
from fabkit.surfaces.tiling.space import Space

_BULGE = 1e-7
_RELAX_STEPS = 6
_SPRING_STEPS = 10
_ROUNDS = 3


@dataclass
class TileMesh:
    """The mesh of one prototype tile.

    Attributes
    ----------
    points : (n, 3) float64, ambient points; the first ``n_corners`` are the corners
    faces : (m, 3) int64, counter-clockwise
    boundary : (b,) int64, the boundary points in counter-clockwise order from corner 0
    n_boundary : int, points ``0 .. n_boundary - 1`` are on the tile's edges
    edge_paths : list of (k,) int64, per tile edge the points from corner i to corner i + 1
    """

    points: np.ndarray
    faces: np.ndarray
    boundary: np.ndarray
    n_boundary: int
    edge_paths: list


def segments(length: float, edge_length: float) -> int:
    """Number of segments of a tile edge of ``length``: ``round(length / edge_length)``, at least 1.

    The length is rounded to 1e-9 first, so that equal edges computed in
    different tiles get the same count.
    """
    return max(1, int(np.floor(round(length, 9) / edge_length + 0.5)))


def _log_chart(space: Space, k: np.ndarray) -> np.ndarray:
    """Chart (..., 2) to normal coordinates about the origin (azimuthal equidistant)."""
    rho = np.hypot(k[..., 0], k[..., 1])
    if space.K == 0:
        return k
    r = np.arctanh(np.minimum(rho, 1 - 1e-16)) if space.K < 0 else np.arctan(rho)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(rho > 0, r / np.where(rho > 0, rho, 1.0), 1.0)
    return k * f[..., None]


def _exp_chart(space: Space, w: np.ndarray) -> np.ndarray:
    """Normal coordinates (..., 2) about the origin to the chart."""
    return space.chart(space.exp(w))


def mesh_tile(space: Space, corners: np.ndarray, centre: np.ndarray, edge_length: float) -> TileMesh:
    """Mesh one convex geodesic polygon to ``edge_length``.

    Parameters
    ----------
    space : Space
    corners : (n, 3) float64, counter-clockwise
    centre : (3,) float64, a point inside
    edge_length : float, intrinsic units

    Returns
    -------
    TileMesh
    """
    from scipy.spatial import Delaunay

    h = float(edge_length)
    n = len(corners)
    M = space.to_origin(centre)
    Minv = space.inverse(M)
    loc = _normalise(space, corners @ M.T)
    bpts = [loc[i] for i in range(n)]
    bidx = []  # boundary order
    for i in range(n):
        a, b = loc[i], loc[(i + 1) % n]
        m = segments(float(space.distance(a, b)), h)
        bidx.append(i)
        if m > 1:
            pts = space.lerp(a, b, np.arange(1, m) / m)
            bidx.extend(range(len(bpts), len(bpts) + m - 1))
            bpts.extend(_normalise(space, pts))
    bpts = np.asarray(bpts)
    boundary = np.asarray(bidx, np.int64)
    nb = len(bpts)
    kb = space.chart(bpts)
    # bulged copy for the triangulation: edge points pushed outward by a hair
    kb_bulged = kb.copy()
    scale = float(np.max(np.abs(kb)))
    order = boundary.tolist()
    corner_pos = [order.index(i) for i in range(n)] + [len(order)]
    for i in range(n):
        run = order[corner_pos[i] + 1 : corner_pos[i + 1]]
        if not run:
            continue
        A, B = kb[i], kb[(i + 1) % n]
        d = B - A
        normal = np.array([d[1], -d[0]]) / np.hypot(*d)  # outward for a counter-clockwise polygon
        # spaced by index (the meshes fabkit has always made), unless the chart spaces the points so
        # unevenly that this bends inward (the long edges of 2,2,n's tiles): then by the position along
        # the chord, which puts them on a parabola
        for t in (np.arange(1, len(run) + 1) / (len(run) + 1), (kb[run] - A) @ d / (d @ d)):
            bulge = (_BULGE * scale * t * (1 - t))[:, None] * normal
            if _bulges_out(A, B, kb[run] + bulge):
                break
        kb_bulged[run] += bulge
    lines = [space.line(loc[i], loc[(i + 1) % n]) for i in range(n)]
    # interior lattice in normal coordinates
    R = float(np.max(space.distance(space.origin, loc))) + h
    rows = np.arange(-np.ceil(R / (h * np.sqrt(3) / 2)), np.ceil(R / (h * np.sqrt(3) / 2)) + 1)
    cols = np.arange(-np.ceil(R / h) - 1, np.ceil(R / h) + 2)
    jj, ii = np.meshgrid(rows, cols, indexing="ij")
    w = np.stack([(ii + 0.5 * (jj % 2)) * h, jj * h * np.sqrt(3) / 2], -1).reshape(-1, 2)
    w = w[np.hypot(w[:, 0], w[:, 1]) <= R]
    inside = _inside(space, lines, space.exp(w), 0.5 * h)
    w = w[inside]
    if len(w) == 0:
        w = np.zeros((1, 2))  # at least the centre, so that no triangle joins three points of one edge
    seg = np.sort(np.stack([boundary, np.roll(boundary, -1)], -1), axis=1)
    w = _relax(space, kb_bulged, _log_chart(space, kb), w, lines, h, seg)
    ki = _exp_chart(space, w)
    tri = Delaunay(np.concatenate([kb_bulged, ki]))
    faces = tri.simplices.astype(np.int64)
    kall = np.concatenate([kb, ki])
    faces = _orient_ccw(kall, faces)
    _check_tile(kall, faces, boundary, nb, kb)
    pts = np.concatenate([bpts, space.exp(w)])
    pts = _normalise(space, pts @ Minv.T)
    ring = np.concatenate([boundary, boundary[:1]])
    paths = [ring[corner_pos[i] : corner_pos[i + 1] + 1].copy() for i in range(n)]
    return TileMesh(points=pts, faces=faces, boundary=boundary, n_boundary=nb, edge_paths=paths)


def _relax(space: Space, kb: np.ndarray, wb: np.ndarray, w: np.ndarray, lines, h: float, seg: np.ndarray) -> np.ndarray:
    """Move the interior points ``w`` (normal coordinates) to even out the mesh.

    First :data:`_RELAX_STEPS` Laplacian steps (each point to the mean of its
    Delaunay neighbours), then :data:`_SPRING_STEPS` steps along the edges
    towards length ``h`` (half the mean correction per step), re-triangulating
    each time; a point that would come closer than ``h / 3`` to a tile edge
    stays where it was. ``kb`` are the (bulged) chart points of the boundary,
    ``wb`` their normal coordinates, ``seg`` (s, 2) the boundary segments
    (sorted pairs), which are never split.
    """
    from scipy.spatial import Delaunay

    nb = len(kb)
    for rnd in range(_ROUNDS):
        for step in range(_RELAX_STEPS + _SPRING_STEPS):
            tri = Delaunay(np.concatenate([kb, _exp_chart(space, w)]))
            pos = np.concatenate([wb, w])
            if step < _RELAX_STEPS:
                moved = _neighbour_mean(tri.simplices, pos)[nb:]
            else:
                moved = w + _spring_step(tri.simplices, pos, h)[nb:]
            ok = _inside(space, lines, space.exp(moved), h / 3)
            w = np.where(ok[:, None], moved, w)
        if rnd == _ROUNDS - 1:
            break
        # remove an interior end of every too short edge, split every too long one
        tri = Delaunay(np.concatenate([kb, _exp_chart(space, w)]))
        pos = np.concatenate([wb, w])
        e = np.unique(np.sort(np.concatenate([tri.simplices[:, [0, 1]], tri.simplices[:, [1, 2]], tri.simplices[:, [2, 0]]]), axis=1), axis=0)
        L = np.hypot(*(pos[e[:, 1]] - pos[e[:, 0]]).T)
        short = e[(L < 0.7 * h) & (e[:, 1] >= nb)]
        drop = set()
        for a, b in short.tolist():
            if a not in drop and b not in drop:
                drop.add(b)  # b >= nb is interior; a may be on the boundary
        nseg = int(seg.max()) + 1
        is_seg = np.isin(e[:, 0] * nseg + e[:, 1], seg[:, 0] * nseg + seg[:, 1]) & (e[:, 1] < nb)
        long_ = e[(L > 1.4 * h) & ~is_seg]
        mids = 0.5 * (pos[long_[:, 0]] + pos[long_[:, 1]])
        mids = mids[_inside(space, lines, space.exp(mids), h / 3)] if len(mids) else mids
        keep = np.setdiff1d(np.arange(len(w)), np.array(sorted(drop), np.int64) - nb)
        if not len(drop) and not len(mids):
            break
        w = np.concatenate([w[keep], mids]) if len(mids) else w[keep]
        if len(w) == 0:
            w = np.zeros((1, 2))
    return w


def _spring_step(faces: np.ndarray, pos: np.ndarray, h: float) -> np.ndarray:
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    d = pos[e[:, 1]] - pos[e[:, 0]]
    L = np.hypot(d[:, 0], d[:, 1])
    f = ((L - h) / np.maximum(L, 1e-300))[:, None] * d  # pulls the ends together when too long
    s = np.zeros_like(pos)
    np.add.at(s, e[:, 0], f)
    np.add.at(s, e[:, 1], -f)
    deg = np.bincount(e.ravel(), minlength=len(pos))
    return 0.5 * s / np.maximum(deg, 1)[:, None]


def _inside(space: Space, lines, X: np.ndarray, margin: float) -> np.ndarray:
    ok = np.ones(len(X), bool)
    for l in lines:
        ok &= space.signed_distance(l, X) >= margin
    return ok


def _neighbour_mean(faces: np.ndarray, pos: np.ndarray) -> np.ndarray:
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    n = len(pos)
    s = np.zeros_like(pos)
    np.add.at(s, e[:, 0], pos[e[:, 1]])
    np.add.at(s, e[:, 1], pos[e[:, 0]])
    deg = np.bincount(e.ravel(), minlength=n)
    return s / np.maximum(deg, 1)[:, None]


def _bulges_out(A: np.ndarray, B: np.ndarray, run: np.ndarray) -> bool:
    """The path A, run..., B turns left at every point (outward, for a counter-clockwise polygon)."""
    P = np.concatenate([A[None], run, B[None]])
    d = np.diff(P, axis=0)
    return bool(np.all(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0] > 0))


def _signed_area2(k: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = k[faces[:, 0]], k[faces[:, 1]], k[faces[:, 2]]
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])


def _orient_ccw(k: np.ndarray, faces: np.ndarray) -> np.ndarray:
    flip = _signed_area2(k, faces) < 0
    faces = faces.copy()
    faces[flip] = faces[flip][:, ::-1]
    return faces


def _check_tile(k: np.ndarray, faces: np.ndarray, boundary: np.ndarray, nb: int, kb: np.ndarray) -> None:
    """The triangulation covers the polygon once, uses every point and joins consecutive boundary points."""
    if len(np.unique(faces)) != len(k):
        raise RuntimeError("tile mesh: a point was left out of the triangulation")
    area = 0.5 * _signed_area2(k, faces)
    poly = kb[boundary]
    poly_area = 0.5 * np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    if np.any(area <= 1e-14 * poly_area) or abs(area.sum() - poly_area) > 1e-9 * poly_area:
        raise RuntimeError("tile mesh: the triangulation does not cover the tile exactly once")
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    have = set(map(tuple, e.tolist()))
    for a, b in zip(boundary, np.roll(boundary, -1)):
        if (min(a, b), max(a, b)) not in have:
            raise RuntimeError("tile mesh: a tile edge segment is not a mesh edge")


@dataclass
class PatchMesh:
    """The assembled mesh of a patch.

    Attributes
    ----------
    points : (n, 3) float64, ambient
    faces : (m, 3) int64, counter-clockwise
    face_type : (m,) int32, tile type per face
    face_tile : (m,) int32, tile index per face
    tile_edge_segments : (s, 2) int64, mesh edges lying on tile edges (sorted pairs)
    tile_corners : (c,) int64, the vertices at tile corners
    tile_edge_paths : list of (k,) int64, each tile edge once, as its vertices from the
        lower-numbered corner to the other
    """

    points: np.ndarray
    faces: np.ndarray
    face_type: np.ndarray
    face_tile: np.ndarray
    tile_edge_segments: np.ndarray
    tile_corners: np.ndarray
    tile_edge_paths: list


def mesh_patch(patch: Patch, edge_length: float) -> PatchMesh:
    """Mesh every tile of ``patch`` and merge the points of shared edges."""
    space = patch.pattern.space
    protos = [mesh_tile(space, t.corners, t.centre, edge_length) for t in patch.pattern.types]
    paths: list[np.ndarray]
    pts, faces, ftype, ftile, segs, is_b, paths, corners = [], [], [], [], [], [], [], []
    offset = 0
    for i, (M, t) in enumerate(zip(patch.matrices, patch.tile_type)):
        pm = protos[t]
        X = _normalise(space, pm.points @ M.T)
        f = pm.faces if np.linalg.det(M) > 0 else pm.faces[:, ::-1]
        pts.append(X)
        faces.append(f + offset)
        ftype.append(np.full(len(f), t, np.int32))
        ftile.append(np.full(len(f), i, np.int32))
        segs.append(np.stack([pm.boundary, np.roll(pm.boundary, -1)], -1) + offset)
        paths.extend(q + offset for q in pm.edge_paths)
        corners.append(np.arange(len(pm.edge_paths)) + offset)
        b = np.zeros(len(X), bool)
        b[: pm.n_boundary] = True
        is_b.append(b)
        offset += len(X)
    pts = np.concatenate(pts)
    faces = np.concatenate(faces)
    is_b = np.concatenate(is_b)
    # merge the boundary points of neighbouring tiles
    bidx = np.flatnonzero(is_b)
    # points of one mesh are at least edge_length / 3 apart; the copies of a point differ by rounding,
    # which grows with the size of the coordinates (cosh of the distance from the centre)
    labels, first = cluster(pts[bidx], 1e-6 * edge_length * max(1.0, float(np.abs(pts).max())))
    new_id = np.empty(len(pts), np.int64)
    n_b = len(first)
    new_id[bidx] = labels
    interior = np.flatnonzero(~is_b)
    new_id[interior] = n_b + np.arange(len(interior))
    points = np.concatenate([pts[bidx[first]], pts[interior]])
    faces = new_id[faces]
    segs = np.unique(np.sort(new_id[np.concatenate(segs)], axis=1), axis=0)
    by_ends: dict[tuple[int, int], np.ndarray] = {}
    for q in paths:
        g = new_id[q]
        if g[0] > g[-1]:
            g = g[::-1]
        by_ends.setdefault((int(g[0]), int(g[-1])), g)
    edge_paths = [by_ends[k] for k in sorted(by_ends)]
    tile_corners = np.unique(new_id[np.concatenate(corners)])
    return PatchMesh(points, faces, np.concatenate(ftype), np.concatenate(ftile), segs, tile_corners, edge_paths)
