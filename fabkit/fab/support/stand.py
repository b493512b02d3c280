"""Stand a solid on the bed: orient it, add a base and struts, one body at z >= 0.

:func:`stand` is the support stage's work as a pure function of a
:class:`~fabkit.mesh.Solid`. Steps:

1. rotate (:mod:`fabkit.fab.support.orient`: ``"auto"``, ``"flat"``, ``"none"`` or Euler degrees),
   centre the bounding box on x = y = 0 and put the lowest point on z = 0;
2. plan the base (:mod:`fabkit.fab.support.base`) and lift the model onto it;
3. find the support points and where each strut ends, by a ray cast straight
   down: on the model below, on the base, or on the bed (:mod:`fabkit.fab.support.struts`);
4. union model, base and struts in one ``Manifold.batch_boolean(..., Add)``;
5. repair the slivers the union leaves where struts graze the model (edges
   and face heights under :attr:`TOL.sliver_mm <fabkit.constants.Tolerances.sliver_mm>`: collapsed or flipped, the mesh
   kept manifold);
6. check: status NoError, one body, no two vertices equal in float32 (as the
   STL stores them; else the union is redone with the struts turned a
   fraction of a segment); lowest point on z = 0.

Face labels of the model's faces survive the union (manifold3d keeps each
triangle's source face id); base faces get the label ``base`` and strut faces
``supports``, appended to the label names.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from fabkit.constants import TOL
from fabkit.errors import StageFailed
from fabkit.fab.support.base import BaseOptions, BasePlan, plan_base
from fabkit.fab.support.orient import (
    CONTACT_MM,
    auto_orientation,
    euler_deg_from_rotation,
    flat_directions,
    face_areas_normals,
    figures,
    overhang_mask,
    rotation_from_euler_deg,
)
from fabkit.fab.support.struts import StrutOptions, strut_solid, support_points
from fabkit.fab.support.trees import Tree, TreeOptions, plan_trees, tree_parts
from fabkit.meshops.repair import float32_collisions, needle_faces, repair_slivers, to_manifold
from fabkit.mesh import Solid


#: Air pockets sealed between struts and the model smaller than this (mm^3) are filled.
POCKET_MM3 = 1.0

#: Unions tried (each with the struts turned further) before giving up on
#: vertices that coincide in float32.
UNION_ATTEMPTS = 4

#: ``orient: auto`` on a pedestal or a rim only chooses between the model's
#: up and upside down: a pedestal holds a disk or a coral as it was made,
#: from below, and a rim stands a pseudosphere or a lantern on one of the
#: boundaries its axis ends in.
AXIAL_DIRECTIONS = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
AXIAL_BASES = ("pedestal", "rim")


@dataclass(frozen=True)
class StandOptions:
    """Everything :func:`stand` reads.

    Attributes
    ----------
    base : {"plate", "pedestal", "rim", "none"}
    supports : {"auto", "tree", "struts", "slicer", "none"}
        "slicer" and "none" add no supports (the slicer's own are to be
        switched on; "slicer" records that the 3MF does it)
    orient : "auto", "flat", "none" or (3,) Euler angles in degrees (see
        :func:`fabkit.fab.support.orient.rotation_from_euler_deg`); "auto" on a
        pedestal or a rim only chooses between up and upside down; "flat" lays the
        model on its thinnest width, the better side down
    base_options, strut_options : dimensions in mm
    """

    base: str = "plate"
    supports: str = "auto"
    orient: str | tuple = "auto"
    base_options: BaseOptions = field(default_factory=BaseOptions)
    strut_options: StrutOptions = field(default_factory=StrutOptions)
    tree_options: TreeOptions = field(default_factory=TreeOptions)


@dataclass(frozen=True)
class Strut:
    """One planned strut: the point it holds (mm), where it ends (mm) and on what."""

    top: np.ndarray
    bottom_z: float
    bottom: str  # "bed", "base" or "model"
    foot_mm: float | None = None  # radius of a bed foot; None: the default
    bottom_xy: np.ndarray | None = None  # a leaning strut's foot on the base; None: under top
    minimum: bool = False  # holds a trough's lowest point (which must be held where it is)


#: Air left between the feet (and pillars) of neighbouring struts on the bed, mm.
FOOT_GAP_MM = 0.2


def space_bed_feet(struts: list[Strut], so: StrutOptions) -> tuple[list[Strut], int]:
    """Keep the feet of struts standing on the bed apart.

    Two feet that touch meet in the bed's plane, where their union leaves
    slivers that fold (zero-area and crossing faces in the STL). Struts are
    placed in turn, those holding a trough's lowest point first (else that
    point's first layer prints in mid-air), then from the lowest point up. A
    strut whose pillar would stand within :data:`FOOT_GAP_MM` of one already
    placed leans its foot away, if it can within :data:`MAX_LEAN`, when it
    holds a trough's lowest point; any other such strut goes (its neighbour
    holds the overhang within the strut spacing). Then each foot shrinks to
    leave the gap to its nearest neighbour, down to the pillar's radius.
    Returns the struts kept and the number dropped.
    """
    from scipy.spatial import cKDTree

    bed = np.array([k for k, s in enumerate(struts) if s.bottom == "bed"], dtype=np.int64)
    if len(bed) < 2:
        return struts, 0
    xy = np.array([struts[k].top[:2] for k in bed])
    z = np.array([struts[k].top[2] for k in bed])
    minimum = np.array([struts[k].minimum for k in bed])
    r_pil = 0.5 * so.pillar_mm
    reach = 2 * r_pil + FOOT_GAP_MM
    foot_xy = xy.copy()
    keep = np.zeros(len(bed), dtype=bool)
    leaned = np.zeros(len(bed), dtype=bool)
    tree = cKDTree(xy)
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    around = np.column_stack([np.cos(ang), np.sin(ang)])

    def crowded(p: np.ndarray) -> np.ndarray:
        """Placed struts whose foot is within reach of ``p``: near by top (leaning is short) or leaned."""
        near = np.asarray(tree.query_ball_point(p, reach + MAX_LEAN * float(z.max())), dtype=np.int64)
        near = near[keep[near]]
        return near[np.linalg.norm(foot_xy[near] - p, axis=1) < reach]

    for a in np.lexsort((z, ~minimum)):  # troughs' lowest points first, then the lowest points
        clash = crowded(xy[a])
        if not len(clash):
            keep[a] = True
            continue
        if not minimum[a]:
            continue
        away = xy[a] - foot_xy[clash].mean(axis=0)
        first = np.arctan2(away[1], away[0]) if np.linalg.norm(away) > 0 else 0.0
        order = np.argsort(np.abs(np.angle(np.exp(1j * (ang - first)))))  # straight away first
        for step in np.arange(0.25, MAX_LEAN * z[a] + 1e-9, 0.25) * r_pil:
            for d in around[order]:
                q = xy[a] + step * d
                if not len(crowded(q)):
                    foot_xy[a], keep[a], leaned[a] = q, True, True
                    break
            if keep[a]:
                break
    foot = np.full(len(bed), so.pillar_mm)
    if keep.sum() >= 2:
        dist, _ = cKDTree(foot_xy[keep]).query(foot_xy[keep], k=2)
        foot[keep] = np.clip(0.5 * dist[:, 1] - FOOT_GAP_MM, r_pil, so.pillar_mm)
    where = {int(k): i for i, k in enumerate(bed)}
    out = []
    for k, s in enumerate(struts):
        i = where.get(k)
        if i is None:
            out.append(s)
        elif keep[i]:
            bottom_xy = foot_xy[i].copy() if leaned[i] else s.bottom_xy
            out.append(Strut(s.top, s.bottom_z, s.bottom, float(foot[i]), bottom_xy, s.minimum))
    return out, int((~keep).sum())


def _rotation(orient, vertices, faces, overhang_deg, base: str) -> np.ndarray:
    if isinstance(orient, str):
        if orient == "none":
            return np.eye(3)
        if orient == "auto":
            dirs = AXIAL_DIRECTIONS if base in AXIAL_BASES else None
            return auto_orientation(vertices, faces, overhang_deg, directions=dirs)
        if orient == "flat":
            return auto_orientation(vertices, faces, overhang_deg, directions=flat_directions(vertices))
        raise ValueError(f"orient must be 'auto', 'flat', 'none' or [rx, ry, rz] degrees, got {orient!r}")
    return rotation_from_euler_deg(orient)


def _foot_ring(p: np.ndarray, so: StrutOptions, plan: BasePlan) -> np.ndarray:
    """(16, 3) points round where a strut's foot would stand, halfway up the base."""
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    r = so.pillar_mm + 0.1
    z = 0.5 * float(plan.info.get("height_mm", 0.0))
    return np.column_stack([p[0] + r * np.cos(ang), p[1] + r * np.sin(ang), np.full(16, z)])


