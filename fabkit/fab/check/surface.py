"""The check stage's work: self-intersections and clearance of an embedded surface, at print scale."""

from __future__ import annotations

import numpy as np


def check_surface(
    surface,
    embedding,
    *,
    search_mm: float = 5.0,
    size_mm: float | None = None,
    scale_mm: float | None = None,
    geodesic_edges: int = 8,
    max_examples: int = 20,
    allow: bool = False,
    progress=None,
):
    """Count self-intersections and measure clearance; fail unless ``allow``.

    Parameters
    ----------
    surface : fabkit.mesh.IntrinsicMesh
    embedding : fabkit.mesh.Embedding
        Positions in hyperbolic units.
    search_mm : float
        Clearance is measured up to this distance, mm (the thicken stage
        compares it with the wall: see :func:`require_clearance`).
    size_mm, scale_mm : float or None
        Print scale, see :func:`fabkit.meshops.scale.scale_mm`.
    geodesic_edges : int
        See :func:`fabkit.fab.check.clearance.clearance`.
    max_examples : int
        Intersections listed in ``info["examples"]``.
    allow : bool
        Report, never fail.

    Returns
    -------
    fabkit.artifact.Artifact
        arrays: ``pairs`` (p, 2) int64 intersecting face pairs, ``points`` (p, 3)
        float64 mm; info: ``intersecting_pairs``, ``intersecting_faces``,
        ``examples`` (``{"faces": [a, b], "point_mm": [x, y, z]}``),
        ``min_clearance_mm`` (None if nothing far apart comes within 1.25 walls),
        ``clearance_point_mm``, ``close_vertices``, ``thickness_mm``, ``scale_mm``, ``ok``.

    Raises
    ------
    fabkit.errors.StageFailed
        Self-intersections, unless ``allow``.
    """
    from fabkit.artifact import Artifact
    from fabkit.errors import StageFailed
    from fabkit.fab.check.clearance import clearance
    from fabkit.meshops.intersect import intersecting_pairs
    from fabkit.meshops.scale import scaled_positions

    s, P = scaled_positions(embedding, size_mm, scale_mm)
    F = np.asarray(surface.faces, np.int64)
    if progress is not None:
        progress.update(f"self-intersections of {len(F)} faces")
    pairs, points = intersecting_pairs(P, F, return_points=True)
    faces_hit = np.unique(pairs.ravel())
    examples = [
        {"faces": [int(a), int(b)], "point_mm": [round(float(x), 4) for x in pt]}
        for (a, b), pt in zip(pairs[:max_examples], points[:max_examples])
    ]
    if progress is not None:
        progress.update("clearance")
    c = clearance(P, F, search_mm, geodesic_edges=geodesic_edges, search=search_mm)
    ok = len(pairs) == 0
    info = {
        "intersecting_pairs": int(len(pairs)),
        "intersecting_faces": int(len(faces_hit)),
        "examples": examples,
        "min_clearance_mm": c.min_distance,
        "clearance_point_mm": None if c.point is None else [round(x, 4) for x in c.point],
        "clearance_vertices": None if c.pair is None else list(c.pair),
        "close_vertices": int(c.close_vertices),
        "clearance_sources_capped": bool(c.sources_capped),
        "clearance_search_mm": float(search_mm),
        "scale_mm": float(s),
        "allowed": bool(allow),
        "ok": bool(ok),
    }
    if not ok and not allow:
        if len(pairs):
            where = points[0]
            raise StageFailed(
                f"the embedded surface crosses itself: {len(pairs)} face pairs ({len(faces_hit)} faces), "
                f"e.g. faces {int(pairs[0, 0])} and {int(pairs[0, 1])} at "
                f"({where[0]:.1f}, {where[1]:.1f}, {where[2]:.1f}) mm",
                hint=_crossing_hint(embedding.info),
            )
    return Artifact(
        arrays={"pairs": pairs.astype(np.int64).reshape(-1, 2), "points": points.astype(np.float64).reshape(-1, 3)},
        info=info,
    )


def require_clearance(
    check_info: dict, thickness_mm: float, *, what: str = "wall", key: str = "thicken.thickness_mm (a thinner wall)"
) -> None:
    """Refuse a wall that would fuse parts of the surface far apart on it.

    Parameters
    ----------
    check_info : dict
        The check stage's info (``min_clearance_mm``, ``clearance_point_mm``,
        ``clearance_search_mm``, ``allowed``).
    thickness_mm : float
        The wall about to be built (or what stands across the surface: a
        strut's diameter, a wall with its ridges on both faces).
    what, key : str
        What that thickness is, and the recipe key that makes it smaller, for the messages.

    Raises
    ------
    fabkit.errors.StageFailed
        The clearance is below the wall (or the wall exceeds the distance the
        clearance was measured to), unless the check section allowed it.
    """
    from fabkit.errors import StageFailed

    if check_info.get("allowed"):
        return
    gap = check_info.get("min_clearance_mm")
    search = float(check_info.get("clearance_search_mm", 0.0))
    if gap is None:
        if thickness_mm > search:
            raise StageFailed(
                f"the {thickness_mm:.2f} mm {what} is thicker than the {search:.2f} mm the clearance was measured to",
                hint="check.clearance_search_mm (measure further), or check.allow: true",
            )
        return
    if gap < thickness_mm:
        x, y, z = check_info.get("clearance_point_mm") or (float("nan"),) * 3
        raise StageFailed(
            f"parts of the surface far apart on it come {gap:.2f} mm close at ({x:.1f}, {y:.1f}, {z:.1f}) mm, "
            f"less than the {thickness_mm:.2f} mm {what}: the walls would fuse",
            hint=f"embed.gap_mm or embed.repulsion (more air), thicken.size_mm (a larger print), {key}, or check.allow: true",
        )


def _crossing_hint(info: dict) -> str:
    """What to change when the embedding crosses itself: the fold floor is the barrier's (the default solver's) alone."""
    kind = info.get("repulsion_kind", "barrier")
    if kind == "barrier":
        first = "embed.fold: auto or 0.5 (hold tight folds of the sheet)"
    else:
        first = f"embed.solver: default (its barrier keeps parts far apart on the surface the gap apart; repulsion here: {kind})"
    return f"{first}, embed.repulsion (push the sheets apart), or check.allow: true to build anyway"
