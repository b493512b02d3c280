"""Surfaces with closed-form figures, built directly as fabkit.mesh objects, to test and benchmark check, thicken and simplify."""

from __future__ import annotations

import numpy as np

from fabkit.mesh import EDGE, Embedding, IntrinsicMesh


def grid_faces(nx: int, ny: int) -> np.ndarray:
    """(2 (nx-1)(ny-1), 3) int64 faces of an nx-by-ny vertex grid, counter-clockwise in (x, y)."""
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    return np.r_[np.c_[a, b, d], np.c_[a, d, c]].astype(np.int64)


def as_pipeline(positions: np.ndarray, faces: np.ndarray, labels: np.ndarray | None = None):
    """(IntrinsicMesh, Embedding) with the embedded edge lengths as rest lengths (a flat-model stand-in)."""
    P = np.asarray(positions, np.float64)
    F = np.asarray(faces, np.int64)
    E = np.unique(np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1), axis=0)
    rest = np.linalg.norm(P[E[:, 0]] - P[E[:, 1]], axis=1)
    surface = IntrinsicMesh(
        uv=P[:, :2].copy(),
        faces=F,
        springs=E,
        rest=rest,
        spring_kind=np.full(len(E), EDGE, np.int8),
        model="euclidean_plane",
        curvature=0.0,
        face_labels=labels,
        label_names=["surface"] if labels is None else [f"l{k}" for k in range(int(labels.max()) + 1)],
    )
    return surface, Embedding(positions=P, residual=np.zeros(len(E)))


def height_field(xs: np.ndarray, ys: np.ndarray, z) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) and faces of the graph z(x, y) over the grid xs by ys."""
    X, Y = np.meshgrid(xs, ys)
    V = np.c_[X.ravel(), Y.ravel(), z(X, Y).ravel()]
    return V, grid_faces(len(xs), len(ys))


def ridge(c: float = 0.15, width: float = 12.0, depth: float = 4.0, dx: float = 0.05, dy: float = 0.4):
    """A sheet with a valley at x = 4 and a crest at x = 8, both of curvature radius about ``c``.

    z = sqrt(c^2 + (x-4)^2) - sqrt(c^2 + (x-8)^2): flat, a 63 degree slope, flat.
    Sharper than half a 1.6 mm wall at both bends, yet its parts stay far apart.
    """
    xs = np.arange(0.0, width + 1e-9, dx)
    ys = np.arange(0.0, depth + 1e-9, dy)
    return height_field(xs, ys, lambda x, y: np.sqrt(c * c + (x - 4) ** 2) - np.sqrt(c * c + (x - 8) ** 2))


def spherical_cap(R: float, theta: float, rings: int = 24):
    """A cap of the sphere of radius R (centre at the origin) up to polar angle ``theta``.

    Returns vertices (n, 3) and faces (m, 3), normals pointing away from the centre.
    """
    from scipy.spatial import Delaunay

    pts = [np.zeros((1, 2))]
    for r in range(1, rings + 1):
        k = 6 * r
        phi = np.linspace(0, 2 * np.pi, k, endpoint=False) + 0.5 * r
        pts.append(np.c_[np.cos(phi), np.sin(phi)] * (r / rings))
    uv = np.concatenate(pts)
    F = Delaunay(uv).simplices.astype(np.int64)
    th = theta * np.linalg.norm(uv, axis=1)
    ang = np.arctan2(uv[:, 1], uv[:, 0])
    V = np.c_[R * np.sin(th) * np.cos(ang), R * np.sin(th) * np.sin(ang), R * np.cos(th)]
    T = V[F]
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    flip = np.einsum("ij,ij->i", n, T.mean(axis=1)) < 0
    F[flip] = F[flip][:, ::-1]
    return V, F


def tube(radius: float, length: float, n_around: int = 48, n_along: int = 40):
    """An open cylinder of the given radius about the z axis, normals outward: vertices, faces."""
    phi = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    z = np.linspace(0, length, n_along)
    P, Z = np.meshgrid(phi, z)
    V = np.c_[radius * np.cos(P.ravel()), radius * np.sin(P.ravel()), Z.ravel()]
    idx = np.arange(n_along * n_around).reshape(n_along, n_around)
    a, b = idx[:-1], np.roll(idx[:-1], -1, axis=1)
    c, d = idx[1:], np.roll(idx[1:], -1, axis=1)
    F = np.r_[np.c_[a.ravel(), b.ravel(), d.ravel()], np.c_[a.ravel(), d.ravel(), c.ravel()]]
    return V, F.astype(np.int64)