def plan_struts(
    model, plan: BasePlan, vertices: np.ndarray, faces: np.ndarray, options: StandOptions, progress=None
):
    """Support points and where each strut ends.

    Parameters
    ----------
    model : manifold3d.Manifold
        The model in print coordinates (lifted onto its base).
    vertices, faces : the same model as arrays (mm).
    progress : fabkit.progress.Progress, optional

    Returns
    -------
    struts : list of Strut
    dropped : int
        Support points beyond ``max_struts``.
    """
    so = options.strut_options
    rest = None if options.base == "pedestal" else plan.lift_mm
    sp = support_points(vertices, faces, so, rest, exclude=plan.contains)
    struts = []
    for i, p in enumerate(sp.points):
        if progress is not None and i % 200 == 0:
            progress.update(f"struts {i}/{len(sp.points)}", i / max(len(sp.points), 1))
        strut = _land(model, plan, p, so)
        if strut is not None and strut.bottom == "bed" and plan.contains is not None:
            ring = _foot_ring(p, so, plan)
            inside = plan.contains(ring)
            if inside.any():
                # A foot beside the base would meet the base's bottom in one
                # plane (slivers): lean the strut onto the base (its tip
                # stays put: a trough's lowest point must be held where it
                # is, or its first layer prints in mid-air), else move it
                # clear of the base, under the model.
                strut = _lean_onto_base(model, plan, p, so, ring, inside) or _clear_of_base(model, plan, p, so, ring, inside)
        if strut is not None:
            struts.append(replace(strut, minimum=bool(sp.kinds[i] == 1)))
    struts, crowded = space_bed_feet(struts, so)
    return struts, sp.dropped + crowded


