"""From an embedded surface to the thicken stage's Solid: scale, thicken, verify, report."""

from __future__ import annotations

import time

import numpy as np

from fabkit.constants import TOL
from fabkit.meshops.scale import extents, scaled_positions
from fabkit.meshops.repair import compact


def thicken_surface(
    surface,
    embedding,
    *,
    thickness_mm: float,
    size_mm: float | None = None,
    scale_mm: float | None = None,
    rim: str = "round",
    emboss_height_mm: float | None = None,
    emboss_width_mm: float = 1.6,
    emboss_sides: str = "both",
    progress=None,
):
    """Scale an embedded surface to mm and thicken it into one verified closed solid.

    Parameters
    ----------
    surface : fabkit.mesh.IntrinsicMesh
        Its faces and face labels are used.
    embedding : fabkit.mesh.Embedding
        Positions in hyperbolic units.
    thickness_mm : float
    size_mm, scale_mm : float or None
        See :func:`fabkit.meshops.scale.scale_mm` (scale_mm wins).
    rim : "round" or "flat"
    emboss_height_mm, emboss_width_mm : float
        When the height is given, raise the lines between tiles of a tiling
        by that much above the wall, ridges that wide (mm); see
        :mod:`fabkit.fab.thicken.emboss`. Their faces get the label ``tile_edges``.
    emboss_sides : "both" or "outer"
        Ridges on both faces of the wall, or on the outer one only (the side
        the normals point to); a closed surface gets its outside only.

    Returns
    -------
    fabkit.mesh.Solid
        Vertices in mm, outward faces, labels from the surface's faces (rims
        carry their boundary face's label), and ``info``: ``scale_mm``,
        ``thickness_mm``, ``size_mm`` (the solid's extents, (3,)), ``volume_mm3``,
        ``area_mm2``, ``surface_area_mm2`` (mid-surface), ``faces``, ``genus``,
        ``method``, ``rim``, ``wall_min_mm`` and ``wall_p01_mm`` (by rays cast
        inward from ``TOL.wall_samples`` random points), ``seconds`` and the
        offset's figures; with emboss, ``emboss_segments`` (mesh edges),
        ``emboss_lines`` (stretches of tile edge), ``emboss_sides``, ``emboss_unions``,
        ``emboss_slivers`` (see :func:`fabkit.fab.thicken.emboss.emboss_wall`),
        ``emboss_length_mm`` (ridge centre lines, all sides), ``wall_volume_mm3``
        (before the ridges) and ``emboss_volume_mm3`` (what they add).

    Raises
    ------
    fabkit.errors.StageFailed
        The surface cannot be thickened, or the result fails manifold3d's or
        the self-intersection check.
    """
    from fabkit.errors import StageFailed
    from fabkit.meshops.solidify import inspect_solid, mesh_area, mesh_volume
    from fabkit.fab.thicken.offset import ThickenError, thicken_offset
    from fabkit.fab.thicken.geometry import euler_characteristic
    from fabkit.mesh import Solid

    t0 = time.monotonic()
    s, V = scaled_positions(embedding, size_mm, scale_mm)
    F = np.asarray(surface.faces, np.int64)
    if not np.all(np.isfinite(V)):
        raise StageFailed("the embedding has non-finite positions", hint="embed.max_iterations")
    try:
        shell = thicken_offset(V, F, thickness_mm, rim=rim, progress=progress)
    except ThickenError as exc:
        raise StageFailed(
            f"cannot thicken to {thickness_mm:.2f} mm at {s:.2f} mm per unit: {exc}",
            hint="thicken.thickness_mm (thinner wall), thicken.size_mm (larger print) or embed.bending (smoother surface)",
        ) from None
    except ValueError as exc:
        raise StageFailed(f"cannot thicken this surface: {exc}", hint="surface") from None
    Vs, Fs = compact(shell.vertices, shell.faces)
    report = inspect_solid(Vs, Fs, self_intersections=False)
    chi = euler_characteristic(F)
    expected_genus = 1 - chi
    problems = []
    if report.status != "NoError":
        problems.append(f"manifold3d status {report.status}")
    if report.bodies != 1:
        problems.append(f"{report.bodies} bodies, expected 1")
    if report.status == "NoError" and report.genus != expected_genus:
        problems.append(f"genus {report.genus}, expected {expected_genus} from the surface's Euler characteristic {chi}")
    if shell.info.get("self_intersecting_pairs", 0) > 0:
        problems.append(f"{shell.info['self_intersecting_pairs']} self-intersecting face pairs")
    volume = mesh_volume(Vs, Fs)
    if volume <= 0:
        problems.append(f"volume {volume:.3g} mm^3 is not positive (faces inward)")
    if problems:
        raise StageFailed(
            "the thickened solid is not printable: " + "; ".join(problems),
            hint="thicken.thickness_mm or thicken.size_mm",
        )
    labels = np.asarray(surface.face_labels, np.int32)[shell.source_face]
    label_names = list(surface.label_names)
    extra = {}
    if emboss_height_mm:
        Vs, Fs, labels, extra = _emboss(
            surface, shell, len(V), Vs, Fs, labels, len(label_names), expected_genus, emboss_height_mm, emboss_width_mm,
            emboss_sides, progress,
        )
        label_names.append("tile_edges")
        volume = mesh_volume(Vs, Fs)
    from fabkit.meshops.walls import inward_thickness

    walls, _ = inward_thickness(Vs, Fs, samples=TOL.wall_samples, max_mm=TOL.wall_ray_reach * thickness_mm)
    mid_area = mesh_area(V, F)
    ext = extents(Vs)
    info = {
        "scale_mm": float(s),
        "thickness_mm": float(thickness_mm),
        "size_mm": [float(x) for x in ext],
        "volume_mm3": float(volume),
        "area_mm2": float(mesh_area(Vs, Fs)),
        "surface_area_mm2": float(mid_area),
        "volume_over_area_thickness": float(volume / (mid_area * thickness_mm)) if mid_area > 0 else None,
        "faces": int(len(Fs)),
        "vertices": int(len(Vs)),
        "genus": int(report.genus),
        "method": "offset-split",
        "rim": rim,
        "label_names": label_names,
        "wall_min_mm": float(walls.min()),
        "wall_p01_mm": float(np.quantile(walls, 0.01)),
        "wall_samples": int(len(walls)),
        "seconds": round(time.monotonic() - t0, 3),
        **shell.info,
        **extra,
    }
    return Solid(vertices=Vs, faces=Fs, face_labels=labels, info=info)


