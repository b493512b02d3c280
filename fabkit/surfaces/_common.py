"""What every generator shares: the common recipe keys, springs, exact targets, quality figures.

A generator produces vertex coordinates (complex, in its model), triangles and
the exact area and boundary length of its region; :func:`finish` orients the
triangles, adds the springs (every edge, plus a bending spring between the two
opposite vertices of each pair of adjacent triangles), gives each spring its
exact length in the model (in the quotient, for periodic surfaces) and measures
the mesh.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from fabkit.mesh import BEND, EDGE, SHEAR, IntrinsicMesh
from fabkit.schema import SectionModel

#: The model of the plane each curvature is meshed in (disk-like kinds).
MODEL_OF_CURVATURE: dict[int, str] = {-1: "poincare_disk", 0: "euclidean_plane", 1: "sphere_stereographic"}


class CommonSection(SectionModel):
    """Keys every surface kind takes."""

    edge_length: float | None = Field(
        default=None,
        gt=0,
        description="target edge length, in hyperbolic units (intrinsic units for curvature 0/+1); "
        "null: the kind's default, sized so its default region has about 50 000 faces",
    )
    mesh: Literal["triangle", "quad"] = Field(
        default="triangle",
        description="triangle: near-equilateral triangles, a bending spring across every interior edge; "
        "quad: a coordinate grid (strip, cylinder, pseudosphere) with shear springs on both diagonals "
        "and bending springs two cells apart; cells then stretch across the rows",
    )
    curvature: Literal[-1, 0, 1] = Field(
        default=-1, description="Gaussian curvature of the plane the region lies in: -1 hyperbolic, 0 flat, +1 unit sphere"
    )


def resolved_edge(section, default: float) -> float:
    """The section's ``edge_length``, or the kind's ``default`` when it is null."""
    return float(section.edge_length) if section.edge_length is not None else float(default)


def require_triangle(section, kind: str) -> None:
    """Refuse ``mesh: quad`` for kinds that mesh with triangles only."""
    if section.mesh != "triangle":
        from fabkit.errors import StageFailed

        raise StageFailed(f"surface kind {kind!r} is meshed with triangles only (mesh: {section.mesh!r})", hint="surface.mesh: triangle")


def require_curvature(section, kind: str, allowed: tuple[int, ...]) -> None:
    """Refuse curvatures the kind has no meaning or no generator in (horocycles need -1)."""
    if section.curvature not in allowed:
        from fabkit.errors import StageFailed

        raise StageFailed(
            f"surface kind {kind!r} exists in curvature {', '.join(map(str, allowed))} only (curvature: {section.curvature})",
            hint="surface.curvature: -1",
        )


def _shift(z: np.ndarray, period: dict | None, k: np.ndarray) -> np.ndarray:
    if period is None:
        return z
    if period["type"] == "translation_x":
        return z + k * period["value"]
    return z * float(period["value"]) ** k


def unwrap(anchor: np.ndarray, z: np.ndarray, model: str, curvature: float, period: dict | None) -> np.ndarray:
    """The copy of each ``z`` (under the period, powers -1, 0, 1) nearest to ``anchor``."""
    if period is None:
        return z
    from fabkit.hyperbolic import distance

    cand = np.stack([_shift(z, period, np.full(z.shape, k)) for k in (-1, 0, 1)])
    d = distance(model, anchor[None], cand, curvature)
    return np.take_along_axis(cand, np.argmin(d, axis=0)[None], axis=0)[0]


def unique_edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edges of a triangle mesh.

    Returns
    -------
    edges : (e, 2) int64, sorted pairs
    face_of_halfedge : (3m,) int64
    edge_of_halfedge : (3m,) int64, halfedge ``3f + k`` is ``faces[f, k] -> faces[f, (k+1)%3]``
    """
    he = np.stack([faces, np.roll(faces, -1, axis=1)], -1).reshape(-1, 2)
    key = np.sort(he, axis=1)
    edges, inv = np.unique(key, axis=0, return_inverse=True)
    return edges, np.repeat(np.arange(len(faces)), 3), inv.ravel()


