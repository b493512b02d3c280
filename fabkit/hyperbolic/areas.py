"""Areas and lengths in constant curvature -1, 0 and +1.

Closed forms for disks (geodesic balls), circles, equilateral triangles and
bands, and the exact area of geodesic triangles given by their vertices in
any model of :mod:`fabkit.hyperbolic.distance`.
"""

from __future__ import annotations

import numpy as np

from fabkit.hyperbolic.isometries import recentre
from fabkit.hyperbolic.models import as_complex, halfplane_to_poincare

__all__ = [
    "disk_area",
    "circle_length",
    "equilateral_triangle_area",
    "band_area",
    "equidistant_factor",
    "horocyclic_band_area",
    "triangle_area",
    "stereographic_to_sphere",
]


def _check_curvature(curvature: float) -> float:
    k = float(curvature)
    if k not in (-1.0, 0.0, 1.0):
        raise ValueError(f"curvature must be -1, 0 or +1, got {curvature!r}")
    return k


def disk_area(radius, curvature: float = -1.0) -> np.ndarray:
    """Area of the geodesic disk of ``radius``: 2π(cosh r − 1), π r², 2π(1 − cos r)."""
    r = np.asarray(radius, dtype=np.float64)
    k = _check_curvature(curvature)
    if k < 0:
        return 4.0 * np.pi * np.sinh(r / 2.0) ** 2  # = 2π(cosh r − 1), without cancellation
    if k == 0:
        return np.pi * r**2
    return 4.0 * np.pi * np.sin(r / 2.0) ** 2


def circle_length(radius, curvature: float = -1.0) -> np.ndarray:
    """Length of the geodesic circle of ``radius``: 2π sinh r, 2π r, 2π sin r."""
    r = np.asarray(radius, dtype=np.float64)
    k = _check_curvature(curvature)
    if k < 0:
        return 2.0 * np.pi * np.sinh(r)
    if k == 0:
        return 2.0 * np.pi * r
    return 2.0 * np.pi * np.sin(r)


def equilateral_triangle_area(edge, curvature: float = -1.0) -> np.ndarray:
    """Area of the equilateral geodesic triangle of side ``edge``.

    Its angle ``alpha`` has ``cos alpha = cosh e / (1 + cosh e)`` (curvature
    −1; area π − 3α) or ``cos e / (1 + cos e)`` (curvature +1; area 3α − π).
    Written as ``6 atan(4 s / ((r + √3)(√3 r + 1)))`` with ``s = sinh²(e/2)``,
    ``r = √(3 + 4 s)`` (curvature +1: ``sin²``, ``√(3 − 4 s)``), the difference
    of π and 3α without its cancellation: a small triangle's area is
    √3/4 e² to full precision (the direct form is 0 or negative below e = 1e-8).
    """
    e = np.asarray(edge, dtype=np.float64)
    k = _check_curvature(curvature)
    if k == 0:
        return np.sqrt(3.0) / 4.0 * e**2
    root3 = np.sqrt(3.0)
    if k < 0:
        s = np.sinh(np.minimum(e, 100.0) / 2.0) ** 2  # past e = 100 the area is pi to the last bit
        r = np.sqrt(3.0 + 4.0 * s)
    else:
        s = np.sin(e / 2.0) ** 2
        r = np.sqrt(3.0 - 4.0 * s)
    return 6.0 * np.arctan(4.0 * s / ((r + root3) * (root3 * r + 1.0)))


def band_area(length, half_width, curvature: float = -1.0) -> np.ndarray:
    """Area of the points within ``half_width`` of a geodesic segment of ``length``, cut off by
    the perpendiculars at its ends: ``2 L sinh w``, ``2 L w``, ``2 L sin w``."""
    L = np.asarray(length, dtype=np.float64)
    w = np.asarray(half_width, dtype=np.float64)
    k = _check_curvature(curvature)
    return 2.0 * L * (np.sinh(w) if k < 0 else (w if k == 0 else np.sin(w)))


def equidistant_factor(r, curvature: float = -1.0) -> np.ndarray:
    """Length of the curve at distance ``r`` from a geodesic, per unit length of the geodesic:
    ``cosh r``, ``1``, ``cos r`` (the Fermi metric is ``dr^2 + factor^2 ds^2``)."""
    r = np.asarray(r, dtype=np.float64)
    k = _check_curvature(curvature)
    return np.cosh(r) if k < 0 else (np.ones_like(r) if k == 0 else np.cos(r))


