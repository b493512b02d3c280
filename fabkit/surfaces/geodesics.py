"""``geodesics``: ribbons along ``count`` geodesics that start parallel, then diverge.

The geodesics are perpendicular to one common geodesic ``g`` (the real
diameter of the Poincaré disk), ``spacing`` apart along it, all on one side of
it. Each carries a ribbon: the points within ``ribbon_width / 2`` of it, from
``g`` out to distance ``length`` (a Fermi rectangle about that geodesic, whose
near end lies on ``g``). A base band along ``g``, ``base_width`` wide on the
other side, joins the ribbons' starts, so the whole is one disk (a comb)
whose teeth spread apart as ``cosh`` of the distance from ``g``.

Faces are labelled ``base`` (0) and ``geodesic 1`` ... ``geodesic <count>``.

Area: ``S sinh(base_width) + count * 2 length sinh(ribbon_width / 2)`` with
``S = (count - 1) spacing + ribbon_width`` the base's length along ``g``.

The same figure exists in curvature 0 (the ribbons stay parallel: ``sinh``
becomes the identity, ``cosh`` 1; model ``euclidean_plane``) and +1 (they
converge towards the pole of ``g``, reached at distance π/2: ``sin``,
``cos``; model ``sphere_stereographic``, ``length < π/2``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from fabkit.surfaces._common import CommonSection

KIND = "geodesics"
DEFAULT_EDGE = 0.021


class Section(CommonSection):
    """Ribbons along `count` geodesics that start parallel, perpendicular to one common geodesic, then diverge (stay parallel when flat, converge on the sphere)."""

    kind: Literal["geodesics"] = Field(default="geodesics", description="ribbons along geodesics perpendicular to one common geodesic")
    count: int = Field(default=5, ge=1, le=64, description="number of geodesics (ribbons)")
    spacing: float = Field(default=1.0, gt=0, description="distance between the geodesics' feet along the common geodesic, hyperbolic units")
    ribbon_width: float = Field(default=0.4, gt=0, description="full width of each ribbon, hyperbolic units (its half-width on each side of its geodesic)")
    length: float = Field(default=4.0, gt=0, description="length of each ribbon, from the common geodesic outwards, hyperbolic units")
    base_width: float = Field(default=0.4, gt=0, description="width of the band along the common geodesic that joins the ribbons, hyperbolic units")
    edge_length: float | None = Field(
        default=None, gt=0, description=f"target edge length, hyperbolic units; null: {DEFAULT_EDGE} (about 50 000 faces at the defaults)"
    )

    @model_validator(mode="after")
    def _apart(self):
        if self.count > 1 and self.spacing <= self.ribbon_width:
            raise ValueError(f"spacing ({self.spacing}) must exceed ribbon_width ({self.ribbon_width}) so that ribbons do not overlap")
        if self.curvature == 1:
            S = (self.count - 1) * self.spacing + self.ribbon_width
            if self.length >= np.pi / 2 or self.base_width >= np.pi / 2 or S > np.pi:
                raise ValueError(
                    "on the unit sphere the ribbons must end before the pole (length < pi/2), "
                    f"base_width < pi/2 and the base at most pi long; got length {self.length}, "
                    f"base_width {self.base_width}, base length {S:.4g}"
                )
        return self


def _base_length(section: Section) -> float:
    return (section.count - 1) * section.spacing + section.ribbon_width


def exact_area(section: Section) -> float:
    from fabkit.hyperbolic import band_area

    S, k = _base_length(section), section.curvature
    base = 0.5 * band_area(S, section.base_width, k)  # one side of g only
    return float(base + section.count * band_area(section.length, section.ribbon_width / 2, k))


def boundary_length(section: Section) -> float:
    """Base's far side, base ends, the gaps along ``g``, each ribbon's two sides and far end."""
    from fabkit.hyperbolic import equidistant_factor

    S, w, n, k = _base_length(section), section.ribbon_width, section.count, section.curvature
    gaps = (n - 1) * (section.spacing - w)
    ribbons = n * (2 * section.length * equidistant_factor(w / 2, k) + w)
    return float(S * equidistant_factor(section.base_width, k) + 2 * section.base_width + gaps + ribbons)


def _base_point(s: np.ndarray, r: np.ndarray, k: int) -> np.ndarray:
    """Fermi coordinates about ``g`` (the real diameter / real axis / a great circle through the pole)."""
    from fabkit.hyperbolic import fermi_to_poincare, fermi_to_sphere

    if k == -1:
        return fermi_to_poincare(s, r)
    if k == 0:
        return s + 1j * r
    return fermi_to_sphere(s, r)


def _ribbon_point(s_foot: float, sigma: np.ndarray, rho: np.ndarray, k: int) -> np.ndarray:
    """Fermi coordinates ``(sigma, rho)`` about the geodesic perpendicular to ``g`` at ``s_foot``;
    ``rho > 0`` towards decreasing ``s`` on ``g``, so ``(0, rho)`` is ``g``'s point ``s_foot - rho``."""
    from fabkit.hyperbolic import fermi_to_poincare

    if k == -1:
        q = 1j * fermi_to_poincare(sigma, rho)  # made perpendicular to g at 0, sigma > 0 into Im z > 0
        t = np.tanh(s_foot / 2)
        return (q + t) / (1.0 + t * q)  # translated along g to the foot
    if k == 0:
        return (s_foot - rho) + 1j * sigma
    C = np.array([np.sin(s_foot), 0.0, np.cos(s_foot)])
    N = np.array([0.0, 1.0, 0.0])
    T = np.array([np.cos(s_foot), 0.0, -np.sin(s_foot)])
    P = (np.cos(rho) * np.cos(sigma))[:, None] * C + (np.cos(rho) * np.sin(sigma))[:, None] * N - np.sin(rho)[:, None] * T
    return (P[:, 0] + 1j * P[:, 1]) / (1.0 + P[:, 2])


