"""Support struts as geometry: where they go and what they look like.

A strut holds one point of the model's underside. It is vertical, one solid of
revolution (so no internal faces where its pieces meet): a short
cone (the head) from a thin tip, sunk half its diameter into the model, down to
a pillar, the pillar, and at the bottom one of

* a foot cone on the bed (twice the pillar's diameter, for adhesion),
* the pillar running ``overlap`` into the base,
* an inverted head with a thin tip on the model below (when the model is in
  the way).

The thin tips break off; everything is unioned with the model by the caller
in one ``Manifold.batch_boolean``.

Support points (:func:`support_points`): faces steeper than ``overhang_deg``
from the vertical and facing down, sampled evenly by area; of those samples,
as few as a greedy set cover finds such that every sample has one within
0.9 ``spacing_mm`` horizontally and below it (:func:`_cover`); and the mesh's
local minima (vertices no higher than their neighbours, on the underside),
which start an island in the slicer's layers whatever their slope.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from fabkit.fab.support.orient import face_areas_normals, overhang_mask


@dataclass(frozen=True)
class StrutOptions:
    """Strut dimensions, mm, and the sampling of support points.

    Attributes
    ----------
    overhang_deg : degrees from the vertical beyond which a downward face needs holding
    tip_mm, pillar_mm : diameters of the tip touching the model and of the pillar, mm
    spacing_mm : every overhang sample gets a strut within 0.9 of this, horizontally and below it, mm
    head_mm : length of the cone from the pillar to the tip, mm
    min_gap_mm : points this close above what the model rests on need no strut, mm
    max_struts : most struts (the lowest points are kept)
    circular_segments : sides of a strut's polygonal cross-section
    """

    overhang_deg: float = 45.0
    tip_mm: float = 0.4
    pillar_mm: float = 1.0
    spacing_mm: float = 4.0
    head_mm: float = 1.5
    min_gap_mm: float = 0.1
    max_struts: int = 3000
    circular_segments: int = 8


@dataclass
class SupportPoints:
    """Where struts hold the model.

    Attributes
    ----------
    points : (k, 3) float64, mm
    kinds : (k,) int8
        0 for an overhang sample, 1 for a local minimum.
    dropped : int
        Points beyond ``max_struts`` (the lowest are kept).
    """

    points: np.ndarray
    kinds: np.ndarray
    dropped: int = 0


def _local_minima(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Indices of vertices no higher than any edge neighbour, on the underside.

    Ties count (a trough whose two lowest vertices are level holds both);
    the area-weighted vertex normal must point down, so that level vertices
    on top of a flat face are not taken for minima.
    """
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    z = vertices[:, 2]
    neigh_min = np.full(len(vertices), np.inf)
    np.minimum.at(neigh_min, e[:, 0], z[e[:, 1]])
    np.minimum.at(neigh_min, e[:, 1], z[e[:, 0]])
    vn_z = np.zeros(len(vertices))
    for k in range(3):
        np.add.at(vn_z, faces[:, k], area * normals[:, 2])
    return np.flatnonzero((z <= neigh_min) & (vn_z < 0))


