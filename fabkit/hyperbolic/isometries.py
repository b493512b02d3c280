"""Orientation-preserving isometries: Möbius maps of the disk and the half-plane.

A :class:`Mobius` is a 2x2 complex matrix ``[[a, b], [c, d]]`` acting by
``z -> (a z + b) / (c z + d)``. Isometries of the Poincaré disk are the
matrices of SU(1, 1) (``[[alpha, beta], [conj(beta), conj(alpha)]]``);
isometries of the upper half-plane are those of SL(2, R). :data:`CAYLEY`
(half-plane to disk) conjugates one family into the other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fabkit.hyperbolic.models import as_complex, like_input

__all__ = [
    "Mobius",
    "CAYLEY",
    "disk_rotation",
    "disk_translation",
    "disk_isometry",
    "halfplane_isometry",
    "halfplane_dilation",
    "halfplane_translation",
    "random_disk_isometry",
    "random_halfplane_isometry",
    "recentre",
]


@dataclass(frozen=True)
class Mobius:
    """The Möbius map ``z -> (a z + b) / (c z + d)``.

    Attributes
    ----------
    matrix : (2, 2) complex128, normalised to determinant 1
    """

    matrix: np.ndarray

    def __post_init__(self) -> None:
        m = np.asarray(self.matrix, dtype=np.complex128).reshape(2, 2)
        det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
        if det == 0:
            raise ValueError("a Möbius matrix must be invertible (determinant 0 given)")
        object.__setattr__(self, "matrix", m / np.sqrt(det))

    def __call__(self, z) -> np.ndarray:
        """Apply to complex or (..., 2) float points; returns the same form."""
        z, pairs = as_complex(z)
        (a, b), (c, d) = self.matrix
        with np.errstate(divide="ignore", invalid="ignore"):
            w = (a * z + b) / (c * z + d)
        return like_input(w, pairs)

    def __matmul__(self, other: "Mobius") -> "Mobius":
        """Composition: ``(f @ g)(z) = f(g(z))``."""
        return Mobius(self.matrix @ other.matrix)

    def inverse(self) -> "Mobius":
        (a, b), (c, d) = self.matrix
        return Mobius(np.array([[d, -b], [-c, a]]))


#: The Cayley map ``w -> (w - i) / (w + i)``, upper half-plane to Poincaré disk.
CAYLEY = Mobius(np.array([[1, -1j], [1, 1j]]))


def disk_rotation(theta: float) -> Mobius:
    """Rotation of the disk about 0 by ``theta`` radians."""
    h = np.exp(0.5j * theta)
    return Mobius(np.array([[h, 0], [0, np.conj(h)]]))


def disk_translation(a: complex) -> Mobius:
    """The transvection of the disk along the diameter through ``a`` that takes 0 to ``a``.

    ``z -> (z + a) / (1 + conj(a) z)``, ``|a| < 1``.
    """
    a = complex(a)
    if abs(a) >= 1:
        raise ValueError(f"disk_translation needs |a| < 1, got |a| = {abs(a)}")
    return Mobius(np.array([[1, a], [np.conj(a), 1]]))


def disk_isometry(a: complex, theta: float = 0.0) -> Mobius:
    """``z -> e^{i theta} (z - a) / (1 - conj(a) z)``: takes ``a`` to 0, then rotates."""
    return disk_rotation(theta) @ disk_translation(a).inverse()


def halfplane_isometry(a: float, b: float, c: float, d: float) -> Mobius:
    """``z -> (a z + b) / (c z + d)`` with real coefficients and ``ad - bc > 0``."""
    if a * d - b * c <= 0:
        raise ValueError(f"a half-plane isometry needs ad - bc > 0, got {a * d - b * c}")
    return Mobius(np.array([[a, b], [c, d]], dtype=np.complex128))


def halfplane_dilation(lam: float) -> Mobius:
    """``z -> lam z`` (``lam > 0``): translation by ``log lam`` along the imaginary axis."""
    return halfplane_isometry(lam, 0.0, 0.0, 1.0)


def halfplane_translation(t: float) -> Mobius:
    """``z -> z + t``: the parabolic isometry fixing infinity."""
    return halfplane_isometry(1.0, t, 0.0, 1.0)


def random_disk_isometry(rng: np.random.Generator, max_shift: float = 0.9) -> Mobius:
    """A random disk isometry: rotation, then translation taking 0 to a point of radius <= ``max_shift``."""
    a = max_shift * np.sqrt(rng.uniform()) * np.exp(2j * np.pi * rng.uniform())
    return disk_translation(a) @ disk_rotation(rng.uniform(0, 2 * np.pi))


def random_halfplane_isometry(rng: np.random.Generator, max_shift: float = 0.9) -> Mobius:
    """A random half-plane isometry (a random disk isometry conjugated by the Cayley map)."""
    return CAYLEY.inverse() @ random_disk_isometry(rng, max_shift) @ CAYLEY


def recentre(a, z) -> np.ndarray:
    """Apply, elementwise, the disk isometry taking ``a`` to 0: ``(z - a) / (1 - conj(a) z)``.

    Parameters
    ----------
    a, z : complex arrays, broadcastable, in the Poincaré disk

    Returns
    -------
    complex128 array
    """
    a = np.asarray(a, dtype=np.complex128)
    z = np.asarray(z, dtype=np.complex128)
    return (z - a) / (1.0 - np.conj(a) * z)
