"""The report's pictures, rendered off-screen with pyvista (no display needed).

* :func:`render_residual`: the embedded surface, edges coloured green (exact)
  to red by the relative length error |residual| (the paper's figure 3);
* :func:`render_model`: the intrinsic mesh in the Poincare disk (half-plane
  meshes are carried over by the Cayley map; curvature 0 and +1 meshes are
  drawn in their model coordinates), edges coloured the same way;
* :func:`render_print_views`: the final print from above, the front and
  below, with overhangs, thin walls, crossings and islands marked, and a
  picture of the layers where islands start;
* :func:`render_colours`: the print coloured by the region each face prints
  in, as the 3MF paints it for a multi-material printer, with the extruders
  named.

Each returns PNG bytes (or a dict of them); :func:`png_arrays` and
:func:`images_from_arrays` carry them in and out of an artifact's arrays as
``png_<name>`` uint8 buffers.
"""

from __future__ import annotations

import io
import signal
import threading
from contextlib import contextmanager
from typing import Iterator

import numpy as np

#: Default picture size, pixels (width, height).
SIZE = (800, 600)

#: Above this many faces the print is decimated for drawing (marks are drawn in full).
DRAW_MAX_FACES = 300_000

#: Above this many edges the residual picture colours faces instead of drawing edges.
DRAW_MAX_EDGES = 120_000

#: Colours of the marks on the print (RGB 0-255).
COLOURS = {
    "body": (205, 205, 200),
    "support": (170, 190, 215),
    "overhang": (220, 40, 40),
    "thin": (255, 150, 0),
    "intersection": (140, 40, 200),
    "island": (230, 0, 200),
}


def load_pyvista():
    """pyvista set up for off-screen rendering, VTK's console chatter silenced.

    The first call imports VTK with Ctrl-C held (:func:`held_interrupt`).
    """
    with held_interrupt():
        import pyvista as pv

        pv.OFF_SCREEN = True
        try:
            import vtk

            vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)
            vtk.vtkObject.GlobalWarningDisplayOff()
        except (ImportError, AttributeError):  # pragma: no cover - older VTK
            pass
    return pv


@contextmanager
def held_interrupt() -> Iterator[None]:
    """Run the block with SIGINT held; raise KeyboardInterrupt after it if one came.

    An import of an extension module (VTK) that a KeyboardInterrupt cuts
    short does not stop: the module's initialisation turns it into an
    ImportError, which looks like a missing library, or the process crashes.
    Held, the interrupt stops the build cleanly right after. Outside the
    main thread (where signals cannot be handled) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    came: list[int] = []

    def hold(signum, frame) -> None:
        came.append(signum)

    before = signal.signal(signal.SIGINT, hold)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)
    if came:
        raise KeyboardInterrupt


def _png(image: np.ndarray) -> bytes:
    """(h, w, 3|4) uint8 to PNG bytes."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, format="PNG", optimize=True)
    return buf.getvalue()


def _shot(pl) -> bytes:
    try:
        img = pl.screenshot(return_img=True)
    finally:
        pl.close()
    return _png(img)


def _polydata(vertices: np.ndarray, faces: np.ndarray):
    pv = load_pyvista()
    f = np.asarray(faces, dtype=np.int64)
    cells = np.hstack([np.full((len(f), 1), 3, dtype=np.int64), f]).ravel()
    return pv.PolyData(np.asarray(vertices, dtype=np.float64), cells)


def _lines(points: np.ndarray, edges: np.ndarray):
    pv = load_pyvista()
    e = np.asarray(edges, dtype=np.int64)
    cells = np.hstack([np.full((len(e), 1), 2, dtype=np.int64), e]).ravel()
    return pv.PolyData(np.asarray(points, dtype=np.float64), lines=cells)


def _residual_clim(values: np.ndarray) -> float:
    """Upper end of the colour scale: the 99th percentile of |residual|, at least 1e-3."""
    if len(values) == 0:
        return 1e-3
    return max(float(np.percentile(values, 99)), 1e-3)


