"""Geodesics, equidistant curves (hypercycles), horocycles and circles.

Fermi coordinates ``(s, r)`` about a geodesic ``g``: the point at signed
distance ``r`` from ``g`` whose foot on ``g`` lies at arclength ``s``. The
metric is ``ds^2 = dr^2 + cosh^2 r ds^2``, so the hypercycle ``r = d`` over an
arc of ``g`` of length ``L`` has length ``L cosh d``, and the curves
``s = const`` are geodesics perpendicular to ``g``. Here ``g`` is the imaginary
axis of the half-plane (``s = 0`` at ``i``, ``r > 0`` towards ``Re z > 0``),
which the Cayley map sends to the real diameter of the disk.

Horocyclic coordinates: in the half-plane the horocycles about infinity are
the lines ``Im z = y``, of length ``|dx| / y``.
"""

from __future__ import annotations

import numpy as np

from fabkit.hyperbolic.distance import distance
from fabkit.hyperbolic.models import as_complex, halfplane_to_poincare

__all__ = [
    "fermi_to_halfplane",
    "fermi_to_sphere",
    "fermi_point",
    "FERMI_MODEL",
    "fermi_to_poincare",
    "halfplane_to_fermi",
    "geodesic_point",
    "geodesic_arc",
    "geodesic_frame",
    "circle_points",
    "hypercycle_points",
    "horocycle_points",
    "polyline_length",
]


