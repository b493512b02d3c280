"""Wall thickness by rays cast inward, as Blender's 3D-Print Toolbox measures it."""

from __future__ import annotations

import numpy as np


def inward_thickness(
    vertices: np.ndarray,
    faces: np.ndarray,
    *,
    samples: int = 2000,
    face_ids: np.ndarray | None = None,
    seed: int = 0,
    max_mm: float = 20.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Distance from sampled surface points, along the inward face normal, to where the ray leaves the solid.

    Parameters
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64, outward
    samples : int
        Points, drawn area-weighted over ``face_ids`` (default all faces).
    face_ids : (k,) int64, optional
        Faces to sample from.
    max_mm : float
        Ray length, mm (long rays are slow in manifold3d); a ray that does not leave
        the solid within it (a wall thicker than that, or an open mesh) gives ``inf``.

    Returns
    -------
    thickness : (s,) float64, mm
    points : (s, 3) float64, mm
        The sampled points.
    """
    from fabkit.meshops import manifold as m3

    V = np.asarray(vertices, np.float64)
    F = np.asarray(faces, np.int64)
    ids = np.arange(len(F)) if face_ids is None else np.asarray(face_ids, np.int64)
    T = V[F[ids]]
    c = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    area = 0.5 * np.linalg.norm(c, axis=1)
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(ids), size=samples, p=area / area.sum())
    r1, r2 = rng.random(samples), rng.random(samples)
    flip = r1 + r2 > 1
    r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
    Tp = T[pick]
    pts = Tp[:, 0] + (Tp[:, 1] - Tp[:, 0]) * r1[:, None] + (Tp[:, 2] - Tp[:, 0]) * r2[:, None]
    n = c[pick] / np.linalg.norm(c[pick], axis=1)[:, None]
    out = np.full(samples, np.inf)
    m, status = m3.try_from_arrays(V, F, precision="float32")
    if status != m3.OK:  # not a closed solid: no ray leaves it
        return out, pts
    scale = float(np.abs(V).max()) if len(V) else 1.0
    eps = 1e-5 * max(scale, 1.0)  # above float32 rounding of the manifold's vertices
    for k in range(samples):
        o = pts[k] - eps * n[k]
        hits = m.ray_cast(o, pts[k] - max_mm * n[k])
        for h in hits:  # h.distance is the fraction of the segment; use the hit position
            d = float(np.linalg.norm(np.asarray(h.position, np.float64) - o))
            if d > 0:
                out[k] = d + eps
                break
    return out, pts
