"""Paper templates from the intrinsic mesh: pieces that lie flat, glue tabs, numbers, pages.

* :mod:`~fabkit.paper.coords`: band coordinates of the rows a surface was meshed on;
* :mod:`~fabkit.paper.cut`: bands, segments, tiles, components; which face sets are disks;
* :mod:`~fabkit.paper.flatten`: conformal start and least-squares edge springs in the plane;
* :mod:`~fabkit.paper.seams`: the glued edges and their numbers;
* :mod:`~fabkit.paper.template`: cut, flatten and seam until every piece fits and is within tolerance;
* :mod:`~fabkit.paper.layout`: turning, tabs and packing on pages;
* :mod:`~fabkit.paper.draw`: the pages;
* :mod:`~fabkit.paper.reassemble`: gluing the pieces back from their labels alone.

:func:`make_template` is what the ``paper`` stage calls.
"""

from __future__ import annotations

import numpy as np

from fabkit.paper.coords import KINDS  # noqa: F401  (the kinds a template is made for)


def _sketch(mesh, kind: str) -> np.ndarray:
    """Per face corner, where the sketch draws it: the model's plane for disks and tilings, else (along, across)."""
    if kind in ("disk", "annulus", "tiling"):
        return mesh.uv[mesh.faces]
    from fabkit.paper.coords import band_coordinates

    b = band_coordinates(mesh, kind)
    a = b.along[mesh.faces]
    if b.period is not None:
        a = a[:, [0]] + np.mod(a - a[:, [0]] + b.period / 2, b.period) - b.period / 2
    return np.stack([a, b.across[mesh.faces]], -1)


def _units(mesh) -> tuple[str, str]:
    """What the template calls its unit of length and an edge's length: hyperbolic ones only on a hyperbolic surface."""
    return ("hyperbolic unit", "hyperbolic length") if float(mesh.curvature) < 0 else ("unit", "length on the surface")


def _instructions(mesh, kind: str, n_pieces: int, n_seams: int, scale_mm: float, worst: float) -> list[str]:
    hyperbolic = float(mesh.curvature) < 0
    soccer = hyperbolic and mesh.info.get("pattern") == "soccer"
    what = {
        "disk": "Annular strips of the disk, as in Thurston's and Taimina's paper models: each strip lies between two circles about the centre",
        "annulus": "Annular strips between circles about the centre",
        "strip": "Strips along the core geodesic, each between two equidistant curves",
        "cylinder": "Strips around the collar, each between two equidistant curves of the closed geodesic",
        "pseudosphere": "Bands between horocycles, as in Beltrami's paper pseudosphere",
        "tiling": "One piece per tile, like the paper hyperbolic soccer ball" if soccer else "One piece per tile",
    }[kind]
    unit, length = _units(mesh)
    return [
        f"{what}. {n_pieces} pieces, {n_seams} glued edges, {scale_mm:g} mm per {unit}. Every edge of every piece is "
        f"within {100 * worst:.2f} % of its {length}.",
        "Cut along the solid lines, tabs included. Fold the grey tabs along the dashed lines. Glue each tab under the edge of "
        "the other piece that carries the same small number, both pieces printed side up; short ticks on long edges meet their "
        "twins. Big bold numbers are the pieces', and the sketch shows where each lies. Glue in number order.",
    ]


