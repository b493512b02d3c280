"""Models of the hyperbolic plane (curvature -1): distances and conversions.

Points of the two-dimensional models are accepted either as complex arrays
(``x + 1j*y``) or as float arrays of shape ``(..., 2)``; every function
returns points in the form it was given (complex in, complex out; pairs in,
pairs out). Hyperboloid points are ``(..., 3)`` float arrays ``(x1, x2, x0)``
on the sheet ``x1^2 + x2^2 - x0^2 = -1, x0 > 0`` with the Minkowski product
``<p, q> = p1 q1 + p2 q2 - p0 q0``.

The distance formulas are written in their ``2 arsinh`` forms
(``sinh(d/2) = ...``), which keep full relative precision both for nearby
points (where ``arccosh(1 + tiny)`` loses half the digits) and near the ideal
boundary (where ``1 - |z|^2`` is formed as ``(1 - |z|)(1 + |z|)``).

Models
------
* Poincaré disk: ``|z| < 1``, ``ds = 2|dz| / (1 - |z|^2)``.
* Upper half-plane: ``Im z > 0``, ``ds = |dz| / Im z``.
* Klein disk: ``|k| < 1``, geodesics are straight chords.
* Hyperboloid: the upper sheet above.

The Cayley map ``z = (w - i) / (w + i)`` takes the half-plane to the disk and
``i`` to ``0``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "as_complex",
    "like_input",
    "poincare_distance",
    "halfplane_distance",
    "hyperboloid_distance",
    "klein_distance",
    "minkowski_dot",
    "poincare_to_halfplane",
    "halfplane_to_poincare",
    "poincare_to_hyperboloid",
    "hyperboloid_to_poincare",
    "poincare_to_klein",
    "klein_to_poincare",
    "halfplane_to_hyperboloid",
    "hyperboloid_to_halfplane",
]


def as_complex(points) -> tuple[np.ndarray, bool]:
    """Points as a complex array.

    Parameters
    ----------
    points : complex array of any shape, or (..., 2) float array

    Returns
    -------
    z : complex128 array
    was_pairs : bool
        True if the input was a ``(..., 2)`` real array.
    """
    a = np.asarray(points)
    if np.iscomplexobj(a):
        return a.astype(np.complex128, copy=False), False
    a = np.asarray(a, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != 2:
        raise ValueError(f"points must be complex or of shape (..., 2); got real array of shape {a.shape}")
    return a[..., 0] + 1j * a[..., 1], True


def like_input(z: np.ndarray, was_pairs: bool) -> np.ndarray:
    """Return ``z`` as ``(..., 2)`` floats if the input was pairs, else as complex."""
    if was_pairs:
        return np.stack([z.real, z.imag], axis=-1)
    return z


def _one_minus_abs2(z: np.ndarray) -> np.ndarray:
    """``1 - |z|^2`` computed as ``(1 - |z|)(1 + |z|)`` (exact to rounding near the rim)."""
    r = np.abs(z)
    return (1.0 - r) * (1.0 + r)


def poincare_distance(z, w) -> np.ndarray:
    """Hyperbolic distance in the Poincaré disk.

    ``sinh(d/2) = |z - w| / sqrt((1 - |z|^2)(1 - |w|^2))``.

    Parameters
    ----------
    z, w : complex or (..., 2) float arrays, broadcastable, ``|z| < 1``

    Returns
    -------
    d : float64 array, hyperbolic units
    """
    z, _ = as_complex(z)
    w, _ = as_complex(w)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.abs(z - w) / np.sqrt(_one_minus_abs2(z) * _one_minus_abs2(w))
    return 2.0 * np.arcsinh(s)


def halfplane_distance(z, w) -> np.ndarray:
    """Hyperbolic distance in the upper half-plane.

    ``sinh(d/2) = |z - w| / (2 sqrt(Im z Im w))``.

    Parameters
    ----------
    z, w : complex or (..., 2) float arrays, broadcastable, ``Im > 0``

    Returns
    -------
    d : float64 array, hyperbolic units
    """
    z, _ = as_complex(z)
    w, _ = as_complex(w)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.abs(z - w) / (2.0 * np.sqrt(z.imag * w.imag))
    return 2.0 * np.arcsinh(s)


def minkowski_dot(p, q) -> np.ndarray:
    """Minkowski product ``p1 q1 + p2 q2 - p0 q0`` of (..., 3) arrays ``(x1, x2, x0)``."""
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    return p[..., 0] * q[..., 0] + p[..., 1] * q[..., 1] - p[..., 2] * q[..., 2]


def hyperboloid_distance(p, q) -> np.ndarray:
    """Hyperbolic distance on the hyperboloid: ``cosh d = -<p, q>``.

    For nearby points the chord form ``d = 2 arsinh(sqrt(<p-q, p-q>) / 2)`` is
    used, which keeps full precision; for distant points ``arccosh``.

    Parameters
    ----------
    p, q : (..., 3) float64 arrays ``(x1, x2, x0)`` on the upper sheet

    Returns
    -------
    d : float64 array, hyperbolic units
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    c = -minkowski_dot(p, q)
    diff = p - q
    chord2 = np.maximum(minkowski_dot(diff, diff), 0.0)
    near = 2.0 * np.arcsinh(np.sqrt(chord2) / 2.0)
    far = np.arccosh(np.maximum(c, 1.0))
    return np.where(c < 2.0, near, far)


