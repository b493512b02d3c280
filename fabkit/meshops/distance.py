"""Distances from points to a triangle mesh, vectorised (closest point on a triangle, after Ericson)."""

from __future__ import annotations

import numpy as np


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(k,) float64: distance from each point p[i] to triangle (a[i], b[i], c[i]); all (k, 3)."""
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    denom = va + vb + vc
    with np.errstate(divide="ignore", invalid="ignore"):
        v = vb / denom
        w = vc / denom
    q = a + ab * v[:, None] + ac * w[:, None]  # interior
    # Regions, later assignments win where they apply (they exclude each other).
    def put(mask, val):
        q[mask] = val[mask]

    with np.errstate(divide="ignore", invalid="ignore"):
        m = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        put(m, b + (c - b) * t[:, None])
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t = d2 / (d2 - d6)
        put(m, a + ac * t[:, None])
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t = d1 / (d1 - d3)
        put(m, a + ab * t[:, None])
    put((d6 >= 0) & (d5 <= d6), c)
    put((d3 >= 0) & (d4 <= d3), b)
    put((d1 <= 0) & (d2 <= 0), a)
    return np.linalg.norm(p - q, axis=1)


def points_to_mesh(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray, k: int = 8) -> np.ndarray:
    """(s,) float64: exact distance from each point to the mesh.

    Triangles are grouped by size (radius within a factor 2). In each group
    the ``k`` triangles with the nearest centroids are tried first; a point
    whose answer could still be beaten by a triangle further down the list
    (its k-th centroid is closer than the distance found plus the group's
    largest radius) is retried with twice as many, until none can.
    """
    from scipy.spatial import cKDTree

    P = np.asarray(points, np.float64).reshape(-1, 3)
    T = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)]
    best = np.full(len(P), np.inf)
    if len(T) == 0 or len(P) == 0:
        return best
    centre = T.mean(axis=1)
    radius = np.linalg.norm(T - centre[:, None, :], axis=2).max(axis=1)
    r0 = max(float(radius[radius > 0].min()) if np.any(radius > 0) else 1.0, 1e-300)
    level = np.floor(np.log2(np.maximum(radius, r0) / r0)).astype(np.int64)
    for L in np.unique(level):
        g = np.flatnonzero(level == L)
        Tg = T[g]
        r_max = float(radius[g].max())
        tree = cKDTree(centre[g])
        todo = np.arange(len(P))
        kk = int(min(k, len(g)))
        while len(todo):
            dist, idx = tree.query(P[todo], k=kk)
            dist = dist.reshape(len(todo), kk)
            idx = idx.reshape(len(todo), kk)
            # A group can only help points whose nearest centroid is within best + r_max.
            useful = dist[:, 0] < best[todo] + r_max
            todo, dist, idx = todo[useful], dist[useful], idx[useful]
            for col in range(kk):
                tri = Tg[idx[:, col]]
                best[todo] = np.minimum(best[todo], point_triangle_distance(P[todo], tri[:, 0], tri[:, 1], tri[:, 2]))
            if kk >= len(g):
                break
            todo = todo[dist[:, -1] < best[todo] + r_max]
            kk = int(min(2 * kk, len(g)))
    return best


def sample_surface(vertices: np.ndarray, faces: np.ndarray, count: int, seed: int = 0) -> np.ndarray:
    """(count + k, 3) float64: area-weighted random points on the mesh, plus up to ``count`` of its vertices."""
    rng = np.random.default_rng(seed)
    V = np.asarray(vertices, np.float64)
    T = V[np.asarray(faces, np.int64)]
    area = 0.5 * np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1)
    if area.sum() <= 0:
        return V.copy()
    f = rng.choice(len(T), size=count, p=area / area.sum())
    r1, r2 = rng.random(count), rng.random(count)
    flip = r1 + r2 > 1
    r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
    pts = T[f, 0] + (T[f, 1] - T[f, 0]) * r1[:, None] + (T[f, 2] - T[f, 0]) * r2[:, None]
    used = np.unique(faces)
    if len(used) > count:
        used = rng.choice(used, size=count, replace=False)
    return np.concatenate([pts, V[used]])


def hausdorff(va, fa, vb, fb, samples: int = 10000) -> float:
    """Largest distance, either way, between two meshes, from sampled points and vertices (mm if they are)."""
    pa = sample_surface(va, fa, samples, seed=1)
    pb = sample_surface(vb, fb, samples, seed=2)
    return float(max(points_to_mesh(pa, vb, fb).max(initial=0.0), points_to_mesh(pb, va, fa).max(initial=0.0)))
