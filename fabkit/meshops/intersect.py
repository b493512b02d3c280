"""Self-intersections of a triangle mesh: which pairs of faces cross.

Broad phase: every pair of faces whose axis-aligned bounding boxes overlap,
from a bounding-volume hierarchy over the faces in Morton order walked
against itself level by level (:func:`box_pairs`); its work is about
n log n plus the pairs found, so long thin faces (a plate's, a strut's)
cost only the boxes along them. Narrow phase: an exact triangle-triangle test in the manner of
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

Typical cost on 2 cores: about 1.5 s per 100 000 faces of a smooth surface,
two thirds of it the narrow phase (``python benchmarks/fab.py`` measures it).
"""

from __future__ import annotations

import numpy as np

#: Candidate pairs handled per vectorised batch (bounds peak memory to ~1 GB).
_BATCH = 400_000

#: Plane distances below this fraction of the pair's size (plus the coordinates' rounding) count as zero.
_REL_EPS = 1e-12

#: Shared-vertex pairs must overlap along more than this fraction of their size.
_REL_OVERLAP = 1e-9


#: Node pairs expanded per vectorised step of the tree walk (bounds peak memory to a few hundred MB).
_WALK_BATCH = 1_000_000

#: Boxes per leaf of the tree walked by :func:`box_pairs` (tested all against all).
_BUCKET = 4


