"""One entry point for the distance in any model a mesh's ``uv`` may be given in.

The names are those of :data:`fabkit.mesh.MODELS`, plus ``"hyperboloid"`` and
``"klein_disk"``; each model belongs to one curvature:

============================  =========  ==============================================
model                         curvature  distance
============================  =========  ==============================================
``poincare_disk``             -1         :func:`~fabkit.hyperbolic.models.poincare_distance`
``upper_half_plane``          -1         :func:`~fabkit.hyperbolic.models.halfplane_distance`
``klein_disk``                -1         :func:`~fabkit.hyperbolic.models.klein_distance`
``hyperboloid``               -1         :func:`~fabkit.hyperbolic.models.hyperboloid_distance`
``euclidean_plane``            0         ``|a - b|``
``sphere_stereographic``      +1         great circle on the unit sphere, stereographic
                                         from the pole opposite ``0``
============================  =========  ==============================================
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from fabkit.hyperbolic.models import (
    as_complex,
    halfplane_distance,
    hyperboloid_distance,
    klein_distance,
    poincare_distance,
)

__all__ = ["distance", "quotient_distance", "euclidean_distance", "sphere_stereographic_distance", "MODEL_CURVATURE"]


def euclidean_distance(a, b) -> np.ndarray:
    """``|a - b|`` of complex or (..., 2) float points."""
    a, _ = as_complex(a)
    b, _ = as_complex(b)
    return np.abs(a - b)


def sphere_stereographic_distance(a, b) -> np.ndarray:
    """Great-circle distance on the unit sphere between stereographic points.

    The plane point ``z`` is the image of a sphere point under projection from
    the pole antipodal to the one sent to ``0``; ``|z| = tan(r/2)`` for the
    point at spherical distance ``r`` from that pole, and
    ``tan(d/2) = |a - b| / |1 + conj(b) a|``.

    Parameters
    ----------
    a, b : complex or (..., 2) float arrays

    Returns
    -------
    d : float64 array, radians on the unit sphere, in [0, pi]
    """
    a, _ = as_complex(a)
    b, _ = as_complex(b)
    return 2.0 * np.arctan2(np.abs(a - b), np.abs(1.0 + np.conj(b) * a))


#: model name -> (curvature, distance function)
_DISTANCES: dict[str, tuple[float, Callable]] = {
    "poincare_disk": (-1.0, poincare_distance),
    "upper_half_plane": (-1.0, halfplane_distance),
    "klein_disk": (-1.0, klein_distance),
    "hyperboloid": (-1.0, hyperboloid_distance),
    "euclidean_plane": (0.0, euclidean_distance),
    "sphere_stereographic": (1.0, sphere_stereographic_distance),
}

#: The curvature each model describes.
MODEL_CURVATURE: dict[str, float] = {name: k for name, (k, _) in _DISTANCES.items()}


def distance(model: str, a, b, curvature: float = -1.0) -> np.ndarray:
    """Intrinsic distance between points ``a`` and ``b`` given in ``model``.

    Parameters
    ----------
    model : str
        A name of :data:`fabkit.mesh.MODELS` (or ``hyperboloid``, ``klein_disk``).
    a, b : arrays of points in that model (complex or (..., 2); (..., 3) for the hyperboloid)
    curvature : float
        Must be the model's curvature (-1, 0 or +1); it is checked so that a
        mesh whose ``model`` and ``curvature`` disagree is refused.

    Returns
    -------
    d : float64 array, intrinsic units (hyperbolic units for curvature -1,
        radians of the unit sphere for +1)
    """
    try:
        k, fn = _DISTANCES[model]
    except KeyError:
        raise ValueError(f"unknown model {model!r}; expected one of {sorted(_DISTANCES)}") from None
    if float(curvature) != k:
        raise ValueError(f"model {model!r} has curvature {k:g}, not {float(curvature):g}")
    return fn(a, b)


def _shift(model: str, b, period: dict, k: int):
    b, pairs = as_complex(b)
    kind, value = period["type"], float(period["value"])
    if kind == "translation_x":
        out = b + k * value
    elif kind == "dilation":
        out = b * value**k
    else:
        raise ValueError(f"unknown period type {kind!r}; expected 'translation_x' or 'dilation'")
    return np.stack([out.real, out.imag], -1) if pairs else out


def quotient_distance(model: str, a, b, period: dict | None, curvature: float = -1.0) -> np.ndarray:
    """Distance in the quotient by ``period``: the least over ``b``, ``g b``, ``g^-1 b``.

    ``period`` is ``None`` (plain :func:`distance`) or
    ``{"type": "translation_x", "value": P}`` (``z -> z + P``) or
    ``{"type": "dilation", "value": lam}`` (``z -> lam z``). For points closer
    than half the shortest closed curve of the quotient, this is the length of
    the short geodesic between them, and it is how a consumer recovers the
    target length of a spring that crosses the seam.
    """
    if period is None:
        return distance(model, a, b, curvature)
    return np.minimum.reduce([distance(model, a, _shift(model, b, period, k), curvature) for k in (-1, 0, 1)])
