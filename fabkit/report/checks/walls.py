"""Checks cast as rays through the solid: wall thickness and unsupported overhangs.

Both need the closed solid (manifold3d's ``ray_cast``); on an open mesh they
report "not checked" and the solid check says why.

* :func:`check_thickness`: rays cast inward from points sampled uniformly
  over the surface (as Blender's 3D-Print Toolbox does); the distance to the
  first face hit is the wall there;
* :func:`check_overhang`: faces tilted further from vertical than
  ``overhang_deg`` whose underside neither rests on the bed nor has material
  within one layer below it.
"""

from __future__ import annotations

import numpy as np

from fabkit.report import limits as L
from fabkit.report.meshdata import PrintMesh, fmt_point
from fabkit.report.result import Finding, make_entry, not_checked

_NEEDS_SOLID = "the mesh is not a closed solid (see the solid check)"

#: A wall within this fraction under the limit is at the limit: a print made
#: exactly ``min_wall_mm`` thick measures a hair under it in float32.
WALL_TOLERANCE = 0.01

#: Thickness rays look this many times the wall limit deep (at least 5 mm);
#: walls beyond are reported as "at least" that.
THICK_ENOUGH_FACTOR = 8.0


def sample_surface(pm: PrintMesh, count: int, seed: int = 0, skip_faces: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Points uniformly distributed over the surface by area.

    Parameters
    ----------
    pm : PrintMesh
    count : int
    seed : int
        The same seed gives the same points.
    skip_faces : (s,) int64, optional
        Faces left out (struts).

    Returns
    -------
    points : (count, 3) float64, mm
    face_index : (count,) int64
    """
    rng = np.random.default_rng(seed)
    area = pm.face_areas.copy()
    if skip_faces is not None and len(skip_faces):
        area[np.asarray(skip_faces, dtype=np.int64)] = 0.0
    cdf = np.cumsum(area)
    face = np.searchsorted(cdf, rng.random(count) * cdf[-1], side="right").clip(0, len(area) - 1)
    r1, r2 = rng.random(count), rng.random(count)
    s = np.sqrt(r1)
    w = np.stack([1 - s, s * (1 - r2), s * r2], axis=1)
    pts = np.einsum("ij,ijk->ik", w, pm.triangles[face])
    return pts, face


def ray_distances(manifold, origins: np.ndarray, directions: np.ndarray, length: float, skip: float = 0.0) -> np.ndarray:
    """Distance along each ray to its first hit beyond ``skip``.

    Parameters
    ----------
    manifold : manifold3d.Manifold
    origins : (r, 3) float64, mm
    directions : (r, 3) float64, unit vectors
    length : float, mm
        Longest distance looked at.
    skip : float, mm
        Hits closer than this are ignored (the face the ray starts on).

    Returns
    -------
    (r,) float64, mm; inf where nothing is hit.
    """
    out = np.full(len(origins), np.inf)
    ends = origins + directions * length
    for i in range(len(origins)):
        for hit in manifold.ray_cast(tuple(origins[i]), tuple(ends[i])):
            d = hit.distance * length
            if d > skip:
                out[i] = d
                break
    return out


def check_thickness(pm: PrintMesh, printer: dict, samples: int = L.THICKNESS_SAMPLES) -> Finding:
    """Wall thickness against ``min_wall_mm``; under two extrusion widths (2 x nozzle) warns.

    Fails when the samples thinner than ``min_wall_mm`` cover more than
    :data:`~fabkit.report.limits.THIN_AREA_FRACTION_FAIL` of the surface;
    fewer thin samples (tips, knife edges) warn. Strut faces
    (``pm.strut_faces``) are not sampled: their tips are thin on purpose.
    """
    if pm.manifold is None:
        return not_checked("thickness", _NEEDS_SOLID, "mm")
    min_wall = printer["min_wall_mm"]
    two_widths = 2.0 * printer["nozzle_mm"]
    pts, face = sample_surface(pm, samples, skip_faces=pm.strut_faces)
    normals = pm.face_normals[face]
    # Short rays first: long ones cost far more in the BVH, and only walls near
    # the limits matter; a ray that meets nothing within ``reach`` is a thick wall.
    reach = max(THICK_ENOUGH_FACTOR * max(min_wall, two_widths), 5.0)
    wall = ray_distances(pm.manifold, pts, -normals, reach, skip=1e-4)
    thin = wall < min_wall * (1.0 - WALL_TOLERANCE)
    narrow = wall < two_widths * (1.0 - WALL_TOLERANCE)
    frac_thin = float(thin.mean())
    frac_narrow = float(narrow.mean())
    i_min = int(np.argmin(wall))
    p05 = float(np.percentile(np.minimum(wall, reach), 5))
    w_min = float(wall[i_min]) if np.isfinite(wall[i_min]) else reach
    extra = dict(min_mm=w_min, p05_mm=p05, thin_fraction=frac_thin, samples=int(len(wall)), reach_mm=reach)
    marks = {"thin_points": pts[thin], "thin_values": wall[thin]}
    at_least = "" if np.isfinite(wall[i_min]) else "at least "
    where = f"thinnest {at_least}{w_min:.2f} mm at {fmt_point(pts[i_min])}"
    if thin.any():
        lo, hi = pts[thin].min(axis=0), pts[thin].max(axis=0)
        region = f"x {lo[0]:.1f}..{hi[0]:.1f}, y {lo[1]:.1f}..{hi[1]:.1f}, z {lo[2]:.1f}..{hi[2]:.1f} mm"
        msg = f"{100 * frac_thin:.1f}% of the surface has walls under {min_wall:.2f} mm ({where}; within {region})"
        status = "fail" if frac_thin > L.THIN_AREA_FRACTION_FAIL else "warn"
        return Finding(make_entry("thickness", status, w_min, min_wall, "mm", msg, **extra), marks)
    if frac_narrow > L.THIN_AREA_FRACTION_FAIL:
        msg = (
            f"{100 * frac_narrow:.1f}% of the surface has walls under two extrusion widths "
            f"({two_widths:.2f} mm, nozzle {printer['nozzle_mm']:.2f} mm): slicers may drop them; {where}"
        )
        return Finding(make_entry("thickness", "warn", w_min, two_widths, "mm", msg, **extra), marks)
    if not np.isfinite(wall[i_min]):
        msg = f"walls over {reach:.1f} mm wherever sampled ({len(wall)} points; limit {min_wall:.2f} mm)"
    else:
        p05_s = f"{p05:.2f} mm" if p05 < reach else f"over {reach:.1f} mm"
        msg = f"walls at least {min_wall:.2f} mm ({where}, 5th percentile {p05_s})"
    return Finding(make_entry("thickness", "pass", w_min, min_wall, "mm", msg, **extra), marks)


def _face_components(pm: PrintMesh, faces: np.ndarray) -> list[np.ndarray]:
    """Groups of the given faces connected through shared edges (largest first)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if len(faces) == 0:
        return []
    _, edge_of, _ = pm._edge_index
    m = len(pm.faces)
    ids = np.concatenate([edge_of[faces], edge_of[faces + m], edge_of[faces + 2 * m]])  # same order as ``owner``
    inv = np.unique(ids, return_inverse=True)[1].reshape(-1)
    k = len(faces)
    owner = np.tile(np.arange(k), 3)
    n = k + int(inv.max()) + 1
    g = coo_matrix((np.ones(3 * k), (owner, k + inv)), shape=(n, n))
    _, lab = connected_components(g, directed=False)
    lab = lab[:k]
    groups = [faces[lab == v] for v in np.unique(lab)]
    area = pm.face_areas
    groups.sort(key=lambda g: -area[g].sum())
    return groups


def near_anchor(pm: PrintMesh, points: np.ndarray, layer_mm: float) -> np.ndarray:
    """(p,) bool: points held up by a support strut of ``pm.anchors``.

    A point is held when an anchor lies within ``anchor_reach_mm`` of it
    horizontally and between ``anchor_reach_mm`` below it and one layer above;
    or, around the contact itself, when it lies within
    :data:`~fabkit.report.limits.CONTACT_HOLD_MM` of an anchor horizontally
    and no more than that below it: a support's tip sinks into the model and
    its head widens beneath, so the skin around a contact rests on the head
    even where it falls away a little from the point of contact.
    """
    out = np.zeros(len(points), dtype=bool)
    if pm.anchors is None or len(pm.anchors) == 0 or pm.anchor_reach_mm <= 0 or len(points) == 0:
        return out
    from scipy.spatial import cKDTree

    reach = float(pm.anchor_reach_mm)
    anchors = np.asarray(pm.anchors, dtype=np.float64).reshape(-1, 3)
    tree = cKDTree(anchors[:, :2])
    near = tree.query_ball_point(points[:, :2], reach)
    counts = np.fromiter((len(n) for n in near), dtype=np.int64, count=len(points))
    if counts.sum() == 0:
        return out
    owner = np.repeat(np.arange(len(points)), counts)
    which = np.fromiter((j for n in near for j in n), dtype=np.int64, count=int(counts.sum()))
    dz = points[owner, 2] - anchors[which, 2]
    ok = (dz >= -layer_mm) & (dz <= reach)
    hold = L.CONTACT_HOLD_MM
    d = np.hypot(*(points[owner, :2] - anchors[which, :2]).T)
    ok |= (d <= hold) & (dz >= -hold) & (dz <= reach)
    out[np.unique(owner[ok])] = True
    return out


def check_overhang(pm: PrintMesh, printer: dict) -> Finding:
    """Area of faces steeper than ``overhang_deg`` that nothing holds up.

    A face's overhang angle is measured from vertical: a wall is 0 deg, a
    ceiling 90 deg. Each steep face is probed at four points (centroid and
    halfway to each corner); a probe is held up when it lies on the bed
    (within half a layer of the lowest point: slicers drop the part onto the
    bed), when a ray cast straight down meets material within one layer, or
    when a support's tip (``pm.anchors``) reaches it (:func:`near_anchor`).
    The supports' own faces (``pm.strut_faces``) are not probed.
    Fails when one connected region of such faces is larger than
    :data:`~fabkit.report.limits.OVERHANG_REGION_FAIL_MM2`; smaller ones warn.
    """
    if pm.manifold is None:
        return not_checked("overhang", _NEEDS_SOLID, "mm^2")
    limit_deg = printer["overhang_deg"]
    layer = printer["layer_mm"]
    nz = pm.face_normals[:, 2]
    steep_mask = (nz < -np.sin(np.radians(limit_deg))) & (pm.face_areas > 0)
    if pm.strut_faces is not None and len(pm.strut_faces):
        steep_mask[pm.strut_faces] = False  # supports are built within their lean
    steep = np.flatnonzero(steep_mask)
    z0 = pm.z_min
    if len(steep):
        tri = pm.triangles[steep]
        c = tri.mean(axis=1)
        probes = np.concatenate([c[:, None, :], 0.5 * (tri + c[:, None, :])], axis=1)  # (s, 4, 3)
        flat = probes.reshape(-1, 3)
        on_bed = flat[:, 2] - z0 <= L.CONTACT_LAYER_FRACTION * layer
        down = np.tile([0.0, 0.0, -1.0], (len(flat), 1))
        held = on_bed.copy()
        todo = np.flatnonzero(~on_bed)
        if len(todo):
            d = ray_distances(pm.manifold, flat[todo], down[todo], layer, skip=1e-4)
            held[todo] = np.isfinite(d)
        held |= near_anchor(pm, flat, layer)
        unheld_frac = (~held).reshape(-1, 4).mean(axis=1)
    else:
        unheld_frac = np.zeros(0)
    area = pm.face_areas[steep] * unheld_frac
    bad = steep[unheld_frac > 0]
    total = float(area.sum())
    marks = {"overhang_faces": bad}
    extra = dict(steep_area_mm2=float(pm.face_areas[steep].sum()), regions=0)
    if total <= 0:
        msg = f"no face steeper than {limit_deg:.0f} deg from vertical hangs free"
        return Finding(make_entry("overhang", "pass", 0.0, L.OVERHANG_REGION_FAIL_MM2, "mm^2", msg, **extra), marks)
    groups = _face_components(pm, bad)
    extra["regions"] = len(groups)
    by_face = dict(zip(steep.tolist(), area.tolist()))
    region_area = [sum(by_face[f] for f in g.tolist()) for g in groups]
    order = np.argsort(region_area)[::-1]
    groups = [groups[i] for i in order]
    region_area = [region_area[i] for i in order]
    extra["largest_region_mm2"] = float(region_area[0])
    parts = []
    for g, a in zip(groups[:3], region_area[:3]):
        zs = pm.triangles[g][:, :, 2]
        centre = (pm.centroids[g] * pm.face_areas[g, None]).sum(axis=0) / pm.face_areas[g].sum()
        parts.append(f"{a:.1f} mm^2 around {fmt_point(centre)} at z {zs.min():.1f}..{zs.max():.1f} mm")
    more = f" and {len(groups) - 3} more regions" if len(groups) > 3 else ""
    msg = f"{total:.1f} mm^2 overhangs steeper than {limit_deg:.0f} deg with nothing below: " + "; ".join(parts) + more
    status = "fail" if region_area[0] > L.OVERHANG_REGION_FAIL_MM2 else "warn"
    if status == "warn":
        msg += f" (each under {L.OVERHANG_REGION_FAIL_MM2:.0f} mm^2: it may droop a little)"
    return Finding(make_entry("overhang", status, total, L.OVERHANG_REGION_FAIL_MM2, "mm^2", msg, **extra), marks)
