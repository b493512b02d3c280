"""Pieces on pages: each turned to its smallest bounding box, given its glue tabs, packed in shelves.

Everything here is in mm on the page. A seam's tab lies on the piece
``seam.pieces[1]``, outside its boundary (to the right of the boundary's
counter-clockwise run), a trapezoid ``tab_mm`` wide whose ends lean in at
45 degrees. Pieces are packed first-fit in shelves, tallest first, page 1
keeping room at the top for the title, the instructions and the assembly
sketch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

GAP_MM = 3.0


@dataclass
class Placed:
    """A piece on a page.

    Attributes
    ----------
    piece : fabkit.paper.template.Piece
    points : (n, 2) float64, mm on the page: the piece's flat vertices
    page : int, 0-based
    tabs : list of (seam number, (j, 2) float64 mm polygon starting with the seam's k points, k)
    """

    piece: object
    points: np.ndarray
    page: int = 0
    tabs: list = field(default_factory=list)


def tab_polygon(chain_mm: np.ndarray, tab_mm: float) -> np.ndarray:
    """The tab along a seam run counter-clockwise by its piece: the seam, then the offset side back.

    Parameters
    ----------
    chain_mm : (k, 2) float64, mm, k >= 2
    tab_mm : float, mm

    Returns
    -------
    (j, 2) float64, mm: a closed polygon (first point not repeated)
    """
    p = np.asarray(chain_mm, np.float64)
    seg = np.diff(p, axis=0)
    seg_len = np.maximum(np.linalg.norm(seg, axis=1), 1e-12)
    right = np.stack([seg[:, 1], -seg[:, 0]], -1) / seg_len[:, None]
    normal = np.zeros_like(p)
    normal[:-1] += right
    normal[1:] += right
    normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-12)[:, None]
    offset = p + normal * tab_mm
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(offset, axis=0), axis=1))])
    total = s[-1]
    t = min(tab_mm, total / 3.0)  # 45 degree ends, or steeper on a short seam

    def at(x: float) -> np.ndarray:
        return np.array([np.interp(x, s, offset[:, 0]), np.interp(x, s, offset[:, 1])])

    inner = offset[(s > t) & (s < total - t)]
    outer = np.vstack([at(t), inner, at(total - t)])
    return np.vstack([p, outer[::-1]])


def _orient(points: np.ndarray) -> np.ndarray:
    """The points turned to their smallest bounding box (over 180 directions), long side across the page."""
    best, best_area = points, np.inf
    for a in np.linspace(0.0, np.pi, 181)[:-1]:
        c, s = np.cos(a), np.sin(a)
        x = points @ np.array([[c, s], [-s, c]])
        area = np.ptp(x[:, 0]) * np.ptp(x[:, 1])
        if area < best_area - 1e-9:
            best, best_area = x, area
    if np.ptp(best[:, 1]) > np.ptp(best[:, 0]):
        best = best @ np.array([[0.0, 1.0], [-1.0, 0.0]])
    return best


def place(pieces, seams, *, scale_mm: float, tab_mm: float, area_mm: tuple[float, float], first_page_top_mm: float):
    """Turn, tab and pack the pieces.

    Parameters
    ----------
    pieces : list of Piece (flat in hyperbolic units)
    seams : list of Seam
    scale_mm : float, mm per hyperbolic unit
    tab_mm : float, mm
    area_mm : (width, height) of the printable area, mm
    first_page_top_mm : float, mm of page 1 kept free at the top

    Returns
    -------
    list of Placed (in piece order); ``points`` and ``tabs`` relative to the printable area's lower left corner
    """
    tabs_of: dict[int, list[tuple[int, list[int]]]] = {}
    for s in seams:
        tabs_of.setdefault(s.pieces[1], []).append((s.number, s.chains[1]))
    shapes = []
    for i, p in enumerate(pieces):
        pts = p.flat * scale_mm
        tabs = [(num, tab_polygon(pts[p.local_ids(chain)], tab_mm), len(chain)) for num, chain in tabs_of.get(i, [])]
        allpts = np.vstack([pts] + [t for _, t, _ in tabs])
        turned = _orient(allpts)
        A, b = _rigid(allpts, turned)  # the same motion for the piece and its tabs
        shapes.append((pts @ A.T + b, [(n, t @ A.T + b, k) for n, t, k in tabs]))
    W, H = area_mm
    order = sorted(range(len(pieces)), key=lambda i: (-np.ptp(shapes[i][0][:, 1]), i))
    placed: list[Placed | None] = [None] * len(pieces)
    page, x, y_top, shelf_h = 0, 0.0, H - first_page_top_mm, 0.0
    for i in order:
        pts, tabs = shapes[i]
        allpts = np.vstack([pts] + [t for _, t, _ in tabs])
        lo = allpts.min(axis=0)
        w, h = np.ptp(allpts, axis=0)
        if x > 0 and x + w > W:
            x, y_top, shelf_h = 0.0, y_top - shelf_h - GAP_MM, 0.0
        if y_top - h < 0:
            page, x, y_top, shelf_h = page + 1, 0.0, H, 0.0
        shift = np.array([x, y_top - h]) - lo
        placed[i] = Placed(pieces[i], pts + shift, page, [(n, t + shift, k) for n, t, k in tabs])
        x += w + GAP_MM
        shelf_h = max(shelf_h, h)
    return placed


def _rigid(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rotation (or rotation with reflection never: dst is a turned copy) and shift taking src to dst."""
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    u, _, vt = np.linalg.svd((dst - cd).T @ (src - cs))
    A = u @ vt
    if np.linalg.det(A) < 0:
        u[:, -1] *= -1
        A = u @ vt
    return A, cd - cs @ A.T
