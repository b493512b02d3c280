"""Self-intersections of a triangle mesh: which pairs of faces cross.

Broad phase: a k-d tree (``scipy.spatial.cKDTree``) on face centroids finds
the pairs whose bounding spheres meet; their axis-aligned boxes are then
compared. Narrow phase: an exact triangle-triangle test in the manner of
Moller (1997), vectorised over all candidate pairs: each triangle is cut by
the other's plane, the two cuts are intervals on the planes' common line, and
the triangles meet iff the intervals overlap. Coplanar pairs are tested in 2D
(edge crossings and vertex containment).

Pairs that share vertices are mesh neighbours and meet there by construction;
they count as intersecting only where they meet *beyond* what they share:

* one shared vertex: the two cuts overlap along a segment of positive length
  (the faces cross through each other near the vertex), or, if coplanar, they
  overlap with positive area;
* one shared edge: only coplanar faces folded onto each other overlap;
* three shared vertices: a duplicated face, always reported.

Faces of zero area take no part (they have no plane); the validate stage
reports them as degenerate.

Typical cost on 2 cores: about 1 s per 100 000 faces of a smooth surface.
"""

from __future__ import annotations

import numpy as np

#: Candidate pairs handled per vectorised batch (bounds peak memory to ~1 GB).
_BATCH = 400_000

#: Plane distances below this fraction of the pair's size (plus the coordinates' rounding) count as zero.
_REL_EPS = 1e-12

#: Shared-vertex pairs must overlap along more than this fraction of their size.
_REL_OVERLAP = 1e-9


def candidate_pairs(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Pairs of faces whose axis-aligned bounding boxes overlap.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64

    Returns
    -------
    (p, 2) int64
        ``a < b``; neighbours (faces sharing vertices) included.
    """
    from scipy.spatial import cKDTree

    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(F) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    T = V[F]
    centre = T.mean(axis=1)
    radius = np.linalg.norm(T - centre[:, None, :], axis=2).max(axis=1)
    lo, hi = T.min(axis=1), T.max(axis=1)

    # Faces grouped by size (radius within a factor 2), so that each k-d tree
    # query uses a radius fitted to the faces it pairs: a few long slivers
    # do not blow up the search for all.
    rpos = radius[radius > 0]
    r0 = float(rpos.min()) if len(rpos) else 1.0
    level = np.floor(np.log2(np.maximum(radius, r0) / r0)).astype(np.int64)
    groups = [np.flatnonzero(level == L) for L in np.unique(level)]
    trees = [cKDTree(centre[g]) for g in groups]
    rmax = [float(radius[g].max()) for g in groups]
    parts = []
    for gi, (g, tree) in enumerate(zip(groups, trees)):
        if len(g) > 1:
            pr = tree.query_pairs(2.0 * rmax[gi], output_type="ndarray")
            parts.append(g[pr])
        for gj in range(gi + 1, len(groups)):
            sd = tree.sparse_distance_matrix(trees[gj], rmax[gi] + rmax[gj], output_type="ndarray")
            if len(sd):
                parts.append(np.stack([g[sd["i"]], groups[gj][sd["j"]]], axis=1))
    if not parts:
        return np.zeros((0, 2), dtype=np.int64)
    P = np.sort(np.concatenate(parts).astype(np.int64), axis=1)
    a, b = P[:, 0], P[:, 1]
    # Bounding spheres, then boxes.
    keep = np.linalg.norm(centre[a] - centre[b], axis=1) <= radius[a] + radius[b]
    P = P[keep]
    a, b = P[:, 0], P[:, 1]
    keep = np.all(lo[a] <= hi[b], axis=1) & np.all(lo[b] <= hi[a], axis=1)
    return P[keep]


def _orient2(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(p,) twice the signed area of 2D triangles (a, b, c), each (p, 2)."""
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])


def _coplanar_overlap(P2: np.ndarray, Q2: np.ndarray, strict: np.ndarray) -> np.ndarray:
    """Do coplanar triangles overlap? P2, Q2: (p, 3, 2) projected corners.

    Separating-axis test: two triangles in the plane are disjoint iff one
    edge of either has the whole other triangle on its outer side. ``strict``
    (p,) bool counts only overlaps of positive area (for pairs that share
    vertices, whose shared corners and edges must not count): then an edge
    with the other triangle on its outer side *or on it* separates.
    """
    separated = np.zeros(len(P2), dtype=bool)
    for A, B in ((P2, Q2), (Q2, P2)):
        sigma = np.sign(_orient2(A[:, 0], A[:, 1], A[:, 2]))
        for i in range(3):
            a, b = A[:, i], A[:, (i + 1) % 3]
            s = np.stack([_orient2(a, b, B[:, k]) for k in range(3)], axis=1) * sigma[:, None]
            separated |= np.where(strict[:, None], s <= 0, s < 0).all(axis=1)
    return ~separated


