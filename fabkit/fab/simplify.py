"""Reduce a solid's face count without breaking it.

fast-simplification (quadric edge collapse) is fast but can leave tears,
non-manifold edges or folded faces, so every result is checked: manifold3d
must accept it as one body of the same genus, and
:func:`fabkit.fab.intersect.intersecting_pairs` must find no crossing.
A broken result is retried with a milder reduction, then replaced by
manifold3d's own ``simplify(tolerance)`` (which keeps the mesh manifold);
if nothing valid reaches the target, the best valid mesh is kept and the
shortfall reported. A broken mesh is never returned.
"""

from __future__ import annotations

import time

import numpy as np

#: Targets tried with fast-simplification, as fractions of the way from the input's count to max_faces.
_MILDER = (1.0, 0.75, 0.5)

#: Tolerances (fractions of the wall thickness) tried with manifold3d's simplify.
_TOLERANCE_STEPS = (0.005, 0.01, 0.02, 0.05)


def _valid(V, F, genus: int):
    from fabkit.fab.solidify import inspect_solid

    r = inspect_solid(V, F, self_intersections=False)
    if not (r.status == "NoError" and r.bodies == 1 and r.genus == genus and r.volume_mm3 > 0):
        return False, f"{r.status}, {r.bodies} bodies, genus {r.genus}"
    from fabkit.fab.intersect import intersecting_pairs

    n = len(intersecting_pairs(V, F))
    return n == 0, f"{n} self-intersecting pairs"


def _carry_labels(V0, F0, L0, V, F):
    from scipy.spatial import cKDTree

    if len(F) == 0:
        return np.zeros(0, np.int32)
    _, idx = cKDTree(V0[F0].mean(axis=1)).query(V[F].mean(axis=1))
    return np.asarray(L0, np.int32)[idx]


def simplify_solid(solid, *, max_faces: int, tolerance_mm: float | None = None, progress=None):
    """Reduce ``solid`` to at most ``max_faces`` faces (and/or within ``tolerance_mm``), keeping it valid.

    Parameters
    ----------
    solid : fabkit.mesh.Solid
        Closed, in mm.
    max_faces : int
    tolerance_mm : float or None
        When given, manifold3d's ``simplify(tolerance_mm)`` runs first
        (every surface moves by less than this); fast-simplification then
        runs only if the count is still above ``max_faces``.

    Returns
    -------
    fabkit.mesh.Solid
        ``info`` adds ``faces_before``, ``faces``, ``method``,
        ``deviation_mm`` (largest distance either way from the input, sampled),
        ``target_reached`` and ``attempts``; when the mesh changed, the walls
        (``wall_min_mm``, ``wall_p01_mm``), ``vertices`` and ``size_mm`` are
        measured again.
    """
    from fabkit.fab.distance import hausdorff
    from fabkit.fab.solidify import from_manifold, inspect_solid, mesh_area, mesh_volume, to_manifold
    from fabkit.mesh import Solid

    t0 = time.monotonic()
    V0 = np.asarray(solid.vertices, np.float64)
    F0 = np.asarray(solid.faces, np.int64)
    n0 = len(F0)
    thickness = float(solid.info.get("thickness_mm", 1.0) or 1.0)
    base = inspect_solid(V0, F0, self_intersections=False)
    genus = base.genus
    attempts: list[dict] = []
    V, F, method = V0, F0, "none"

    if tolerance_mm is not None and tolerance_mm > 0:
        m = to_manifold(V0, F0).simplify(float(tolerance_mm))
        Vt, Ft = from_manifold(m)
        ok, why = _valid(Vt, Ft, genus)
        attempts.append({"method": "manifold3d", "tolerance_mm": float(tolerance_mm), "faces": len(Ft), "ok": ok, "why": why})
        if ok:
            V, F, method = Vt, Ft, "manifold3d"

    if len(F) > max_faces:
        import fast_simplification

        done = False
        for frac in _MILDER:
            target = int(round(len(F) - frac * (len(F) - max_faces)))
            if progress is not None:
                progress.update(f"fast-simplification to {target} faces")
            Vs, Fs = fast_simplification.simplify(
                np.ascontiguousarray(V, np.float32), np.ascontiguousarray(F, np.int64), target_count=target, agg=7
            )
            Vs = np.asarray(Vs, np.float64)
            Fs = np.asarray(Fs, np.int64)
            ok, why = _valid(Vs, Fs, genus)
            attempts.append({"method": "fast-simplification", "target": target, "faces": len(Fs), "ok": ok, "why": why})
            if ok:
                V, F, method = Vs, Fs, "fast-simplification"
                done = len(Fs) <= max_faces
                break
        if not done:
            for step in _TOLERANCE_STEPS:
                tol = step * thickness
                m = to_manifold(V, F).simplify(tol)
                Vt, Ft = from_manifold(m)
                ok, why = _valid(Vt, Ft, genus)
                attempts.append({"method": "manifold3d", "tolerance_mm": tol, "faces": len(Ft), "ok": ok, "why": why})
                if ok and len(Ft) < len(F):
                    V, F, method = Vt, Ft, "manifold3d"
                if ok and len(Ft) <= max_faces:
                    break

    info = dict(solid.info)
    if method == "none":
        deviation = 0.0
        labels = np.asarray(solid.face_labels, np.int32)
    else:
        from fabkit.fab.walls import inward_thickness

        deviation = hausdorff(V0, F0, V, F)
        labels = _carry_labels(V0, F0, solid.face_labels, V, F)
        walls, _ = inward_thickness(V, F, samples=2000, max_mm=5.0 * thickness)
        info.update(
            {
                "wall_min_mm": float(walls.min()),
                "wall_p01_mm": float(np.quantile(walls, 0.01)),
                "vertices": int(len(V)),
                "genus": int(genus),
                "self_intersecting_pairs": 0,
                "size_mm": [float(x) for x in (V.max(axis=0) - V.min(axis=0))],
            }
        )
    info.update(
        {
            "faces_before": int(n0),
            "faces": int(len(F)),
            "max_faces": int(max_faces),
            "tolerance_mm": tolerance_mm,
            "method": method,
            "deviation_mm": float(deviation),
            "target_reached": bool(len(F) <= max_faces),
            "attempts": attempts,
            "volume_mm3": float(mesh_volume(V, F)),
            "area_mm2": float(mesh_area(V, F)),
            "simplify_seconds": round(time.monotonic() - t0, 3),
        }
    )
    if "method" in solid.info:
        info["thicken_method"] = solid.info["method"]
    return Solid(vertices=V, faces=F, face_labels=labels, info=info)
