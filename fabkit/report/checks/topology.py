"""Checks of the mesh as a solid: closed and wound, not crossing itself, no degenerate faces.

* :func:`check_solid`: open edges, non-manifold edges, inconsistent winding,
  negative volume; number of bodies (more than one warns: each must stand);
* :func:`check_intersections`: pairs of faces that cross (the check stage's
  exact test, :func:`fabkit.meshops.intersect.intersecting_pairs`), and bodies
  that overlap each other (manifold3d boolean intersection);
* :func:`check_degenerate`: zero-area faces and zero-length edges.
"""

from __future__ import annotations

import numpy as np

from fabkit.constants import TOL
from fabkit.report.meshdata import PrintMesh, fmt_count, fmt_point
from fabkit.report.result import Finding, make_entry


def _where_edges(pm: PrintMesh, mask: np.ndarray, limit: int = 3) -> str:
    """The first ``limit`` flagged edges' midpoints, in mm."""
    idx = np.flatnonzero(mask)[:limit]
    mids = pm.vertices[pm.incidence.edges[idx]].mean(axis=1)
    more = "" if mask.sum() <= limit else ", ..."
    return ", ".join(fmt_point(p) for p in mids) + more


def check_solid(pm: PrintMesh, printer: dict) -> Finding:
    """Closed, edge-manifold, consistently wound, positive volume; the number of bodies.

    Fails on any open edge (used by one face), non-manifold edge (more than
    two faces), edge whose two faces run it the same way, or a volume that is
    not positive (faces pointing inward). More than one body warns.
    """
    inc = pm.incidence
    open_ = inc.count == 1
    nonman = inc.count > 2
    wrong = inc.inconsistent
    volume = pm.signed_volume
    bodies = pm.n_bodies
    problems = []
    if open_.any():
        problems.append(f"{fmt_count(int(open_.sum()), 'open edge')} at {_where_edges(pm, open_)}")
    if nonman.any():
        problems.append(f"{fmt_count(int(nonman.sum()), 'non-manifold edge')} at {_where_edges(pm, nonman)}")
    if wrong.any():
        problems.append(f"{fmt_count(int(wrong.sum()), 'edge')} with inconsistent winding at {_where_edges(pm, wrong)}")
    if volume <= 0:
        problems.append(f"volume {volume:.1f} mm^3 is not positive (faces point inward)")
    figures = dict(
        open_edges=int(open_.sum()),
        nonmanifold_edges=int(nonman.sum()),
        inconsistent_edges=int(wrong.sum()),
        volume_mm3=volume,
        bodies=bodies,
    )
    marks = {"solid_edges": inc.edges[open_ | nonman | wrong]}
    if problems:
        return Finding(make_entry("solid", "fail", len(problems), 0, "problems", "; ".join(problems), **figures), marks)
    if bodies > 1:
        labels = pm.body_labels
        lows = [pm.vertices[pm.faces[labels == b]].reshape(-1, 3).min(axis=0) for b in range(min(bodies, 4))]
        where = ", ".join(f"body {b + 1} from {fmt_point(p)}" for b, p in enumerate(lows))
        msg = f"closed, {bodies} separate bodies ({where}{', ...' if bodies > 4 else ''}): each must print and stand on its own"
        return Finding(make_entry("solid", "warn", bodies, 1, "bodies", msg, **figures), marks)
    msg = f"closed and consistently wound, one body, volume {volume:.1f} mm^3"
    return Finding(make_entry("solid", "pass", bodies, 1, "bodies", msg, **figures), marks)


def _body_overlaps(pm: PrintMesh) -> list[tuple[int, int, float, np.ndarray]]:
    """Pairs of bodies whose solids overlap: (a, b, volume mm^3, centre (3,) mm)."""
    from fabkit.meshops import manifold as m3

    if pm.manifold is None or pm.n_bodies < 2:
        return []
    parts = m3.shells(pm.manifold)
    out = []
    boxes = [np.array(p.bounding_box()).reshape(2, 3) for p in parts]
    for a in range(len(parts)):
        for b in range(a + 1, len(parts)):
            lo = np.maximum(boxes[a][0], boxes[b][0])
            hi = np.minimum(boxes[a][1], boxes[b][1])
            if np.any(hi <= lo):
                continue
            common = m3.intersection([parts[a], parts[b]])
            vol = float(common.volume()) if m3.status(common) == m3.OK else 0.0
            if vol > 1e-6:
                box = np.array(common.bounding_box()).reshape(2, 3)
                out.append((a, b, vol, box.mean(axis=0)))
    return out


