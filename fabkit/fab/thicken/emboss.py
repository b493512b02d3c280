"""Emboss a tiling's edges: ridges raised on the thickened wall along the lines between tiles.

A ridge runs on each face of the wall (or on the outer one only; on a
closed surface, the outside only) along every mesh edge that has faces of two different tiles on its two
sides. Its cross-section (:func:`ridge_profile`) stands ``height_mm`` above
the wall's sheet and is ``width_mm`` across where it meets it; below the
sheet it continues into the wall (``DEPTH_FRACTION`` of the wall deep), so
that it crosses the sheet instead of touching it, and no corner of it lies
on the sheet.

Above the sheet the profile is an arc of a circle whose centre lies on or
below the sheet, which needs ``width_mm >= 2 height_mm`` (the default, 1.6
by 0.8 mm, is the half-round). Every facet of a polygon inscribed in a
circle has its normal through the centre, so a ray cast inward from any
point of the ridge passes (within half a facet of) the centre, below the
sheet, and goes on through the wall: rays from a ridge measure the wall
beneath plus the ridge, never only the ridge's width, and the walls measured
by inward rays stay at least the thickness. A narrower ridge (``width_mm <
2 height_mm``) is half an ellipse; rays across its sides measure about its
width.

Each line between tiles is one tube swept along its vertices on the sheet
(lines meeting two by two are one tube, mitred at the corner;
:mod:`fabkit.meshops.sweep`), run on a little past its ends (``TOL.sweep_extend`` of its
width, tapering to ``TOL.sweep_taper``): where three meet at a tile corner, each end
lies inside the other two, so the corner needs no joint of its own and is
no higher than the ridges (a bump there would be a low point of the print's
underside, printed in mid-air); where one meets the rim it ends square. All
are united with the wall in one manifold3d batch boolean, their faces
labelled apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fabkit.constants import TOL


#: Largest angle between the arc's points, degrees.
ARC_STEP_DEG = 20.0

#: A ridge reaches this fraction of the wall thickness below the sheet it stands on.
DEPTH_FRACTION = 0.4


def ridge_profile(height_mm: float, width_mm: float, depth_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """The ridge's cross-section as (distance across from its axis, height above the sheet), mm, from the top down.

    Above the sheet: the arc through the top (0, height) and the feet
    (+-width / 2, 0), of a circle centred on or below the sheet (half an
    ellipse when width < 2 height), sampled so that the feet fall in the
    middle of a facet; the arc's last point lies half a step below the
    sheet. Below: a quarter ellipse from there to ``depth_mm`` under the
    axis.
    """
    a, h = 0.5 * float(width_mm), float(height_mm)
    if a >= h:
        R = (h * h + a * a) / (2.0 * h)
        z0 = h - R  # the centre, on or below the sheet
        foot = np.arccos(np.clip(-z0 / R, -1.0, 1.0))  # angle from the top to the feet
        steps = max(2, int(np.ceil(np.degrees(foot) / ARC_STEP_DEG)))
        beta = (foot / (steps - 0.5)) * np.arange(steps + 1)
        r_up, z_up = R * np.sin(beta), z0 + R * np.cos(beta)
    else:
        steps = max(2, int(np.ceil(90.0 / ARC_STEP_DEG)))
        beta = (0.5 * np.pi / (steps - 0.5)) * np.arange(steps + 1)
        r_up, z_up = a * np.sin(beta), h * np.cos(beta)
    r_up[0] = 0.0
    r_last, z_last = r_up[-1], z_up[-1]
    gamma = np.radians([45.0, 90.0])
    depth = max(float(depth_mm), 2.0 * -z_last)
    r_down = r_last * np.cos(gamma)
    z_down = z_last - (depth + z_last) * np.sin(gamma)
    r_down[-1] = 0.0
    return np.r_[r_up, r_down], np.r_[z_up, z_down]


def profile_area(radius: np.ndarray, height: np.ndarray) -> float:
    """Area of the mirrored profile above the sheet (z >= 0), mm^2: the ridge's cross-section that shows."""
    from fabkit.meshops.sweep import ring

    sec = ring(radius, height)
    # clip the polygon to z >= 0 (Sutherland-Hodgman against one line)
    out = []
    for p, q in zip(sec, np.roll(sec, -1, axis=0)):
        if p[1] >= 0:
            out.append(p)
        if (p[1] >= 0) != (q[1] >= 0):
            t = p[1] / (p[1] - q[1])
            out.append(p + t * (q - p))
    x, y = np.asarray(out).T
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