def render_residual(positions: np.ndarray, faces: np.ndarray, edges: np.ndarray, edge_residual: np.ndarray, size=SIZE) -> bytes:
    """The embedded surface with edges coloured by |length error|.

    Parameters
    ----------
    positions : (n, 3) float64, hyperbolic units
    faces : (m, 3) int64
    edges : (e, 2) int64
        The EDGE springs.
    edge_residual : (e,) float64
        Relative length error of each edge.
    size : (int, int)
        Width and height, pixels.

    Returns
    -------
    bytes
        A PNG.
    """
    pv = load_pyvista()
    err = 100.0 * np.abs(np.asarray(edge_residual, dtype=np.float64))
    top = 100.0 * _residual_clim(err / 100.0)
    pl = pv.Plotter(off_screen=True, window_size=list(size))
    pl.set_background("white")
    surf = _polydata(positions, faces)
    bar = dict(title="|length error| %", color="black", fmt="%.2f")
    if len(edges) <= DRAW_MAX_EDGES:
        pl.add_mesh(surf, color=(235, 235, 235), smooth_shading=True, opacity=0.6)
        lines = _lines(positions, edges)
        lines.cell_data["err"] = err
        pl.add_mesh(lines, scalars="err", cmap="RdYlGn_r", clim=[0.0, top], line_width=1.5, scalar_bar_args=bar)
    else:
        per_vertex = np.zeros(len(positions))
        count = np.zeros(len(positions))
        for k in (0, 1):
            np.add.at(per_vertex, edges[:, k], err)
            np.add.at(count, edges[:, k], 1.0)
        surf.point_data["err"] = per_vertex / np.maximum(count, 1.0)
        pl.add_mesh(surf, scalars="err", cmap="RdYlGn_r", clim=[0.0, top], smooth_shading=True, scalar_bar_args=bar)
    pl.add_text(f"embedded surface: edge length error (rms {np.sqrt(np.mean(err ** 2)) if len(err) else 0:.3f} %)", font_size=10, color="black")
    pl.view_isometric()
    pl.reset_camera()
    return _shot(pl)


def to_disk(uv: np.ndarray, model: str, recentre: bool = False) -> tuple[np.ndarray, str]:
    """Drawing coordinates of the intrinsic mesh.

    Parameters
    ----------
    uv : (n, 2) float64
        Coordinates in ``model``.
    model : str
    recentre : bool
        For ``upper_half_plane``, first apply the isometry
        ``z -> (z - x0) / s`` (``x0`` the middle of the x range, ``s`` the
        geometric mean of the y range), so that the region sits around the
        disk's centre instead of crowding its rim; the picture stays exact.

    Returns
    -------
    xy : (n, 2) float64
        Poincare disk coordinates for ``poincare_disk`` and ``upper_half_plane``
        (Cayley map, i -> 0); the model's own coordinates otherwise.
    title : str
    """
    uv = np.asarray(uv, dtype=np.float64)
    if model == "poincare_disk":
        return uv, "Poincare disk"
    if model == "upper_half_plane":
        from fabkit.hyperbolic.models import halfplane_to_poincare

        w = uv[:, 0] + 1j * uv[:, 1]
        if recentre and len(uv):
            x0 = 0.5 * (uv[:, 0].min() + uv[:, 0].max())
            ylo, yhi = max(float(uv[:, 1].min()), 1e-300), float(uv[:, 1].max())
            w = (w - x0) / np.sqrt(ylo * yhi)
        z = np.asarray(halfplane_to_poincare(w))
        if not np.iscomplexobj(z):
            z = z.reshape(-1, 2) @ np.array([1.0, 1j])
        return np.stack([z.real, z.imag], axis=1), "Poincare disk (from the upper half-plane)"
    return uv, f"{model.replace('_', ' ')} (model coordinates)"


