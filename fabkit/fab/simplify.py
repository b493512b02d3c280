"""Reduce a solid's face count without breaking it.

fast-simplification (quadric edge collapse) is fast but can leave tears,
non-manifold edges or folded faces, so every result is checked: manifold3d
must accept it as one body of the same genus, and
:func:`fabkit.meshops.intersect.intersecting_pairs` must find no crossing.
Where the result crosses itself, the faces round each crossing are kept as
they were and the rest simplified again; a result still broken is retried
with a milder reduction, then replaced by
manifold3d's own ``simplify(tolerance)`` (which keeps the mesh manifold);
if nothing valid reaches the target, the best valid mesh is kept and the
shortfall reported. A broken mesh is never returned.
"""

from __future__ import annotations

import time

import numpy as np

from fabkit.constants import TOL

#: Targets tried with fast-simplification, as fractions of the way from the input's count to max_faces.
_MILDER = (1.0, 0.75, 0.5)

#: Rounds of leaving the faces round fast-simplification's crossings as they were.
PROTECT_ROUNDS = 3

#: Radius of the region kept round each crossing, in wall thicknesses.
PROTECT_RADIUS = 2.0

#: Figures of the thickened solid that the later stages and the report read, carried through.
CARRIED = ("scale_mm", "thickness_mm", "label_names", "mode", "strut_mm")

#: Tolerances (fractions of the wall thickness) tried with manifold3d's simplify.
_TOLERANCE_STEPS = (0.005, 0.01, 0.02, 0.05)


def _valid(V, F, genus: int):
    ok, why, _ = _valid_where(V, F, genus)
    return ok, why


def _valid_where(V, F, genus: int):
    """As :func:`_valid`, plus a point on each crossing (empty when the mesh fails otherwise or not at all)."""
    from fabkit.meshops.intersect import intersecting_pairs
    from fabkit.meshops.solidify import inspect_solid

    r = inspect_solid(V, F, self_intersections=False)
    if not (r.status == "NoError" and r.bodies == 1 and r.genus == genus and r.volume_mm3 > 0):
        return False, f"{r.status}, {r.bodies} bodies, genus {r.genus}", np.zeros((0, 3))
    pairs, points = intersecting_pairs(V, F, return_points=True)
    return len(pairs) == 0, f"{len(pairs)} self-intersecting pairs", points


