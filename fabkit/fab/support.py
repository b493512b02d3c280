"""Stand a solid on the bed: orient it, add a base and struts, one body at z >= 0.

:func:`stand` is the support stage's work as a pure function of a
:class:`~fabkit.mesh.Solid`. Steps:

1. rotate (:mod:`fabkit.fab.orient`: ``"auto"``, ``"none"`` or Euler degrees),
   centre the bounding box on x = y = 0 and put the lowest point on z = 0;
2. plan the base (:mod:`fabkit.fab.base`) and lift the model onto it;
3. find the support points and build the struts (:mod:`fabkit.fab.struts`);
4. union model, base and struts in one ``Manifold.batch_boolean(..., Add)``;
5. check: status NoError, one body; put the lowest point on z = 0.

Face labels of the model's faces survive the union (manifold3d keeps each
triangle's source face id); base faces get the label ``base`` and strut faces
``supports``, appended to the label names.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fabkit.errors import StageFailed
from fabkit.fab.base import BaseOptions, plan_base
from fabkit.fab.orient import (
    auto_orientation,
    euler_deg_from_rotation,
    figures,
    rotation_from_euler_deg,
)
from fabkit.fab.struts import StrutOptions, strut_solid, support_points
from fabkit.mesh import Solid

#: Edges shorter than this (mm) are collapsed after the union.
CLEAN_MM = 1e-4


@dataclass(frozen=True)
class StandOptions:
    """Everything :func:`stand` reads.

    Attributes
    ----------
    base : {"plate", "pedestal", "rim", "none"}
    supports : {"auto", "none"}
    orient : "auto", "none" or (3,) Euler angles in degrees (see
        :func:`fabkit.fab.orient.rotation_from_euler_deg`); "auto" on a
        pedestal only chooses between up and upside down
    base_options, strut_options : dimensions in mm
    """

    base: str = "plate"
    supports: str = "auto"
    orient: str | tuple = "auto"
    base_options: BaseOptions = field(default_factory=BaseOptions)
    strut_options: StrutOptions = field(default_factory=StrutOptions)


#: ``orient: auto`` on a pedestal only chooses between the model's up and
#: upside down: a pedestal holds a disk or a coral as it was made, from below.
PEDESTAL_DIRECTIONS = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])


def _rotation(orient, vertices, faces, overhang_deg, base: str) -> np.ndarray:
    if isinstance(orient, str):
        if orient == "none":
            return np.eye(3)
        if orient == "auto":
            dirs = PEDESTAL_DIRECTIONS if base == "pedestal" else None
            return auto_orientation(vertices, faces, overhang_deg, directions=dirs)
        raise ValueError(f"orient must be 'auto', 'none' or [rx, ry, rz] degrees, got {orient!r}")
    return rotation_from_euler_deg(orient)


def to_manifold(vertices: np.ndarray, faces: np.ndarray, original_id: int | None = None):
    """A ``manifold3d.Manifold`` of a closed mesh, each triangle's face id its index.

    Raises
    ------
    StageFailed
        When manifold3d refuses the mesh (open, non-manifold, unwelded).
    """
    from manifold3d import Manifold, Mesh64

    F = np.ascontiguousarray(faces, dtype=np.uint64)
    kw = {}
    if original_id is not None:
        kw = {
            "run_index": np.array([0, 3 * len(F)], dtype=np.uint64),
            "run_original_id": np.array([original_id], dtype=np.uint32),
        }
    mesh = Mesh64(
        vert_properties=np.ascontiguousarray(vertices, dtype=np.float64),
        tri_verts=F,
        face_id=np.arange(len(F), dtype=np.uint64),
        **kw,
    )
    m = Manifold(mesh)
    status = m.status()
    if status.name != "NoError" or m.is_empty():
        raise StageFailed(
            f"support: the input solid ({len(vertices)} vertices, {len(F)} faces) is not a closed "
            f"manifold mesh (manifold3d status {status.name})",
            hint="simplify.max_faces (a milder reduction keeps the solid manifold)",
        )
    return m


def _labels_from_runs(mesh, model_id: int, model_labels: np.ndarray, other_label: np.ndarray) -> np.ndarray:
    """Per output triangle: the model's label via face id, else the label of its source part."""
    n_tri = len(mesh.tri_verts)
    run_index = np.asarray(mesh.run_index, np.int64) // 3
    run_ids = np.asarray(mesh.run_original_id, np.int64)
    face_id = np.asarray(mesh.face_id, np.int64)
    tri_run = np.repeat(np.arange(len(run_ids)), np.diff(run_index))
    assert len(tri_run) == n_tri
    src = run_ids[tri_run]
    labels = np.empty(n_tri, dtype=np.int32)
    is_model = src == model_id
    labels[is_model] = model_labels[face_id[is_model]]
    labels[~is_model] = other_label[~is_model]
    return labels