def fermi_to_halfplane(s, r) -> np.ndarray:
    """Half-plane point with Fermi coordinates ``(s, r)`` about the imaginary axis.

    ``z = e^s (tanh r + i sech r)``.

    Parameters
    ----------
    s, r : float arrays, broadcastable, hyperbolic units

    Returns
    -------
    z : complex128 array
    """
    s = np.asarray(s, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    return np.exp(s) * (np.tanh(r) + 1j / np.cosh(r))


def fermi_to_sphere(s, r) -> np.ndarray:
    """Stereographic point with Fermi coordinates ``(s, r)`` about a great circle of the unit sphere.

    The great circle runs through the pole ``(0, 0, 1)`` (stereographic 0) in
    the xz-plane, ``s = 0`` at the pole, ``s > 0`` towards ``+x``; ``r > 0``
    towards ``+y``. The sphere point is ``cos r (sin s, 0, cos s) + sin r (0, 1, 0)``.

    Returns
    -------
    z : complex128 array, ``(X + i Y) / (1 + Z)``
    """
    s = np.asarray(s, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    X, Y, Z = np.cos(r) * np.sin(s), np.sin(r), np.cos(r) * np.cos(s)
    return (X + 1j * Y) / (1.0 + Z)


def fermi_point(s, r, curvature: float = -1.0) -> np.ndarray:
    """Point with Fermi coordinates ``(s, r)`` about the reference geodesic of each curvature's model.

    -1: the imaginary axis of the half-plane (:func:`fermi_to_halfplane`); 0: the
    real axis of the plane (``s + i r``); +1: :func:`fermi_to_sphere`.
    """
    k = float(curvature)
    if k < 0:
        return fermi_to_halfplane(s, r)
    if k == 0:
        return np.asarray(s, dtype=np.float64) + 1j * np.asarray(r, dtype=np.float64)
    return fermi_to_sphere(s, r)


#: The model :func:`fermi_point` gives points in, per curvature.
FERMI_MODEL = {-1: "upper_half_plane", 0: "euclidean_plane", 1: "sphere_stereographic"}


def halfplane_to_fermi(z) -> tuple[np.ndarray, np.ndarray]:
    """Fermi coordinates ``(s, r)`` about the imaginary axis of half-plane points."""
    z, _ = as_complex(z)
    return np.log(np.abs(z)), np.arcsinh(z.real / z.imag)


def fermi_to_poincare(s, r) -> np.ndarray:
    """Disk point with Fermi coordinates ``(s, r)`` about the real diameter (``s = 0`` at 0).

    ``r > 0`` is the side ``Im z > 0``; ``s > 0`` the side ``Re z > 0``. (This
    is the Cayley image of :func:`fermi_to_halfplane` reflected in the real
    axis.)

    Parameters
    ----------
    s, r : float arrays, broadcastable, hyperbolic units

    Returns
    -------
    z : complex128 array
    """
    s = np.asarray(s, dtype=np.float64)
    r = np.asarray(r, dtype=np.float64)
    # Point i*tanh(r/2) on the imaginary diameter, translated along the real
    # diameter by s: (p + t) / (1 + t p) with t = tanh(s/2).
    p = 1j * np.tanh(r / 2.0)
    t = np.tanh(s / 2.0)
    return (p + t) / (1.0 + t * p)


def geodesic_point(z, w, t) -> np.ndarray:
    """Point at distance ``t`` from ``z`` along the geodesic towards ``w`` (Poincaré disk).

    Parameters
    ----------
    z, w : complex arrays, broadcastable, ``z != w``
    t : float array, hyperbolic units (negative goes away from ``w``)

    Returns
    -------
    complex128 array
    """
    z, _ = as_complex(z)
    w, _ = as_complex(w)
    w0 = (w - z) / (1.0 - np.conj(z) * w)
    p = np.tanh(np.asarray(t, dtype=np.float64) / 2.0) * w0 / np.abs(w0)
    return (p + z) / (1.0 + np.conj(z) * p)


def geodesic_frame(z: complex, w: complex):
    """The disk isometry taking the real diameter to the geodesic through ``z`` and ``w``.

    It takes 0 to ``z`` and the direction of ``+1`` to that of ``w``, so
    ``geodesic_frame(z, w)(fermi_to_poincare(s, r))`` are Fermi coordinates
    about the geodesic ``z w`` (``s`` from ``z`` towards ``w``), and with
    ``r = d`` fixed, points of the hypercycle at distance ``d`` from it.

    Returns
    -------
    :class:`~fabkit.hyperbolic.isometries.Mobius`
    """
    from fabkit.hyperbolic.isometries import disk_rotation, disk_translation, recentre

    w0 = complex(recentre(complex(z), complex(w)))
    if w0 == 0:
        raise ValueError("geodesic_frame needs two distinct points")
    return disk_translation(complex(z)) @ disk_rotation(float(np.angle(w0)))


def geodesic_arc(z: complex, w: complex, n: int) -> np.ndarray:
    """``n`` points equally spaced in distance along the geodesic segment from ``z`` to ``w`` (disk).

    Returns
    -------
    (n,) complex128, the first ``z`` and the last ``w``
    """
    z = complex(z)
    w = complex(w)
    d = float(distance("poincare_disk", np.complex128(z), np.complex128(w)))
    if d == 0.0:
        return np.full(n, z, dtype=np.complex128)
    pts = geodesic_point(np.complex128(z), np.complex128(w), np.linspace(0.0, d, n))
    pts[-1] = w
    return pts


def circle_points(radius, theta, centre: complex = 0j) -> np.ndarray:
    """Points of the hyperbolic circle of ``radius`` about ``centre`` (disk), at angles ``theta``."""
    p = np.tanh(np.asarray(radius, dtype=np.float64) / 2.0) * np.exp(1j * np.asarray(theta, dtype=np.float64))
    c = complex(centre)
    return (p + c) / (1.0 + np.conj(c) * p)


def hypercycle_points(s, d, model: str = "poincare_disk") -> np.ndarray:
    """Points at arclength ``s`` of the hypercycle at distance ``d`` from the reference geodesic.

    The reference geodesic is the real diameter (disk) or the imaginary axis
    (half-plane).
    """
    if model == "poincare_disk":
        return fermi_to_poincare(s, d)
    if model == "upper_half_plane":
        return fermi_to_halfplane(s, d)
    raise ValueError(f"hypercycle_points: model must be poincare_disk or upper_half_plane, not {model!r}")


def horocycle_points(x, y: float, model: str = "upper_half_plane") -> np.ndarray:
    """Points ``x + i y`` of the horocycle ``Im z = y`` about infinity (or their Cayley image in the disk)."""
    z = np.asarray(x, dtype=np.float64) + 1j * float(y)
    if model == "upper_half_plane":
        return z
    if model == "poincare_disk":
        return halfplane_to_poincare(z)
    raise ValueError(f"horocycle_points: model must be poincare_disk or upper_half_plane, not {model!r}")


def polyline_length(points, model: str = "poincare_disk", curvature: float = -1.0, closed: bool = False) -> float:
    """Sum of the exact distances between consecutive points of a polyline.

    Parameters
    ----------
    points : (n,) complex or (n, 2) float array in ``model``
    closed : bool
        Add the segment from the last point back to the first.
    """
    z, _ = as_complex(points)
    nxt = np.roll(z, -1) if closed else z[1:]
    cur = z if closed else z[:-1]
    return float(np.sum(distance(model, cur, nxt, curvature)))
