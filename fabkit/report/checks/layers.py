"""Island detection, as resin slicers do it: regions of a layer that overlap nothing below.

The solid is sliced (manifold3d ``slice``) at the middle of every layer above
the first; each connected region of a layer (``CrossSection.decompose``) that
shares no area with the previous layer starts in mid-air. The first layer
rests on the bed (the lowest point: slicers drop the part onto the bed).

The same slices give the print-time estimate its input (:func:`layer_table`):
per layer, the regions, the area and the length of the loops, and of those
short enough for a slicer's small-perimeter speed.
"""

from __future__ import annotations

import numpy as np

from fabkit.report import limits as L
from fabkit.report.meshdata import PrintMesh, fmt_count
from fabkit.report.result import Finding, make_entry, not_checked


def _centroid(cs) -> np.ndarray:
    """(2,) float64, mm: area centroid of a CrossSection's polygons (holes count negative)."""
    total = 0.0
    acc = np.zeros(2)
    for poly in cs.to_polygons():
        p = np.asarray(poly, dtype=np.float64)
        q = np.roll(p, -1, axis=0)
        cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        a = 0.5 * cross.sum()
        if a == 0:
            continue
        acc += ((p + q) * cross[:, None]).sum(axis=0) / 6.0
        total += a
    if total == 0:
        lo = np.asarray(cs.bounds()[:2])
        hi = np.asarray(cs.bounds()[2:])
        return 0.5 * (lo + hi)
    return acc / total


def _count_regions(cs) -> int:
    """Connected regions of a layer (a contour with its holes is one)."""
    n = cs.num_contour()
    return n if n <= 1 else len(cs.decompose())


#: A slicer prints a loop this long or shorter (mm) at its small-perimeter speed
#: (PrusaSlicer: a radius of at most 6.5 mm).
SMALL_LOOP_MM = 2 * np.pi * 6.5


def layer_figures(cs) -> tuple[float, float, float]:
    """A layer's area (mm^2), the length of all its loops (outlines and holes, mm) and of its small loops (mm)."""
    total = small = 0.0
    for poly in cs.to_polygons():
        p = np.asarray(poly, dtype=np.float64)
        if len(p) < 2:
            continue
        length = float(np.linalg.norm(p - np.roll(p, -1, axis=0), axis=1).sum())
        total += length
        if length <= SMALL_LOOP_MM:
            small += length
    return float(cs.area()), total, small


def _boxes(parts) -> np.ndarray:
    """(k, 4) float64: xmin, ymin, xmax, ymax of each CrossSection."""
    return np.array([p.bounds() for p in parts], dtype=np.float64).reshape(-1, 4)


def unsupported_regions(layer, below) -> list:
    """The connected regions of ``layer`` that share no area with ``below``.

    A layer inside the one below (one difference) has none. Otherwise two
    booleans per layer, whatever the number of regions (a layer through a
    thousand struts has a thousand): every connected piece of ``layer ^ below``
    lies in exactly one region of ``layer``; it is matched by bounding-box
    containment, and only a piece whose box fits several regions (a region in
    another's hole) is settled by an exact intersection.

    Parameters
    ----------
    layer, below : manifold3d.CrossSection, mm

    Returns
    -------
    list of manifold3d.CrossSection
        Regions of at least ``ISLAND_MIN_AREA_MM2``.
    """
    if not below.is_empty() and (layer - below).area() < L.ISLAND_MIN_AREA_MM2:
        return []  # the layer lies within the one below: every region rests on it
    regions = [r for r in layer.decompose() if r.area() >= L.ISLAND_MIN_AREA_MM2]
    if not regions:
        return []
    if below.is_empty():
        return regions
    pieces = [p for p in (layer ^ below).decompose() if p.area() >= L.ISLAND_MIN_AREA_MM2]
    held = np.zeros(len(regions), dtype=bool)
    if pieces:
        rb = _boxes(regions)
        pb = _boxes(pieces)
        eps = 1e-6
        inside = (
            (rb[None, :, 0] <= pb[:, None, 0] + eps)
            & (rb[None, :, 1] <= pb[:, None, 1] + eps)
            & (rb[None, :, 2] >= pb[:, None, 2] - eps)
            & (rb[None, :, 3] >= pb[:, None, 3] - eps)
        )  # (pieces, regions)
        single = inside.sum(axis=1) == 1
        held[np.argmax(inside[single], axis=1)] = True
        for j in np.flatnonzero(~single):
            for i in np.flatnonzero(inside[j]):
                if not held[i] and (regions[i] ^ pieces[j]).area() >= L.ISLAND_MIN_AREA_MM2:
                    held[i] = True
    return [r for r, h in zip(regions, held) if not h]