def render_model(uv: np.ndarray, model: str, edges: np.ndarray, edge_residual: np.ndarray | None = None, size=SIZE) -> bytes:
    """The intrinsic mesh drawn flat in the Poincare disk (or its model), edges coloured by |residual|.

    For quotient surfaces the fundamental domain is drawn: edges across the
    seam (drawn more than 20 times the median edge) are left out.

    Parameters
    ----------
    uv : (n, 2) float64
        Coordinates in ``model``.
    model : str
        One of :data:`fabkit.mesh.MODELS`.
    edges : (e, 2) int64
    edge_residual : (e,) float64, optional
    """
    pv = load_pyvista()
    xy, title = to_disk(uv, model, recentre=True)
    pts = np.column_stack([xy, np.zeros(len(xy))])
    e = np.asarray(edges, dtype=np.int64)
    if len(e):
        length = np.linalg.norm(xy[e[:, 0]] - xy[e[:, 1]], axis=1)
        keep = np.isfinite(length) & (length <= 20.0 * max(float(np.median(length)), 1e-12))
    else:
        keep = np.zeros(0, dtype=bool)
    pl = pv.Plotter(off_screen=True, window_size=list(size))
    pl.set_background("white")
    lines = _lines(pts, e[keep])
    if edge_residual is not None and len(edge_residual) == len(e):
        err = 100.0 * np.abs(np.asarray(edge_residual, dtype=np.float64))[keep]
        lines.cell_data["err"] = err
        pl.add_mesh(lines, scalars="err", cmap="RdYlGn_r", clim=[0.0, 100.0 * _residual_clim(err / 100.0)], line_width=1.0,
                    scalar_bar_args=dict(title="|length error| %", color="black", fmt="%.2f"))
    else:
        pl.add_mesh(lines, color=(60, 60, 60), line_width=1.0)
    if title.startswith("Poincare disk"):
        t = np.linspace(0.0, 2 * np.pi, 361)
        circle = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])
        pl.add_mesh(pv.lines_from_points(circle), color="black", line_width=2.0)
    pl.add_text(title, font_size=10, color="black")
    pl.view_xy()
    pl.enable_parallel_projection()
    pl.reset_camera()
    return _shot(pl)


def _face_colours(n_faces: int, marks: dict, strut_faces=None) -> np.ndarray:
    """(m, 3) uint8: the body colour, struts paler, overhang and crossing faces marked."""
    rgb = np.tile(np.array(COLOURS["body"], dtype=np.uint8), (n_faces, 1))
    if strut_faces is not None and len(strut_faces):
        rgb[np.asarray(strut_faces, dtype=np.int64)] = COLOURS["support"]
    for key, colour in (("overhang_faces", "overhang"), ("intersecting_faces", "intersection")):
        idx = np.asarray(marks.get(key, []), dtype=np.int64)
        idx = idx[(idx >= 0) & (idx < n_faces)]
        rgb[idx] = COLOURS[colour]
    return rgb


