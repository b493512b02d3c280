"""Draw the template's pages: cut lines, fold lines, glue tabs, numbers, and on page 1 the instructions and a sketch.

Conventions, said on page 1: solid lines are cut, dashed lines are folded,
grey tabs are glued under the edge of the other piece that carries the same
number; big bold numbers are piece numbers. Alignment ticks sit on shared
mesh vertices every :data:`TICK_MM` along long seams, at the same places on
both pieces. A 50 mm bar checks that the page was printed at 100 %.
"""

from __future__ import annotations

import numpy as np

MARGIN_MM = 10.0
HEADER_MM = 78.0
TICK_MM = 40.0
LABEL_EVERY_MM = 90.0
#: fill colours of face labels (tile types, rings)
FILLS = ("#ffffff", "#d9d9d9", "#fde0c5", "#c6dbef", "#d9f0d3", "#f2d7ee")


def _upright(deg: float) -> float:
    deg = (deg + 180.0) % 360.0 - 180.0
    return deg - 180.0 if deg > 90 else (deg + 180.0 if deg <= -90 else deg)


def _along(points: np.ndarray, at_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit direction at arclength ``at_mm`` of a polyline."""
    seg = np.diff(points, axis=0)
    length = np.linalg.norm(seg, axis=1)
    s = np.concatenate([[0.0], np.cumsum(length)])
    k = int(np.clip(np.searchsorted(s, at_mm) - 1, 0, len(seg) - 1))
    t = (at_mm - s[k]) / max(length[k], 1e-12)
    return points[k] + t * seg[k], seg[k] / max(length[k], 1e-12)


def _label_positions(total: float) -> list[float]:
    n = max(1, int(total // LABEL_EVERY_MM))
    return [total * (i + 0.5) / n for i in range(n)]


def _deepest(points: np.ndarray, faces: np.ndarray, loop: np.ndarray, avoid: list) -> np.ndarray:
    """The face centroid farthest from the piece's boundary and clear of the seam labels: where its number goes."""
    c = points[faces].mean(axis=1)
    b = points[loop]
    if len(b) > 400:
        b = b[np.linspace(0, len(b) - 1, 400).astype(int)]
    d = np.min(np.linalg.norm(c[:, None, :] - b[None, :, :], axis=2), axis=1)
    if avoid:
        a = np.array(avoid)
        d = np.minimum(d, 0.5 * np.min(np.linalg.norm(c[:, None, :] - a[None, :, :], axis=2), axis=1))
    return c[int(np.argmax(d))]


def draw_piece(ax, placed, seams_on, origin, font_pt: float, tab_mm: float) -> None:
    """One piece with its tabs, cut and fold lines and numbers; ``origin`` is the printable area's corner (mm)."""
    from matplotlib.patches import Polygon

    from fabkit.paper.seams import boundary_loops

    piece = placed.piece
    pts = placed.points + origin
    loop = np.array(boundary_loops(piece.faces)[0])
    ax.add_patch(Polygon(pts[loop], closed=True, facecolor=FILLS[piece.label % len(FILLS)], edgecolor="none", zorder=1))
    fold = set()
    for seam, chain, has_tab in seams_on:
        if has_tab:
            ids = piece.local_ids(chain)
            fold |= {(a, b) for a, b in zip(ids[:-1], ids[1:])}
    ring = np.concatenate([loop, loop[:1]])
    for a, b in zip(ring[:-1], ring[1:]):
        style = "--" if (int(a), int(b)) in fold else "-"
        ax.plot(*pts[[a, b]].T, ls=style, lw=0.35 if style == "--" else 0.5, color="0.45" if style == "--" else "black",
                zorder=3, solid_capstyle="round", dash_capstyle="butt")
    for number, poly, k in placed.tabs:
        poly = poly + origin
        ax.add_patch(Polygon(poly, closed=True, facecolor="#ececec", edgecolor="none", zorder=0))
        cut = np.vstack([poly[k - 1 :], poly[:1]])
        ax.plot(*cut.T, lw=0.5, color="black", zorder=3)
    anchors = []
    for seam, chain, has_tab in seams_on:
        ids = piece.local_ids(chain)
        line = pts[ids]
        total = float(np.sum(np.linalg.norm(np.diff(line, axis=0), axis=1)))
        inward = -1.0 if has_tab else 1.0  # tabs lie to the right of the run; the piece to its left
        off = (0.5 * tab_mm if has_tab else 0.55 * font_pt * 0.3528 + 1.2)
        for at in _label_positions(total):
            p, d = _along(line, at)
            n = np.array([-d[1], d[0]]) * inward
            q = p + n * off
            anchors.append(q)
            ax.text(q[0], q[1], str(seam.number), fontsize=font_pt, ha="center", va="center", color="#08306b",
                    rotation=_upright(np.degrees(np.arctan2(d[1], d[0]))), rotation_mode="anchor", zorder=4)
        if total > 1.5 * TICK_MM:
            for at in np.arange(TICK_MM, total - 0.5 * TICK_MM, TICK_MM):
                p, d = _along(line, at)
                n = np.array([-d[1], d[0]]) * inward
                ax.plot(*np.stack([p, p + n * 2.0]).T, lw=0.5, color="black", zorder=3)
    c = _deepest(pts, piece.faces, loop, anchors)
    ax.text(c[0], c[1], str(piece.number), fontsize=font_pt + 3, fontweight="bold", ha="center", va="center", zorder=5)


def draw_sketch(fig, box, sketch: np.ndarray, faces: np.ndarray, piece_of_face: np.ndarray, labels: np.ndarray, numbers) -> None:
    """The pieces where they lie on the surface: faces in ``sketch`` coordinates (per face corner), numbered."""
    from matplotlib.collections import PolyCollection

    ax = fig.add_axes(box)
    ax.set_aspect("equal")
    ax.set_axis_off()
    shade = np.where(piece_of_face % 2 == 0, 0.0, 0.08)
    colours = [tuple(np.clip(np.array(_rgb(FILLS[int(lab) % len(FILLS)])) - s, 0, 1)) for lab, s in zip(labels, shade)]
    # matplotlib takes an (m, 3, 2) array of polygons; its stubs ask for a Sequence
    ax.add_collection(PolyCollection(sketch, facecolors=colours, edgecolors="none"))  # type: ignore[arg-type]
    # piece outlines: each face's sides whose other face lies in another piece (or none)
    other: dict[tuple[int, int], int] = {}
    for f, tri in enumerate(faces.tolist()):
        for k in range(3):
            other[(tri[k], tri[(k + 1) % 3])] = int(piece_of_face[f])
    segs = []
    for f, tri in enumerate(faces.tolist()):
        for k in range(3):
            if other.get((tri[(k + 1) % 3], tri[k]), -1) != piece_of_face[f]:
                segs.append(sketch[f, [k, (k + 1) % 3]])
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection(segs, colors="0.25", linewidths=0.3))
    lo, hi = np.percentile(sketch.reshape(-1, 2), [1, 99], axis=0)
    pad = 0.04 * (hi - lo)
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    centres = np.zeros((piece_of_face.max() + 1, 2))
    np.add.at(centres, piece_of_face, sketch.mean(axis=1))
    centres /= np.bincount(piece_of_face)[:, None]
    if len(centres) <= 160:
        size = 6 if len(centres) <= 60 else 4.5
        for i, c in enumerate(centres):
            if lo[0] <= c[0] <= hi[0] and lo[1] <= c[1] <= hi[1]:
                ax.text(c[0], c[1], str(numbers[i]), fontsize=size, ha="center", va="center")


