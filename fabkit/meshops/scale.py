"""Print scale: millimetres per hyperbolic unit.

The recipe gives the print's size one of two ways (``thicken`` section):

* ``scale_mm``: millimetres per hyperbolic unit, used as given;
* ``size_mm``: the largest extent of the embedded surface's axis-aligned
  bounding box, in mm, after scaling (the mid-surface's extent: the solid is
  larger by about one wall thickness, and a round rim adds half a wall on
  each side).

``scale_mm`` wins when both are given, so a recipe can keep its default
``size_mm`` and set ``scale_mm`` alone.
"""

from __future__ import annotations

import numpy as np


def scale_mm(positions: np.ndarray, size_mm: float | None = None, scale_mm: float | None = None) -> float:
    """Millimetres per hyperbolic unit.

    Parameters
    ----------
    positions : (n, 3) float64, hyperbolic units
        The embedded surface.
    size_mm : float or None
        Largest bounding-box extent wanted, mm.
    scale_mm : float or None
        Millimetres per hyperbolic unit; wins over ``size_mm``.

    Returns
    -------
    float
        mm per hyperbolic unit.

    Raises
    ------
    ValueError
        Neither given, a non-positive value, or a surface of zero extent.
    """
    if scale_mm is not None:
        s = float(scale_mm)
        if not np.isfinite(s) or s <= 0:
            raise ValueError(f"scale_mm must be > 0, got {scale_mm!r}")
        return s
    if size_mm is None:
        raise ValueError("give size_mm or scale_mm")
    size = float(size_mm)
    if not np.isfinite(size) or size <= 0:
        raise ValueError(f"size_mm must be > 0, got {size_mm!r}")
    P = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    extent = float(np.max(P.max(axis=0) - P.min(axis=0))) if len(P) else 0.0
    if not np.isfinite(extent) or extent <= 0:
        raise ValueError(f"the surface has extent {extent} (hyperbolic units): cannot scale it to {size} mm")
    return size / extent


def extents(positions: np.ndarray) -> np.ndarray:
    """(3,) float64: the axis-aligned bounding box's side lengths, in the unit of ``positions``."""
    P = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    if not len(P):
        return np.zeros(3)
    return P.max(axis=0) - P.min(axis=0)


def scaled_positions(embedding, size_mm: float | None = None, scale: float | None = None) -> tuple[float, np.ndarray]:
    """The print scale and the embedded positions at it, for a stage: ``(mm per unit, (n, 3) float64 mm)``.

    ``size_mm`` and ``scale`` (mm per unit) as :func:`scale_mm` takes them.

    Raises
    ------
    fabkit.errors.StageFailed
        The scale cannot be had (see :func:`scale_mm`); the hint names the recipe keys.
    """
    from fabkit.errors import StageFailed

    try:
        s = scale_mm(embedding.positions, size_mm=size_mm, scale_mm=scale)
    except ValueError as exc:
        raise StageFailed(f"cannot scale the surface: {exc}", hint="thicken.size_mm or thicken.scale_mm") from None
    return s, np.asarray(embedding.positions, np.float64) * s