def _draw_print(pl, pm, marks: dict) -> None:
    pv = load_pyvista()
    rgb = _face_colours(len(pm.faces), marks, pm.strut_faces)
    if len(pm.faces) > DRAW_MAX_FACES:
        import fast_simplification

        v, f = fast_simplification.simplify(
            pm.vertices.astype(np.float32), pm.faces.astype(np.int32), target_count=DRAW_MAX_FACES
        )
        pl.add_mesh(_polydata(v, f), color=COLOURS["body"], ambient=0.35)
        plain = np.all(rgb == np.array(COLOURS["body"], dtype=np.uint8), axis=1) | np.all(
            rgb == np.array(COLOURS["support"], dtype=np.uint8), axis=1
        )
        marked = np.flatnonzero(~plain)
        if len(marked):
            sub = _polydata(pm.vertices, pm.faces[marked])
            sub.cell_data["rgb"] = rgb[marked]
            actor = pl.add_mesh(sub, scalars="rgb", rgb=True, ambient=0.35)
            actor.mapper.SetResolveCoincidentTopologyToPolygonOffset()
    else:
        mesh = _polydata(pm.vertices, pm.faces)
        mesh.cell_data["rgb"] = rgb
        pl.add_mesh(mesh, scalars="rgb", rgb=True, ambient=0.35)
    thin = np.asarray(marks.get("thin_points", np.zeros((0, 3))), dtype=np.float64).reshape(-1, 3)
    if len(thin):
        step = max(1, len(thin) // 400)
        pl.add_mesh(pv.PolyData(thin[::step]), color=COLOURS["thin"], point_size=5, render_points_as_spheres=True)
    islands = marks.get("islands") or []
    if islands:
        pts = np.array([[i["x_mm"], i["y_mm"], i["z_mm"]] for i in islands], dtype=np.float64)
        pl.add_mesh(pv.PolyData(pts), color=COLOURS["island"], point_size=14, render_points_as_spheres=True)


def legend(marks: dict, pm=None) -> list:
    items = []
    if pm is not None and pm.strut_faces is not None and len(pm.strut_faces):
        items.append(["supports", np.array(COLOURS["support"]) / 255])
    if len(marks.get("overhang_faces", [])):
        items.append(["overhang", np.array(COLOURS["overhang"]) / 255])
    if len(marks.get("thin_points", [])):
        items.append(["thin wall", np.array(COLOURS["thin"]) / 255])
    if len(marks.get("intersecting_faces", [])):
        items.append(["crossing faces", np.array(COLOURS["intersection"]) / 255])
    if marks.get("islands"):
        items.append(["island start", np.array(COLOURS["island"]) / 255])
    return items


def render_print_views(pm, marks: dict, printer: dict | None = None, size=(1200, 450)) -> dict[str, bytes]:
    """The final print from three sides, problems marked; and the island layers.

    Parameters
    ----------
    pm : fabkit.report.meshdata.PrintMesh, mm
    marks : dict
        The checks' marks (``overhang_faces``, ``thin_points``,
        ``intersecting_faces``, ``islands``), as :func:`fabkit.report.checks.run_checks` returns them.
    printer : dict, optional
        The resolved printer (its layer height labels the island picture).
    size : (int, int)
        Width and height of the three-view picture, pixels.

    Returns
    -------
    dict
        ``"print"``: PNG of the three views; ``"islands"``: PNG of the layers
        where islands start (only when there are islands).
    """
    pv = load_pyvista()
    pl = pv.Plotter(off_screen=True, window_size=list(size), shape=(1, 3), border=False)
    lo, hi = pm.bounds
    centre = 0.5 * (lo + hi)
    dist = 2.5 * float(np.linalg.norm(hi - lo)) + 1.0
    views = (
        ("from above", (1.0, -1.0, 0.8)),
        ("front (-y)", (0.0, -1.0, 0.0)),
        ("from below", (0.7, -0.7, -1.6)),
    )
    items = legend(marks, pm)
    for i, (label, direction) in enumerate(views):
        pl.subplot(0, i)
        pl.set_background("white")
        _draw_print(pl, pm, marks)
        d = np.asarray(direction, dtype=np.float64)
        pl.camera_position = [tuple(centre + dist * d / np.linalg.norm(d)), tuple(centre), (0.0, 0.0, 1.0)]
        pl.add_text(label, font_size=9, color="black")
        if i == 0:
            for k, (name, colour) in enumerate(reversed(items)):
                pl.add_text(f"- {name}", position=(10, 10 + 20 * k), font_size=10, color=tuple(colour))
        pl.reset_camera()
    out = {"print": _shot(pl)}
    islands = marks.get("islands") or []
    if islands:
        out["islands"] = render_islands(pm, islands, printer, size=SIZE)
    return out


def render_islands(pm, islands: list[dict], printer: dict | None = None, size=SIZE) -> bytes:
    """The print, translucent, with each island's start marked and labelled by layer and height."""
    pv = load_pyvista()
    pl = pv.Plotter(off_screen=True, window_size=list(size))
    pl.set_background("white")
    pl.add_mesh(_polydata(pm.vertices, pm.faces), color=COLOURS["body"], opacity=0.35)
    lo, hi = pm.bounds
    for isl in islands[:20]:
        z = isl["z_mm"]
        plane = pv.Plane(center=(0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), z), direction=(0, 0, 1),
                         i_size=1.1 * (hi[0] - lo[0]) + 1, j_size=1.1 * (hi[1] - lo[1]) + 1)
        pl.add_mesh(plane, color=COLOURS["island"], opacity=0.15)
    pts = np.array([[i["x_mm"], i["y_mm"], i["z_mm"]] for i in islands[:20]], dtype=np.float64)
    labels = [f"layer {i['layer']}, z {i['z_mm']:.2f} mm" for i in islands[:20]]
    pl.add_point_labels(pts, labels, point_color=COLOURS["island"], point_size=24, font_size=12,
                        render_points_as_spheres=True, text_color="black", shape_opacity=0.6)
    layer = f" ({printer['layer_mm']:.2f} mm layers)" if printer else ""
    pl.add_text(f"{len(islands)} islands: where each starts{layer}", font_size=10, color="black")
    pl.view_isometric()
    pl.reset_camera()
    return _shot(pl)


