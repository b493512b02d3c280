"""Tubes swept along polylines and united with manifold3d: emboss ridges and lattice struts.

A profile (a convex polygon in the plane of the local normal, given as
distance across from the axis and height along the normal, from the top
down one side) is swept along each polyline as one closed tube: rings
square to the polyline's direction (mitred where it turns), joined by
quads, closed by flat caps at the two ends or joined round on a loop. A
polyline needs no boolean along its length, so the tube has no slivers
there. Tubes ending at one point (a tiling's vertex) are run on a little
past it, inside each other (see :func:`ring_points`).

Tubes and the solid they stand on are united in one
``Manifold.batch_boolean(..., Add)``; the solid keeps its face labels
through the union (manifold3d carries each triangle's source face id). A
union of curved polyhedra crossing a mesh leaves slivers where two
crossings nearly meet (edges of nanometres, triangles of three nearly
collinear points); :func:`fabkit.meshops.repair.repair_slivers` removes
them.
"""

from __future__ import annotations

import numpy as np

from fabkit.constants import TOL


#: Rounds of that repair (one fix can expose another).
SLIVER_ROUNDS = 12



def circle_profile(radius: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """A circle of ``radius`` about the origin: ``steps + 1`` points from the top (angle 0) to the bottom (pi)."""
    beta = np.pi * np.arange(steps + 1) / steps
    r = radius * np.sin(beta)
    r[0] = r[-1] = 0.0
    return r, radius * np.cos(beta)


def ring(radius: np.ndarray, height: np.ndarray) -> np.ndarray:
    """(q, 2) float64: the profile mirrored across the normal, as (across, up) points around the cross-section.

    The profile runs from the top (on the axis) down one side to the bottom
    (on the axis); the ring goes down the +across side and up the other,
    counter-clockwise seen along the polyline.
    """
    r = np.asarray(radius, np.float64)
    z = np.asarray(height, np.float64)
    inner = slice(1, len(r) - 1)
    return np.concatenate(
        [np.c_[[0.0], z[:1]], np.c_[r[inner], z[inner]], np.c_[[0.0], z[-1:]], np.c_[-r[inner][::-1], z[inner][::-1]]]
    )


def path_frames(points: np.ndarray, normals: np.ndarray, closed: bool = False):
    """Per ring of a polyline: the direction along it, across it, the normal (unit (m, 3) each) and the mitre.

    The direction at an inner point is the bisector of its two segments'
    (through the end on a closed polyline); the normal is made square to it.
    ``mitre`` (m,) is 1 / cos(half the turn) there: a ring in the bisecting
    plane is that much longer along the bend than the section, so that the
    tube keeps its section on both sides of a bend. ``bend`` (m, 3) is the
    unit direction of that stretch (zero where the polyline runs straight).
    """
    P = np.asarray(points, np.float64)
    d = np.diff(np.concatenate([P, P[:1]]) if closed else P, axis=0)
    d /= np.maximum(np.linalg.norm(d, axis=1), 1e-300)[:, None]
    before = np.roll(d, 1, axis=0) if closed else np.concatenate([d[:1], d])
    after = d if closed else np.concatenate([d, d[-1:]])
    X = before + after
    X /= np.maximum(np.linalg.norm(X, axis=1), 1e-300)[:, None]
    N = np.asarray(normals, np.float64) - np.einsum("ij,ij->i", normals, X)[:, None] * X
    N /= np.maximum(np.linalg.norm(N, axis=1), 1e-300)[:, None]
    half = np.clip(np.einsum("ij,ij->i", after, X), 0.3, 1.0)  # cos(half the turn); at most 145 degrees of turn
    bend = after - before
    length = np.linalg.norm(bend, axis=1)
    bend = np.where((length > 1e-9)[:, None], bend / np.maximum(length, 1e-300)[:, None], 0.0)
    return X, np.cross(N, X), N, 1.0 / half, bend


def ring_points(
    points: np.ndarray,
    normals: np.ndarray,
    *,
    corners=(),
    extend_mm: float = 0.0,
    taper: float = 1.0,
    closed: bool = False,
    at: float = 0.5,
):
    """Where a tube's rings go along a polyline: (points, normals, scales).

    A ring on each segment (``at`` of the way along it: the midpoint), and
    at each of ``corners`` (indices of vertices where the polyline may turn
    sharply; then none on its two segments: the inner side of the mitre
    reaches back along them by the tube's half-width times tan(half the
    turn)). Elsewhere the tube runs straight from one segment's ring to the
    next, a hair (the segments' sagitta) off the bending polyline: a ring at
    every vertex of a path along a mesh's edges would lie across the mesh's
    edges leaving that vertex, which a tube standing on the mesh then meets
    at a grazing angle. An open polyline's ends are kept and run on by
    ``extend_mm``, at size ``taper``.
    """
    P = np.asarray(points, np.float64)
    Nv = np.asarray(normals, np.float64)
    nxt = np.roll(P, -1, axis=0) if closed else P[1:]
    nnx = np.roll(Nv, -1, axis=0) if closed else Nv[1:]
    base = P if closed else P[:-1]
    mids, mnorm = (1.0 - at) * base + at * nxt, _unit_rows((1.0 - at) * Nv[: len(base)] + at * nnx)
    d = _unit_rows(nxt - base)
    sharp = np.zeros(len(P), bool)
    sharp[np.asarray(corners, np.int64)] = True
    if not closed:
        sharp[0] = sharp[-1] = False
    crowded = sharp[: len(base)] | (np.roll(sharp, -1)[: len(base)] if closed else sharp[1:])
    pts, nrm, scale = [], [], []
    for i in range(len(base)):
        if sharp[i]:
            pts.append(P[i])
            nrm.append(Nv[i])
            scale.append(1.0)
        if not crowded[i]:
            pts.append(mids[i])
            nrm.append(mnorm[i])
            scale.append(1.0)
    pts, nrm, scale = np.array(pts).reshape(-1, 3), np.array(nrm).reshape(-1, 3), np.array(scale)
    if closed:
        return pts, nrm, scale
    head = [P[0] - extend_mm * d[0], P[0]] if extend_mm > 0 else [P[0]]
    tail = [P[-1], P[-1] + extend_mm * d[-1]] if extend_mm > 0 else [P[-1]]
    k = len(head)
    return (
        np.concatenate([np.array(head), pts, np.array(tail)]),
        np.concatenate([np.repeat(Nv[:1], k, axis=0), nrm, np.repeat(Nv[-1:], k, axis=0)]),
        np.concatenate([[taper, 1.0][-k:], scale, [1.0, taper][:k]]),
    )


def _unit_rows(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=1), 1e-300)[:, None]


