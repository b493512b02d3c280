"""Crochet patterns from the exact lengths of a surface's curves (Henderson and Taimina's hyperbolic crochet).

* :mod:`~fabkit.crochet.rounds`: the stitch count of each round, from the closed-form length of its curve;
* :mod:`~fabkit.crochet.instructions`: where each round's increases go, in crochet terms;
* :mod:`~fabkit.crochet.pattern`: the written pattern and the report's figures;
* :mod:`~fabkit.crochet.pdf`: the pattern as pages with a chart.

:func:`make_pattern` is what the ``crochet`` stage calls.
"""

from __future__ import annotations


def make_pattern(surface, *, title: str, scale_mm: float, stitch_mm: float, row_mm: float, terms: str = "US",
                 yarn_per_stitch_mm: float | None = None, page: str = "A4") -> tuple[dict[str, bytes], dict]:
    """The pattern's files and report section.

    Parameters
    ----------
    surface : the recipe's surface Section (a kind of :data:`~fabkit.crochet.rounds.KINDS`)
    title : str, the recipe's name
    scale_mm : float, mm per hyperbolic unit
    stitch_mm, row_mm : float, mm
    terms : ``US`` or ``UK``
    yarn_per_stitch_mm : float or None, mm
    page : ``A4`` or ``Letter``

    Returns
    -------
    files : dict
        ``crochet.pdf``, ``crochet.txt`` and ``crochet.png`` (the first page, 600 px wide) -> bytes.
    report : dict
        ``report.json``'s ``crochet`` section.
    """
    from fabkit.crochet import pattern as text
    from fabkit.crochet.pdf import figures
    from fabkit.crochet.rounds import plan
    from fabkit.io.sheets import pdf_bytes, png_bytes
    from fabkit.surfaces import kind_module

    p = plan(surface, scale_mm=scale_mm, stitch_mm=stitch_mm, row_mm=row_mm)
    options = text.Options(title=title, terms=terms, yarn_per_stitch_mm=yarn_per_stitch_mm)
    paragraphs = text.document(p, options)
    pages = figures(paragraphs, p, title, page)
    files = {
        "crochet.pdf": pdf_bytes(pages),
        "crochet.txt": text.text_file(paragraphs).encode("utf-8"),
        "crochet.png": png_bytes(pages[0]),
    }
    section = text.report(p, options, kind_module(surface.kind).exact_area(surface))
    section["pages"] = len(pages)
    return files, section