def bend_pairs(faces: np.ndarray, edges: np.ndarray, edge_of_he: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Opposite vertices of the two triangles at each interior edge.

    Returns
    -------
    pairs : (b, 2) int64
    counts : (e,) int64, faces per edge (1 on the boundary, 2 inside)
    """
    counts = np.bincount(edge_of_he, minlength=len(edges))
    opposite = np.roll(faces, -2, axis=1).ravel()  # vertex opposite halfedge 3f + k
    order = np.argsort(edge_of_he, kind="stable")
    e_sorted = edge_of_he[order]
    starts = np.searchsorted(e_sorted, np.arange(len(edges)))
    inner = np.flatnonzero(counts == 2)
    first = opposite[order[starts[inner]]]
    second = opposite[order[starts[inner] + 1]]
    return np.stack([first, second], -1), counts


def triangle_angles(la: np.ndarray, lb: np.ndarray, lc: np.ndarray, curvature: float) -> np.ndarray:
    """Angles (radians) opposite sides ``la, lb, lc`` by the law of cosines of the curvature.

    Returns
    -------
    (m, 3) float64
    """

    def angle(opp, s1, s2):
        if curvature < 0:
            c = (np.cosh(s1) * np.cosh(s2) - np.cosh(opp)) / (np.sinh(s1) * np.sinh(s2))
        elif curvature > 0:
            c = (np.cos(opp) - np.cos(s1) * np.cos(s2)) / (np.sin(s1) * np.sin(s2))
        else:
            c = (s1**2 + s2**2 - opp**2) / (2 * s1 * s2)
        return np.arccos(np.clip(c, -1.0, 1.0))

    return np.stack([angle(la, lb, lc), angle(lb, lc, la), angle(lc, la, lb)], -1)


#: Largest relative rounding error of a spring target that is accepted.
TARGET_PRECISION = 1e-7


def check_precision(z: np.ndarray, springs: np.ndarray, rest: np.ndarray, model: str) -> float:
    """Refuse regions whose coordinates cannot carry the targets to :data:`TARGET_PRECISION`.

    A coordinate carries a rounding of about ``eps |z|`` (floating point is relative); the
    metric's conformal factor (``2 / (1 - |z|^2)`` in the disk, ``1 / y`` in
    the half-plane) turns it into a length. Far out in the Poincaré disk, or
    near the real axis of the half-plane far from 0, that error grows past the
    edge length's resolution.

    Returns
    -------
    float : the estimated largest relative error of a target
    """
    from fabkit.errors import StageFailed

    r = np.abs(z)
    if model == "poincare_disk":
        factor = 2.0 / np.maximum((1.0 - r) * (1.0 + r), 1e-300)
    elif model == "upper_half_plane":
        factor = 1.0 / np.maximum(z.imag, 1e-300)
    else:
        return 0.0
    per_vertex = 4 * np.finfo(float).eps * factor * r
    err = float((np.maximum(per_vertex[springs[:, 0]], per_vertex[springs[:, 1]]) / rest).max()) if len(rest) else 0.0
    if err > TARGET_PRECISION:
        raise StageFailed(
            f"the region reaches too far out in the {model} model for double precision: "
            f"spring targets would be off by up to {err:.1e} (relative; limit {TARGET_PRECISION:g})",
            hint="shrink the region (radius, length) or raise surface.edge_length",
        )
    return err


def finish(
    z: np.ndarray,
    faces: np.ndarray,
    *,
    model: str,
    curvature: float,
    edge_length: float,
    area: float,
    boundary_length: float,
    period: dict | None = None,
    face_labels: np.ndarray | None = None,
    label_names: list[str] | None = None,
    extra_info: dict | None = None,
) -> IntrinsicMesh:
    """Orient, add springs with exact targets, measure; return the :class:`IntrinsicMesh`.

    Parameters
    ----------
    z : (n,) complex128
        Vertex coordinates in ``model``.
    faces : (m, 3) int64
        Triangles, any orientation.
    model, curvature, period
        As in :class:`~fabkit.mesh.IntrinsicMesh`.
    edge_length : float
        Target edge length (hyperbolic units), for the ratios.
    area, boundary_length : float
        Exact area and boundary length of the region.
    """
    from fabkit.hyperbolic import quotient_distance, triangle_area

    faces = np.asarray(faces, np.int64)
    a = z[faces[:, 0]]
    b = unwrap(a, z[faces[:, 1]], model, curvature, period)
    c = unwrap(a, z[faces[:, 2]], model, curvature, period)
    signed = ((b - a) * np.conj(c - a)).imag  # < 0: counter-clockwise
    flip = signed > 0
    faces = faces.copy()
    faces[flip] = faces[flip][:, [0, 2, 1]]

    edges, _, edge_of_he = unique_edges(faces)
    bends, counts = bend_pairs(faces, edges, edge_of_he)
    if counts.max(initial=0) > 2:
        raise ValueError(f"non-manifold mesh: an edge is shared by {counts.max()} faces")
    springs = np.concatenate([edges, bends])
    kinds = np.concatenate([np.full(len(edges), EDGE, np.int8), np.full(len(bends), BEND, np.int8)])
    rest = quotient_distance(model, z[springs[:, 0]], z[springs[:, 1]], period, curvature)
    precision = check_precision(z, springs, rest, model)

    # quality
    le = rest[: len(edges)]
    he_len = le[edge_of_he].reshape(-1, 3)  # side k joins vertex k and k+1
    ang = triangle_angles(he_len[:, 1], he_len[:, 2], he_len[:, 0], curvature)
    face_area = triangle_area(model, a, b, c, curvature)
    chi = len(z) - len(edges) + len(faces)
    info = {
        "area": float(area),
        "boundary_length": float(boundary_length),
        "mesh_area": float(face_area.sum()),
        "mesh_boundary_length": float(le[counts == 1].sum()),
        "euler_characteristic": int(chi),
        "edge_length": float(edge_length),
        "edge_ratio_min": float(le.min() / edge_length),
        "edge_ratio_max": float(le.max() / edge_length),
        "min_angle_deg": float(np.degrees(ang.min())),
        "max_angle_deg": float(np.degrees(ang.max())),
        "n_vertices": int(len(z)),
        "n_faces": int(len(faces)),
        "n_edges": int(len(edges)),
        "n_boundary_edges": int((counts == 1).sum()),
        "target_precision": precision,
    }
    if extra_info:
        info.update(extra_info)
    return IntrinsicMesh(
        uv=np.stack([z.real, z.imag], -1),
        faces=faces,
        springs=springs,
        rest=rest,
        spring_kind=kinds,
        model=model,
        curvature=float(curvature),
        period=period,
        face_labels=face_labels,
        label_names=list(label_names) if label_names else ["surface"],
        info=info,
    )


def finish_quads(
    z: np.ndarray,
    quads: np.ndarray,
    bends: np.ndarray,
    *,
    model: str,
    curvature: float,
    edge_length: float,
    area: float,
    boundary_length: float,
    period: dict | None = None,
    extra_info: dict | None = None,
) -> IntrinsicMesh:
    """Like :func:`finish`, for a quad grid.

    Faces are the quads split along their ``0-2`` diagonal; springs are the quad
    sides (EDGE), both diagonals (SHEAR) and ``bends`` (BEND, pairs two cells apart).

    Parameters
    ----------
    quads : (q, 4) int64, corners in cyclic order (any orientation)
    bends : (b, 2) int64
    """
    from fabkit.hyperbolic import quotient_distance, triangle_area

    quads = np.asarray(quads, np.int64).copy()
    a = z[quads[:, 0]]
    b = unwrap(a, z[quads[:, 1]], model, curvature, period)
    c = unwrap(a, z[quads[:, 2]], model, curvature, period)
    flip = ((b - a) * np.conj(c - a)).imag > 0
    quads[flip] = quads[flip][:, ::-1]
    faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])

    sides = np.stack([quads, np.roll(quads, -1, axis=1)], -1).reshape(-1, 2)
    edges, inv, counts = np.unique(np.sort(sides, axis=1), axis=0, return_inverse=True, return_counts=True)
    if counts.max(initial=0) > 2:
        raise ValueError(f"non-manifold quad mesh: a side is shared by {counts.max()} quads")
    diagonals = np.concatenate([quads[:, [0, 2]], quads[:, [1, 3]]])
    springs = np.concatenate([edges, diagonals, bends])
    kinds = np.concatenate(
        [np.full(len(edges), EDGE, np.int8), np.full(len(diagonals), SHEAR, np.int8), np.full(len(bends), BEND, np.int8)]
    )
    rest = quotient_distance(model, z[springs[:, 0]], z[springs[:, 1]], period, curvature)
    precision = check_precision(z, springs, rest, model)
    le = rest[: len(edges)]
    side = le[inv.ravel()].reshape(-1, 4)  # side k joins corners k and k+1
    diag = rest[len(edges) : len(edges) + len(diagonals)]
    d02, d13 = diag[: len(quads)], diag[len(quads) :]
    # corner k between sides k-1 and k, opposite the diagonal joining its neighbours
    ang = np.concatenate(
        [
            triangle_angles(d13, side[:, 3], side[:, 0], curvature)[:, :1],
            triangle_angles(d02, side[:, 0], side[:, 1], curvature)[:, :1],
            triangle_angles(d13, side[:, 1], side[:, 2], curvature)[:, :1],
            triangle_angles(d02, side[:, 2], side[:, 3], curvature)[:, :1],
        ],
        axis=1,
    )
    fa = z[faces[:, 0]]
    face_area = triangle_area(
        model,
        fa,
        unwrap(fa, z[faces[:, 1]], model, curvature, period),
        unwrap(fa, z[faces[:, 2]], model, curvature, period),
        curvature,
    )
    n_tri_edges = len(edges) + len(quads)  # each quad adds its split diagonal
    info = {
        "area": float(area),
        "boundary_length": float(boundary_length),
        "mesh_area": float(face_area.sum()),
        "mesh_boundary_length": float(le[counts == 1].sum()),
        "euler_characteristic": int(len(z) - n_tri_edges + len(faces)),
        "edge_length": float(edge_length),
        "edge_ratio_min": float(le.min() / edge_length),
        "edge_ratio_max": float(le.max() / edge_length),
        "min_angle_deg": float(np.degrees(ang.min())),
        "max_angle_deg": float(np.degrees(ang.max())),
        "n_vertices": int(len(z)),
        "n_faces": int(len(faces)),
        "n_quads": int(len(quads)),
        "n_edges": int(len(edges)),
        "n_boundary_edges": int((counts == 1).sum()),
        "target_precision": precision,
    }
    if extra_info:
        info.update(extra_info)
    return IntrinsicMesh(
        uv=np.stack([z.real, z.imag], -1),
        faces=faces,
        springs=springs,
        rest=rest,
        spring_kind=kinds,
        model=model,
        curvature=float(curvature),
        period=period,
        info=info,
    )