def _land(model, plan: BasePlan, p: np.ndarray, so: StrutOptions) -> Strut | None:
    """Where a strut from ``p`` straight down ends; None when ``p`` needs none."""
    start = (p[0], p[1], p[2] - 1e-3)
    end = (p[0], p[1], -1.0)
    hits = model.ray_cast(start, end)
    if len(hits) % 2:  # starts inside the model (a fold touching itself): nothing to hold
        return None
    z_model = max((h.position[2] for h in hits), default=-np.inf)
    z_base = -np.inf
    if plan.part is not None:
        bh = plan.part.ray_cast(start, end)
        if len(bh) % 2:  # inside the base already
            return None
        if bh:
            z_base = max(h.position[2] for h in bh)
    if z_model > max(z_base, 0.0):
        if p[2] - z_model < so.min_gap_mm:
            return None  # the model below is close enough to bridge
        return Strut(p, float(z_model), "model")
    if z_base > -np.inf:
        return Strut(p, float(z_base), "base")
    return Strut(p, 0.0, "bed")


#: Steepest lean of a strut onto the base, as horizontal run over height.
MAX_LEAN = 0.4


def _lean_onto_base(model, plan: BasePlan, p, so: StrutOptions, ring, inside, steps: int = 12) -> Strut | None:
    """A strut from ``p`` leaning towards the base until its whole foot stands on the base's top."""
    toward = (ring[inside, :2] - p[:2]).mean(axis=0)
    norm = np.linalg.norm(toward)
    if norm == 0 or plan.part is None:
        return None
    toward /= norm
    r = 0.5 * so.pillar_mm + 0.2
    ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    for k in range(1, steps + 1):
        xy = p[:2] + k * 0.25 * so.pillar_mm * toward
        hits = plan.part.ray_cast((xy[0], xy[1], p[2]), (xy[0], xy[1], -1.0))
        if not hits:
            continue
        z_top = max(h.position[2] for h in hits)
        ring_pts = np.column_stack([xy[0] + r * np.cos(ang), xy[1] + r * np.sin(ang), np.full(12, z_top - 0.05)])
        if not plan.contains(ring_pts).all():  # type: ignore[misc]  # called only when plan.contains is set
            continue
        height = p[2] - z_top
        if height <= so.head_mm or np.linalg.norm(xy - p[:2]) > MAX_LEAN * height:
            return None
        return Strut(p, float(z_top), "base", bottom_xy=xy.copy())
    return None