@dataclass
class Ridges:
    """The ridges to unite with a wall."""

    parts: list  #: manifold3d.Manifold per tube, all sides
    keys: list  #: per part: (side, chain index)
    boxes: np.ndarray  #: (parts, 2, 3) float64 mm: each part's bounding box, with a margin
    segments: int  #: tile-boundary mesh edges embossed
    sides: int  #: 2 (both faces of the wall) or 1 (the outside of a closed surface)
    length_mm: float  #: total length of the ridges' centre lines, summed over the sides


def _draw(k: int) -> tuple[float, float]:
    """Two numbers in [-1/2, 1/2): zeros for draw 0, then a low-discrepancy sequence (golden ratios)."""
    if k == 0:
        return 0.0, 0.0
    return (k * 0.6180339887498949) % 1.0 - 0.5, (k * 0.7548776662466927) % 1.0 - 0.5


def ridges_on_shell(sheets, paths: list, *, height_mm: float, width_mm: float, draws: dict | None = None) -> Ridges:
    """Ridges along ``paths`` on each sheet of a thickened wall, one tube per path.

    Parameters
    ----------
    sheets : list of (positions (n, 3) float64 mm, normals (n, 3) float64, wall (n,) float64 mm)
        Per side of the wall: where the sheet passes each surface vertex, the
        unit direction out of the wall there and the local wall thickness.
    paths : list of (k,) int64
        Surface vertex chains along the lines between tiles.
    height_mm, width_mm : float
        Ridge height above the sheet and width across, mm.
    draws : dict, optional
        (side, chain index) -> draw number: a tube drawn again (draw > 0) has
        its rings moved along the segments (up to 15 % of a segment) and its
        section scaled (up to 2 %), so that it meets the wall's mesh
        elsewhere (see :func:`emboss_wall`); from draw :data:`HULL_DRAW` on it is
        built of convex pieces, which cannot fold through each other.
    """
    from fabkit.meshops.sweep import ring, ring_points, tube, tube_of_hulls
    from fabkit.fab.thicken.tile_edges import chains

    draws = draws or {}
    used = np.unique(np.concatenate(paths)) if paths else np.zeros(0, np.int64)
    parts, keys, boxes, length = [], [], [], 0.0
    margin = width_mm + height_mm
    for side, (positions, normals, wall) in enumerate(sheets):
        P = np.asarray(positions, np.float64)
        N = np.asarray(normals, np.float64)
        depth = DEPTH_FRACTION * float(np.min(np.asarray(wall, np.float64)[used])) if len(used) else 0.0
        section = ring(*ridge_profile(height_mm, width_mm, depth))
        for i, (p, closed, joins) in enumerate(chains(paths)):
            u, w = _draw(draws.get((side, i), 0))
            pts, nrm, scale = ring_points(
                P[p], N[p], corners=joins, extend_mm=TOL.sweep_extend * width_mm, taper=TOL.sweep_taper, closed=closed, at=0.5 + 0.3 * u
            )
            # drawn again more than once: the tube itself folds through itself, so build it of convex pieces
            make = tube_of_hulls if draws.get((side, i), 0) >= HULL_DRAW else tube
            parts.append(make(pts, nrm, section * (1.0 + 0.04 * w), scale, closed=closed))
            keys.append((side, i))
            boxes.append(np.stack([pts.min(axis=0) - margin, pts.max(axis=0) + margin]))
            length += float(np.linalg.norm(np.diff(P[np.r_[p, p[:1]] if closed else p], axis=0), axis=1).sum())
    return Ridges(
        parts=parts,
        keys=keys,
        boxes=np.array(boxes).reshape(-1, 2, 3),
        segments=int(sum(len(p) - 1 for p in paths)),
        sides=len(sheets),
        length_mm=length,
    )


#: Unions tried, each drawing again the tubes next to the slivers the last one left.
ATTEMPTS = 4