def _faces_near(V, F, points, radius_mm: float) -> np.ndarray:
    """(m,) bool: faces whose centroid lies within ``radius_mm`` of any of ``points``."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(points).query(V[F].mean(axis=1), distance_upper_bound=radius_mm)
    return np.isfinite(d)


def _fast_simplify(V, F, target: int, keep: np.ndarray):
    """fast-simplification of ``(V, F)`` to about ``target`` faces, the faces marked ``keep`` left as they are.

    The kept faces are cut out, the rest simplified with its new border
    fixed (``preserve_border``: no edge touching it collapses, so its
    vertices stay where they were), and the kept faces put back on those
    vertices.
    """
    import fast_simplification

    V = np.ascontiguousarray(V, np.float64)
    if not keep.any():
        Vs, Fs = fast_simplification.simplify(V, np.ascontiguousarray(F, np.int64), target_count=target, agg=7)
        return np.asarray(Vs, np.float64), np.asarray(Fs, np.int64)
    rest = np.ascontiguousarray(F[~keep], np.int64)
    Vs, Fs = fast_simplification.simplify(
        V, rest, target_count=max(target - int(keep.sum()), 4), agg=7, preserve_border=True
    )
    Vs, Fs = np.asarray(Vs, np.float64), np.asarray(Fs, np.int64)
    # the kept faces' vertices: on the border, found in the output where they were; inside, added
    index = {p.tobytes(): i for i, p in enumerate(Vs)}
    used = np.unique(F[keep])
    lut = np.full(len(V), -1, np.int64)
    extra: list[np.ndarray] = []
    for v in used.tolist():
        i = index.get(V[v].tobytes())
        if i is None:
            i = len(Vs) + len(extra)
            extra.append(V[v])
        lut[v] = i
    if extra:
        Vs = np.vstack([Vs, np.array(extra)])
    return Vs, np.vstack([Fs, lut[F[keep]]])


def _manifold_simplify(V, F, tolerance_mm: float):
    """manifold3d's ``simplify`` of a closed mesh (float32, as an STL keeps it); empty when it refuses the mesh."""
    from fabkit.meshops import manifold as m3

    man, status = m3.try_from_arrays(V, F, precision="float32")
    if status != m3.OK:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
    return m3.to_arrays(m3.simplify(man, tolerance_mm), precision="float32")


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
    from fabkit.meshops.distance import hausdorff
    from fabkit.meshops.solidify import inspect_solid, mesh_area, mesh_volume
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
        Vt, Ft = _manifold_simplify(V0, F0, float(tolerance_mm))
        ok, why = _valid(Vt, Ft, genus)
        attempts.append({"method": "manifold3d", "tolerance_mm": float(tolerance_mm), "faces": len(Ft), "ok": ok, "why": why})
        if ok:
            V, F, method = Vt, Ft, "manifold3d"

    if len(F) > max_faces:
        done = False
        for frac in _MILDER:
            target = int(round(len(F) - frac * (len(F) - max_faces)))
            keep = np.zeros(len(F), dtype=bool)
            for _ in range(PROTECT_ROUNDS + 1):
                if progress is not None:
                    progress.update(f"fast-simplification to {target} faces" + (f", {int(keep.sum())} kept as they are" if keep.any() else ""))
                Vs, Fs = _fast_simplify(V, F, target, keep)
                ok, why, points = _valid_where(Vs, Fs, genus)
                attempts.append(
                    {"method": "fast-simplification", "target": target, "faces": len(Fs), "kept_faces": int(keep.sum()), "ok": ok, "why": why}
                )
                if ok or not len(points):
                    break
                # leave the faces round each crossing as they were, and simplify the rest again
                grown = keep | _faces_near(V, F, points, PROTECT_RADIUS * thickness)
                if grown.sum() == keep.sum():
                    break
                keep = grown
            if ok:
                V, F, method = Vs, Fs, "fast-simplification"
                done = len(Fs) <= max_faces
                break
        if not done:
            for step in _TOLERANCE_STEPS:
                tol = step * thickness
                Vt, Ft = _manifold_simplify(V, F, tol)
                ok, why = _valid(Vt, Ft, genus)
                attempts.append({"method": "manifold3d", "tolerance_mm": tol, "faces": len(Ft), "ok": ok, "why": why})
                if ok and len(Ft) < len(F):
                    V, F, method = Vt, Ft, "manifold3d"
                if ok and len(Ft) <= max_faces:
                    break

    # What the stages after this one read of the thickened solid; the rest of thicken's figures stay its own.
    info = {k: solid.info[k] for k in CARRIED if k in solid.info}
    info.update({k: solid.info[k] for k in ("wall_min_mm", "wall_p01_mm", "genus") if k in solid.info})
    if method == "none":
        deviation = 0.0
        labels = np.asarray(solid.face_labels, np.int32)
    else:
        from fabkit.meshops.walls import inward_thickness

        deviation = hausdorff(V0, F0, V, F)
        labels = _carry_labels(V0, F0, solid.face_labels, V, F)
        walls, _ = inward_thickness(V, F, samples=TOL.wall_samples, max_mm=TOL.wall_ray_reach * thickness)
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
            "vertices": int(len(V)),
            "volume_mm3": float(mesh_volume(V, F)),
            "area_mm2": float(mesh_area(V, F)),
            "simplify_seconds": round(time.monotonic() - t0, 3),
        }
    )
    if "method" in solid.info:
        info["thicken_method"] = solid.info["method"]
    return Solid(vertices=V, faces=F, face_labels=labels, info=info)
