"""Geometry the thickener needs: face and vertex normals, boundary loops, rim directions.

All functions take a triangle mesh in any length unit (the thicken stage
calls them in mm) and are vectorised with numpy.
"""

from __future__ import annotations

import numpy as np


def face_normals(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit face normals and face areas.

    Returns
    -------
    normals : (m, 3) float64
        Unit normals, right-handed in the face's corner order; zero for faces of zero area.
    areas : (m,) float64
    """
    T = V[F]
    c = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    d = np.linalg.norm(c, axis=1)
    n = c / np.where(d > 0, d, 1.0)[:, None]
    return n, 0.5 * d


def vertex_normals(V: np.ndarray, F: np.ndarray, fn: np.ndarray) -> np.ndarray:
    """(n, 3) float64 unit vertex normals, weighted by the faces' corner angles.

    A vertex whose weighted sum vanishes (a crumpled fan) takes the normal of
    its largest-angle face.
    """
    T = V[F]
    w = np.empty((len(F), 3))
    for k in range(3):
        a = T[:, (k + 1) % 3] - T[:, k]
        b = T[:, (k + 2) % 3] - T[:, k]
        na = np.linalg.norm(a, axis=1)
        nb = np.linalg.norm(b, axis=1)
        cosang = np.einsum("ij,ij->i", a, b) / np.maximum(na * nb, 1e-300)
        w[:, k] = np.arccos(np.clip(cosang, -1.0, 1.0))
    N = np.zeros_like(V)
    for k in range(3):
        np.add.at(N, F[:, k], fn * w[:, k : k + 1])
    length = np.linalg.norm(N, axis=1)
    weak = length < 1e-6
    if np.any(weak):
        # fall back to the face with the largest corner angle at that vertex
        best = np.full(len(V), -1.0)
        pick = np.zeros((len(V), 3))
        for k in range(3):
            upd = w[:, k] > best[F[:, k]]
            idx = F[upd, k]
            best[idx] = w[upd, k]
            pick[idx] = fn[upd]
        N[weak] = pick[weak]
        length = np.linalg.norm(N, axis=1)
    return N / np.where(length > 0, length, 1.0)[:, None]


def min_face_cosine(F: np.ndarray, fn: np.ndarray, vn: np.ndarray, n_vertices: int) -> np.ndarray:
    """(n,) float64: at each vertex, the smallest cosine between its normal and its faces' normals."""
    out = np.ones(n_vertices)
    for k in range(3):
        c = np.einsum("ij,ij->i", vn[F[:, k]], fn)
        np.minimum.at(out, F[:, k], c)
    return out


def directed_boundary(F: np.ndarray) -> np.ndarray:
    """Boundary edges in their face's orientation, and a check of the surface's orientation.

    Returns
    -------
    (b, 3) int64
        Rows ``(i, j, f)``: directed edge i -> j of face f with no face across it.

    Raises
    ------
    ValueError
        An edge used twice in the same direction (inconsistent orientation or a
        non-manifold edge) or by more than two faces.
    """
    m = len(F)
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    face = np.tile(np.arange(m), 3)
    n = int(F.max()) + 1 if m else 0
    key = E[:, 0] * n + E[:, 1]
    uniq, counts = np.unique(key, return_counts=True)
    if np.any(counts > 1):
        bad = uniq[counts > 1][:3]
        raise ValueError(
            f"{int(np.sum(counts > 1))} directed edges are used twice (the surface is not consistently "
            f"oriented or has non-manifold edges), e.g. {[(int(k // n), int(k % n)) for k in bad]}"
        )
    rkey = E[:, 1] * n + E[:, 0]
    has_twin = np.isin(rkey, key)
    return np.column_stack([E[~has_twin], face[~has_twin]]).astype(np.int64)


def rim_directions(V: np.ndarray, vn: np.ndarray, boundary: np.ndarray) -> np.ndarray:
    """(n, 3) float64: at boundary vertices, the unit direction out of the surface, perpendicular to the normal.

    For a boundary edge i -> j (interior on its left seen from the normal's
    side) the outward direction is (x_j - x_i) x n; a vertex averages its two
    boundary edges'. Zero at interior vertices.
    """
    out = np.zeros_like(V)
    if len(boundary) == 0:
        return out
    i, j = boundary[:, 0], boundary[:, 1]
    e = V[j] - V[i]
    nm = vn[i] + vn[j]
    d = np.cross(e, nm)
    d /= np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None]
    np.add.at(out, i, d)
    np.add.at(out, j, d)
    out -= np.einsum("ij,ij->i", out, vn)[:, None] * vn
    length = np.linalg.norm(out, axis=1)
    return out / np.where(length > 0, length, 1.0)[:, None]


def euler_characteristic(F: np.ndarray) -> int:
    """V - E + F over the vertices the faces use."""
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    n_e = len(np.unique(E, axis=0))
    return int(len(np.unique(F)) - n_e + len(F))


def vertex_neighbours(F: np.ndarray, n_vertices: int):
    """Sparse (n, n) adjacency of the mesh's edges, as a scipy CSR matrix of ones."""
    from scipy.sparse import coo_matrix

    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    A = coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n_vertices, n_vertices)).tocsr()
    A = ((A + A.T) > 0).astype(np.float64)
    return A
