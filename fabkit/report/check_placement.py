"""Checks of where the print sits: on the bed, within it, and standing up.

* :func:`check_fit`: the extents against the printer's bed (x and y may be
  swapped by turning the part on the bed), and the lowest point at z = 0;
* :func:`check_stability`: the centre of mass over the convex hull of the
  bed contact, and the contact area.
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


def check_stability(pm: PrintMesh, printer: dict) -> Finding:
    """The centre of mass lies over the bed contact's convex hull.

    The contact is every face whose corners all lie within half a layer of
    the lowest point. Fails when there is no contact area or the centre of
    mass lies outside the hull; within ``STABILITY_MARGIN_MM`` of its edge warns.
    """
    from scipy.spatial import ConvexHull, QhullError

    if not pm.is_closed or pm.signed_volume <= 0:
        return not_checked("stability", "the mesh is not a closed solid (see the solid check)", "mm")
    layer = printer["layer_mm"]
    z0 = pm.z_min
    tri = pm.triangles
    on_bed = np.all(tri[:, :, 2] - z0 <= L.CONTACT_LAYER_FRACTION * layer, axis=1)
    contact_area = float((pm.face_areas[on_bed] * np.abs(pm.face_normals[on_bed, 2])).sum())
    com = centre_of_mass(pm)
    extra = dict(contact_area_mm2=contact_area, centre_of_mass_mm=com, margin_mm=None)
    if contact_area <= 1e-9:
        msg = f"no face lies flat on the bed (lowest point z {z0:.2f} mm): the part rests on points or edges and will tip"
        return Finding(make_entry("stability", "fail", 0.0, None, "mm^2", msg, **extra))
    pts = tri[on_bed][:, :, :2].reshape(-1, 2)
    try:
        hull = ConvexHull(pts)
    except QhullError:
        msg = f"the bed contact ({contact_area:.1f} mm^2) is a line: the part will tip"
        return Finding(make_entry("stability", "fail", contact_area, None, "mm^2", msg, **extra))
    margin = float(-np.max(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2]))
    extra["margin_mm"] = margin
    if margin < 0:
        msg = (
            f"centre of mass {fmt_point(com)} lies {-margin:.1f} mm outside the bed contact "
            f"({contact_area:.1f} mm^2): the part tips over; add a base or reorient"
        )
        return Finding(make_entry("stability", "fail", margin, 0.0, "mm", msg, **extra))
    status = "warn" if margin < L.STABILITY_MARGIN_MM else "pass"
    msg = f"centre of mass {fmt_point(com)} lies {margin:.1f} mm inside the bed contact ({contact_area:.1f} mm^2)"
    return Finding(make_entry("stability", status, margin, L.STABILITY_MARGIN_MM, "mm", msg, **extra))