def unsupported_overhang_mm2(
    vertices: np.ndarray, faces: np.ndarray, overhang_deg: float, tips: np.ndarray, reach_mm: float
) -> float:
    """Overhang area (mm²) off the bed and farther than ``reach_mm`` from every strut tip.

    Parameters
    ----------
    vertices : (n, 3) float64, mm, lowest point at z = 0
    faces : (m, 3) int64
    tips : (k, 3) float64, mm
        Where struts touch the model.
    """
    from scipy.spatial import cKDTree

    from fabkit.fab.orient import CONTACT_MM, face_areas_normals, overhang_mask

    area, normals = face_areas_normals(vertices, faces)
    down = overhang_mask(normals[:, 2], overhang_deg) & (vertices[faces, 2].max(axis=1) > CONTACT_MM)
    if len(tips) and down.any():
        dist, _ = cKDTree(tips).query(vertices[faces[down]].mean(axis=1))
        far = np.zeros_like(down)
        far[np.flatnonzero(down)] = dist > reach_mm
        down = far
    return float(area[down].sum())


def stand(solid: Solid, options: StandOptions, progress=None) -> Solid:
    """Orient ``solid``, add base and supports, and stand it on z = 0.

    Parameters
    ----------
    solid : Solid
        Closed mesh in mm, outward normals. Not modified.
    options : StandOptions
    progress : fabkit.progress.Progress, optional

    Returns
    -------
    Solid
        One manifold body, lowest point at z = 0. ``info`` holds
        ``orientation`` (``matrix`` and ``euler_deg``), ``base``,
        ``supports`` (count), ``overhang_area_mm2`` (``before``/``after``),
        ``contact_area_mm2``, ``extents_mm``, ``label_names``.
    """
    from manifold3d import Manifold, OpType

    def say(text, frac=None):
        if progress is not None:
            progress.update(text, frac)

    so = options.strut_options
    V0 = np.asarray(solid.vertices, np.float64)
    F = np.asarray(solid.faces, np.int64)
    labels = np.asarray(solid.face_labels, np.int32)
    names = list(solid.info.get("label_names") or [])
    n_lab = max(int(labels.max(initial=0)) + 1, len(names))
    names = names + [f"region {i}" for i in range(len(names), n_lab)]

    say("orienting")
    R = _rotation(options.orient, V0, F, so.overhang_deg, options.base)
    V = V0 @ R.T
    lo, hi = V.min(axis=0), V.max(axis=0)
    V = V - np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), lo[2]])
    before = figures(V, F, so.overhang_deg, floor_z=0.0)

    model_id = int(Manifold.reserve_ids(1))
    model = to_manifold(V, F, original_id=model_id)

    say(f"base: {options.base}")
    plan = plan_base(options.base, model, options.base_options)
    model = model.translate((0.0, 0.0, plan.lift_mm))
    V = V + np.array([0.0, 0.0, plan.lift_mm])
    parts = [model]
    base_id = None
    if plan.part is not None:
        base_part = plan.part.as_original()
        base_id = int(base_part.original_id())
        parts.append(base_part)

    n_struts, dropped, n_landing = 0, 0, {"bed": 0, "base": 0, "model": 0}
    tips = []
    if options.supports == "auto":
        say("finding support points")
        rest = None if options.base == "pedestal" else plan.lift_mm
        sp = support_points(V, F, so, rest)
        dropped = sp.dropped
        say(f"building {len(sp.points)} struts")
        overlap = plan.info.get("overlap_mm", 0.0)
        for p in sp.points:
            start = (p[0], p[1], p[2] - 1e-3)
            end = (p[0], p[1], -1.0)
            hits = model.ray_cast(start, end)
            z_model = max((h.position[2] for h in hits), default=-np.inf)
            z_base = -np.inf
            if plan.part is not None:
                bh = plan.part.ray_cast(start, end)
                if len(bh) % 2:  # the point is inside the base already
                    continue
                if bh:
                    z_base = max(h.position[2] for h in bh)
            if len(hits) % 2:  # inside the model (a touching fold): nothing to hold
                continue
            if z_model > max(z_base, 0.0):
                if p[2] - z_model < so.min_gap_mm + so.tip_mm:
                    continue
                kind, z_bottom = "model", z_model
            elif z_base > -np.inf:
                kind, z_bottom = "base", z_base
            else:
                kind, z_bottom = "bed", 0.0
            parts.append(strut_solid(p, z_bottom, kind, so, overlap_mm=overlap))
            tips.append(p)
            n_struts += 1
            n_landing[kind] += 1
    elif options.supports != "none":
        raise ValueError(f"supports must be 'auto' or 'none', got {options.supports!r}")

    say(f"union of {len(parts)} solids")
    united = Manifold.batch_boolean(parts, OpType.Add) if len(parts) > 1 else model
    # Collapse the slivers the union leaves where struts cut faces (edges far
    # below print resolution), so that no two vertices meet in float32.
    united = united.simplify(CLEAN_MM)
    status = united.status()
    if status.name != "NoError":
        raise StageFailed(f"support: the union of model, base and struts failed (manifold3d status {status.name})")
    bodies = len(united.decompose())
    if bodies != 1:
        raise StageFailed(
            f"support: model, base and {n_struts} struts make {bodies} separate bodies, not one",
            hint="support.base: plate (joins every piece resting on the bed) or support.supports: auto",
        )

    out = united.to_mesh64()
    Vout = np.asarray(out.vert_properties, np.float64)[:, :3].copy()
    Fout = np.asarray(out.tri_verts, np.int64).copy()
    n32 = len(np.unique(Vout.astype(np.float32), axis=0))
    if n32 != len(Vout):
        raise StageFailed(
            f"support: {len(Vout) - n32} vertices of the result coincide in float32 (as an STL stores them); "
            "the STL would not be manifold",
            hint="support.spacing_mm or support.orient (struts meeting the model differently)",
        )
    z_shift = Vout[:, 2].min()
    Vout[:, 2] -= z_shift

    base_label = n_lab
    strut_label = n_lab + (1 if base_id is not None else 0)
    tri_src = np.repeat(
        np.asarray(out.run_original_id, np.int64), np.diff(np.asarray(out.run_index, np.int64) // 3)
    )
    other = np.where(tri_src == (base_id if base_id is not None else -2), base_label, strut_label).astype(np.int32)
    out_labels = _labels_from_runs(out, model_id, labels, other)
    out_names = list(names)
    if base_id is not None:
        out_names.append("base")
    if n_struts:
        out_names.append("supports")

    after = figures(Vout, Fout, so.overhang_deg, floor_z=0.0)
    tip_points = np.array(tips, dtype=np.float64).reshape(-1, 3) - np.array([0.0, 0.0, z_shift])
    unsupported = unsupported_overhang_mm2(Vout, Fout, so.overhang_deg, tip_points, so.spacing_mm)
    ext = Vout.max(axis=0) - Vout.min(axis=0)
    info = {
        **{k: v for k, v in solid.info.items() if k not in ("label_names",)},
        "orientation": {"matrix": R.tolist(), "euler_deg": euler_deg_from_rotation(R)},
        "base": plan.info,
        "supports": int(n_struts),
        "supports_landing": n_landing,
        "supports_dropped": int(dropped),
        "overhang_area_mm2": {
            "before": before.overhang_area_mm2,
            "after": after.overhang_area_mm2,
            "unsupported": unsupported,
        },
        "contact_area_mm2": after.contact_area_mm2,
        "extents_mm": [float(x) for x in ext],
        "volume_mm3": float(united.volume()),
        "label_names": out_names,
    }
    return Solid(vertices=Vout, faces=Fout, face_labels=out_labels, info=info)
