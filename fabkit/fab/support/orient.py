"""Orientation on the bed: rotations, overhang and contact figures, auto-orientation.

A rotation ``R`` (3x3, proper) turns the model's coordinates into print
coordinates, z up. The model stands on the plane ``z = min z`` after it.

Figures of an orientation (all in mm², from the faces' areas and normals after
rotation):

* overhang area: faces whose outward normal points down more steeply than the
  overhang limit, ``n_z < -sin(overhang_deg)`` (``overhang_deg`` measured from
  the vertical, as slicers do: 45° is a face leaning 45° out of the vertical), not
  counting those lying on the bed;
* contact area: faces within ``contact_mm`` of the lowest point that face down
  the same way; they rest on the bed (or the base).

:func:`flat_directions` gives the two sides a model lies flat on (its thinnest
width vertical), for disks and other sheets.

:func:`auto_orientation` scores candidate "down" directions as Tweaker-3 does,
preferring little overhang and much contact: ``(overhang + a0) / (contact +
a0)``, with ``a0`` a small fraction of the surface area so that a model with no
flat face still ranks by overhang alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Faces within this height (mm) of the lowest point count as lying on the bed.
CONTACT_MM = 0.1


def rotation_from_euler_deg(angles_deg) -> np.ndarray:
    """Rotation matrix of extrinsic x, then y, then z rotations.

    Parameters
    ----------
    angles_deg : (3,) float, degrees
        ``[rx, ry, rz]``: rotate about the fixed x axis by ``rx``, then about
        the fixed y axis by ``ry``, then about z by ``rz`` (right hand rule).

    Returns
    -------
    (3, 3) float64
        ``Rz @ Ry @ Rx``.
    """
    rx, ry, rz = np.radians(np.asarray(angles_deg, dtype=np.float64).reshape(3))
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def euler_deg_from_rotation(R: np.ndarray) -> list[float]:
    """Inverse of :func:`rotation_from_euler_deg` (``ry`` in [-90°, 90°]); degrees."""
    R = np.asarray(R, dtype=np.float64)
    sy = -R[2, 0]
    ry = np.arcsin(np.clip(sy, -1.0, 1.0))
    if abs(sy) < 1 - 1e-9:
        rx = np.arctan2(R[2, 1], R[2, 2])
        rz = np.arctan2(R[1, 0], R[0, 0])
    else:  # gimbal lock: put everything in rz
        rx = 0.0
        rz = np.arctan2(-R[0, 1], R[1, 1])
    return [float(np.degrees(a)) for a in (rx, ry, rz)]


def rotation_down_to(direction: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``direction`` to -z.

    Parameters
    ----------
    direction : (3,) float
        The model's direction that should point down (need not be unit).

    Returns
    -------
    (3, 3) float64, proper rotation.
    """
    d = np.asarray(direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    target = np.array([0.0, 0.0, -1.0])
    c = float(d @ target)
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-12:  # d = +z: turn over about x
        return np.diag([1.0, -1.0, -1.0])
    axis = np.cross(d, target)
    s = np.linalg.norm(axis)
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def fibonacci_directions(n: int) -> np.ndarray:
    """(n, 3) float64 unit vectors spread evenly over the sphere (Fibonacci lattice)."""
    i = np.arange(n, dtype=np.float64) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(np.maximum(0.0, 1 - z * z))
    phi = np.pi * (3 - np.sqrt(5.0)) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def face_areas_normals(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Areas (m,) mm² and unit outward normals (m, 3) of triangles."""
    t = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)]
    cr = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    ln = np.linalg.norm(cr, axis=1)
    normals = np.divide(cr, ln[:, None], out=np.zeros_like(cr), where=ln[:, None] > 0)
    return 0.5 * ln, normals


@dataclass(frozen=True)
class OrientationFigures:
    """Overhang and contact of one orientation, mm²."""

    overhang_area_mm2: float
    contact_area_mm2: float


def overhang_mask(normals_z: np.ndarray, overhang_deg: float) -> np.ndarray:
    """Faces steeper than ``overhang_deg`` from the vertical, facing down: bool mask."""
    return normals_z < -np.sin(np.radians(overhang_deg))


def figures(
    vertices: np.ndarray,
    faces: np.ndarray,
    overhang_deg: float,
    floor_z: float | None = None,
    contact_mm: float = CONTACT_MM,
) -> OrientationFigures:
    """Overhang and contact areas of a mesh as it stands (z up).

    Parameters
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64
    overhang_deg : float, degrees from the vertical
    floor_z : float, mm, optional
        Height of the surface the model rests on; default its lowest point.
        Faces whose highest corner is within ``contact_mm`` of it are on it.
    """
    V = np.asarray(vertices, np.float64)
    F = np.asarray(faces, np.int64)
    area, normals = face_areas_normals(V, F)
    floor = V[:, 2].min() if floor_z is None else floor_z
    down = overhang_mask(normals[:, 2], overhang_deg)
    on_floor = V[F, 2].max(axis=1) <= floor + contact_mm
    contact = down & on_floor
    return OrientationFigures(float(area[down & ~on_floor].sum()), float(area[contact].sum()))


def candidate_directions(vertices: np.ndarray, n_sphere: int = 200, n_hull: int = 60) -> np.ndarray:
    """Candidate "down" directions: the current -z, the six axes, the normals
    of the largest convex-hull faces (where a model can rest flat) and a
    Fibonacci sphere.

    Returns
    -------
    (k, 3) float64 unit vectors, the current orientation (-z) first.
    """
    dirs = [np.array([[0.0, 0.0, -1.0]]), np.vstack([np.eye(3), -np.eye(3)])]
    try:
        from scipy.spatial import ConvexHull

        hull = ConvexHull(np.asarray(vertices, np.float64))
        eq = hull.equations  # outward normal (a, b, c) and offset
        tri = hull.points[hull.simplices]
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        # merge coplanar hull facets: round the normals
        key = np.round(eq[:, :3], 3)
        uniq, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.reshape(-1)
        sums = np.bincount(inv, weights=area)
        mean = np.column_stack([np.bincount(inv, weights=area * eq[:, k]) for k in range(3)])
        order = np.argsort(-sums, kind="stable")[:n_hull]
        n = mean[order]
        dirs.append(n / np.linalg.norm(n, axis=1, keepdims=True))
    except Exception:  # degenerate point sets (flat) have no 3D hull  # noqa: BLE001
        pass
    if n_sphere:
        dirs.append(fibonacci_directions(n_sphere))
    return np.vstack(dirs)


def score_directions(
    vertices: np.ndarray,
    faces: np.ndarray,
    directions: np.ndarray,
    overhang_deg: float,
    contact_mm: float = CONTACT_MM,
    chunk: int = 16,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Overhang area, contact area and score for each candidate "down" direction.

    Parameters
    ----------
    directions : (k, 3) float64 unit vectors
        ``d`` means: rotate so that ``d`` points to -z.

    Returns
    -------
    overhang_mm2, contact_mm2, score : three (k,) float64
        ``score = (overhang + a0) / (contact + a0)``, lower is better,
        ``a0 = 1e-3 * total area``.
    """
    V = np.asarray(vertices, np.float64)
    F = np.asarray(faces, np.int64)
    D = np.asarray(directions, np.float64)
    area, normals = face_areas_normals(V, F)
    sin_lim = np.sin(np.radians(overhang_deg))
    over = np.empty(len(D))
    cont = np.empty(len(D))
    for s in range(0, len(D), chunk):
        d = D[s : s + chunk]  # (c, 3)
        nz = -(normals @ d.T)  # (m, c): normal's z after rotation
        h = -(V @ d.T)  # (n, c): vertex heights after rotation
        hmin = h.min(axis=0)
        top = np.maximum(np.maximum(h[F[:, 0]], h[F[:, 1]]), h[F[:, 2]])  # (m, c)
        down = nz < -sin_lim
        on_floor = top <= hmin + contact_mm
        over[s : s + chunk] = area @ (down & ~on_floor)
        cont[s : s + chunk] = area @ (down & on_floor)
    a0 = 1e-3 * area.sum()
    return over, cont, (over + a0) / (cont + a0)


def auto_orientation(
    vertices: np.ndarray,
    faces: np.ndarray,
    overhang_deg: float,
    n_sphere: int = 200,
    directions: np.ndarray | None = None,
) -> np.ndarray:
    """Best rotation among candidate "down" directions.

    Parameters
    ----------
    directions : (k, 3) float64, optional
        The candidates; default :func:`candidate_directions`.

    Ties (scores within 1e-9 relative) keep the earliest candidate, so a model
    that already stands well is left as it is.

    Returns
    -------
    (3, 3) float64 rotation matrix.
    """
    D = candidate_directions(vertices, n_sphere=n_sphere) if directions is None else np.asarray(directions, float)
    _, _, score = score_directions(vertices, faces, D, overhang_deg)
    best = int(np.flatnonzero(score <= score.min() * (1 + 1e-9))[0])
    return rotation_down_to(D[best])


def flat_directions(vertices: np.ndarray) -> np.ndarray:
    """The two "down" directions that lay the model flat: along its thinnest width.

    The width of the convex hull along a unit vector ``n`` is
    ``max(v . n) - min(v . n)``; the smallest over the hull's facet normals is
    the model's thickness when lying flat (exact for the minimum over facet
    directions, which is where a flat print rests).

    Returns
    -------
    (2, 3) float64
        ``n`` and ``-n``; :func:`auto_orientation` picks the better side.
    """
    from scipy.spatial import ConvexHull

    V = np.asarray(vertices, np.float64)
    hull = ConvexHull(V)
    normals = hull.equations[:, :3]
    proj = V[hull.vertices] @ normals.T  # (h, f)
    width = proj.max(axis=0) - proj.min(axis=0)
    n = normals[int(np.argmin(width))]
    n = n / np.linalg.norm(n)
    return np.vstack([n, -n])