#: From this draw on, a tube is the union of its segments' convex hulls (:func:`fabkit.meshops.sweep.tube_of_hulls`).
HULL_DRAW = 2


def sliver_points(vertices: np.ndarray, faces: np.ndarray, tol_mm: float) -> np.ndarray:
    """(s, 3) centres of the faces with an edge shorter than ``tol_mm`` or a height over their longest edge under it."""
    T = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)]
    edges = np.linalg.norm(T - np.roll(T, -1, axis=1), axis=2)
    height = np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1) / np.maximum(edges.max(axis=1), 1e-300)
    return T[(edges.min(axis=1) < tol_mm) | (height <= tol_mm)].mean(axis=1)


def emboss_wall(vertices, faces, labels, sheets, paths: list, *, height_mm, width_mm, ridge_label: int, progress=None):
    """The wall united with its ridges, the tubes drawn again where slivers or crossings are left.

    The union's slivers are repaired (:func:`fabkit.meshops.sweep.union_labelled`);
    the few a repair cannot reach (a thin triangle whose flip would double an
    edge) would fold under a later clean-up, and now and then two nearly
    coincident faces cross by a hair. The tubes whose boxes hold one are
    drawn again (:func:`ridges_on_shell`) and the union redone, up to
    ``ATTEMPTS`` times; the caller checks what comes out.

    Returns
    -------
    vertices, faces, labels, status
        As :func:`fabkit.meshops.sweep.union_labelled`.
    ridges : Ridges
        The last draw.
    figures : dict
        ``emboss_unions`` (unions made) and ``emboss_slivers`` (faces left under
        :attr:`fabkit.constants.Tolerances.sliver_mm`).
    """
    from fabkit.meshops.intersect import intersecting_pairs
    from fabkit.meshops.sweep import union_labelled
    from fabkit.meshops.manifold import NotASolid

    draws: dict = {}
    ridges = None
    bad = np.zeros((0, 3))
    crossing = np.zeros((0, 2), np.int64)
    for attempt in range(1, ATTEMPTS + 1):
        if progress is not None:
            progress.update(f"emboss: union {attempt}" + (f", {len(draws)} tubes drawn again" if draws else ""))
        try:
            ridges = ridges_on_shell(sheets, paths, height_mm=height_mm, width_mm=width_mm, draws=draws)
        except NotASolid as exc:  # a ridge's own tube is no solid: said as the union's status
            V, F, L, status = None, None, None, exc.status
            break
        V, F, L, status = union_labelled(vertices, faces, labels, ridges.parts, ridge_label)
        if status != "NoError":
            break
        crossing = intersecting_pairs(V, F)
        bad = np.concatenate([sliver_points(V, F, TOL.sliver_mm), V[F[crossing.ravel()]].mean(axis=1)])
        if not len(bad) or attempt == ATTEMPTS:
            break
        inside = (bad[:, None, :] >= ridges.boxes[None, :, 0]) & (bad[:, None, :] <= ridges.boxes[None, :, 1])
        for k in np.flatnonzero(np.all(inside, axis=2).any(axis=0)):
            draws[ridges.keys[k]] = draws.get(ridges.keys[k], 0) + 1
    return V, F, L, status, ridges, {"emboss_unions": attempt, "emboss_slivers": int(len(bad)) - 2 * int(len(crossing))}


def shell_sheets(shell_vertices: np.ndarray, n: int, one_side: bool):
    """The sheets of a :func:`fabkit.fab.thicken.offset.build_shell` shell for :func:`ridges_on_shell`.

    The shell's first ``n`` vertices are the outer sheet at the surface's
    vertices (the side its normals point to), the next ``n`` the inner
    sheet; ``one_side`` keeps the outer one only (a closed surface shows no
    other).
    """
    top = np.asarray(shell_vertices[:n], np.float64)
    bottom = np.asarray(shell_vertices[n : 2 * n], np.float64)
    d = top - bottom
    wall = np.linalg.norm(d, axis=1)
    normal = d / np.maximum(wall, 1e-300)[:, None]
    sheets = [(top, normal, wall)]
    if not one_side:
        sheets.append((bottom, -normal, wall))
    return sheets