def make_template(mesh, *, kind: str, title: str, scale_mm: float, page: str = "A4", strip_width: float = 0.3,
                  piece_length_mm: float | None = None, tab_mm: float = 6.0, tolerance: float = 0.02, progress=None):
    """The template's files and report section.

    Parameters
    ----------
    mesh : IntrinsicMesh
    kind : str, one of :data:`KINDS`
    title : str, the recipe's name
    scale_mm : float, mm per hyperbolic unit
    page : ``A4`` or ``Letter``
    strip_width : float, hyperbolic units
    piece_length_mm : float or None, mm
    tab_mm : float, mm
    tolerance : float, largest relative edge-length error

    Returns
    -------
    files : dict, ``paper.pdf``, ``paper.svg`` (every page, one under the other), ``paper.png`` (page 1) -> bytes
    report : dict, ``report.json``'s ``paper`` section
    """
    from fabkit.paper import draw, layout
    from fabkit.paper.reassemble import reassemble, topology
    from fabkit.paper.template import Options, make_pieces
    from fabkit.io.sheets import PAGE_MM, pdf_bytes, png_bytes

    W, H = PAGE_MM[page]
    area = (W - 2 * draw.MARGIN_MM, H - 2 * draw.MARGIN_MM)
    options = Options(scale_mm=scale_mm, fit_mm=(min(area), max(area) - draw.HEADER_MM * 0), strip_width=strip_width,
                      piece_length_mm=piece_length_mm, tolerance=tolerance, tab_mm=tab_mm)
    pieces, seams, width = make_pieces(mesh, kind, options, progress)
    placed = layout.place(pieces, seams, scale_mm=scale_mm, tab_mm=tab_mm, area_mm=area, first_page_top_mm=draw.HEADER_MM)
    errors = np.concatenate([p.error for p in pieces])
    worst = float(np.abs(errors).max())
    piece_of_face = np.empty(len(mesh.faces), dtype=np.int64)
    index = {tuple(sorted(f)): k for k, f in enumerate(mesh.faces.tolist())}
    for i, p in enumerate(pieces):
        for f in p.vertices[p.faces].tolist():
            piece_of_face[index[tuple(sorted(f))]] = i
    sketch = (_sketch(mesh, kind), mesh.faces, piece_of_face, mesh.face_labels, [p.number for p in pieces])
    figs = draw.pages(placed, seams, page=page, title=f"Paper template: {title}",
                      lines=_instructions(mesh, kind, len(pieces), len(seams), scale_mm, worst), sketch_data=sketch, tab_mm=tab_mm)
    files = {"paper.pdf": pdf_bytes(figs), "paper.png": png_bytes(figs[0]), "paper.svg": _stack_svg(figs, W, H)}
    glued = reassemble(pieces, seams)
    report = {
        "pieces": len(pieces),
        "pages": len(figs),
        "seams": len(seams),
        "length_error_max": round(worst, 6),
        "length_error_rms": round(float(np.sqrt(np.mean(errors**2))), 6),
        "scale_mm": float(scale_mm),
        "page": page,
        "strip_width": None if width is None else round(float(width), 6),
        "tab_mm": float(tab_mm),
        "reassembles": glued == topology(mesh.faces),
    }
    report["summary"] = (f"{len(pieces)} pieces on {len(figs)} {page} pages, every edge within {100 * worst:.2f} % "
                         f"of its {_units(mesh)[1]}")
    return files, report


def _stack_svg(figs, width_mm: float, height_mm: float) -> bytes:
    """One SVG of the pages one under the other: each page's SVG body as a group moved down by the pages above."""
    import re

    from fabkit.io.sheets import svg_bytes

    bodies = []
    for k, fig in enumerate(figs):
        text = svg_bytes(fig).decode("utf-8")
        body = text[text.index(">", text.index("<svg")) + 1 : text.rindex("</svg>")]
        body = re.sub(r'id="([^"]+)"', lambda m: f'id="p{k}-{m.group(1)}"', body)
        body = re.sub(r'(href|clip-path)="(url\()?#([^")]+)', lambda m: f'{m.group(1)}="{m.group(2) or ""}#p{k}-{m.group(3)}', body)
        pt_h = height_mm / 25.4 * 72
        bodies.append(f'<g transform="translate(0 {k * pt_h:.3f})">{body}</g>')
    pt_w, total = width_mm / 25.4 * 72, height_mm / 25.4 * 72 * len(figs)
    head = (f'<?xml version="1.0" encoding="utf-8" standalone="no"?>\n<svg xmlns="http://www.w3.org/2000/svg" '
            f'xmlns:xlink="http://www.w3.org/1999/xlink" width="{width_mm:g}mm" height="{height_mm * len(figs):g}mm" '
            f'viewBox="0 0 {pt_w:.3f} {total:.3f}" version="1.1">\n')
    return (head + "\n".join(bodies) + "\n</svg>\n").encode("utf-8")