def _emboss(surface, shell, n, Vs, Fs, labels, ridge_label, genus, height_mm, width_mm, sides, progress):
    """The wall (Vs, Fs, labels) with ridges along the tile boundaries, verified; and the emboss figures."""
    from fabkit.errors import StageFailed
    from fabkit.fab.thicken.emboss import emboss_wall, shell_sheets
    from fabkit.meshops.solidify import mesh_volume, solid_problems
    from fabkit.fab.thicken.geometry import directed_boundary
    from fabkit.fab.thicken.tile_edges import tile_edges

    try:
        edges = tile_edges(surface, between_tiles_only=True)
    except ValueError as exc:
        raise StageFailed(f"cannot emboss: {exc}", hint="thicken.emboss: false") from None
    closed = len(directed_boundary(np.asarray(surface.faces, np.int64))) == 0
    wall_volume = mesh_volume(Vs, Fs)
    V2, F2, L2, status, ridges, figures = emboss_wall(
        Vs,
        Fs,
        labels,
        shell_sheets(shell.vertices, n, one_side=closed or sides == "outer"),
        edges.paths,
        height_mm=height_mm,
        width_mm=width_mm,
        ridge_label=ridge_label,
        progress=progress,
    )
    problems = solid_problems(V2, F2, status, genus, ": ridges meet across a gap")
    if problems:
        raise StageFailed(
            "the embossed solid is not printable: " + "; ".join(problems),
            hint="thicken.emboss_height_mm (lower ridges) or thicken.emboss: false",
        )
    return V2, F2, L2, {
        "emboss_height_mm": float(height_mm),
        "emboss_width_mm": float(width_mm),
        "emboss_segments": ridges.segments,
        "emboss_lines": len(edges.paths),
        "emboss_sides": ridges.sides,
        "emboss_length_mm": ridges.length_mm,
        "wall_volume_mm3": float(wall_volume),
        "emboss_volume_mm3": float(mesh_volume(V2, F2) - wall_volume),
        **figures,
    }