def generate(section: Section):
    from fabkit.errors import StageFailed
    from fabkit.hyperbolic import equidistant_factor
    from fabkit.surfaces._common import MODEL_OF_CURVATURE, finish, require_triangle, resolved_edge
    from fabkit.surfaces._rows import row_counts, row_positions, zip_open

    require_triangle(section, KIND)
    e = resolved_edge(section, DEFAULT_EDGE)
    n, w, L, K = section.count, section.ribbon_width, section.length, section.curvature
    gap = section.spacing - w
    if n > 1 and gap < 0.5 * e:
        raise StageFailed(f"the gap between ribbons ({gap:.4g}) is under half an edge ({e:g})", hint="surface.spacing or surface.edge_length")
    S = _base_length(section)
    s_feet = (np.arange(n) - (n - 1) / 2) * section.spacing  # feet on g, centred at 0

    # Ribbon rows: hypercycles rho = const about each geodesic, rho in [-w/2, w/2].
    rho = row_positions([-w / 2, w / 2], e)
    # Row j of a ribbon starts on g at arclength s_foot - rho_j (see module docstring).
    top = [np.concatenate([s_feet[k] - rho[::-1], []]) for k in range(n)]
    pieces = [top[0]]
    for k in range(1, n):
        m = max(1, int(round(gap / e)))
        a, b = top[k - 1][-1], top[k][0]
        pieces.append(a + (b - a) * np.arange(1, m) / m)
        pieces.append(top[k])
    s_top = np.concatenate(pieces)  # increasing, on g (r = 0)

    # Base rows: hypercycles r = const about g, r in [-base_width, 0]; the last row is g itself.
    r_base = row_positions([-section.base_width, 0.0], e)
    counts = row_counts(S * equidistant_factor(r_base[:-1], K), e, minimum=1, stagger=True)
    s0 = s_top[0]
    base_params = [np.linspace(0.0, 1.0, c + 1) for c in counts] + [(s_top - s0) / S]
    z_parts, idx_rows, start = [], [], 0
    for p, r in zip(base_params, r_base):
        z_parts.append(_base_point(s0 + S * p, np.full(len(p), r), K))
        idx_rows.append(np.arange(start, start + len(p)))
        start += len(p)
    faces = [zip_open(idx_rows[k], base_params[k], idx_rows[k + 1], base_params[k + 1]) for k in range(len(idx_rows) - 1)]
    labels = [np.zeros(sum(len(f) for f in faces), np.int32)]
    top_index = idx_rows[-1]

    # Ribbon k: rows rho_j (j reversed so its first vertex is s_top ascending), sigma in [0, L].
    sigma_counts = row_counts(L * equidistant_factor(rho, K), e, minimum=1, stagger=True)
    pos_in_top = np.searchsorted(s_top, top[0][0])
    for k in range(n):
        first = top_index[pos_in_top : pos_in_top + len(rho)]  # ascending s = descending rho
        pos_in_top = pos_in_top + len(rho) + (max(1, int(round(gap / e))) - 1 if k < n - 1 else 0)
        rows, params = [], []
        for j_desc, j in enumerate(range(len(rho) - 1, -1, -1)):
            p = np.linspace(0.0, 1.0, sigma_counts[j] + 1)
            zk = _ribbon_point(s_feet[k], L * p[1:], np.full(len(p) - 1, rho[j]), K)
            z_parts.append(zk)
            rows.append(np.concatenate([[first[j_desc]], np.arange(start, start + len(zk))]))
            params.append(p)
            start += len(zk)
        f = [zip_open(rows[i], params[i], rows[i + 1], params[i + 1]) for i in range(len(rows) - 1)]
        faces.extend(f)
        labels.append(np.full(sum(len(x) for x in f), k + 1, np.int32))

    z = np.concatenate(z_parts)
    return finish(
        z,
        np.concatenate(faces),
        model=MODEL_OF_CURVATURE[K],
        curvature=K,
        edge_length=e,
        area=exact_area(section),
        boundary_length=boundary_length(section),
        face_labels=np.concatenate(labels),
        label_names=["base"] + [f"geodesic {k + 1}" for k in range(n)],
        extra_info={"kind": KIND},
    )
