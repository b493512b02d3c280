"""Checks of where the print sits: on the bed, within it, and standing up.

* :func:`check_fit`: the extents against the printer's bed (x and y may be
  swapped by turning the part on the bed), and the lowest point at z = 0;
* :func:`check_stability`: the centre of mass over the convex hull of the
  bed contact, and the contact area (with the slicer's supports' footprint
  when the print leaves its supports to the slicer).
"""

from __future__ import annotations

import numpy as np

from fabkit.report import limits as L
from fabkit.report.meshdata import PrintMesh, fmt_point
from fabkit.report.result import Finding, make_entry, not_checked


def check_fit(pm: PrintMesh, printer: dict) -> Finding:
    """Extents within the bed, lowest point at z = 0 (within ``BED_Z_TOL_MM``).

    A part whose largest extent is under ``SMALL_PART_MM`` warns: its file
    is probably in metres or inches.
    """
    lo, hi = pm.bounds
    ext = hi - lo
    bed = np.asarray(printer["bed_mm"], dtype=np.float64)
    fits_xy = bool(np.all(np.sort(ext[:2]) <= np.sort(bed[:2])))
    fits_z = bool(ext[2] <= bed[2])
    turned = fits_xy and not bool(np.all(ext[:2] <= bed[:2]))
    zmin = float(lo[2])
    size = " x ".join(f"{e:.1f}" if e >= 0.1 else f"{e:.3g}" for e in ext) + " mm"
    bed_s = f"{bed[0]:.0f} x {bed[1]:.0f} x {bed[2]:.0f} mm"
    problems = []
    if not fits_xy:
        problems.append(f"footprint {ext[0]:.1f} x {ext[1]:.1f} mm exceeds the bed {bed[0]:.0f} x {bed[1]:.0f} mm")
    if not fits_z:
        problems.append(f"height {ext[2]:.1f} mm exceeds the build height {bed[2]:.0f} mm")
    if zmin > L.BED_Z_TOL_MM:
        problems.append(f"lowest point at z {zmin:.3f} mm: the part floats above the bed (lower it to z = 0)")
    elif zmin < -L.BED_Z_TOL_MM:
        problems.append(f"lowest point at z {zmin:.3f} mm: the bed cuts the part (raise it to z = 0)")
    extra = dict(extents_mm=ext, min_z_mm=zmin, turned=turned)
    if problems:
        return Finding(make_entry("fit", "fail", ext, bed, "mm", f"{size}: " + "; ".join(problems), **extra))
    note = " (turned 90 deg on the bed)" if turned else ""
    msg = f"{size} fits the bed {bed_s}{note}, standing on z = 0"
    if float(ext.max()) < L.SMALL_PART_MM:
        msg = f"{size} is tiny: is the file in metres or inches? (STL has no unit; fabkit reads mm); " + msg
        return Finding(make_entry("fit", "warn", ext, bed, "mm", msg, **extra))
    return Finding(make_entry("fit", "pass", ext, bed, "mm", msg, **extra))


def centre_of_mass(pm: PrintMesh) -> np.ndarray:
    """(3,) float64, mm: centre of mass of the closed solid (uniform density)."""
    t = pm.triangles
    ref = pm.vertices.mean(axis=0)
    a, b, c = t[:, 0] - ref, t[:, 1] - ref, t[:, 2] - ref
    vol = np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0
    total = vol.sum()
    if total == 0:
        return ref
    return ref + (vol[:, None] * (a + b + c) / 4.0).sum(axis=0) / total


def slicer_support_footprint(pm: PrintMesh, printer: dict) -> tuple[np.ndarray, float]:
    """Where the slicer's own supports would stand on the bed.

    A slicer supports the faces steeper than ``overhang_deg`` from vertical
    that face down; those with nothing of the part straight below their
    centroid get a support standing on the bed, under their shadow.

    Returns
    -------
    points : (k, 2) float64, mm
        The corners of those faces, projected on the bed.
    area_mm2 : float
        Their shadow's area.
    """
    from fabkit.report.checks.walls import ray_distances

    nz = pm.face_normals[:, 2]
    z0 = pm.z_min
    steep = (nz < -np.sin(np.radians(printer["overhang_deg"]))) & (pm.face_areas > 0)
    steep &= pm.centroids[:, 2] - z0 > L.CONTACT_LAYER_FRACTION * printer["layer_mm"]
    faces = np.flatnonzero(steep)
    if not len(faces) or pm.manifold is None:
        return np.zeros((0, 2)), 0.0
    origins = pm.centroids[faces]
    down = np.tile([0.0, 0.0, -1.0], (len(faces), 1))
    hit = ray_distances(pm.manifold, origins, down, float(origins[:, 2].max() - z0) + 1.0, skip=1e-4)
    on_bed = faces[~np.isfinite(hit)]
    area = float((pm.face_areas[on_bed] * np.abs(nz[on_bed])).sum())
    return pm.triangles[on_bed][:, :, :2].reshape(-1, 2), area


