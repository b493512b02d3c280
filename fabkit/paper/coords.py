"""Band coordinates of a mesh's vertices: across the rows (a distance) and along them.

The row generators (:mod:`fabkit.surfaces._rows`) place every vertex on a
curve of a family that foliates the region: circles about a disk's centre,
equidistant curves about a strip's or cylinder's core, horocycles of the
pseudosphere. :func:`band_coordinates` recovers, per vertex, the curve's
parameter ``across`` (hyperbolic units: the radius, the signed distance from
the core, or ``log y``) and the position ``along`` it (an angle, an arclength
of the core, or ``x``), and says whether the rows close on themselves (with
their period) or are open. The paper stage cuts bands of constant
``across`` and segments of ``along``; the assembly sketch draws them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: surface kinds cut into bands of rows; ``tiling`` is cut into its tiles
BAND_KINDS = ("disk", "annulus", "strip", "cylinder", "pseudosphere")
KINDS = (*BAND_KINDS, "tiling")


@dataclass(frozen=True)
class Bands:
    """Per-vertex band coordinates.

    Attributes
    ----------
    across : (n,) float64, hyperbolic units
        The row's parameter (a distance up to a constant).
    along : (n,) float64
        Position along the row: radians (disk, annulus), hyperbolic units of the core (strip, cylinder),
        ``x`` of the half-plane (pseudosphere).
    period : float or None
        Period of ``along`` when the rows are closed curves, else None.
    centre : (n,) bool
        Vertices where ``along`` means nothing (a disk's centre).
    """

    across: np.ndarray
    along: np.ndarray
    period: float | None
    centre: np.ndarray


def _radius(z: np.ndarray, model: str) -> np.ndarray:
    r = np.abs(z)
    if model == "poincare_disk":
        return 2.0 * np.arctanh(np.minimum(r, 1.0 - 1e-16))
    if model == "sphere_stereographic":
        return 2.0 * np.arctan(r)
    return r


def _fermi(z: np.ndarray, model: str) -> tuple[np.ndarray, np.ndarray]:
    """(s, r) about the model's reference geodesic (see :func:`fabkit.hyperbolic.fermi_point`)."""
    if model == "upper_half_plane":
        from fabkit.hyperbolic import halfplane_to_fermi

        s, r = halfplane_to_fermi(z)
        return np.asarray(s, np.float64), np.asarray(r, np.float64)
    if model == "euclidean_plane":
        return z.real.copy(), z.imag.copy()
    from fabkit.hyperbolic import stereographic_to_sphere

    p = stereographic_to_sphere(z)
    return np.arctan2(p[:, 0], p[:, 2]), np.arcsin(np.clip(p[:, 1], -1.0, 1.0))


def band_coordinates(mesh, kind: str) -> Bands:
    """The band coordinates of an :class:`~fabkit.mesh.IntrinsicMesh` of a kind in :data:`BAND_KINDS`."""
    z = mesh.uv[:, 0] + 1j * mesh.uv[:, 1]
    none = np.zeros(len(z), dtype=bool)
    if kind in ("disk", "annulus"):
        r = _radius(z, mesh.model)
        return Bands(r, np.angle(z), 2 * np.pi, r < 1e-12)
    if kind == "pseudosphere":
        period = float(mesh.period["value"])
        return Bands(np.log(z.imag), np.mod(z.real, period), period, none)
    if kind == "strip":
        s, r = _fermi(z, mesh.model)
        return Bands(r, s, None, none)
    if kind == "cylinder":
        period = mesh.period or {}
        if period.get("type") == "dilation":
            s, r = _fermi(z, "upper_half_plane")
            length = float(np.log(period["value"]))
        else:
            s, r, length = z.real.copy(), z.imag.copy(), float(period["value"])
        return Bands(r, np.mod(s, length), length, none)
    raise ValueError(f"surface kind {kind!r} has no bands; expected one of {', '.join(BAND_KINDS)}")


def rows(across: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """The distinct row values of ``across``, increasing (values within ``rtol`` of the range are one row)."""
    values = np.sort(np.asarray(across, np.float64))
    span = max(float(values[-1] - values[0]), 1e-300)
    keep = np.concatenate([[True], np.diff(values) > rtol * span])
    return values[keep]


def face_along(bands: Bands, faces: np.ndarray) -> np.ndarray:
    """``along`` at each face's centroid (circular mean for closed rows; a disk's centre left out).

    Returns
    -------
    (m,) float64, in ``[0, period)`` for closed rows
    """
    a = bands.along[faces]
    if bands.period is None:
        return a.mean(axis=1)
    P = bands.period
    ref = a[:, [0]]
    d = np.mod(a - ref + P / 2, P) - P / 2  # each corner next to the first
    w = (~bands.centre[faces]).astype(np.float64)
    mean = ref[:, 0] + (d * w).sum(axis=1) / np.maximum(w.sum(axis=1), 1.0)
    first_ok = ~bands.centre[faces[:, 0]]
    # when the first corner is the centre its angle is meaningless: use the second corner as reference
    if not first_ok.all():
        bad = ~first_ok
        ref2 = a[bad][:, [1]]
        d2 = np.mod(a[bad] - ref2 + P / 2, P) - P / 2
        mean[bad] = ref2[:, 0] + (d2 * w[bad]).sum(axis=1) / np.maximum(w[bad].sum(axis=1), 1.0)
    return np.mod(mean, P)