def render_colours(pm, face_labels: np.ndarray, label_names: list[str], extruder: np.ndarray, colours: list[str], size=(1200, 600)) -> bytes:
    """The print from above and from the front, each face in its region's colour, the extruders named.

    Parameters
    ----------
    pm : fabkit.report.meshdata.PrintMesh, mm
    face_labels : (m,) int
        Label of each face.
    label_names : list of str
        Name of each label.
    extruder : (n_labels,) int
        Extruder of each label, 0 for one that is not painted (it prints with
        extruder 1), as :func:`fabkit.io.threemf.region_extruders` gives it.
    colours : list of str
        ``'#RRGGBB[AA]'`` of each label, as the 3MF carries them.
    """
    pv = load_pyvista()
    labels = np.asarray(face_labels, np.int64)
    rgb_of = np.array([[int(c[i : i + 2], 16) for i in (1, 3, 5)] for c in colours], dtype=np.uint8).reshape(-1, 3)
    mesh = _polydata(pm.vertices, pm.faces)
    mesh.cell_data["rgb"] = rgb_of[labels]
    lo, hi = pm.bounds
    centre = 0.5 * (lo + hi)
    dist = 2.5 * float(np.linalg.norm(hi - lo)) + 1.0
    pl = pv.Plotter(off_screen=True, window_size=list(size), shape=(1, 2), border=False)
    by_extruder: dict[int, tuple[tuple, list[str]]] = {}  # extruder -> (colour, names)
    for lab in np.unique(labels):
        ext = int(extruder[lab]) or 1
        colour, names = by_extruder.setdefault(ext, (tuple(rgb_of[lab] / 255.0), []))
        if extruder[lab]:  # the region itself gives the line its colour
            by_extruder[ext] = (tuple(rgb_of[lab] / 255.0), names)
        names.append(label_names[lab] if lab < len(label_names) else f"region {lab}")
    for i, (label, direction) in enumerate((("from above", (1.0, -1.0, 0.8)), ("front (-y)", (0.0, -1.0, 0.0)))):
        pl.subplot(0, i)
        pl.set_background("white")
        pl.add_mesh(mesh, scalars="rgb", rgb=True, ambient=0.35)
        d = np.asarray(direction, dtype=np.float64)
        pl.camera_position = [tuple(centre + dist * d / np.linalg.norm(d)), tuple(centre), (0.0, 0.0, 1.0)]
        pl.add_text(label, font_size=9, color="black")
        if i == 0:
            for k, (ext, (colour, names)) in enumerate(sorted(by_extruder.items(), reverse=True)):
                pl.add_text(f"- extruder {ext}: {', '.join(names)}", position=(10, 10 + 20 * k), font_size=10, color=colour)
        pl.reset_camera()
    return _shot(pl)


def png_arrays(images: dict[str, bytes]) -> dict[str, np.ndarray]:
    """``{name: png}`` to artifact arrays ``{"png_<name>": uint8 buffer}``."""
    return {f"png_{name}": np.frombuffer(data, dtype=np.uint8).copy() for name, data in images.items()}


def images_from_arrays(arrays: dict[str, np.ndarray]) -> dict[str, bytes]:
    """The inverse of :func:`png_arrays`: the ``png_*`` arrays of an artifact as PNG bytes."""
    return {k[4:]: np.asarray(v, dtype=np.uint8).tobytes() for k, v in arrays.items() if k.startswith("png_")}