def find_islands(
    manifold, layer_mm: float, z_min: float, z_max: float, max_layers: int = L.ISLAND_MAX_LAYERS, figures: list | None = None
) -> tuple[list[dict], float, int]:
    """Regions of each layer with no overlap with the layer below.

    Parameters
    ----------
    manifold : manifold3d.Manifold, mm
    layer_mm : float, mm
    z_min, z_max : float, mm
        The part's lowest and highest point.
    max_layers : int
        Above this many layers the step grows to a multiple of ``layer_mm``.
    figures : list, optional
        When given, one row per layer sliced is appended to it: regions,
        area (mm^2), loop length and small-loop length (mm) (:func:`layer_figures`),
        the print-time estimate's input.

    Returns
    -------
    islands : list of dict
        ``layer`` (index from the bed, 0-based), ``z_mm`` (slice height),
        ``x_mm``, ``y_mm`` (region centroid), ``area_mm2``.
    step_mm : float
        The slicing step used.
    region_layers : int
        Connected regions summed over the layers (scaled to every layer when
        the step is coarser): the print-time estimate's travel count.
    """
    height = z_max - z_min
    n = max(int(np.floor(height / layer_mm)), 1)
    stride = max(1, int(np.ceil(n / max_layers)))
    step = layer_mm * stride
    islands: list[dict] = []
    prev = None
    k = 0
    regions = 0
    while True:
        z = z_min + (k + 0.5) * step
        if z >= z_max:
            break
        cs = manifold.slice(z)
        count = _count_regions(cs)
        regions += count
        if figures is not None:
            figures.append((count, *layer_figures(cs)))
        if prev is not None and not cs.is_empty():
            for region in unsupported_regions(cs, prev):
                c = _centroid(region)
                islands.append(
                    {"layer": k * stride, "z_mm": float(z), "x_mm": float(c[0]), "y_mm": float(c[1]), "area_mm2": float(region.area())}
                )
        prev = cs
        k += 1
    return islands, step, regions * stride


def layer_table(rows: list, stride: float = 1.0) -> np.ndarray:
    """(k, 4) float64: the rows of :func:`find_islands`'s ``figures`` (regions, area mm^2, loops mm, small loops mm); each stands for ``stride`` layers."""
    table = np.asarray(rows, dtype=np.float64).reshape(-1, 4)
    if stride > 1.0001:
        table = np.repeat(table, int(round(stride)), axis=0)
    return table


def check_islands(pm: PrintMesh, printer: dict) -> Finding:
    """Count of islands and the layers they start at; any island fails."""
    if pm.manifold is None:
        return not_checked("islands", "the mesh is not a closed solid (see the solid check)", "count")
    layer = printer["layer_mm"]
    lo, hi = pm.bounds
    rows: list = []
    islands, step, region_layers = find_islands(pm.manifold, layer, float(lo[2]), float(hi[2]), figures=rows)
    marks = {"islands": islands, "region_layers": region_layers, "layers": layer_table(rows, step / layer)}
    coarse = f" (sliced every {step:.2f} mm)" if step > layer * 1.0001 else ""
    extra = dict(islands=islands[:50], step_mm=step, region_layers=region_layers)
    if not islands:
        msg = f"every layer of {layer:.2f} mm rests on the layer below{coarse}"
        return Finding(make_entry("islands", "pass", 0, 0, "count", msg, **extra), marks)
    parts = [
        f"layer {i['layer']} (z {i['z_mm']:.2f} mm) at ({i['x_mm']:.1f}, {i['y_mm']:.1f}), {i['area_mm2']:.1f} mm^2"
        for i in islands[:4]
    ]
    more = f", and {len(islands) - 4} more" if len(islands) > 4 else ""
    msg = f"{fmt_count(len(islands), 'island')} {'starts' if len(islands) == 1 else 'start'} in mid-air: " + "; ".join(parts) + more + coarse
    return Finding(make_entry("islands", "fail", len(islands), 0, "count", msg, **extra), marks)