def _spread_bits(x: np.ndarray) -> np.ndarray:
    """(n,) uint64 < 2**21 -> the same bits two zeros apart (for 63-bit Morton codes)."""
    x = x.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F), (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def box_pairs(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Every pair of closed axis-aligned boxes that overlap (touching counts).

    A bounding-volume hierarchy walked against itself, level by level, all
    node pairs of a level at once: the boxes are sorted along a Morton curve
    of their centres, the tree is the complete binary tree over that order
    (a node's box bounds its leaves' boxes), and a pair of nodes is split
    into its children's pairs only while the two boxes overlap. The work is
    about n log n plus the number of overlapping pairs, whatever the boxes'
    sizes and shapes: a long thin box meets only the boxes along it.

    Parameters
    ----------
    lo, hi : (n, 3) float64
        Corners of the boxes (any length unit). A box with a NaN corner
        meets nothing.

    Returns
    -------
    (p, 2) int64
        Box indices ``i < j``, each overlapping pair once, in no particular order.
    """
    lo = np.asarray(lo, np.float64).reshape(-1, 3)
    hi = np.asarray(hi, np.float64).reshape(-1, 3)
    n = len(lo)
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    centre = 0.5 * (lo + hi)
    finite = np.all(np.isfinite(centre), axis=1)
    c = np.where(finite[:, None], centre, 0.0)
    c0 = c[finite].min(axis=0) if finite.any() else np.zeros(3)
    span = float((c[finite].max(axis=0) - c0).max()) if finite.any() else 0.0
    q = np.clip((c - c0) * ((2**21 - 1) / span if span > 0 else 0.0), 0, 2**21 - 1).astype(np.uint64)
    code = _spread_bits(q[:, 0]) | (_spread_bits(q[:, 1]) << np.uint64(1)) | (_spread_bits(q[:, 2]) << np.uint64(2))
    order = np.argsort(code, kind="stable")

    # The complete tree over buckets of _BUCKET consecutive boxes (padding
    # boxes are empty: +inf, -inf, and so are NaN boxes: they meet nothing).
    nb = -(-n // _BUCKET)
    depth = max(0, int(np.ceil(np.log2(nb))))
    slots = _BUCKET << depth
    lo_s = np.full((slots, 3), np.inf)
    hi_s = np.full((slots, 3), -np.inf)
    ok = finite[order]
    lo_s[:n][ok], hi_s[:n][ok] = lo[order][ok], hi[order][ok]
    lo_s = lo_s.reshape(-1, _BUCKET, 3)
    hi_s = hi_s.reshape(-1, _BUCKET, 3)
    levels = [(np.ascontiguousarray(lo_s.min(axis=1).T), np.ascontiguousarray(hi_s.max(axis=1).T))]
    for _ in range(depth):
        lo_c, hi_c = levels[-1]
        levels.append((np.minimum(lo_c[:, 0::2], lo_c[:, 1::2]), np.maximum(hi_c[:, 0::2], hi_c[:, 1::2])))
    levels.reverse()  # levels[d]: (3, 2**d) boxes of the nodes at depth d

    # Walk: node pairs (a <= b) of one depth whose boxes overlap.
    A = np.zeros(1, np.int64)
    B = np.zeros(1, np.int64)
    for d in range(depth):
        lo_d, hi_d = levels[d + 1]
        next_a, next_b = [], []
        for s in range(0, len(A), _WALK_BATCH):
            a, b = A[s : s + _WALK_BATCH], B[s : s + _WALK_BATCH]
            same = a == b
            sa, da, db = a[same], a[~same], b[~same]
            # A node with itself: (left, left), (left, right), (right, right);
            # two nodes a < b: the four pairs of their children (still first < second).
            ca = np.concatenate([2 * sa, 2 * sa, 2 * sa + 1, 2 * da, 2 * da, 2 * da + 1, 2 * da + 1])
            cb = np.concatenate([2 * sa, 2 * sa + 1, 2 * sa + 1, 2 * db, 2 * db + 1, 2 * db, 2 * db + 1])
            for k in range(3):
                keep = (lo_d[k, ca] <= hi_d[k, cb]) & (lo_d[k, cb] <= hi_d[k, ca])
                ca, cb = ca[keep], cb[keep]
            next_a.append(ca)
            next_b.append(cb)
        A, B = np.concatenate(next_a), np.concatenate(next_b)
        if len(A) == 0:
            return np.zeros((0, 2), dtype=np.int64)

    # Leaves: the boxes of two overlapping buckets, all against all.
    upper = np.triu(np.ones((_BUCKET, _BUCKET), bool), 1)
    out = []
    for s in range(0, len(A), _WALK_BATCH // _BUCKET):
        a, b = A[s : s + _WALK_BATCH // _BUCKET], B[s : s + _WALK_BATCH // _BUCKET]
        la, ha, lb, hb = lo_s[a], hi_s[a], lo_s[b], hi_s[b]  # (p, bucket, 3)
        m = np.where((a == b)[:, None, None], upper, True)
        for k in range(3):
            m &= (la[:, :, None, k] <= hb[:, None, :, k]) & (lb[:, None, :, k] <= ha[:, :, None, k])
        p, i, j = np.nonzero(m)
        out.append(np.stack([order[a[p] * _BUCKET + i], order[b[p] * _BUCKET + j]], axis=1))
    return np.sort(np.concatenate(out), axis=1)


def candidate_pairs(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Pairs of faces whose axis-aligned bounding boxes overlap (touching counts).

    See :func:`box_pairs`: about n log n plus the pairs found, however long
    and thin some faces are.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64

    Returns
    -------
    (p, 2) int64
        ``a < b``; neighbours (faces sharing vertices) included.
    """
    V = np.asarray(vertices, dtype=np.float64)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(F) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    T = V[F]
    return box_pairs(T.min(axis=1), T.max(axis=1))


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
            from fabkit.meshops.distance import point_triangle_distance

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


def intersecting_pairs(
    vertices: np.ndarray, faces: np.ndarray, *, return_points: bool = False, involving: np.ndarray | None = None
):
    """Every pair of faces that intersect, beyond what they share as neighbours.

    Parameters
    ----------
    vertices : (n, 3) float64
        Any length unit.
    faces : (m, 3) int64
    return_points : bool
        Also return one point of each intersection.
    involving : (m,) bool, optional
        Only the pairs with at least one face marked here (to check the
        faces a repair changed against the whole mesh).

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
    if involving is not None:
        mark = np.asarray(involving, dtype=bool)
        C = C[mark[C[:, 0]] | mark[C[:, 1]]]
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