def _troughs(vertices: np.ndarray, faces: np.ndarray, minima: np.ndarray, level: float) -> np.ndarray:
    """(k,) int: which trough each of the ``minima`` (vertex indices) lies in.

    Minima joined by a mesh edge whose ends differ in height by at most
    ``level`` are one trough.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if len(minima) == 0:
        return np.zeros(0, dtype=np.int64)
    local = np.full(len(vertices), -1, np.int64)
    local[minima] = np.arange(len(minima))
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e = e[(local[e[:, 0]] >= 0) & (local[e[:, 1]] >= 0)]
    e = e[np.abs(vertices[e[:, 0], 2] - vertices[e[:, 1], 2]) <= level]
    k = len(minima)
    graph = coo_matrix((np.ones(len(e)), (local[e[:, 0]], local[e[:, 1]])), shape=(k, k))
    return connected_components(graph, directed=False)[1]


def _area_samples(
    vertices: np.ndarray, faces: np.ndarray, area: np.ndarray, spacing_mm: float, max_samples: int = 400_000, return_faces: bool = False
):
    """Points spread over triangles, about 16 per ``spacing_mm`` square, at least one per face.

    Large triangles (flat regions after simplification) get many points, so a
    single big face is still sampled all over. The points come from a fixed
    low-discrepancy sequence: the same mesh gives the same points.

    Returns
    -------
    points : (s, 3) float64, mm
    weight : (s,) float64, mm², the area each point stands for (sums to the total area)
    face : (s,) int64, only with ``return_faces``: the face each point lies on
    """
    if len(faces) == 0:
        return (np.zeros((0, 3)), np.zeros(0)) + ((np.zeros(0, np.int64),) if return_faces else ())
    density = 16.0 / spacing_mm**2
    total = float(area.sum())
    if total * density > max_samples:
        density = max_samples / total
    k = np.maximum(1, np.ceil(area * density)).astype(np.int64)
    face = np.repeat(np.arange(len(faces)), k)
    j = np.arange(len(face)) - np.repeat(np.cumsum(k) - k, k)  # index within its face
    u = np.mod(0.5 + j * 0.7548776662466927, 1.0)  # R2 sequence
    v = np.mod(0.5 + j * 0.5698402909980532, 1.0)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    single = k[face] == 1
    u[single], v[single] = 1 / 3, 1 / 3  # one point: the centroid
    t = vertices[faces[face]]
    points = t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])
    if return_faces:
        return points, (area / k)[face], face
    return points, (area / k)[face]


#: Support points hold every overhang sample within this fraction of the spacing,
#: horizontally and from below (validate counts a whole spacing as held).
COVER = 0.9


def _holds(samples: np.ndarray, reach: float):
    """Sparse (s, s) bool: a tip at sample j holds sample i (column i of row j).

    Held means within ``reach`` horizontally, at most ``reach`` above the tip
    and a hair below it (what validate counts, with its own reach).
    """
    from scipy.sparse import csr_matrix
    from scipy.spatial import cKDTree

    pairs = cKDTree(samples[:, :2]).query_pairs(reach, output_type="ndarray")
    rows = np.r_[np.arange(len(samples)), pairs[:, 0], pairs[:, 1]]
    cols = np.r_[np.arange(len(samples)), pairs[:, 1], pairs[:, 0]]
    dz = samples[cols, 2] - samples[rows, 2]
    on = (dz >= -0.05) & (dz <= reach)
    n = len(samples)
    return csr_matrix((np.ones(int(on.sum()), bool), (rows[on], cols[on])), shape=(n, n))


def _cover(samples: np.ndarray, weight: np.ndarray, reach: float) -> np.ndarray:
    """Indices of the fewest samples, as near as greedy finds, that hold every sample (:func:`_holds`).

    Greedy weighted set cover: the next tip is the sample that holds the
    most overhang area not yet held (ties: the lower, then the first). Each
    sample holds itself, so every sample ends up held. Greedy is within a
    factor ln(s) of the fewest; under disk-r3's overhangs it needs 180 tips
    where one per spacing cube (and a tip for each sample that missed) took 293.
    """
    import heapq

    if not len(samples):
        return np.zeros(0, np.int64)
    holds = _holds(samples, reach)
    free = np.ones(len(samples), bool)

    def held(j: int) -> np.ndarray:
        return holds.indices[holds.indptr[j] : holds.indptr[j + 1]]

    heap = [(-float(g), float(z), j) for j, (g, z) in enumerate(zip(holds @ weight, samples[:, 2]))]
    heapq.heapify(heap)
    chosen = []
    while heap:  # lazy greedy: a tip's gain only falls as others are chosen
        g, z, j = heapq.heappop(heap)
        mine = held(j)
        now = float(weight[mine[free[mine]]].sum())
        if now <= 0.0:
            continue
        if now < -g * (1.0 - 1e-12):
            heapq.heappush(heap, (-now, z, j))
            continue
        chosen.append(j)
        free[mine] = False
    return np.array(chosen, np.int64)


def support_points(
    vertices: np.ndarray,
    faces: np.ndarray,
    options: StrutOptions,
    rest_z_mm: float | None,
    exclude: Callable[[np.ndarray], np.ndarray] | None = None,
) -> SupportPoints:
    """Choose the points of the model's underside that need a strut.

    Parameters
    ----------
    vertices : (n, 3) float64, mm, print coordinates (z up)
    faces : (m, 3) int64, outward winding
    options : StrutOptions
    rest_z_mm : float or None
        Height of what the model rests on (its lowest point on a plate or the
        bed); points within ``min_gap_mm`` above it need no strut. None when
        the model rests on nothing (a pedestal).
    exclude : callable, optional
        ``exclude(points (k, 3)) -> (k,) bool``: points already held (inside
        the base); they are dropped before the thinning, so that a cell
        half inside the base still gets a strut from its other half.

    Returns
    -------
    SupportPoints
    """
    V = np.asarray(vertices, np.float64)
    F = np.asarray(faces, np.int64)
    area, normals = face_areas_normals(V, F)
    floor = (rest_z_mm if rest_z_mm is not None else -np.inf) + options.min_gap_mm
    down = overhang_mask(normals[:, 2], options.overhang_deg) & (V[F, 2].max(axis=1) > floor)
    idx = np.flatnonzero(down)
    pts, kinds, weight = [], [], []
    s = options.spacing_mm
    # four times the usual density: a point of the underside then lies within s / 8 of a sample, and the
    # cover's 0.9 s leaves it within the whole spacing that validate counts
    samples, sample_area = _area_samples(V, F[idx], area[idx], spacing_mm=0.5 * s)
    free = samples[:, 2] > floor
    if exclude is not None and len(samples):
        free &= ~np.asarray(exclude(samples), dtype=bool)
    samples, sample_area = samples[free], sample_area[free]
    for q in samples[_cover(samples, sample_area, COVER * s)]:
        pts.append(q)
        kinds.append(0)
        weight.append(q[2])
    minima = _local_minima(V, F, normals, area)
    minima = minima[V[minima, 2] > floor]
    if exclude is not None and len(minima):
        minima = minima[~np.asarray(exclude(V[minima]), dtype=bool)]
    # Every trough's lowest point starts an island of its own and gets a
    # strut, unless an overhang sample at that level is within a tip's width
    # of it (its first layer then rests on that tip). Level minima joined by mesh
    # edges are one trough (a flat ceiling, a level pair of vertices) and get
    # one strut; level minima apart are two dips (along a ridge), each its own,
    # unless one lies under the other's strut tip.
    level = 0.1 * options.min_gap_mm
    taken = np.array(pts).reshape(-1, 3)
    trough = _troughs(V, F, minima, level)
    held: list[np.ndarray] = []
    seen: set[int] = set()
    tips: dict[tuple, list[np.ndarray]] = {}  # held points by grid cell of the tip's size
    for i in np.argsort(V[minima, 2], kind="stable"):
        q = V[minima[i]]
        if trough[i] in seen:
            continue
        c = np.floor(q / options.tip_mm).astype(np.int64)
        near = [h for d in np.ndindex(3, 3, 3) for h in tips.get(tuple(c + np.array(d) - 1), ())]
        if near and np.min(np.linalg.norm(np.array(near) - q, axis=1)) < options.tip_mm:
            continue  # under the tip of a strut already there
        if len(taken):
            close = np.linalg.norm(taken - q, axis=1) < options.tip_mm  # under its tip: the first layer rests on it
            if np.any(close & (np.abs(taken[:, 2] - q[2]) <= level)):
                continue
        seen.add(int(trough[i]))
        held.append(q)
        tips.setdefault(tuple(c), []).append(q)
    for q in held:
        pts.append(q)
        kinds.append(1)
        weight.append(q[2] - 1e6)  # minima first when capping at max_struts
    pts = np.array(pts, dtype=np.float64).reshape(-1, 3)
    kinds = np.array(kinds, dtype=np.int8)
    dropped = 0
    if len(pts) > options.max_struts:
        order = np.argsort(np.array(weight), kind="stable")[: options.max_struts]
        dropped = len(pts) - options.max_struts
        pts, kinds = pts[np.sort(order)], kinds[np.sort(order)]
    return SupportPoints(points=pts, kinds=kinds, dropped=dropped)


def strut_profile(
    z_top: float,
    bottom_z: float,
    bottom: str,
    options: StrutOptions,
    overlap_mm: float = 0.4,
    foot_mm: float | None = None,
) -> np.ndarray:
    """The (r, z) outline of one strut, from the axis at the bottom round to the axis at the tip.

    Parameters
    ----------
    z_top : float, mm
        Height of the supported point on the model's underside.
    bottom_z : float, mm
        Where the strut ends: 0 on the bed, the base's top, or the model below.
    bottom : {"bed", "base", "model"}
    overlap_mm : float
        How far the pillar runs into the base.
    foot_mm : float or None
        Radius of the foot on the bed (default: the pillar's diameter);
        never less than the pillar's radius.

    Returns
    -------
    (p, 2) float64, mm
        A simple polygon, counter-clockwise, with r >= 0; revolved about the
        z axis it is the strut, one closed solid (no internal faces).
    """
    r_tip, r_pil = 0.5 * options.tip_mm, 0.5 * options.pillar_mm
    depth = 0.5 * options.tip_mm  # tips sink this far into the model
    length = z_top - bottom_z
    head = min(options.head_mm, 0.5 * length) if bottom == "model" else min(options.head_mm, length)
    z_head = z_top - head
    if bottom == "bed":
        foot_h = min(options.pillar_mm, max(z_head, 0.0))
        r_foot = max(r_pil, options.pillar_mm if foot_mm is None else float(foot_mm)) if foot_h > 0 else r_pil
        lower = [(0.0, 0.0), (r_foot, 0.0)] + ([(r_pil, foot_h)] if foot_h < z_head - 1e-6 else [])
    elif bottom == "base":
        lower = [(0.0, bottom_z - overlap_mm), (r_pil, bottom_z - overlap_mm)]
    else:  # an inverted head with its tip in the model below
        z_low = bottom_z + head
        lower = [(0.0, bottom_z - depth), (r_tip, bottom_z - depth)] + (
            [(r_pil, z_low)] if z_low < z_head - 1e-6 else []
        )
    upper = [(r_pil, z_head), (r_tip, z_top + depth), (0.0, z_top + depth)]
    prof = np.array(lower + upper, dtype=np.float64)
    step = np.linalg.norm(np.diff(prof, axis=0, append=prof[:1]), axis=1)
    return prof[step > 1e-6]  # no repeated corner (a strut too short for its foot or head)


def strut_solid(
    top: np.ndarray,
    bottom_z: float,
    bottom: str,
    options: StrutOptions,
    overlap_mm: float = 0.4,
    phase_deg: float = 0.0,
    foot_mm: float | None = None,
    bottom_xy: np.ndarray | None = None,
):
    """One strut as a ``manifold3d.Manifold``: :func:`strut_profile` revolved, moved under ``top``.

    Parameters
    ----------
    top : (3,) float64, mm
        The supported point on the model's underside.
    phase_deg : float, degrees
        Turn of the polygonal strut about its axis.
    foot_mm : float or None
        Radius of the foot on the bed (see :func:`strut_profile`).
    bottom_xy : (2,) float64 or None, mm
        Where the strut's axis meets ``bottom_z``, when not under ``top``: the
        strut leans (sheared, so every layer is the same round section shifted).
    """
    from fabkit.meshops import manifold as m3

    prof = strut_profile(float(top[2]), bottom_z, bottom, options, overlap_mm, foot_mm)
    solid = m3.revolve(m3.cross_section([prof]), options.circular_segments)
    if phase_deg:
        solid = solid.rotate((0.0, 0.0, float(phase_deg)))
    if bottom_xy is not None:
        height = float(top[2]) - float(bottom_z)
        a, b = (np.asarray(bottom_xy, np.float64) - np.asarray(top[:2], np.float64)) / height
        z0 = float(top[2])
        solid = solid.transform([[1.0, 0.0, -a, a * z0], [0.0, 1.0, -b, b * z0], [0.0, 0.0, 1.0, 0.0]])
    return solid.translate((float(top[0]), float(top[1]), 0.0))