def _clear_of_base(model, plan: BasePlan, p, so: StrutOptions, ring, inside, steps: int = 6) -> Strut | None:
    """Move a bed strut away from the base until its foot is clear, re-aiming its tip at the model."""
    away = -(ring[inside, :2] - p[:2]).mean(axis=0)
    norm = np.linalg.norm(away)
    if norm == 0:
        return None
    away /= norm
    step = 0.25 * so.pillar_mm
    for k in range(1, steps + 1):
        xy = p[:2] + k * step * away
        q = np.array([xy[0], xy[1], p[2]])
        if plan.contains(_foot_ring(q, so, plan)).any():  # type: ignore[misc]  # called only when plan.contains is set
            continue
        # the model's underside above the new spot, near the old tip
        reach = so.spacing_mm
        hits = model.ray_cast((xy[0], xy[1], p[2] - reach), (xy[0], xy[1], p[2] + reach))
        undersides = [h.position[2] for h in hits if h.normal[2] < 0]
        if not undersides:
            return None
        z = min(undersides, key=lambda zz: abs(zz - p[2]))  # the same sheet, not one above or below
        top = np.array([xy[0], xy[1], z])
        strut = _land(model, plan, top, so)
        return strut if strut is not None and strut.bottom == "bed" else None
    return None


def _union(model, base_part, struts, options: StandOptions, overlap_mm: float, phase_deg: float):
    from fabkit.meshops import manifold as m3

    parts = [model] + ([base_part] if base_part is not None else [])
    if isinstance(struts, Tree):
        parts += tree_parts(struts, options.tree_options.segments, phase_deg=phase_deg)
    else:
        parts += [
            strut_solid(
                s.top, s.bottom_z, s.bottom, options.strut_options, overlap_mm,
                phase_deg=phase_deg, foot_mm=s.foot_mm, bottom_xy=s.bottom_xy,
            )
            for s in struts
        ]
    united = m3.union(parts)
    # Collapse the slivers the union leaves where struts cut faces (edges far
    # below print resolution), so that no two vertices meet in float32.
    return _fill_pockets(m3.simplify(united, TOL.clean_mm))


def _union_problem(vertices: np.ndarray, faces: np.ndarray) -> str | None:
    """What would make the repaired union fail the STL checks, or None.

    Vertices that coincide in float32 weld in an STL reader and make edges
    non-manifold; a face thinner than ``TOL.weld_mm`` is what the validate
    stage counts as zero-area. Another union, with the struts' polygons
    turned, meets the model at other points.
    """
    clash = float32_collisions(vertices)
    if len(clash):
        return (
            f"{len(clash)} vertices of the result coincide in float32 (as an STL stores them), "
            f"e.g. at {np.round(vertices[clash[0]], 3).tolist()} mm; the STL would not be manifold"
        )
    thin = needle_faces(vertices, faces, TOL.weld_mm)
    if len(thin):
        return (
            f"{len(thin)} faces thinner than {TOL.weld_mm:g} mm remain where struts meet the model, "
            f"e.g. at {np.round(vertices[faces[thin[0]]].mean(axis=0), 3).tolist()} mm"
        )
    return None


def _fill_pockets(united):
    """The union without the air pockets and crumbs it can leave, if they are all tiny.

    A strut tip landing beside a ridge or in a fold can close off a pocket
    of air far below print resolution (nanolitres), and where a branch
    grazes the model the union can leave a crumb of a few cubic micrometres
    apart; either shell would count as a second body. When one body holds
    all but shells of under ``POCKET_MM3`` (pockets, negative, or crumbs),
    those are dropped; anything else is left for the bodies check.
    """
    from fabkit.meshops import manifold as m3

    if m3.status(united) != m3.OK:
        return united
    parts = m3.shells(united)
    if len(parts) < 2:
        return united
    big = [p for p in parts if abs(p.volume()) >= POCKET_MM3]
    if len(big) != 1 or big[0].volume() <= 0:
        return united
    return big[0]


