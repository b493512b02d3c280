"""A tiling's wire model: every tile edge a round strut, the struts joined at the tiling's vertices.

The thicken stage's ``mode: lattice``. Each tile edge becomes one round
strut swept along its vertices on the embedded surface (the mesh edges along
it, see :mod:`fabkit.fab.thicken.tile_edges`), so it follows the surface's curve;
edges meeting two by two (round the patch's outline) make one strut, mitred
at the corner (:mod:`fabkit.meshops.sweep`). Where three meet, at the tiling's
vertices, each strut runs on a little past the vertex (``TOL.sweep_extend`` of its
diameter, tapering to ``TOL.sweep_taper``), inside the other two: the joint is the
struts' own round union, no ball. (A ball wider than the struts would be
the lowest point of the joint on the print's underside, so every joint
there would need a support of its own, crowding the ones its struts need;
one as wide as the struts would touch them tangentially.) All struts are
united in one manifold3d batch boolean and the result verified: status,
one body, genus (the tile graph's cycle rank, edges - vertices + 1: one
hole per tile), no self-intersections.

A strut's cross-section is the regular polygon of ``AROUND`` sides inscribed
in its circle: walls measured across it are at least ``cos(pi / AROUND)``
of the diameter (0.966 for 12).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from fabkit.constants import TOL

#: Sides of a strut's cross-section (even: the section is a profile mirrored, see :mod:`fabkit.meshops.sweep`).
AROUND = 12


def graph_figures(segments: np.ndarray) -> tuple[int, int, int]:
    """(vertices, edges, connected pieces) of the graph of ``segments``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    used, inv = np.unique(segments, return_inverse=True)
    inv = inv.reshape(-1, 2)
    n = len(used)
    g = coo_matrix((np.ones(len(inv)), (inv[:, 0], inv[:, 1])), shape=(n, n))
    pieces, _ = connected_components(g, directed=False)
    return n, len(segments), int(pieces)


def strut_section(strut_mm: float) -> np.ndarray:
    """(AROUND, 2) float64: a strut's cross-section, the regular polygon inscribed in its circle (mm)."""
    from fabkit.meshops.sweep import circle_profile, ring

    return ring(*circle_profile(0.5 * strut_mm, AROUND // 2))


def lattice_solid(
    surface,
    embedding,
    *,
    strut_mm: float,
    size_mm: float | None = None,
    scale_mm: float | None = None,
    progress=None,
):
    """Scale an embedded tiling to mm and build its wire model, verified.

    Parameters
    ----------
    surface : fabkit.mesh.IntrinsicMesh
        Of kind ``tiling`` (its ``info`` has the tile edges).
    embedding : fabkit.mesh.Embedding
        Positions in hyperbolic units.
    strut_mm : float
        Strut diameter, mm.
    size_mm, scale_mm : float or None
        See :func:`fabkit.meshops.scale.scale_mm` (of the surface, as for a wall).

    Returns
    -------
    fabkit.mesh.Solid
        Vertices in mm, outward faces, every face labelled ``struts``, and
        ``info``: ``mode`` ("lattice"), ``scale_mm``, ``strut_mm``,
        ``thickness_mm`` (the strut diameter: the print's wall), ``struts``
        (tile edges), ``strut_segments`` (mesh edges along them), ``joints``
        (tiling vertices),
        ``strut_length_mm`` (sum of the segments' lengths, centre to centre),
        ``size_mm``, ``volume_mm3``, ``area_mm2``, ``faces``, ``vertices``,
        ``genus``, ``wall_min_mm``, ``wall_p01_mm``, ``seconds``.

    Raises
    ------
    fabkit.errors.StageFailed
        The surface has no tile edges, the tile graph falls apart, or the
        union fails manifold3d's or the self-intersection check.
    """
    from fabkit.errors import StageFailed
    from fabkit.meshops.scale import extents, scaled_positions
    from fabkit.meshops.solidify import mesh_area, mesh_volume, solid_problems
    from fabkit.meshops.sweep import ring_points, tube, union_labelled
    from fabkit.fab.thicken.geometry import face_normals, vertex_normals
    from fabkit.fab.thicken.tile_edges import chains, tile_edges
    from fabkit.meshops.walls import inward_thickness
    from fabkit.mesh import Solid
    from fabkit.meshops.manifold import NotASolid

    t0 = time.monotonic()
    try:
        edges = tile_edges(surface)
    except ValueError as exc:
        raise StageFailed(f"thicken.mode 'lattice': {exc}", hint="thicken.mode: solid") from None
    s, V = scaled_positions(embedding, size_mm, scale_mm)
    if not np.all(np.isfinite(V)):
        raise StageFailed("the embedding has non-finite positions", hint="embed.max_iterations")
    n_joints, n_segments, pieces = graph_figures(edges.segments)
    if pieces != 1:
        raise StageFailed(f"the tile edges fall into {pieces} pieces; a wire model must be one", hint="surface.depth or surface.radius")
    fn, _ = face_normals(V, np.asarray(surface.faces, np.int64))
    vn = vertex_normals(V, np.asarray(surface.faces, np.int64), fn)
    if progress is not None:
        progress.update(f"lattice: {len(edges.paths)} struts")
    section = strut_section(strut_mm)
    parts = []
    # the arrays, or None when the union failed: solid_problems then reports the status and the stage stops
    Vs: Any
    Fs: Any
    labels: Any
    try:
        for chain, closed, joins in chains(edges.paths):
            pts, nrm, scale = ring_points(
                V[chain], vn[chain], corners=joins, extend_mm=TOL.sweep_extend * strut_mm, taper=TOL.sweep_taper, closed=closed
            )
            parts.append(tube(pts, nrm, section, scale, closed=closed))
        Vs, Fs, labels, status = union_labelled(None, None, None, parts, 0)
    except NotASolid as exc:  # a strut's own tube is no solid
        Vs, Fs, labels, status = None, None, None, exc.status
    expected_genus = n_segments - n_joints + 1
    problems = solid_problems(
        Vs, Fs, status, expected_genus, " (one hole per cycle of the tile graph): struts far apart on the surface touch"
    )
    if problems:
        raise StageFailed(
            "the lattice is not printable: " + "; ".join(problems),
            hint="thicken.strut_mm (thinner struts), thicken.size_mm (a larger print) or embed.gap_mm",
        )
    walls, _ = inward_thickness(Vs, Fs, samples=TOL.wall_samples, max_mm=TOL.wall_ray_reach * strut_mm)
    length = float(np.linalg.norm(V[edges.segments[:, 1]] - V[edges.segments[:, 0]], axis=1).sum())
    info = {
        "mode": "lattice",
        "method": "lattice-hulls",
        "scale_mm": float(s),
        "strut_mm": float(strut_mm),
        "thickness_mm": float(strut_mm),
        "struts": int(len(edges.paths)),
        "strut_segments": int(n_segments),
        "joints": int(len(edges.ends)),
        "strut_length_mm": length,
        "size_mm": [float(x) for x in extents(Vs)],
        "volume_mm3": float(mesh_volume(Vs, Fs)),
        "area_mm2": float(mesh_area(Vs, Fs)),
        "faces": int(len(Fs)),
        "vertices": int(len(Vs)),
        "genus": int(expected_genus),
        "label_names": ["struts"],
        "wall_min_mm": float(walls.min()),
        "wall_p01_mm": float(np.quantile(walls, 0.01)),
        "wall_samples": int(len(walls)),
        "seconds": round(time.monotonic() - t0, 3),
    }
    return Solid(vertices=Vs, faces=Fs, face_labels=labels, info=info)
