"""Figures of merit of an embedding: residuals, dihedral angles, clearance (crossing faces: :mod:`fabkit.meshops.intersect`)."""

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