def _cut_interval(T: np.ndarray, d: np.ndarray, D: np.ndarray):
    """Where the other plane cuts triangles T, as an interval along direction D.

    T : (p, 3, 3) corners; d : (p, 3) signed distances to the other plane,
    with zeros exact; D : (p, 3) unit direction of the planes' common line.
    Returns lo, hi (p,) and the 3D points at lo and hi, (p, 3) each.
    """
    pts = []
    ok = []
    for i in range(3):
        pts.append(T[:, i])
        ok.append(d[:, i] == 0)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        di, dj = d[:, i], d[:, j]
        cross = di * dj < 0
        denom = np.where(cross, di - dj, 1.0)
        s = np.where(cross, di / denom, 0.0)
        pts.append(T[:, i] + (T[:, j] - T[:, i]) * s[:, None])
        ok.append(cross)
    pts = np.stack(pts, axis=1)  # (p, 6, 3)
    ok = np.stack(ok, axis=1)  # (p, 6)
    t = np.einsum("pkc,pc->pk", pts, D)
    t_lo = np.where(ok, t, np.inf)
    t_hi = np.where(ok, t, -np.inf)
    ilo, ihi = t_lo.argmin(axis=1), t_hi.argmax(axis=1)
    r = np.arange(len(T))
    return t_lo[r, ilo], t_hi[r, ihi], pts[r, ilo], pts[r, ihi]


