"""Figures of merit of an embedding: residuals, dihedral angles, clearance, crossing faces."""

from __future__ import annotations

import numpy as np


def relative_residual(x: np.ndarray, springs: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """(|x_i - x_j| - rest) / rest per spring.

    Parameters
    ----------
    x : (n, 3) float64, hyperbolic units
    springs : (k, 2) int64
    rest : (k,) float64, hyperbolic units

    Returns
    -------
    (k,) float64, dimensionless
    """
    d = x[springs[:, 0]] - x[springs[:, 1]]
    return (np.sqrt(np.einsum("ij,ij->i", d, d)) - rest) / rest


def rms_max(res: np.ndarray) -> tuple[float, float]:
    """Root mean square and largest absolute value of residuals (0, 0 when empty)."""
    if len(res) == 0:
        return 0.0, 0.0
    return float(np.sqrt(np.mean(res * res))), float(np.max(np.abs(res)))


def interior_edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of faces sharing an edge.

    Returns
    -------
    fa, fb : (e,) int64
        Face indices of the two sides of every interior edge.
    """
    f = np.asarray(faces, dtype=np.int64)
    m = len(f)
    half = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    owner = np.tile(np.arange(m), 3)
    lo, hi = np.minimum(half[:, 0], half[:, 1]), np.maximum(half[:, 0], half[:, 1])
    order = np.lexsort((hi, lo))
    lo, hi, owner = lo[order], hi[order], owner[order]
    same = (lo[1:] == lo[:-1]) & (hi[1:] == hi[:-1])
    k = np.nonzero(same)[0]
    return owner[k], owner[k + 1]


def face_normals(x: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) unit normals (zero for degenerate faces)."""
    n = np.cross(x[faces[:, 1]] - x[faces[:, 0]], x[faces[:, 2]] - x[faces[:, 0]])
    norm = np.linalg.norm(n, axis=1)
    return n / np.where(norm > 0, norm, 1.0)[:, None]


def dihedral_deg(x: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Bend angle in degrees at every interior edge: 0 where flat, 180 where folded shut.

    Parameters
    ----------
    x : (n, 3) float64
    faces : (m, 3) int64, consistently oriented

    Returns
    -------
    (e,) float64, degrees
    """
    fa, fb = interior_edges(faces)
    nrm = face_normals(x, faces)
    c = np.clip(np.einsum("ij,ij->i", nrm[fa], nrm[fb]), -1.0, 1.0)
    return np.degrees(np.arccos(c))


def min_far_distance(x: np.ndarray, exclusion: float, pair_distance, radius: float) -> float | None:
    """Smallest R^3 distance between vertices at least ``exclusion`` apart on the surface.

    Searches pairs closer than ``radius`` (doubling it up to four times when
    no far pair is found). Returns None when no far pair is closer than
    ``16 * radius``.
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(x)
    r = float(radius)
    for _ in range(5):
        pairs = tree.query_pairs(r, output_type="ndarray")
        if len(pairs):
            far = pair_distance(pairs[:, 0], pairs[:, 1]) >= exclusion
            if np.any(far):
                p = pairs[far]
                return float(np.min(np.linalg.norm(x[p[:, 0]] - x[p[:, 1]], axis=1)))
        r *= 2
    return None


def _segments_hit_triangles(p0, p1, a, b, c, eps=1e-12):
    """Vectorised Möller-Trumbore: does segment p0-p1 cross triangle abc (strictly inside)?"""
    d = p1 - p0
    e1, e2 = b - a, c - a
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > eps
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = p0 - a
    u = inv * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    v = inv * np.einsum("ij,ij->i", d, q)
    t = inv * np.einsum("ij,ij->i", e2, q)
    return ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)


def intersecting_faces(x: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces that cross a face they share no vertex with (KD-tree broad phase, exact narrow phase).

    Prefers ``fabkit.meshops.intersect.intersecting_pairs`` when it exists.

    Returns
    -------
    (q,) int64, sorted indices of the faces taking part in a crossing.
    """
    faces = np.asarray(faces, dtype=np.int64)
    try:
        from fabkit.meshops.intersect import intersecting_pairs  # type: ignore[import-not-found]
    except ImportError:
        intersecting_pairs = None
    if intersecting_pairs is not None:
        pairs = np.asarray(intersecting_pairs(x, faces), dtype=np.int64).reshape(-1, 2)
        return np.unique(pairs)
    from scipy.spatial import cKDTree

    tri = x[faces]
    centre = tri.mean(axis=1)
    radius = np.max(np.linalg.norm(tri - centre[:, None, :], axis=2), axis=1)
    tree = cKDTree(centre)
    cand = tree.query_pairs(2 * float(radius.max()), output_type="ndarray")
    if len(cand) == 0:
        return np.zeros(0, dtype=np.int64)
    i, j = cand[:, 0], cand[:, 1]
    dist = np.linalg.norm(centre[i] - centre[j], axis=1)
    keep = dist <= radius[i] + radius[j]
    i, j = i[keep], j[keep]
    share = np.zeros(len(i), dtype=bool)
    for a in range(3):
        for b in range(3):
            share |= faces[i, a] == faces[j, b]
    i, j = i[~share], j[~share]
    hit = np.zeros(len(i), dtype=bool)
    for first, second in ((i, j), (j, i)):
        ta, tb = tri[first], tri[second]
        for k in range(3):
            hit |= _segments_hit_triangles(ta[:, k], ta[:, (k + 1) % 3], tb[:, 0], tb[:, 1], tb[:, 2])
    return np.unique(np.concatenate([i[hit], j[hit]]))