def horocyclic_band_area(width_x, y_min, y_max) -> np.ndarray:
    """Area of ``{0 <= x <= width_x, y_min <= y <= y_max}`` in the half-plane: ``width_x (1/y_min − 1/y_max)``."""
    return np.asarray(width_x, dtype=np.float64) * (1.0 / np.asarray(y_min, dtype=np.float64) - 1.0 / np.asarray(y_max, dtype=np.float64))


def stereographic_to_sphere(z) -> np.ndarray:
    """Unit-sphere point of a stereographic plane point: ``(2x, 2y, 1 − |z|²) / (1 + |z|²)``.

    ``0`` goes to the pole ``(0, 0, 1)``; ``|z| = tan(r/2)`` at spherical distance ``r`` from it.

    Returns
    -------
    (..., 3) float64
    """
    z, _ = as_complex(z)
    a2 = np.abs(z) ** 2
    return np.stack([2 * z.real, 2 * z.imag, 1.0 - a2], axis=-1) / (1.0 + a2)[..., None]


def triangle_area(model: str, a, b, c, curvature: float = -1.0) -> np.ndarray:
    """Exact area of geodesic triangles given by their vertices.

    Hyperbolic: each triangle is moved by a disk isometry so that ``a`` sits at
    0 (which keeps the computation well conditioned anywhere in the plane), and
    ``tan(A/2) = |det(p, q, r)| / (1 − <p,q> − <q,r> − <r,p>)`` on the
    hyperboloid (in the half-plane, ``a`` is first taken to ``i`` by
    ``z -> (z - Re a) / Im a``, which is exact to rounding at any scale). Sphere: ``tan(E/2) = |p·(q×r)| / (1 + p·q + q·r + r·p)``
    (Van Oosterom–Strackee). Plane: half the cross product.

    Parameters
    ----------
    model : str
        ``poincare_disk``, ``upper_half_plane``, ``euclidean_plane`` or ``sphere_stereographic``.
    a, b, c : complex or (..., 2) float arrays, broadcastable
    curvature : float
        The model's curvature.

    Returns
    -------
    area : float64 array (unsigned), squared intrinsic units
    """
    from fabkit.hyperbolic.distance import MODEL_CURVATURE

    if MODEL_CURVATURE.get(model) != _check_curvature(curvature):
        raise ValueError(f"model {model!r} does not describe curvature {curvature!r}")
    a, _ = as_complex(a)
    b, _ = as_complex(b)
    c, _ = as_complex(c)
    if model == "euclidean_plane":
        return 0.5 * np.abs(((b - a) * np.conj(c - a)).imag)
    if model == "sphere_stereographic":
        p, q, r = (stereographic_to_sphere(x) for x in (a, b, c))
        num = np.abs(np.einsum("...i,...i->...", p, np.cross(q, r)))
        den = 1.0 + np.einsum("...i,...i->...", p, q) + np.einsum("...i,...i->...", q, r) + np.einsum("...i,...i->...", r, p)
        return 2.0 * np.arctan2(num, den)
    if model == "upper_half_plane":
        # z -> (z - Re a) / Im a takes a to i with relative rounding only; Cayley then takes i to 0
        q = halfplane_to_poincare((b - a.real) / a.imag)
        r = halfplane_to_poincare((c - a.real) / a.imag)
    elif model == "poincare_disk":
        q = recentre(a, b)
        r = recentre(a, c)
    else:
        raise ValueError(f"triangle_area: unsupported model {model!r}")
    # Hyperboloid images: p = (0, 0, 1); q, r from the disk points.
    def lift(z):
        d = (1.0 - np.abs(z)) * (1.0 + np.abs(z))
        return 2 * z.real / d, 2 * z.imag / d, (1.0 + np.abs(z) ** 2) / d

    q1, q2, q0 = lift(q)
    r1, r2, r0 = lift(r)
    det = np.abs(q1 * r2 - q2 * r1)
    # -<p,q> = q0, -<p,r> = r0, -<q,r> = q0 r0 - q1 r1 - q2 r2
    den = 1.0 + q0 + r0 + (q0 * r0 - q1 * r1 - q2 * r2)
    return 2.0 * np.arctan2(det, den)