def _rings(points, normals, section, scale, closed) -> np.ndarray:
    """(m, q, 3) float64: the section placed at every point of the polyline (see :func:`tube`)."""
    X, Y, N, mitre, bend = path_frames(points, normals, closed)
    P = np.asarray(points, np.float64)
    m = len(P)
    k = np.ones(m) if scale is None else np.asarray(scale, np.float64)
    S = k[:, None, None] * np.asarray(section, np.float64)[None]  # (m, q, 2)
    offset = S[:, :, 0:1] * Y[:, None, :] + S[:, :, 1:2] * N[:, None, :]
    along = np.einsum("mqk,mk->mq", offset, bend)  # stretch the offsets along the bend by the mitre
    offset += ((mitre - 1.0)[:, None] * along)[:, :, None] * bend[:, None, :]
    return P[:, None, :] + offset


def tube_of_hulls(points: np.ndarray, normals: np.ndarray, section: np.ndarray, scale: np.ndarray | None = None, closed: bool = False):
    """The tube of :func:`tube` as the union of the convex hulls of its consecutive rings.

    Where the polyline turns tighter than the section is wide (a ridge
    across a sheet bent hard), :func:`tube`'s sides fold through each other;
    a union of convex pieces cannot cross itself. Same arguments as
    :func:`tube` (the section is convex, so each piece is the tube between
    two rings exactly).
    """
    from fabkit.meshops import manifold as m3

    rings = _rings(points, normals, section, scale, closed)
    m = len(rings)
    joins = [(i, (i + 1) % m) for i in range(m if closed else m - 1)]
    return m3.union([m3.hull(np.concatenate([rings[i], rings[j]])) for i, j in joins])