def check_stability(pm: PrintMesh, printer: dict, slicer_supports: bool = False) -> Finding:
    """The centre of mass lies over the bed contact's convex hull.

    The contact is every face whose corners all lie within half a layer of
    the lowest point. Fails when there is no contact area or the centre of
    mass lies outside the hull; within ``STABILITY_MARGIN_MM`` of its edge warns.

    With ``slicer_supports`` (the print leaves its supports to the slicer), a
    part that does not stand on its own contact is judged on what it will
    stand on in the slicer: its contact together with the footprint of the
    slicer's supports that reach the bed (:func:`slicer_support_footprint`).
    A flat, bare disk resting on a ruffle's 1-2 mm^2 prints well that way.
    """
    if not pm.is_closed or pm.signed_volume <= 0:
        return not_checked("stability", "the mesh is not a closed solid (see the solid check)", "mm")
    layer = printer["layer_mm"]
    z0 = pm.z_min
    tri = pm.triangles
    on_bed = np.all(tri[:, :, 2] - z0 <= L.CONTACT_LAYER_FRACTION * layer, axis=1)
    contact_area = float((pm.face_areas[on_bed] * np.abs(pm.face_normals[on_bed, 2])).sum())
    com = centre_of_mass(pm)
    extra = dict(contact_area_mm2=contact_area, centre_of_mass_mm=com, margin_mm=None)
    pts = tri[on_bed][:, :, :2].reshape(-1, 2)
    own = _stand(pts, com)
    if slicer_supports and (own is None or own < L.STABILITY_MARGIN_MM):
        footprint, shadow = slicer_support_footprint(pm, printer)
        with_supports = _stand(np.concatenate([pts, footprint]), com) if len(footprint) else None
        if with_supports is not None:  # the hull of more points holds the centre of mass at least as well
            extra.update(margin_mm=with_supports, slicer_support_shadow_mm2=shadow)
            where = f"{with_supports:.1f} mm inside" if with_supports >= 0 else f"{-with_supports:.1f} mm outside"
            msg = (
                f"centre of mass {fmt_point(com)} lies {where} the footprint of the bed contact ({contact_area:.1f} mm^2) "
                f"and of the slicer's supports that stand on the bed (under {shadow:.0f} mm^2 of overhang): "
                "it stands on them, so switch supports on in the slicer (support.supports is 'none')"
            )
            if with_supports < 0:
                return Finding(make_entry("stability", "fail", with_supports, 0.0, "mm", msg + "; it tips over even so: add a base or reorient", **extra))
            status = "warn" if with_supports < L.STABILITY_MARGIN_MM else "pass"
            return Finding(make_entry("stability", status, with_supports, L.STABILITY_MARGIN_MM, "mm", msg, **extra))
    if contact_area <= 1e-9:
        msg = f"no face lies flat on the bed (lowest point z {z0:.2f} mm): the part rests on points or edges and will tip"
        return Finding(make_entry("stability", "fail", 0.0, None, "mm^2", msg, **extra))
    if own is None:
        msg = f"the bed contact ({contact_area:.1f} mm^2) is a line: the part will tip"
        return Finding(make_entry("stability", "fail", contact_area, None, "mm^2", msg, **extra))
    extra["margin_mm"] = own
    if own < 0:
        msg = (
            f"centre of mass {fmt_point(com)} lies {-own:.1f} mm outside the bed contact "
            f"({contact_area:.1f} mm^2): the part tips over; add a base or reorient"
        )
        return Finding(make_entry("stability", "fail", own, 0.0, "mm", msg, **extra))
    status = "warn" if own < L.STABILITY_MARGIN_MM else "pass"
    msg = f"centre of mass {fmt_point(com)} lies {own:.1f} mm inside the bed contact ({contact_area:.1f} mm^2)"
    return Finding(make_entry("stability", status, own, L.STABILITY_MARGIN_MM, "mm", msg, **extra))


def _stand(points: np.ndarray, com: np.ndarray) -> float | None:
    """How far (mm) the centre of mass lies inside the convex hull of ``points`` (negative: outside); None without a hull."""
    from scipy.spatial import ConvexHull, QhullError

    if len(points) < 3:
        return None
    try:
        hull = ConvexHull(points)
    except QhullError:
        return None
    return float(-np.max(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2]))