def _face_size(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(m,) float64: each face's largest bounding-box side."""
    T = V[F]
    return (T.max(axis=1) - T.min(axis=1)).max(axis=1)


def _test_pairs(V: np.ndarray, F: np.ndarray, P: np.ndarray, eps_abs: float, face_size: np.ndarray):
    """Narrow phase on a batch. Returns (hit (p,) bool, point (p, 3) float64).

    ``eps_abs``: the coordinates' own rounding; a pair's zero tolerance is
    that plus ``_REL_EPS`` times the pair's size.
    """
    a, b = P[:, 0], P[:, 1]
    Fa, Fb = F[a], F[b]
    shared = (Fa[:, :, None] == Fb[:, None, :]).sum(axis=(1, 2))
    TA, TB = V[Fa], V[Fb]
    pair_size = np.maximum(face_size[a], face_size[b])
    eps = (eps_abs + _REL_EPS * pair_size)[:, None]
    nA = np.cross(TA[:, 1] - TA[:, 0], TA[:, 2] - TA[:, 0])
    nB = np.cross(TB[:, 1] - TB[:, 0], TB[:, 2] - TB[:, 0])
    lA, lB = np.linalg.norm(nA, axis=1), np.linalg.norm(nB, axis=1)
    good = (lA > 0) & (lB > 0)
    nA = nA / np.where(lA > 0, lA, 1.0)[:, None]
    nB = nB / np.where(lB > 0, lB, 1.0)[:, None]
    dB = np.einsum("pkc,pc->pk", TB - TA[:, :1], nA)  # B's corners vs A's plane
    dA = np.einsum("pkc,pc->pk", TA - TB[:, :1], nB)
    dB = np.where(np.abs(dB) <= eps, 0.0, dB)
    dA = np.where(np.abs(dA) <= eps, 0.0, dA)
    sep = np.all(dB > 0, 1) | np.all(dB < 0, 1) | np.all(dA > 0, 1) | np.all(dA < 0, 1)
    # A face touching the other's plane only at the shared vertex cannot cross it.
    one_zero_B = ((dB == 0).sum(1) == 1) & (np.all(dB >= 0, 1) | np.all(dB <= 0, 1))
    one_zero_A = ((dA == 0).sum(1) == 1) & (np.all(dA >= 0, 1) | np.all(dA <= 0, 1))
    sep |= (shared == 1) & (one_zero_A | one_zero_B)
    coplanar = np.all(dB == 0, 1) | np.all(dA == 0, 1)
    centre = 0.5 * (TA.mean(axis=1) + TB.mean(axis=1))
    hit = np.zeros(len(P), dtype=bool)
    point = centre.copy()

    # Coplanar: 2D test in the plane, dropping the normal's dominant axis.
    cp = np.flatnonzero(good & coplanar & ~sep)
    if len(cp):
        axis = np.abs(nA[cp]).argmax(axis=1)
        keep = np.array([[1, 2], [0, 2], [0, 1]])[axis]  # (c, 2)
        P2 = np.take_along_axis(TA[cp], keep[:, None, :], axis=2)
        Q2 = np.take_along_axis(TB[cp], keep[:, None, :], axis=2)
        hit[cp] = _coplanar_overlap(P2, Q2, strict=shared[cp] > 0)

    # General position: overlap of the two cuts along the common line.
    gp = np.flatnonzero(good & ~coplanar & ~sep & (shared < 2))
    if len(gp):
        D = np.cross(nA[gp], nB[gp])
        D = D / np.maximum(np.linalg.norm(D, axis=1), 1e-300)[:, None]
        loA, hiA, pLoA, pHiA = _cut_interval(TA[gp], dA[gp], D)
        loB, hiB, pLoB, pHiB = _cut_interval(TB[gp], dB[gp], D)
        lo = np.maximum(loA, loB)
        hi = np.minimum(hiA, hiB)
        size = pair_size[gp]
        need = np.where(shared[gp] > 0, _REL_OVERLAP * size, 0.0)
        ok = np.where(shared[gp] > 0, hi - lo > need, hi >= lo)
        p_lo = np.where((loA >= loB)[:, None], pLoA, pLoB)
        p_hi = np.where((hiA <= hiB)[:, None], pHiA, pHiB)
        mid = 0.5 * (p_lo + p_hi)
        # Guard against ill-conditioned lines (nearly parallel planes): the
        # crossing found must lie on both triangles.
        k = np.flatnonzero(ok)
        if len(k):
            from fabkit.fab.distance import point_triangle_distance

            g = gp[k]
            tol = 1e-6 * size[k] + 10 * eps[g, 0]
            dA = point_triangle_distance(mid[k], TA[g, 0], TA[g, 1], TA[g, 2])
            dB_ = point_triangle_distance(mid[k], TB[g, 0], TB[g, 1], TB[g, 2])
            ok[k] = (dA <= tol) & (dB_ <= tol)
        hit[gp] = ok
        point[gp] = mid

    hit |= shared == 3
    return hit, point


def _scale_eps(V: np.ndarray) -> float:
    """The rounding of the coordinates themselves (a few ulps of the largest)."""
    if len(V) == 0:
        return 0.0
    return 8.0 * np.finfo(np.float64).eps * float(np.abs(V).max())


def intersecting_pairs(vertices: np.ndarray, faces: np.ndarray, *, return_points: bool = False):
    """Every pair of faces that intersect, beyond what they share as neighbours.

    Parameters
    ----------
    vertices : (n, 3) float64
        Any length unit.
    faces : (m, 3) int64
    return_points : bool
        Also return one point of each intersection.

    Returns
    -------
    pairs : (p, 2) int64
        Face indices ``a < b``, sorted lexicographically.
    points : (p, 3) float64, only if ``return_points``
        A point on each intersection (the middle of the crossing segment; for
        coplanar overlaps the mean of the two centroids), in the unit of
        ``vertices``.
    """
    V = np.ascontiguousarray(vertices, dtype=np.float64).reshape(-1, 3)
    F = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    C = candidate_pairs(V, F)
    eps = _scale_eps(V)
    size = _face_size(V, F)
    hits, pts = [], []
    for s in range(0, len(C), _BATCH):
        batch = C[s : s + _BATCH]
        h, p = _test_pairs(V, F, batch, eps, size)
        hits.append(batch[h])
        pts.append(p[h])
    pairs = np.concatenate(hits) if hits else np.zeros((0, 2), dtype=np.int64)
    points = np.concatenate(pts) if pts else np.zeros((0, 3), dtype=np.float64)
    pairs = pairs.astype(np.int64).reshape(-1, 2)
    points = points.reshape(-1, 3)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    pairs, points = pairs[order], points[order]
    if return_points:
        return pairs, points.reshape(-1, 3)
    return pairs


def intersecting_faces(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(q,) int64: sorted ids of the faces that take part in a self-intersection."""
    return np.unique(intersecting_pairs(vertices, faces).ravel()).astype(np.int64)


def pairs_between(
    vertices_a: np.ndarray, faces_a: np.ndarray, vertices_b: np.ndarray, faces_b: np.ndarray
) -> np.ndarray:
    """Pairs (i in A, j in B) of intersecting faces between two separate meshes.

    Returns
    -------
    (p, 2) int64
        Face index in A, face index in B.
    """
    Va = np.asarray(vertices_a, np.float64).reshape(-1, 3)
    Vb = np.asarray(vertices_b, np.float64).reshape(-1, 3)
    Fa = np.asarray(faces_a, np.int64).reshape(-1, 3)
    Fb = np.asarray(faces_b, np.int64).reshape(-1, 3) + len(Va)
    V = np.concatenate([Va, Vb])
    F = np.concatenate([Fa, Fb])
    C = candidate_pairs(V, F)
    C = C[(C[:, 0] < len(Fa)) & (C[:, 1] >= len(Fa))]
    eps = _scale_eps(V)
    size = _face_size(V, F)
    out = []
    for s in range(0, len(C), _BATCH):
        batch = C[s : s + _BATCH]
        h, _ = _test_pairs(V, F, batch, eps, size)
        out.append(batch[h])
    P = np.concatenate(out) if out else np.zeros((0, 2), dtype=np.int64)
    P = P.astype(np.int64).reshape(-1, 2)
    P[:, 1] -= len(Fa)
    return P