def poincare_to_halfplane(z) -> np.ndarray:
    """Inverse Cayley map ``w = i (1 + z) / (1 - z)``: disk to half-plane (``0 -> i``)."""
    z, pairs = as_complex(z)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = 1j * (1.0 + z) / (1.0 - z)
    return like_input(w, pairs)


def halfplane_to_poincare(w) -> np.ndarray:
    """Cayley map ``z = (w - i) / (w + i)``: half-plane to disk (``i -> 0``)."""
    w, pairs = as_complex(w)
    z = (w - 1j) / (w + 1j)
    return like_input(z, pairs)


def poincare_to_hyperboloid(z) -> np.ndarray:
    """Disk point to the hyperboloid: ``(2x, 2y, 1 + |z|^2) / (1 - |z|^2)``.

    Returns
    -------
    p : (..., 3) float64 ``(x1, x2, x0)``
    """
    z, _ = as_complex(z)
    den = _one_minus_abs2(z)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.stack([2 * z.real / den, 2 * z.imag / den, (1.0 + np.abs(z) ** 2) / den], axis=-1)


def hyperboloid_to_poincare(p, as_pairs: bool = False) -> np.ndarray:
    """Hyperboloid point to the disk: ``z = (x1 + i x2) / (1 + x0)``.

    Parameters
    ----------
    p : (..., 3) float64
    as_pairs : bool
        Return (..., 2) floats instead of complex.
    """
    p = np.asarray(p, dtype=np.float64)
    z = (p[..., 0] + 1j * p[..., 1]) / (1.0 + p[..., 2])
    return like_input(z, as_pairs)


def halfplane_to_hyperboloid(w) -> np.ndarray:
    """Half-plane point to the hyperboloid (through the Cayley map)."""
    w, _ = as_complex(w)
    return poincare_to_hyperboloid(halfplane_to_poincare(w))


def hyperboloid_to_halfplane(p, as_pairs: bool = False) -> np.ndarray:
    """Hyperboloid point to the half-plane (through the Cayley map)."""
    return poincare_to_halfplane(hyperboloid_to_poincare(p, as_pairs=as_pairs))


def poincare_to_klein(z) -> np.ndarray:
    """Disk to Klein disk: ``k = 2 z / (1 + |z|^2)``."""
    z, pairs = as_complex(z)
    return like_input(2.0 * z / (1.0 + np.abs(z) ** 2), pairs)


def klein_to_poincare(k) -> np.ndarray:
    """Klein disk to disk: ``z = k / (1 + sqrt(1 - |k|^2))``."""
    k, pairs = as_complex(k)
    return like_input(k / (1.0 + np.sqrt(_one_minus_abs2(k))), pairs)


def klein_distance(k, m) -> np.ndarray:
    """Hyperbolic distance in the Klein disk (through the Poincaré disk, for precision).

    Parameters
    ----------
    k, m : complex or (..., 2) float arrays, ``|k| < 1``

    Returns
    -------
    d : float64 array, hyperbolic units
    """
    k, _ = as_complex(k)
    m, _ = as_complex(m)
    return poincare_distance(klein_to_poincare(k), klein_to_poincare(m))