def tube(points: np.ndarray, normals: np.ndarray, section: np.ndarray, scale: np.ndarray | None = None, closed: bool = False):
    """The closed tube of cross-section ``section`` along a polyline, as a ``manifold3d.Manifold``.

    Parameters
    ----------
    points : (m, 3) float64, mm
        Where the rings go (see :func:`ring_points`), m >= 2.
    normals : (m, 3) float64
        The up direction of the section at each ring (the surface's normal).
    section : (q, 2) float64, mm
        From :func:`ring`: (across, up) points, convex, around the section's origin on the polyline.
    scale : (m,) float64, optional
        The section's size at each ring (default 1): a tube can taper.
    closed : bool
        The polyline is a loop: the last ring joins the first, no caps.
    """
    from fabkit.meshops import manifold as m3

    rings = _rings(points, normals, section, scale, closed)
    m, q = rings.shape[:2]
    V = rings.reshape(-1, 3)
    n_joins = m if closed else m - 1
    k = np.arange(n_joins)[:, None] * q
    j = np.arange(q)[None, :]
    a, b = k + j, k + (j + 1) % q
    c, d = (a + q) % (m * q), (b + q) % (m * q)
    side = np.concatenate([np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)])
    # Caps fanned from the section's first point (its top), not from a centre: a ridge's centre
    # lies near the sheet it stands on, and a fan whose hub the sheet passes by a hair is all slivers.
    j = np.arange(1, q - 1)
    last = (m - 1) * q
    cap0 = np.column_stack([np.zeros(q - 2, np.int64), j, j + 1])
    cap1 = np.column_stack([np.full(q - 2, last), last + j + 1, last + j])
    F = np.concatenate([side] if closed else [side, cap0, cap1])
    out = m3.from_arrays(V, F)
    if out.volume() < 0:  # never for a counter-clockwise section
        out = m3.from_arrays(V, F[:, ::-1])
    return out


def union_labelled(vertices, faces, labels, parts: list, part_label: int):
    """Unite a labelled closed mesh with ``parts`` in one batch boolean; labels survive.

    Parameters
    ----------
    vertices : (n, 3) float64, mm, or None (then only the parts are united)
    faces : (m, 3) int64, outward
    labels : (m,) int32
    parts : list of manifold3d.Manifold
    part_label : int
        The label of faces that come from ``parts``.

    Returns
    -------
    vertices : (n', 3) float64, mm
    faces : (m', 3) int64
    labels : (m',) int32
    status : str
        manifold3d's status of the union ("NoError" when valid), or of the
        first part it refused.
    """
    from fabkit.meshops.repair import back_to_back, compact, repair_slivers
    from fabkit.meshops import manifold as m3

    for p in parts:
        if m3.status(p) != m3.OK:
            return None, None, None, m3.status(p)
    operands = list(parts)
    base_id = None
    if vertices is not None:
        base_id = m3.reserve_ids(1)
        base, status = m3.try_from_arrays(vertices, faces, face_ids=True, original_id=base_id)
        if status != m3.OK:
            return None, None, None, status
        operands.insert(0, base)
    united = m3.simplify(m3.union(operands), TOL.clean_mm)
    status = m3.status(united)
    if status != m3.OK:
        return None, None, None, status
    mesh = m3.labelled_arrays(united)
    V, Fo = mesh.vertices, mesh.faces
    out = np.full(len(Fo), part_label, np.int32)
    if base_id is not None:
        mine = mesh.source_id == base_id
        out[mine] = np.asarray(labels, np.int32)[mesh.face_id[mine]]
    V, Fo, kept = repair_slivers(V, Fo, TOL.repair_mm, rounds=SLIVER_ROUNDS)
    keep = ~back_to_back(Fo)  # the repair drops fins, but returns its input unchanged when it fails
    V, Fo = compact(V, Fo[keep])
    return V, Fo, out[kept][keep], status
