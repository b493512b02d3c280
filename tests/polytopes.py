"""Volumes of convex polytopes by scipy's half-space intersection: closed forms the thicken tests compare manifold3d's unions with."""

from __future__ import annotations

import numpy as np


def convex_volume(halfspaces: np.ndarray, interior: np.ndarray) -> float:
    """Volume of the convex polytope {x : A x + b <= 0} (rows [A, b]); ``interior`` strictly inside it."""
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    return float(ConvexHull(HalfspaceIntersection(halfspaces, interior).intersections).volume)


def prism_halfspaces(section: np.ndarray, origin, X, Y, N, length: float) -> np.ndarray:
    """Half-spaces of the prism of a convex (across, up) polygon, from ``origin`` along unit X for ``length``.

    The polygon's points are ``origin + across Y + up N``; the rows are
    [A, b] with A x + b <= 0 inside.
    """
    rows = []
    centre = section.mean(axis=0)
    for (y0, z0), (y1, z1) in zip(section, np.roll(section, -1, axis=0)):
        n2 = np.array([z1 - z0, -(y1 - y0)])
        n2 *= np.sign(n2 @ (np.array([y0, z0]) - centre))  # outward
        n3 = n2[0] * Y + n2[1] * N
        rows.append(np.r_[n3, -n3 @ (origin + y0 * Y + z0 * N)])
    rows.append(np.r_[-X, X @ origin])
    rows.append(np.r_[X, -X @ (origin + length * X)])
    return np.array(rows)
