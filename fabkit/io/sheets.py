"""Pages for paper outputs (crochet patterns, paper templates): sizes, figures, deterministic bytes.

Everything is drawn with matplotlib's object API (``Figure`` and a canvas, no
pyplot and so no global state), in millimetres: :func:`page_figure` gives a
figure of the page's size whose one axes spans the page with ``(0, 0)`` at
its lower left corner and one data unit per mm. :func:`pdf_bytes`,
:func:`svg_bytes` and :func:`png_bytes` return the bytes with the creation
date left out and the SVG's ids salted by a constant, so the same recipe
gives the same files, byte for byte.
"""

from __future__ import annotations

import io

#: page name -> (width, height), mm, portrait
PAGE_MM: dict[str, tuple[float, float]] = {"A4": (210.0, 297.0), "Letter": (215.9, 279.4)}

MM_PER_INCH = 25.4

#: the font of every text, shipped with matplotlib
FONT = "DejaVu Sans"
MONO = "DejaVu Sans Mono"


def _style():
    from matplotlib import rcParams

    rcParams["svg.hashsalt"] = "fabkit"
    rcParams["svg.fonttype"] = "path"
    rcParams["pdf.fonttype"] = 42
    rcParams["font.family"] = FONT


def page_figure(width_mm: float, height_mm: float):
    """A figure of ``width_mm`` x ``height_mm`` with one axes in mm covering it.

    Returns
    -------
    (Figure, Axes)
        The axes has limits ``[0, width_mm] x [0, height_mm]``, equal aspect, no frame.
    """
    from matplotlib.figure import Figure

    _style()
    fig = Figure(figsize=(width_mm / MM_PER_INCH, height_mm / MM_PER_INCH))
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0.0, width_mm)
    ax.set_ylim(0.0, height_mm)
    ax.set_aspect("equal")
    ax.set_axis_off()
    return fig, ax


def pt_to_mm(points: float) -> float:
    """A length in typographic points (1/72 inch) in mm."""
    return points * MM_PER_INCH / 72.0


def pdf_bytes(figures) -> bytes:
    """One PDF with a page per figure, without a creation date (deterministic)."""
    from matplotlib.backends.backend_pdf import PdfPages

    _style()
    buf = io.BytesIO()
    with PdfPages(buf, metadata={"Creator": "fabkit", "Producer": "fabkit", "CreationDate": None}) as pdf:
        for fig in figures:
            pdf.savefig(fig)
    return buf.getvalue()


def svg_bytes(figure) -> bytes:
    """The figure as SVG, without a date, ids salted by a constant (deterministic)."""
    from matplotlib.backends.backend_svg import FigureCanvasSVG

    _style()
    buf = io.BytesIO()
    FigureCanvasSVG(figure).print_svg(buf, metadata={"Date": None, "Creator": "fabkit"})
    return buf.getvalue()


def png_bytes(figure, width_px: int = 600) -> bytes:
    """The figure as a PNG ``width_px`` wide (a preview, e.g. of a first page)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    _style()
    dpi = width_px / figure.get_figwidth()
    buf = io.BytesIO()
    FigureCanvasAgg(figure)
    figure.savefig(buf, format="png", dpi=dpi, metadata={"Software": "fabkit"})
    return buf.getvalue()


def pdf_page_count(data: bytes) -> int:
    """Pages of a PDF written by :func:`pdf_bytes`: its ``/Type /Page`` objects."""
    import re

    return len(re.findall(rb"/Type\s*/Page\b(?!s)", data))
