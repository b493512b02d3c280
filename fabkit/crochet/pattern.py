"""The written pattern: what the model is, how big, gauge, yarn, terms, start, round by round.

:func:`document` turns a :class:`~fabkit.crochet.rounds.Pattern` into
paragraphs (kind, text) that the text file and the PDF both print, and
:func:`report` into the figures of ``report.json``'s ``crochet`` section.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fabkit.crochet.instructions import TERMS, round_texts
from fabkit.crochet.rounds import Pattern

#: stitches a minute, for the time estimate (a relaxed pace in single crochet)
STITCHES_PER_MINUTE = 15.0


@dataclass(frozen=True)
class Options:
    """What the pattern's text depends on besides the stitch counts.

    Attributes
    ----------
    title : str
        The recipe's name.
    terms : str
        ``US`` or ``UK``.
    yarn_per_stitch_mm : float or None, mm
        Yarn one stitch takes; None: ``2 row_mm + 3 stitch_mm``.
    """

    title: str
    terms: str = "US"
    yarn_per_stitch_mm: float | None = None


def yarn_per_stitch(pattern: Pattern, options: Options) -> float:
    """mm of yarn per stitch: the option, or 2 x row height + 3 x stitch width (a single crochet's
    two loops up the row and three strands across it)."""
    if options.yarn_per_stitch_mm is not None:
        return float(options.yarn_per_stitch_mm)
    return 2.0 * pattern.row_height_mm + 3.0 * pattern.stitch_mm


def yarn_m(pattern: Pattern, options: Options) -> float:
    """Yarn for the whole model, m: stitches x yarn per stitch, a chain taking 2 stitch widths."""
    rounds = sum(pattern.rounds) * yarn_per_stitch(pattern, options)
    chains = pattern.foundation * 2.0 * pattern.stitch_mm
    return float((rounds + chains) / 1000.0)


def _what(pattern: Pattern) -> str:
    g = pattern.geometry
    k = {-1: "cosh", 0: None, 1: "cos"}[g.curvature]
    if g.kind in ("disk", "annulus"):
        how = {
            "cosh": "every circle of radius r about the centre is 2 pi sinh r long, longer than a flat circle's "
            "2 pi r, and the fabric ruffles to hold it",
            "cos": "every circle of radius r is 2 pi sin r long, shorter than a flat circle's 2 pi r: the fabric cups "
            "into a cap of a sphere",
            None: "every circle of radius r is 2 pi r long: the fabric lies flat",
        }[k]
    elif g.kind == "pseudosphere":
        step = float(np.exp(pattern.row_height_mm / pattern.scale_mm))
        how = (f"each round is a horocycle, {step:.3f} times as long as the one before (increase about one stitch in "
               f"{1 / (step - 1):.1f}): a trumpet that follows Beltrami's pseudosphere while y >= 1 and ruffles past its rim")
    else:
        how = {
            "cosh": "the curve at distance d from the core is cosh d times as long as the core: the rows grow, and the "
            "fabric ruffles along its edges",
            "cos": "the curve at distance d from the core is cos d times as long: the rows shrink, and the fabric curls",
            None: "every row is as long as the core: the fabric lies flat",
        }[k]
    return f"{g.description[0].upper()}{g.description[1:]}, crocheted at {pattern.scale_mm:g} mm per unit: {how}."


def document(pattern: Pattern, options: Options) -> list[tuple[str, str]]:
    """The pattern as paragraphs ``(kind, text)``; kind is ``title``, ``heading``, ``text`` or ``round``."""
    g, st = pattern.geometry, TERMS[options.terms]
    s = st["st"]
    n = len(pattern.counts)
    word = "round" if g.closed else "row"
    edge_mm = float(pattern.lengths_mm[-1])
    out: list[tuple[str, str]] = [("title", f"Crochet pattern: {options.title}"), ("text", _what(pattern))]
    size = f"{n} {word}s of {pattern.row_height_mm:.2f} mm"
    if g.sides == 2:
        size += f" on each side of the foundation chain: {2 * pattern.size_mm:.0f} mm across, {pattern.foundation * pattern.stitch_mm:.0f} mm along the chain"
    else:
        size += f": {pattern.size_mm:.0f} mm from the start to the edge, measured along the fabric"
    size += f"; the {'edges are' if g.sides == 2 else 'edge is'} {edge_mm:.0f} mm long. {pattern.total_stitches:,} stitches in all"
    minutes = pattern.total_stitches / STITCHES_PER_MINUTE
    size += f", about {minutes / 60:.1f} hours at {STITCHES_PER_MINUTE:g} stitches a minute." if minutes >= 90 else f", about {minutes:.0f} minutes at {STITCHES_PER_MINUTE:g} stitches a minute."
    out += [("heading", "Finished size"), ("text", size)]
    per10 = 100.0 / pattern.stitch_mm
    out += [
        ("heading", "Gauge"),
        ("text", f"Stitches {pattern.stitch_mm:g} mm wide and {word}s {pattern.row_height_mm:.2f} mm tall in {st['name']}: "
                 f"{per10:.0f} stitches and {100 / pattern.row_height_mm:.0f} {word}s to 10 cm. Crochet a swatch first; if yours "
                 "differ, set crochet.stitch_mm and crochet.row_mm to what you measure and build again: the counts follow."),
    ]
    ys = yarn_per_stitch(pattern, options)
    how_ys = "as set in crochet.yarn_per_stitch_mm" if options.yarn_per_stitch_mm is not None else \
        "an estimate: 2 x row height + 3 x stitch width; unravel 10 of your stitches and measure to know yours (crochet.yarn_per_stitch_mm)"
    m = yarn_m(pattern, options)
    out += [("heading", "Yarn"), ("text", f"About {m:.1f} m, {1.1 * m:.1f} m with 10 % to spare ({ys:.0f} mm per stitch, {how_ys}).")]
    terms = (f"{options.terms} terms: {s} = {st['name']} ({st['other']}); inc = 2 {s} in the same stitch; "
             f"dec = {s}2tog, 2 stitches worked together; [ ... ] xN = repeat N times; the number after each {word} is its stitch count.")
    terms += " Work in a continuous spiral: mark the first stitch of each round and move the marker up." if g.closed else \
        " Each row begins with ch 1 and turn; the turning chain is not a stitch."
    out += [("heading", "Terms"), ("text", terms)]
    out += [("heading", "Start")]
    if g.start == "magic_ring":
        out.append(("text", "Make a magic (adjustable) ring."))
    elif g.start == "chain_ring":
        out.append(("text", f"Ch {pattern.foundation} and join with a slip stitch into a ring, without twisting the chain "
                            f"({pattern.foundation} ch, {pattern.foundation * pattern.stitch_mm:.0f} mm: the start curve)."))
    else:
        out.append(("text", f"Ch {pattern.foundation + 1}: {pattern.foundation} stitches of the core and 1 to turn "
                            f"({pattern.foundation * pattern.stitch_mm:.0f} mm). Row 1 is worked from the 2nd chain from the hook."))
    marks = {max(1, int(round(d / g.distance * n))): what for d, what in g.marks}
    for side in range(g.sides):
        if g.sides == 2:
            out.append(("heading", f"Side {'AB'[side]}"))
            if side == 1:
                out.append(("text", f"Turn the piece over and work the same {n} {word}s into the other loops of the foundation chain."))
        else:
            out.append(("heading", f"{word.capitalize()}s"))
        below = 0 if g.start == "magic_ring" else pattern.foundation
        for r in round_texts(pattern.counts, below, options.terms):
            sign = f"+{r.change}" if r.change >= 0 else str(r.change)
            out.append(("round", f"{'R' if g.closed else 'Row '}{r.number}: {r.text} ({r.count}; {sign})"))
            if side == 0 and r.number in marks:
                out.append(("text", f"Change colour here: the top of {word} {r.number} is the circle of {marks[r.number]}."))
    out += [("heading", "Finish"), ("text", "Fasten off and weave in the ends. The fabric finds its own shape: do not block it flat.")]
    return out


def text_file(paragraphs: list[tuple[str, str]], width: int = 96) -> str:
    """The paragraphs as plain text, wrapped at ``width`` characters."""
    import textwrap

    lines: list[str] = []
    for kind, text in paragraphs:
        if kind == "title":
            lines += [text, "=" * len(text), ""]
            continue
        if kind == "heading":
            if lines and lines[-1] != "":
                lines.append("")
            lines += [text, "-" * len(text)]
            continue
        indent = "    " if kind == "round" else ""
        lines += textwrap.wrap(text, width, subsequent_indent=indent + ("  " if kind == "round" else ""), break_on_hyphens=False)
        if kind == "text":
            lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def report(pattern: Pattern, options: Options, exact_area: float | None) -> dict:
    """``report.json``'s ``crochet`` section.

    Parameters
    ----------
    exact_area : float or None, squared hyperbolic units
        The region's exact area, to compare the fabric's with.
    """
    g = pattern.geometry
    area_mm2 = None if exact_area is None else float(exact_area) * pattern.scale_mm**2
    out = {
        "rounds": pattern.rounds,
        "total_stitches": pattern.total_stitches,
        "round_count": len(pattern.rounds),
        "foundation": pattern.foundation,
        "start": g.start,
        "sides": g.sides,
        "terms": options.terms,
        "scale_mm": pattern.scale_mm,
        "stitch_mm": pattern.stitch_mm,
        "row_mm": pattern.row_mm,
        "row_height_mm": round(pattern.row_height_mm, 6),
        "size_mm": round(pattern.size_mm, 3),
        "edge_mm": round(float(pattern.lengths_mm[-1]), 3),
        "yarn_per_stitch_mm": round(yarn_per_stitch(pattern, options), 3),
        "yarn_m": round(yarn_m(pattern, options), 3),
        "fabric_area_mm2": round(pattern.fabric_area_mm2, 3),
        "exact_area_mm2": None if area_mm2 is None else round(area_mm2, 3),
    }
    out["summary"] = (f"{len(pattern.rounds)} {'rounds' if g.closed else 'rows'}, {pattern.total_stitches:,} stitches "
                      f"({pattern.rounds[-1]} in the last), about {out['yarn_m']:.1f} m of yarn")
    return out