def _volumes(model, base_part, total_mm3: float) -> dict:
    """The print's volume split into the model, the base and the supports (mm^3), and the supports' share."""
    from fabkit.meshops import manifold as m3

    model_mm3 = float(model.volume())
    with_base = float(m3.union([model, base_part]).volume()) if base_part is not None else model_mm3
    supports = max(total_mm3 - with_base, 0.0)
    return {
        "volume_mm3": total_mm3,
        "model_volume_mm3": model_mm3,
        "base_volume_mm3": with_base - model_mm3,
        "support_volume_mm3": supports,
        "support_share": supports / total_mm3 if total_mm3 > 0 else 0.0,
    }


def _labels(mesh, model_id: int, model_labels: np.ndarray, base_id: int | None, base_label: int, strut_label: int):
    """Per output triangle of ``mesh`` (:class:`fabkit.meshops.manifold.LabelledArrays`): the model's label (through its source face id), ``base`` or ``supports``."""
    labels = np.full(len(mesh.faces), strut_label, dtype=np.int32)
    if base_id is not None:
        labels[mesh.source_id == base_id] = base_label
    is_model = mesh.source_id == model_id
    labels[is_model] = model_labels[mesh.face_id[is_model]]
    return labels


#: Layer height the model is sliced at to find where layers start in mid air, mm (a typical FDM layer).
ISLAND_LAYER_MM = 0.2


