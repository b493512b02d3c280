"""What the print stands on: base kinds as a registry.

Every kind takes the oriented model (a ``manifold3d.Manifold`` in mm whose
lowest point is at z = 0) and returns a :class:`BasePlan`: how far to lift the
model, the base body in print coordinates (or None), and a test of which
points lie inside it (struts that come down over the base end in it).

The model always sinks ``overlap_mm`` into its base so that the union is one
body (a model touching a plate at a single point would otherwise be a second
part to a slicer).

* ``plate``: a flat plate of ``base_height_mm`` under the convex hull of the
  model's shadow, widened by ``base_margin_mm``;
* ``pedestal``: a round foot (``foot_diameter_mm`` x ``base_height_mm``) and a
  column (``column_diameter_mm``) rising ``column_height_mm`` above it and into
  the model, under the model's area centroid (for disks and corals);
* ``rim``: a flat ring under the lowest boundary: the shadow of the model's
  bottom ``rim_probe_mm``, widened by ``base_margin_mm`` (for the pseudosphere
  and the lantern standing on a boundary);
* ``none``: nothing; the model stands on the bed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from fabkit.constants import TOL


@dataclass(frozen=True)
class BaseOptions:
    """Dimensions of the base kinds, mm.

    ``rim_probe_mm`` is the height of the model's bottom band whose shadow
    makes the ring; ``overlap_mm`` how far the model sinks into its base (at
    most half the base's height).
    """

    base_height_mm: float = 2.0
    base_margin_mm: float = 3.0
    column_diameter_mm: float = 6.0
    foot_diameter_mm: float = 30.0
    column_height_mm: float = 10.0
    rim_probe_mm: float = 2.0
    overlap_mm: float = 0.4
    circular_segments: int = 48


@dataclass
class BasePlan:
    """The base chosen for a model.

    Attributes
    ----------
    lift_mm : float
        Height the model's lowest point is raised to.
    part : manifold3d.Manifold or None
        The base body, in print coordinates (its bottom at z = 0).
    info : dict
        Dimensions for the stage's report.
    contains : callable or None
        ``contains(points (k, 3) mm) -> (k,) bool``: points inside the base
        (already held; no strut needed there).
    """

    lift_mm: float
    part: Any
    info: dict = field(default_factory=dict)
    contains: Callable[[np.ndarray], np.ndarray] | None = None


def inside_polygons(xy: np.ndarray, polygons: list[np.ndarray]) -> np.ndarray:
    """Even-odd point-in-polygon test.

    Parameters
    ----------
    xy : (k, 2) float64, mm
    polygons : list of (p, 2) float64
        Closed contours (outer boundaries and holes, as
        ``CrossSection.to_polygons()`` gives them).

    Returns
    -------
    (k,) bool
    """
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    inside = np.zeros(len(xy), dtype=bool)
    rows, row_of = np.unique(xy[:, 1], return_inverse=True)
    row_of = row_of.reshape(-1)
    for poly in polygons:
        a = np.asarray(poly, np.float64)
        b = np.roll(a, -1, axis=0)
        if 8 * len(rows) < len(xy):  # a grid's points share their rows: cut each row once
            inside ^= _crossings_right_by_row(xy[:, 0], rows, row_of, a, b) % 2 == 1
            continue
        x, y = xy[:, 0:1], xy[:, 1:2]
        crosses = (a[:, 1] > y) != (b[:, 1] > y)  # (k, p)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        inside ^= (np.count_nonzero(crosses & (x < x_at), axis=1) % 2).astype(bool)
    return inside


def _crossings_right_by_row(x: np.ndarray, rows: np.ndarray, row_of: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(k,) int: for each point, the polygon edges (a -> b) its row crosses to the right of it.

    The same crossings, computed the same way, as the dense test counts:
    an edge crosses the row at height y where one end is above y and the
    other not, at x_at; it counts where x < x_at. Per row the crossings are
    sorted once and the row's points looked up in them.
    """
    out = np.zeros(len(x), dtype=np.int64)
    order = np.argsort(row_of, kind="stable")
    bounds = np.searchsorted(row_of[order], np.arange(len(rows) + 1))
    for r, y in enumerate(rows):
        here = order[bounds[r] : bounds[r + 1]]
        crosses = (a[:, 1] > y) != (b[:, 1] > y)
        if not crosses.any():
            continue
        ac, bc = a[crosses], b[crosses]
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = np.sort(ac[:, 0] + (y - ac[:, 1]) * (bc[:, 0] - ac[:, 0]) / (bc[:, 1] - ac[:, 1]))
        out[here] = len(x_at) - np.searchsorted(x_at, x[here], side="right")
    return out


def _slab(outline, height_mm: float) -> Callable[[np.ndarray], np.ndarray]:
    """Points inside the extruded ``outline`` (a CrossSection), 0 <= z < height."""
    polys = [np.asarray(p, np.float64) for p in outline.to_polygons()]

    def contains(p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, np.float64).reshape(-1, 3)
        low = (p[:, 2] < height_mm) & (p[:, 2] >= 0)
        out = np.zeros(len(p), dtype=bool)
        if low.any():
            out[low] = inside_polygons(p[low, :2], polys)
        return out

    return contains


def _overlap(opt: BaseOptions) -> float:
    return float(min(opt.overlap_mm, 0.5 * opt.base_height_mm))


def _model_xy(model) -> np.ndarray:
    from fabkit.meshops import manifold as m3

    return m3.to_arrays(model, precision="float32")[0][:, :2]


#: The base's outline is closed and opened by this much (grown and shrunk back,
#: then shrunk and grown back), mm: a sliver of the offset outline (where the
#: shadow nearly touches itself) would stand as a fin or a crack a micrometre wide.
OPEN_MM = 0.05


def _outline(shadow, opt: BaseOptions):
    """The shadow grown by the margin, with no spike or slit narrower than twice :data:`OPEN_MM`."""
    from fabkit.meshops import manifold as m3

    seg = opt.circular_segments
    out = m3.offset_round(shadow, opt.base_margin_mm + OPEN_MM, seg)
    out = m3.offset_round(out, -2.0 * OPEN_MM, seg)
    out = m3.offset_round(out, OPEN_MM, seg)
    return out.simplify(TOL.outline_clean_mm)


def _slab_plan(kind: str, outline, opt: BaseOptions) -> BasePlan:
    """A flat base of ``base_height_mm`` over ``outline`` (a CrossSection), the model sunk into it."""
    ov = _overlap(opt)
    return BasePlan(
        lift_mm=opt.base_height_mm - ov,
        part=outline.extrude(opt.base_height_mm),
        info={"kind": kind, "height_mm": opt.base_height_mm, "area_mm2": float(outline.area()), "overlap_mm": ov},
        contains=_slab(outline, opt.base_height_mm),
    )


def _plate(model, opt: BaseOptions) -> BasePlan:
    from fabkit.meshops import manifold as m3

    return _slab_plan("plate", _outline(m3.hull_2d(_model_xy(model)), opt), opt)


def _rim(model, opt: BaseOptions) -> BasePlan:
    from fabkit.meshops import manifold as m3

    lo, hi = np.asarray(model.bounding_box()[:3]), np.asarray(model.bounding_box()[3:])
    pad = 1.0
    slab = m3.cube((hi[0] - lo[0] + 2 * pad, hi[1] - lo[1] + 2 * pad, opt.rim_probe_mm)).translate(
        (lo[0] - pad, lo[1] - pad, lo[2] - 1e-3)
    )
    band = model ^ slab
    shadow = m3.cross_section(band.project().to_polygons(), "positive")
    return _slab_plan("rim", _outline(shadow, opt), opt)


def _pedestal(model, opt: BaseOptions) -> BasePlan:
    from fabkit.meshops import manifold as m3

    ov = _overlap(opt)
    seg = opt.circular_segments
    r_col = 0.5 * opt.column_diameter_mm
    lift = opt.base_height_mm + opt.column_height_mm
    V, F = m3.to_arrays(model, precision="float32")
    t = V[F]
    area = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    centroid = (area[:, None] * t.mean(axis=1)).sum(axis=0) / area.sum()
    lo, hi = model.bounding_box()[2], model.bounding_box()[5]

    def meets(xy) -> float | None:
        probe = m3.cylinder(hi - lo + 2.0, r_col, r_col, seg).translate((xy[0], xy[1], lo - 1.0))
        piece = model ^ probe
        return None if piece.is_empty() else float(piece.bounding_box()[2])

    axis = centroid[:2]
    z_hit = meets(axis)
    if z_hit is None:  # nothing above the centroid (a ring, a saddle): under the lowest point
        axis = V[np.argmin(V[:, 2]), :2]
        z_hit = meets(axis)
    # In print coordinates the model is lifted by `lift`.
    top = lift + (z_hit - lo) + ov
    foot = m3.cylinder(opt.base_height_mm, 0.5 * opt.foot_diameter_mm, 0.5 * opt.foot_diameter_mm, seg)
    column = m3.cylinder(top - opt.base_height_mm + ov, r_col, r_col, seg).translate(
        (0.0, 0.0, opt.base_height_mm - ov)
    )
    part = (foot + column).translate((axis[0], axis[1], 0.0))
    centre = np.array([axis[0], axis[1]], dtype=np.float64)

    def contains(p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, np.float64).reshape(-1, 3)
        r = np.linalg.norm(p[:, :2] - centre, axis=1)
        in_column = (r < r_col) & (p[:, 2] < top)
        in_foot = (r < 0.5 * opt.foot_diameter_mm) & (p[:, 2] < opt.base_height_mm)
        return (in_column | in_foot) & (p[:, 2] >= 0)
    return BasePlan(
        lift_mm=lift,
        part=part,
        info={
            "kind": "pedestal",
            "height_mm": opt.base_height_mm,
            "column_xy_mm": [float(axis[0]), float(axis[1])],
            "column_top_mm": float(top),
            "overlap_mm": ov,
        },
        contains=contains,
    )


def _none(model, opt: BaseOptions) -> BasePlan:
    return BasePlan(lift_mm=0.0, part=None, info={"kind": "none"})


#: Base kinds by recipe name (``support.base``).
BASE_KINDS: dict[str, Callable[[Any, BaseOptions], BasePlan]] = {
    "plate": _plate,
    "pedestal": _pedestal,
    "rim": _rim,
    "none": _none,
}


def plan_base(kind: str, model, options: BaseOptions) -> BasePlan:
    """Make the base ``kind`` for ``model`` (a Manifold, mm, lowest point z = 0)."""
    try:
        make = BASE_KINDS[kind]
    except KeyError:
        raise ValueError(f"unknown base kind {kind!r}; expected one of {sorted(BASE_KINDS)}") from None
    return make(model, options)
