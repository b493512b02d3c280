"""Exact isometric embeddings in R^3 of regions the generators mesh.

They give the embed stage's tests (and its start) a known answer: Beltrami's
tractricoid for the horocyclic band ``y >= 1`` of the half-plane modulo
``x -> x + 2π``, the unit sphere for stereographic coordinates, the plane for
Euclidean ones.
"""

from __future__ import annotations

import numpy as np

from fabkit.hyperbolic.areas import stereographic_to_sphere
from fabkit.hyperbolic.models import as_complex

__all__ = ["tractricoid", "sphere", "plane", "exact_embedding"]


def tractricoid(uv) -> np.ndarray:
    """Beltrami's tractricoid: the half-plane point ``x + i y`` (``y >= 1``) at angle ``x``,
    radius ``1 / y`` and height ``arccosh y − sqrt(1 − 1/y²)``.

    The horocycle at height ``y`` becomes the circle of radius ``1/y`` (length
    ``2π / y``) and the vertical ``dy / y`` the tractrix, so the map is an
    isometry of the band modulo ``x -> x + 2π``; the rim ``y = 1`` is the
    unit circle at height 0.

    Parameters
    ----------
    uv : (n,) complex or (n, 2) float, ``Im >= 1``

    Returns
    -------
    (n, 3) float64, hyperbolic units
    """
    z, _ = as_complex(uv)
    y = z.imag
    if np.any(y < 1.0 - 1e-12):
        raise ValueError(f"the tractricoid holds only y >= 1; got y down to {y.min():.6g}")
    y = np.maximum(y, 1.0)
    r = 1.0 / y
    height = np.arccosh(y) - np.sqrt((1.0 - r) * (1.0 + r))
    return np.stack([r * np.cos(z.real), r * np.sin(z.real), height], axis=-1)


def sphere(uv) -> np.ndarray:
    """The unit sphere: stereographic coordinates to points of the sphere (0 to the pole (0, 0, 1))."""
    return stereographic_to_sphere(uv)


def plane(uv) -> np.ndarray:
    """The plane ``z = 0``: Euclidean coordinates as they are."""
    z, _ = as_complex(uv)
    return np.stack([z.real, z.imag, np.zeros_like(z.real)], axis=-1)


def exact_embedding(model: str, uv, period: dict | None = None) -> np.ndarray:
    """The exact isometric embedding of a mesh's vertices where one is known.

    ``euclidean_plane`` -> :func:`plane`, ``sphere_stereographic`` -> :func:`sphere`,
    ``upper_half_plane`` with period ``translation_x`` 2π and ``y >= 1`` -> :func:`tractricoid`.

    Raises
    ------
    ValueError
        When no exact embedding is known for the model and region.
    """
    if model == "euclidean_plane":
        return plane(uv)
    if model == "sphere_stereographic":
        return sphere(uv)
    if model == "upper_half_plane" and period and period.get("type") == "translation_x" and np.isclose(period["value"], 2 * np.pi):
        return tractricoid(uv)
    raise ValueError(f"no exact embedding known for model {model!r} with period {period!r}")
