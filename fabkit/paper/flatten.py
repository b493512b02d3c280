"""Lay a piece flat: a least-squares conformal start, then the edge springs at their hyperbolic lengths.

A piece is a disk of triangles whose edges have exact hyperbolic lengths.
No flat layout keeps them all (the plane has no curvature to give), so the
piece is laid out to keep them as well as it can: first a least-squares
conformal map (Lévy et al. 2002; each triangle's own flat shape from its
three lengths, two far vertices pinned), which gets the shape right, then
``minimise sum ((|x_i - x_j| - l_ij) / l_ij)^2`` over the edges with
scipy's trust-region least squares and a sparse Jacobian, which gets the
lengths right. The result is in hyperbolic units, counter-clockwise like
the faces.
"""

from __future__ import annotations

import numpy as np


def _triangle_frames(lengths: np.ndarray) -> np.ndarray:
    """Flat corners of triangles with sides ``lengths[:, k]`` from corner k to k+1: (t, 3) complex."""
    l01, l12, l20 = lengths[:, 0], lengths[:, 1], lengths[:, 2]
    x = (l01**2 + l20**2 - l12**2) / (2 * l01)
    y = np.sqrt(np.maximum(l20**2 - x**2, 1e-30))
    return np.stack([np.zeros_like(l01), l01 + 0j, x + 1j * y], -1)


def conformal(faces: np.ndarray, edge_length, n_vertices: int) -> np.ndarray:
    """Least-squares conformal map of a disk of triangles.

    Parameters
    ----------
    faces : (t, 3) int64, local vertex ids, counter-clockwise
    edge_length : callable (u, v arrays) -> (k,) float64, hyperbolic units
    n_vertices : int

    Returns
    -------
    (n, 2) float64, up to a similarity
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.linalg import lsqr

    lengths = np.stack([edge_length(faces[:, k], faces[:, (k + 1) % 3]) for k in range(3)], -1)
    w = _triangle_frames(lengths)
    area2 = np.abs(((w[:, 1] - w[:, 0]) * np.conj(w[:, 2] - w[:, 0])).imag)
    coef = np.stack([w[:, 2] - w[:, 1], w[:, 0] - w[:, 2], w[:, 1] - w[:, 0]], -1) / np.sqrt(area2)[:, None]
    # pin the two vertices farthest apart along a breadth-first sweep (good enough: any two distinct will do)
    a = int(faces[0, 0])
    b = _farthest(faces, a, n_vertices)
    a = _farthest(faces, b, n_vertices)
    pinned = {a: 0.0 + 0.0j, b: 1.0 + 0.0j}
    free = np.array([v for v in range(n_vertices) if v not in pinned])
    col = -np.ones(n_vertices, dtype=np.int64)
    col[free] = np.arange(len(free))
    rows, cols, vals = [], [], []
    rhs = np.zeros(2 * len(faces))
    t = np.arange(len(faces))
    for k in range(3):
        v = faces[:, k]
        c = coef[:, k]
        fixed = col[v] < 0
        # complex equation sum c z = 0 -> real rows 2t (real part) and 2t+1 (imaginary part)
        f = ~fixed
        for r_off, cu, cv in ((0, c.real, -c.imag), (1, c.imag, c.real)):
            rows += [2 * t[f] + r_off, 2 * t[f] + r_off]
            cols += [2 * col[v[f]], 2 * col[v[f]] + 1]
            vals += [cu[f], cv[f]]
        for i in np.flatnonzero(fixed):
            z = pinned[int(v[i])]
            rhs[2 * i] -= c[i].real * z.real - c[i].imag * z.imag
            rhs[2 * i + 1] -= c[i].imag * z.real + c[i].real * z.imag
    A = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(2 * len(faces), 2 * len(free))).tocsr()
    sol = lsqr(A, rhs, atol=1e-12, btol=1e-12, iter_lim=20 * A.shape[1])[0]
    out = np.zeros((n_vertices, 2))
    out[free] = sol.reshape(-1, 2)
    for v, z in pinned.items():
        out[v] = (z.real, z.imag)
    return out


def _farthest(faces: np.ndarray, start: int, n: int) -> int:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    order = breadth_first_order(g, start, directed=False, return_predecessors=False)
    return int(order[-1])


def springs(x0: np.ndarray, edges: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Positions minimising the squared relative edge-length errors, from ``x0``.

    Parameters
    ----------
    x0 : (n, 2) float64
    edges : (k, 2) int64
    lengths : (k,) float64, hyperbolic units

    Returns
    -------
    (n, 2) float64
    """
    from scipy.optimize import least_squares
    from scipy.sparse import coo_matrix

    n, k = len(x0), len(edges)
    i, j = edges[:, 0], edges[:, 1]
    rows = np.repeat(np.arange(k), 4)
    cols = np.stack([2 * i, 2 * i + 1, 2 * j, 2 * j + 1], -1).ravel()
    sparsity = coo_matrix((np.ones(4 * k), (rows, cols)), shape=(k, 2 * n))

    def fun(x):
        p = x.reshape(-1, 2)
        return np.linalg.norm(p[i] - p[j], axis=1) / lengths - 1.0

    def jac(x):
        p = x.reshape(-1, 2)
        d = p[i] - p[j]
        r = np.maximum(np.linalg.norm(d, axis=1), 1e-300)
        g = d / (r * lengths)[:, None]
        vals = np.stack([g[:, 0], g[:, 1], -g[:, 0], -g[:, 1]], -1).ravel()
        return coo_matrix((vals, (rows, cols)), shape=(k, 2 * n)).tocsr()

    res = least_squares(fun, x0.ravel(), jac=jac, jac_sparsity=None, method="trf", tr_solver="lsmr",
                        x_scale=1.0, ftol=1e-12, xtol=1e-12, gtol=1e-12, max_nfev=200)
    del sparsity
    return res.x.reshape(-1, 2)


def flatten(faces: np.ndarray, edges: np.ndarray, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flat positions of a piece and the relative error of each edge.

    Parameters
    ----------
    faces : (t, 3) int64, local ids 0..n-1, counter-clockwise
    edges : (k, 2) int64, every edge of the faces once
    lengths : (k,) float64, hyperbolic units, the edges' targets

    Returns
    -------
    positions : (n, 2) float64, hyperbolic units (1 unit of the plane per unit of length)
    error : (k,) float64, ``|x_i - x_j| / l_ij - 1``
    """
    n = int(faces.max()) + 1
    lookup = {(int(a), int(b)): float(l) for (a, b), l in zip(edges, lengths)}

    def edge_length(u, v):
        return np.array([lookup.get((int(a), int(b)), lookup.get((int(b), int(a)), np.nan)) for a, b in zip(u, v)])

    x = conformal(faces, edge_length, n)
    d = np.linalg.norm(x[edges[:, 0]] - x[edges[:, 1]], axis=1)
    x *= float(np.sum(d * lengths) / np.sum(d * d))  # the best scale
    x = springs(x, edges, lengths)
    err = np.linalg.norm(x[edges[:, 0]] - x[edges[:, 1]], axis=1) / lengths - 1.0
    return x, err


def flipped(faces: np.ndarray, positions: np.ndarray) -> int:
    """How many triangles are clockwise (turned over) in the flat layout."""
    p = positions[:, 0] + 1j * positions[:, 1]
    a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
    return int(np.sum(((b - a) * np.conj(c - a)).imag > 0))
