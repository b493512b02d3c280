"""Crochet instructions for one round: where the increases (or decreases) go, in crochet terms.

A round of ``N`` stitches is worked into the ``P`` stitches of the round
below. When ``P < N <= 2P`` the ``N - P`` increases (two stitches into one) are spread
in groups ``[sc m, inc]`` of ``m`` or ``m + 1`` plain stitches; when
``P/2 <= N < P`` the ``P - N`` decreases (two stitches worked together,
``dec``) the same way. Beyond (the first rounds of a disk) every stitch
below gets ``N // P`` stitches or one more, by Bresenham's rule. The
start moves half a group on from round to round, so increases do not stack
into corners.

The actions are then written as a crocheter reads them: runs of plain
stitches as ``sc 3``, a repeated group as ``[sc 3, inc] x6``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: stitch names per terminology: plain stitch, two worked together
TERMS: dict[str, dict[str, str]] = {
    "US": {"st": "sc", "name": "single crochet", "other": "in UK terms: double crochet, dc"},
    "UK": {"st": "dc", "name": "double crochet", "other": "in US terms: single crochet, sc"},
}


def spread(extras: int, slots: int, phase: float = 0.0) -> np.ndarray:
    """Which of ``slots`` places get one of ``extras`` items, spread evenly (Bresenham).

    Returns
    -------
    (slots,) bool
    """
    out = np.zeros(slots, dtype=bool)
    if extras <= 0 or slots <= 0:
        return out
    idx = np.floor((np.arange(extras) + phase) * slots / extras).astype(np.int64)
    out[np.clip(idx, 0, slots - 1)] = True
    return out


def _groups(special: int, groups: int, plain: int, shift: bool) -> list[int]:
    """``groups`` groups of plain stitches then one ``special`` action: ``m`` or ``m + 1`` plain
    stitches each (the longer groups last), ``plain`` in all; with ``shift`` half of the first
    group's plain stitches move to the end of the round, so the specials sit between those of the round below."""
    m, longer = divmod(plain, groups)
    sizes = [m] * (groups - longer) + [m + 1] * longer
    acts: list[int] = []
    for g in sizes:
        acts += [1] * g + [special]
    if shift and m >= 2:
        h = m // 2
        acts = acts[h:] + acts[:h]
    return acts


def actions(into: int, count: int, shift: bool = False) -> list[int]:
    """The round's actions, in order: ``+m`` = m stitches into the next stitch below, ``-m`` = m stitches below worked together.

    Up to one increase (or decrease) per stitch below, the changes are spread as
    groups ``[sc m, inc]`` of two sizes that differ by one stitch (what a
    crocheter can follow: ``[sc 4, inc] x17, [sc 5, inc] x5``); beyond that,
    every stitch below gets ``N // P`` or one more, Bresenham-spread.

    Parameters
    ----------
    into : int
        Stitches of the round below (``P``).
    count : int
        Stitches of this round (``N``).
    shift : bool
        Start the round half a group on (alternate rounds), so changes do not stack.

    Returns
    -------
    list of int; they consume exactly ``into`` stitches below and make ``count``.
    """
    if into <= 0 or count <= 0:
        raise ValueError(f"a round needs stitches below and in it (into {into}, count {count})")
    if count == into:
        return [1] * count
    if into < count <= 2 * into:
        extra = count - into
        return _groups(2, extra, into - extra, shift)
    if into > count >= (into + 1) // 2:
        fewer = into - count
        return _groups(-2, fewer, into - 2 * fewer, shift)
    phase = 0.5 if shift else 0.0
    if count > into:
        q, r = divmod(count, into)
        return [int(q + e) for e in spread(r, into, phase)]
    q, r = divmod(into, count)  # each new stitch takes q or q + 1 stitches below
    takes = q + spread(r, count, phase).astype(np.int64)
    return [1 if t == 1 else -int(t) for t in takes]


def consumed(acts: list[int]) -> tuple[int, int]:
    """(stitches below used, stitches made) by a list of actions."""
    below = sum(1 if a > 0 else -a for a in acts)
    made = sum(a if a > 0 else 1 for a in acts)
    return below, made


def _token(a: int, st: str) -> str:
    if a == 1:
        return st
    if a == 2:
        return "inc"
    if a > 2:
        return f"{a} {st} in next st"
    if a == -2:
        return "dec"
    return f"{st}{-a}tog"


def _runs(acts: list[int]) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    for a in acts:
        if out and out[-1][0] == a:
            out[-1] = (a, out[-1][1] + 1)
        else:
            out.append((a, 1))
    return out


def _render_runs(runs, st: str) -> list[str]:
    parts = []
    for a, n in runs:
        if a == 1:
            parts.append(f"{st} {n}" if n > 1 else st)
        else:
            tok = _token(a, st)
            parts.append(tok if n == 1 else f"{tok} x{n}")
    return parts


def describe(acts: list[int], terms: str = "US") -> str:
    """The actions as one line of crochet, e.g. ``sc 2, [inc, sc 4] x16, [inc, sc 5] x5, inc, sc 2``.

    Runs of one action are written once with their count; then, from left to
    right, the block of up to 4 runs that repeats most often (by stitches
    covered) is written as ``[...] xk``.
    """
    st = TERMS[terms]["st"]
    runs = _runs(acts)
    parts: list[str] = []
    i = 0
    while i < len(runs):
        best_p, best_k, best_cover = 1, 1, 0
        for p in range(1, 5):
            block = runs[i : i + p]
            if len(block) < p:
                break
            k = 1
            while runs[i + k * p : i + (k + 1) * p] == block:
                k += 1
            cover = k * p if k >= 2 else 0
            if cover > best_cover:
                best_p, best_k, best_cover = p, k, cover
        if best_k >= 2:
            inner = ", ".join(_render_runs(runs[i : i + best_p], st))
            parts.append(f"[{inner}] x{best_k}")
            i += best_p * best_k
        else:
            parts += _render_runs(runs[i : i + 1], st)
            i += 1
    return ", ".join(parts)


@dataclass(frozen=True)
class RoundText:
    """One round of a pattern: its number, stitch count, change and instruction."""

    number: int
    count: int
    change: int
    text: str


def round_texts(counts, below: int, terms: str = "US", first_number: int = 1) -> list[RoundText]:
    """Instructions of consecutive rounds, the first worked into ``below`` stitches.

    Parameters
    ----------
    counts : sequence of int, stitches per round
    below : int
        Stitches the first round is worked into (the foundation); 0 for a magic ring,
        whose first round is ``N sc into the ring``.
    """
    out = []
    prev = int(below)
    st = TERMS[terms]["st"]
    for i, n in enumerate(int(c) for c in counts):
        number = first_number + i
        if prev == 0:
            text = f"{n} {st} into the magic ring"
        else:
            text = describe(actions(prev, n, shift=bool(i % 2)), terms)
        out.append(RoundText(number, n, n - prev, text))
        prev = n
    return out
