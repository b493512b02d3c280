"""Checks of a user's mesh before it becomes an intrinsic mesh: each names the problem in one line.

Every check raises :class:`~fabkit.errors.StageFailed` with the file's name,
the count of bad elements and the first of them, and the hint
``surface.path``. Vertices are named as the file numbers them (``number``:
from 1 in an OBJ, from 0 in a PLY or OFF), so that the user can find them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fabkit.errors import StageFailed


def fail(path: Path, message: str) -> StageFailed:
    return StageFailed(f"{path.name}: {message}", hint="surface.path: fix the mesh file")


def check_topology(path: Path, faces: np.ndarray, number: np.ndarray) -> None:
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    rep = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    if rep.any():
        i = int(np.flatnonzero(rep)[0])
        raise fail(path, f"{int(rep.sum())} faces repeat a vertex (first: the face on vertices {number[faces[i]].tolist()})")
    key = np.sort(faces, axis=1)
    _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    if (counts > 1).any():
        inv = inv.ravel()
        dup = int(np.flatnonzero(counts[inv] > 1)[0])
        raise fail(path, f"{int((counts - 1).sum())} duplicate faces (first: two faces on vertices {sorted(number[faces[dup]].tolist())})")
    he = np.stack([faces, np.roll(faces, -1, axis=1)], -1).reshape(-1, 2)
    ekey = np.sort(he, axis=1)
    edges, einv, ecount = np.unique(ekey, axis=0, return_inverse=True, return_counts=True)
    einv = einv.ravel()
    if (ecount > 2).any():
        k = int(np.flatnonzero(ecount > 2)[0])
        raise fail(
            path, f"{int((ecount > 2).sum())} non-manifold edges, shared by more than two faces (first: edge {number[edges[k]].tolist()}, {int(ecount[k])} faces)"
        )
    # vertices where two fans of faces meet only at the vertex
    m = len(faces)
    corner = np.arange(3 * m).reshape(m, 3)  # corner (f, k) of vertex faces[f, k]
    he_corner_a = corner.reshape(-1)  # halfedge 3f+k starts at corner (f, k)
    he_corner_b = np.roll(corner, -1, axis=1).reshape(-1)
    order = np.argsort(einv, kind="stable")
    inner = np.flatnonzero(ecount == 2)
    starts = np.searchsorted(einv[order], inner)
    h1, h2 = order[starts], order[starts + 1]
    # the two halfedges of an interior edge: join the corners of the same vertex
    same = he[h1, 0] == he[h2, 0]
    pa = np.where(same, he_corner_a[h2], he_corner_b[h2])
    pb = np.where(same, he_corner_b[h2], he_corner_a[h2])
    rows = np.concatenate([he_corner_a[h1], he_corner_b[h1]])
    cols = np.concatenate([pa, pb])
    g = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * m, 3 * m))
    _, comp = connected_components(g, directed=False)
    vert = faces.reshape(-1)
    fans = np.unique(np.stack([vert, comp], -1), axis=0)
    per_vertex = np.bincount(fans[:, 0])
    if (per_vertex > 1).any():
        v = int(np.flatnonzero(per_vertex > 1)[0])
        raise fail(path, f"{int((per_vertex > 1).sum())} non-manifold vertices, where separate sheets of faces touch (first: vertex {number[v]})")


def check_domain(path: Path, z: np.ndarray, model: str, number: np.ndarray) -> None:
    if model == "poincare_disk":
        bad = np.abs(z) >= 1.0
        what = "outside the Poincaré disk (|x + iy| >= 1)"
    elif model == "upper_half_plane":
        bad = z.imag <= 0.0
        what = "outside the upper half-plane (y <= 0)"
    else:
        return
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise fail(path, f"{int(bad.sum())} vertices lie {what} (first: vertex {number[i]} at ({z[i].real:g}, {z[i].imag:g}))")


def check_faces(path: Path, model: str, K: int, z: np.ndarray, faces: np.ndarray, number: np.ndarray) -> None:
    from fabkit.hyperbolic import distance
    from fabkit.surfaces._common import unique_edges

    e, _, _ = unique_edges(faces)
    d = distance(model, z[e[:, 0]], z[e[:, 1]], K)
    if (d <= 0).any():
        k = int(np.flatnonzero(d <= 0)[0])
        raise fail(path, f"{int((d <= 0).sum())} edges join vertices at the same x, y (first: edge {number[e[k]].tolist()})")
    a, b, c = z[faces[:, 0]], z[faces[:, 1]], z[faces[:, 2]]
    s = ((b - a) * np.conj(c - a)).imag
    tiny = np.abs(s) <= 1e-14 * np.maximum(np.abs(b - a), np.abs(c - a)) ** 2
    if tiny.any():
        i = int(np.flatnonzero(tiny)[0])
        raise fail(path, f"{int(tiny.sum())} faces have zero area in the x, y plane (first: the face on vertices {number[faces[i]].tolist()})")


def check_oriented(path: Path, faces: np.ndarray) -> None:
    he = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    if len(np.unique(he, axis=0)) != len(he):
        raise fail(
            path,
            "the faces overlap in the x, y plane (the mesh folds over itself, or is not orientable): "
            "the coordinates must be a flat picture of the surface in the model",
        )
