"""The crochet pattern as pages: the text of :func:`fabkit.crochet.pattern.document` and a chart.

Page 1 carries the title, the description, and a chart of the stitches per
round beside the exact length of each round's curve (the closed form the
counts come from); the rounds follow, flowing onto as many pages as they
need. Each page has a footer with the pattern's name and the page number.
"""

from __future__ import annotations

import textwrap

import numpy as np

from fabkit.crochet.rounds import Pattern

MARGIN_MM = 16.0
#: (font size pt, line height mm, font weight, monospace) per paragraph kind
STYLES = {
    "title": (15.0, 8.0, "bold", False),
    "heading": (10.5, 6.0, "bold", False),
    "text": (9.0, 4.4, "normal", False),
    "round": (8.5, 4.1, "normal", True),
}
CHART_MM = 62.0


def _wrap(kind: str, text: str, width_mm: float) -> list[str]:
    size, _, _, mono = STYLES[kind]
    char_mm = (0.602 if mono else 0.52) * size * 25.4 / 72.0
    chars = max(20, int(width_mm / char_mm))
    return textwrap.wrap(text, chars, subsequent_indent="      " if kind == "round" else "", break_on_hyphens=False) or [""]


def _layout(paragraphs, page_mm: tuple[float, float]) -> list[list[tuple[str, str, float]]]:
    """Lines per page: ``(kind, text, y_mm)``; a ``chart`` line reserves the chart's height on page 1."""
    width, height = page_mm
    top, bottom = height - MARGIN_MM, MARGIN_MM + 8.0
    pages: list[list[tuple[str, str, float]]] = [[]]
    y = top
    placed_chart = False
    for kind, text in paragraphs:
        lines = _wrap(kind, text, width - 2 * MARGIN_MM)
        _, lh, _, _ = STYLES[kind]
        gap = 2.5 if kind == "heading" else (1.0 if kind == "text" else 0.0)
        if kind == "heading" and not placed_chart and len(pages) == 1 and any(k == "heading" for k, _, _ in pages[0]):
            # the chart goes after the description and the first heading's paragraph
            pages[0].append(("chart", "", y - CHART_MM))
            y -= CHART_MM + 3.0
            placed_chart = True
        y -= gap
        keep = 2 * lh if kind == "heading" else lh
        if y - len(lines) * lh < bottom and (kind != "round" or y - lh - keep < bottom):
            pages.append([])
            y = top
        for line in lines:
            if y - lh < bottom:
                pages.append([])
                y = top
            y -= lh
            pages[-1].append((kind, line, y))
    return pages


def _chart(fig, box, pattern: Pattern) -> None:
    """Bars: stitches per round, over the rows they span; line: the exact length of the curve / stitch width."""
    ax = fig.add_axes(box)
    n = len(pattern.counts)
    k = np.arange(1, n + 1)
    ax.bar(k - 0.5, pattern.counts, color="#9ecae1", width=0.8, label="stitches in the round")
    fine = np.linspace(0.0, pattern.geometry.distance, 200)
    exact = np.asarray(pattern.geometry.length_at(fine)) * pattern.scale_mm / pattern.stitch_mm
    ax.plot(fine / pattern.geometry.distance * n, exact, color="#08519c", lw=1.2, label="exact length of the curve / stitch width")
    ax.set_xlabel("rows from the start (round k spans k - 1 to k; it has the length at its middle)", fontsize=7)
    ax.set_ylabel("stitches", fontsize=7)
    ax.tick_params(labelsize=7)
    ax.set_xlim(0, n + 0.2)
    ax.legend(fontsize=7, frameon=False, loc="upper left")
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)


def figures(paragraphs, pattern: Pattern, title: str, page: str = "A4"):
    """The pages as matplotlib figures, in order."""
    from fabkit.io.sheets import MONO, PAGE_MM, page_figure

    width, height = PAGE_MM[page]
    pages = _layout(paragraphs, (width, height))
    out = []
    for i, lines in enumerate(pages):
        fig, ax = page_figure(width, height)
        for kind, text, y in lines:
            if kind == "chart":
                box = (MARGIN_MM / width, y / height, (width - 2 * MARGIN_MM) / width * 0.9, (CHART_MM - 8) / height)
                _chart(fig, box, pattern)
                continue
            size, _, weight, mono = STYLES[kind]
            ax.text(MARGIN_MM, y, text, fontsize=size, fontweight=weight, family=MONO if mono else None, va="baseline")
        ax.text(MARGIN_MM, MARGIN_MM * 0.6, f"{title}: crochet pattern made by fabkit", fontsize=7, color="0.4")
        ax.text(width - MARGIN_MM, MARGIN_MM * 0.6, f"page {i + 1} of {len(pages)}", fontsize=7, color="0.4", ha="right")
        out.append(fig)
    return out