def check_intersections(pm: PrintMesh, printer: dict) -> Finding:
    """Faces that cross other faces, and bodies that overlap.

    Uses :func:`fabkit.meshops.intersect.intersecting_pairs` (exact tests over all
    candidate pairs); overlapping separate bodies are also measured by the
    volume they share. Fails on any crossing. Pairs with a zero-area face
    (:func:`zero_area_faces`) are left to the degenerate check.
    """
    try:
        from fabkit.meshops.intersect import intersecting_pairs
    except ImportError:  # pragma: no cover - the module ships with fabkit
        intersecting_pairs = None  # type: ignore[assignment]  # mypy types the fallback as the function
    points = np.zeros((0, 3))
    pairs = np.zeros((0, 2), dtype=np.int64)
    if intersecting_pairs is not None:
        pairs, points = intersecting_pairs(pm.vertices, pm.faces, return_points=True)
        # a zero-area face (the degenerate check's) has no plane: one with a repeated corner "shares" all three with
        # each neighbour, as if duplicated, and a sliver's noisy plane cuts them
        proper = ~zero_area_faces(pm)[pairs].any(axis=1)
        pairs, points = pairs[proper], points[proper]
    faces_hit = np.unique(pairs.ravel())
    overlaps = _body_overlaps(pm)
    parts = []
    if len(pairs):
        lo, hi = points.min(axis=0), points.max(axis=0)
        parts.append(
            f"{fmt_count(len(pairs), 'crossing face pair')} ({fmt_count(len(faces_hit), 'face')}) near {fmt_point(points[0])}, "
            f"within x {lo[0]:.1f}..{hi[0]:.1f}, y {lo[1]:.1f}..{hi[1]:.1f}, z {lo[2]:.1f}..{hi[2]:.1f} mm"
        )
    for a, b, vol, centre in overlaps[:3]:
        parts.append(f"bodies {a + 1} and {b + 1} overlap by {vol:.1f} mm^3 around {fmt_point(centre)}")
    marks = {"intersecting_faces": faces_hit, "intersection_points": points}
    extra = dict(pairs=int(len(pairs)), faces=int(len(faces_hit)), overlap_mm3=float(sum(o[2] for o in overlaps)))
    if parts:
        return Finding(make_entry("intersections", "fail", int(len(pairs)), 0, "face pairs", "; ".join(parts), **extra), marks)
    if intersecting_pairs is None:
        return Finding(make_entry("intersections", "warn", None, 0, "face pairs", "face-pair test unavailable; bodies do not overlap", **extra))
    return Finding(make_entry("intersections", "pass", 0, 0, "face pairs", "no faces cross each other", **extra), marks)


def zero_area_faces(pm: PrintMesh) -> np.ndarray:
    """(m,) bool: faces whose height over their longest edge is below ``TOL.weld_mm`` (needles and caps alike).

    Such a face has no plane to speak of: the degenerate check reports it, the intersection check leaves it out.
    """
    tri = pm.triangles
    lengths = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)  # (m, 3)
    longest = lengths.max(axis=1)
    return (pm.face_areas <= 0.5 * TOL.weld_mm * longest) | (longest <= TOL.weld_mm)


def check_degenerate(pm: PrintMesh, printer: dict) -> Finding:
    """Zero-area faces and zero-length edges.

    An edge is zero-length below ``TOL.weld_mm``; a face is zero-area when
    its height over its longest edge is below ``TOL.weld_mm`` (needles and
    caps alike). Fails on any.
    """
    zero_face = zero_area_faces(pm)
    edges = pm.incidence.edges
    edge_len = np.linalg.norm(pm.vertices[edges[:, 0]] - pm.vertices[edges[:, 1]], axis=1)
    zero_edge = edge_len <= TOL.weld_mm
    marks = {"degenerate_faces": np.flatnonzero(zero_face)}
    n_f, n_e = int(zero_face.sum()), int(zero_edge.sum())
    extra = dict(zero_area_faces=n_f, zero_length_edges=n_e)
    if n_f or n_e:
        where = pm.centroids[zero_face][:3]
        msg = (
            f"{fmt_count(n_f, 'zero-area face')} and {fmt_count(n_e, 'zero-length edge')} (under {TOL.weld_mm:g} mm)"
            + (f" at {', '.join(fmt_point(p) for p in where)}{', ...' if n_f > 3 else ''}" if n_f else "")
        )
        return Finding(make_entry("degenerate", "fail", n_f + n_e, 0, "count", msg, **extra), marks)
    return Finding(make_entry("degenerate", "pass", 0, 0, "count", "no zero-area faces or zero-length edges", **extra), marks)