def _rgb(hex_colour: str) -> tuple[float, ...]:
    h = hex_colour.lstrip("#")
    return tuple(int(h[i : i + 2], 16) / 255.0 for i in (0, 2, 4))


def pages(placed, seams, *, page: str, title: str, lines: list[str], sketch_data, tab_mm: float):
    """The template's pages as figures.

    Parameters
    ----------
    placed : list of Placed
    seams : list of Seam
    page : ``A4`` or ``Letter``
    title : str
    lines : list of str, the text of page 1 (description and instructions)
    sketch_data : (sketch, faces, piece_of_face, labels) for :func:`draw_sketch`, or None
    tab_mm : float
    """
    import textwrap

    from fabkit.io.sheets import PAGE_MM, page_figure

    W, H = PAGE_MM[page]
    n_pages = max(p.page for p in placed) + 1
    by_piece: dict[int, list] = {}
    for s in seams:
        by_piece.setdefault(s.pieces[0], []).append((s, s.chains[0], False))
        by_piece.setdefault(s.pieces[1], []).append((s, s.chains[1], True))
    origin = np.array([MARGIN_MM, MARGIN_MM])
    figs = []
    for k in range(n_pages):
        fig, ax = page_figure(W, H)
        if k == 0:
            y = H - MARGIN_MM - 5
            ax.text(MARGIN_MM, y, title, fontsize=14, fontweight="bold")
            y -= 6
            for line in lines:
                for wrapped in textwrap.wrap(line, 78) or [""]:
                    ax.text(MARGIN_MM, y, wrapped, fontsize=7.5)
                    y -= 3.6
                y -= 1.2
            ax.plot([MARGIN_MM, MARGIN_MM + 50], [y - 1, y - 1], color="black", lw=1.0)
            for x in (MARGIN_MM, MARGIN_MM + 50):
                ax.plot([x, x], [y - 2.5, y + 0.5], color="black", lw=0.8)
            ax.text(MARGIN_MM + 52, y - 1.8, "50 mm: print at 100 % (no fit to page)", fontsize=7)
            if sketch_data is not None:
                box = ((W - MARGIN_MM - 62) / W, (H - MARGIN_MM - HEADER_MM + 4) / H, 62 / W, (HEADER_MM - 8) / H)
                draw_sketch(fig, box, *sketch_data)
        for p in placed:
            if p.page == k:
                draw_piece(ax, p, by_piece.get(p.piece.number - 1, []), origin, 6.5, tab_mm)
        ax.text(MARGIN_MM, MARGIN_MM * 0.45, f"{title}: paper template made by fabkit", fontsize=6.5, color="0.4")
        ax.text(W - MARGIN_MM, MARGIN_MM * 0.45, f"page {k + 1} of {n_pages}", fontsize=6.5, color="0.4", ha="right")
        figs.append(fig)
    return figs