def island_points(model, vertices: np.ndarray, points: np.ndarray, options: StrutOptions, ground=None) -> np.ndarray:
    """Points on the model's underside where a slicer's layer would start in mid air and no support point is.

    The underside's samples and its troughs' lowest vertices (:func:`support_points`)
    hold almost every island; a sheet that leans out further than its own
    width from one layer to the next starts one too, with no vertex lower than
    its neighbours there. The model is sliced every :data:`ISLAND_LAYER_MM`
    as the report's islands check slices it, and each island gets a point
    (the lowest model vertex within a tip's width of its centre, in the layer
    below) unless a support point is within a tip's width of it already.

    Returns
    -------
    (k, 3) float64, mm
    """
    from scipy.spatial import cKDTree

    from fabkit.report.checks.layers import find_islands

    lo, hi = np.asarray(model.bounding_box()[:3]), np.asarray(model.bounding_box()[3:])
    islands, step, _ = find_islands(model, ISLAND_LAYER_MM, float(lo[2]), float(hi[2]))
    if not islands:
        return np.zeros((0, 3))
    V = np.asarray(vertices, np.float64)
    flat = cKDTree(V[:, :2])
    taken = cKDTree(points) if len(points) else None
    out = []
    for isl in islands:
        c = np.array([isl["x_mm"], isl["y_mm"]])
        z = isl["z_mm"]
        js = np.asarray(flat.query_ball_point(c, max(options.tip_mm, np.sqrt(isl["area_mm2"]))), dtype=np.int64)
        js = js[(V[js, 2] >= z - step - 1e-9) & (V[js, 2] <= z + 1e-9)]
        if not len(js):
            continue
        q = V[js[np.argmin(V[js, 2])]]
        if ground is not None and bool(np.asarray(ground(q[None]))[0]):
            continue
        if taken is not None and taken.query_ball_point(q, options.tip_mm):
            continue
        out.append(q)
    return np.array(out, dtype=np.float64).reshape(-1, 3)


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
        ``supports`` (count), ``supports_landing`` (counts by what they stand
        on), ``overhang_area_mm2`` (``before``, ``after`` and ``unsupported``),
        ``contact_area_mm2``, ``extents_mm``, ``volume_mm3``, ``label_names``.

    Raises
    ------
    StageFailed
        The input is not a closed manifold, or the result is not one body.
    """
    from fabkit.meshops import manifold as m3

    def say(text, frac=None):
        if progress is not None:
            progress.update(text, frac)

    if options.supports not in ("auto", "struts", "tree", "slicer", "none"):
        raise ValueError(f"supports must be 'auto', 'struts', 'tree', 'slicer' or 'none', got {options.supports!r}")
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

    model_id = m3.reserve_ids(1)
    model = to_manifold(V, F, original_id=model_id)

    say(f"base: {options.base}")
    plan = plan_base(options.base, model, options.base_options)
    model = model.translate((0.0, 0.0, plan.lift_mm))
    V = V + np.array([0.0, 0.0, plan.lift_mm])
    base_part, base_id = None, None
    if plan.part is not None:
        base_part = plan.part.as_original()
        base_id = int(base_part.original_id())

    struts: Any  # a list of Strut, or with tree supports the Tree
    struts, dropped = [], 0
    tree = None
    if options.supports == "struts":
        say("finding support points")
        struts, dropped = plan_struts(model, plan, V, F, options, progress)
    elif options.supports in ("auto", "tree"):
        say("finding support points")
        rest = None if options.base == "pedestal" else plan.lift_mm
        sp = support_points(V, F, so, rest, exclude=plan.contains)
        points = np.vstack([sp.points, island_points(model, V, sp.points, so, plan.contains)])
        tree = plan_trees(V, F, points, model=model, ground=plan.contains, options=options.tree_options, progress=progress)
        say(f"tree supports: {len(tree.tips)} tips")
        struts = tree
        dropped = sp.dropped

    overlap = plan.info.get("overlap_mm", 0.0)
    segment = 360.0 / (options.tree_options.segments if tree is not None else so.circular_segments)
    for attempt in range(UNION_ATTEMPTS):
        say(f"union of the model, base and {len(struts)} struts")
        united = _union(model, base_part, struts, options, overlap, phase_deg=segment * attempt / UNION_ATTEMPTS)
        status = m3.status(united)
        if status != m3.OK:
            raise StageFailed(f"support: the union of model, base and struts failed (manifold3d status {status})")
        out = m3.labelled_arrays(united)
        Vout, Fout, kept = repair_slivers(out.vertices, out.faces, TOL.sliver_mm)
        problem = _union_problem(Vout, Fout)
        if problem is None:
            break
    else:
        raise StageFailed(
            f"support: {problem}, after {UNION_ATTEMPTS} unions with the struts turned",
            hint="support.spacing_mm or support.orient (struts meeting the model differently)",
        )
    bodies = len(m3.shells(united))
    if bodies != 1:
        raise StageFailed(
            f"support: model, base and {len(struts)} struts make {bodies} separate bodies, not one",
            hint="support.base: plate (joins every piece resting on the bed) or support.supports: auto",
        )

    z_shift = Vout[:, 2].min()
    Vout[:, 2] -= z_shift
    base_label = n_lab
    strut_label = n_lab + (1 if base_id is not None else 0)
    out_labels = _labels(out, model_id, labels, base_id, base_label, strut_label)[kept]
    out_names = list(names) + (["base"] if base_id is not None else []) + (["supports"] if struts else [])

    after = figures(Vout, Fout, so.overhang_deg, floor_z=0.0)
    if tree is not None:
        tips = tree.held - np.array([0.0, 0.0, z_shift])
        landing = tree.landing()
        n_supports = len(tree.held)
    else:
        tips = np.array([s.top for s in struts], dtype=np.float64).reshape(-1, 3) - np.array([0.0, 0.0, z_shift])
        landing = {k: sum(s.bottom == k for s in struts) for k in ("bed", "base", "model")}
        n_supports = len(struts)
    volumes = _volumes(model, base_part, float(united.volume()))
    info = {
        **{k: solid.info[k] for k in ("scale_mm", "thickness_mm") if k in solid.info},
        "faces": int(len(Fout)),
        "vertices": int(len(Vout)),
        "supports_kind": "tree" if tree is not None else ("struts" if struts else ("slicer" if options.supports == "slicer" else "none")),
        **volumes,
        "orientation": {"matrix": R.tolist(), "euler_deg": euler_deg_from_rotation(R)},
        "base": plan.info,
        "supports": n_supports,
        "contacts_mm": np.round(tips, 4).tolist(),
        "supports_landing": landing,
        "supports_dropped": int(dropped),
        "union_attempts": attempt + 1,
        "overhang_area_mm2": {
            "before": before.overhang_area_mm2,
            "after": after.overhang_area_mm2,
            "unsupported": unsupported_overhang_mm2(Vout, Fout, so.overhang_deg, tips, so.spacing_mm),
        },
        "contact_area_mm2": after.contact_area_mm2,
        "extents_mm": [float(x) for x in Vout.max(axis=0) - Vout.min(axis=0)],
        "label_names": out_names,
    }
    return Solid(vertices=Vout, faces=Fout, face_labels=out_labels, info=info)
