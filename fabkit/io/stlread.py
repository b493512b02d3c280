"""Read an STL file a user brings, binary or ASCII, and name what is wrong with a malformed one.

Binary and ASCII STL are told apart as admesh and PrusaSlicer do, by the
file's size and content, not by its first bytes: a binary STL is exactly
``84 + 50 * count`` bytes, ``count`` the uint32 at byte 80 (its 80-byte
header may well start with ``solid``, as SolidWorks writes it); an ASCII STL
starts with ``solid`` (after an optional UTF-8 byte-order mark and
whitespace) and holds ``facet`` and ``endsolid`` lines. The solid's name is
free text: UTF-8 (``solid Würfel``) is fine, only the keywords and numbers
are read.

:func:`read_stl_triangles` returns the triangles as written (not welded)
and notes about what it had to assume; :class:`StlError` carries one line
saying what was wrong and what was expected.
"""

from __future__ import annotations

import re

import numpy as np

from fabkit.io.stl import parse_records

#: The UTF-8 byte-order mark some editors write before ``solid``.
BOM = b"\xef\xbb\xbf"

_FLAGS = re.MULTILINE  # matched against the lowered file: keywords in any case
_FACET = re.compile(rb"^[ \t]*facet\b", _FLAGS)
_ENDFACET = re.compile(rb"^[ \t]*endfacet\b", _FLAGS)
_VERTEX = re.compile(rb"^[ \t]*vertex[ \t]+(\S+)[ \t]+(\S+)[ \t]+(\S+)[ \t]*\r?$", _FLAGS)
_VERTEX_WORD = re.compile(rb"^[ \t]*vertex\b", _FLAGS)


class StlError(ValueError):
    """A file that is not a usable STL; the message says what was found and what was expected (one line)."""


def read_stl_triangles(data: bytes) -> tuple[np.ndarray, list[str]]:
    """The triangles of an STL file's bytes.

    Parameters
    ----------
    data : bytes
        The whole file.

    Returns
    -------
    triangles : (m, 3, 3) float64, the file's unit (mm by convention)
        As written, in file order; m may be 0 (an ASCII STL with no facet).
    notes : list of str
        What was assumed to read the file (a binary header whose count is 0
        while the file holds whole triangles: those are read, as admesh does).

    Raises
    ------
    StlError
        Neither a binary STL of the size its header gives nor an ASCII STL;
        a binary STL truncated or with bytes after its last triangle; an ASCII
        STL cut short (no ``endsolid``), with a facet of other than three
        vertices or with a coordinate that is not a number.
    """
    n = len(data)
    count = int.from_bytes(data[80:84], "little") if n >= 84 else -1
    expected = 84 + 50 * count
    if n == expected:
        return parse_records(data, count), []
    lowered = data.lower()  # ASCII keywords in any case
    if _ascii_signature(lowered):
        return _read_ascii(lowered), []
    if count == 0 and n > 84 and (n - 84) % 50 == 0:
        whole = (n - 84) // 50
        note = f"the binary STL's header gives 0 triangles, its size {n:,} bytes holds {whole:,}: read those (as admesh does)"
        return parse_records(data, whole), [note]
    binary = _binary_reason(n, count)
    if _looks_like_text(data):
        raise StlError(f"not a mesh: neither a binary STL ({binary}) nor an ASCII STL ({_ascii_reason(lowered)})")
    if count < 0:
        raise StlError(f"not a mesh: {binary}")
    if n < expected:
        whole = (n - 84) // 50
        raise StlError(
            f"binary STL truncated: its header promises {count:,} triangles ({expected:,} bytes), "
            f"the file holds {n:,} bytes, {whole:,} whole triangles"
        )
    raise StlError(
        f"binary STL with {n - expected:,} bytes after its {count:,} triangles: expected {expected:,} bytes (84 + 50 x {count:,}), "
        f"the file has {n:,}; slicers refuse it too: cut it to {expected:,} bytes or fix the header's count"
    )


def _binary_reason(n: int, count: int) -> str:
    if count < 0:
        return f"one needs at least 84 bytes, the file has {n:,}"
    return f"size {n:,} does not match the {count:,} triangles its header gives, {84 + 50 * count:,} bytes"


def _text_start(data: bytes) -> bytes:
    """The file without a byte-order mark and leading whitespace."""
    return (data[len(BOM) :] if data.startswith(BOM) else data).lstrip()


def _ascii_signature(lowered: bytes) -> bool:
    """Starts with ``solid`` and has a ``facet`` line (``lowered``: the file in lower case): read as ASCII (truncated or not)."""
    return _text_start(lowered)[:5] == b"solid" and _FACET.search(lowered) is not None


def _looks_like_text(data: bytes) -> bool:
    """The first 4 KiB are UTF-8 text: no NUL or other control bytes but tab and line breaks."""
    head = data[:4096]
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError as exc:
        if exc.start < len(head) - 3:  # not just a character cut at the end of the window
            return False
        text = head[: exc.start].decode("utf-8")
    return all(c >= " " or c in "\t\n\r" for c in text)


def _ascii_reason(lowered: bytes) -> str:
    if _text_start(lowered)[:5] != b"solid":
        return "it does not start with 'solid'"
    return "no 'facet' line"


def _line_of(data: bytes, offset: int) -> int:
    return data.count(b"\n", 0, offset) + 1


def _read_ascii(data: bytes) -> np.ndarray:
    """The triangles of an ASCII STL (``data`` in lower case); every facet must have three vertices and the file must end with ``endsolid``."""
    body = data.rstrip()
    if not body.rsplit(b"\n", 1)[-1].strip().startswith(b"endsolid"):
        n_facets, n_ends = len(_FACET.findall(data)), len(_ENDFACET.findall(data))
        where = f"inside facet {n_facets:,}" if n_facets > n_ends else f"after facet {n_ends:,}"
        raise StlError(
            f"ASCII STL cut short: it ends at line {_line_of(data, len(body)):,}, {where}, without 'endsolid'; "
            "expected 'endsolid' after the last facet"
        )
    fields = _VERTEX.findall(data)
    n_words = len(_VERTEX_WORD.findall(data))
    n_facets, n_ends = len(_FACET.findall(data)), len(_ENDFACET.findall(data))
    if n_words != len(fields) or n_facets != n_ends or len(fields) != 3 * n_facets:
        raise StlError(_ascii_structure(data))
    try:
        coords = np.array(fields, dtype=np.bytes_).reshape(-1, 3).astype(np.float64)
    except ValueError:
        for m in _VERTEX.finditer(data):
            try:
                [float(g) for g in m.groups()]
            except ValueError:
                raise StlError(
                    f"ASCII STL: line {_line_of(data, m.start()):,}: expected 'vertex X Y Z' with numbers, got {_shown_line(data, m.start())}"
                ) from None
        raise
    return coords.reshape(-1, 3, 3)


def _ascii_structure(data: bytes) -> str:
    """What is wrong with an ASCII STL whose counts of facet, endfacet and vertex lines do not agree, by line."""
    good = {m.start() for m in _VERTEX.finditer(data)}
    for w in (m.start() for m in _VERTEX_WORD.finditer(data)):
        if w not in good:
            return f"ASCII STL: line {_line_of(data, w):,}: expected 'vertex X Y Z', got {_shown_line(data, w)}"
    facets = np.asarray([m.start() for m in _FACET.finditer(data)], dtype=np.int64)
    ends = np.asarray([m.start() for m in _ENDFACET.finditer(data)], dtype=np.int64)
    if len(facets) != len(ends):
        return f"ASCII STL: {len(facets):,} 'facet' lines but {len(ends):,} 'endfacet' lines; expected one of each per triangle"
    starts = np.asarray(sorted(good), dtype=np.int64)
    per = np.searchsorted(starts, ends) - np.searchsorted(starts, facets)
    if (per != 3).any():
        i = int(np.flatnonzero(per != 3)[0])
        return f"ASCII STL: line {_line_of(data, int(facets[i])):,}: facet {i + 1:,} has {int(per[i])} vertices; expected 3"
    return f"ASCII STL: {len(starts):,} vertex lines for {len(facets):,} facets; expected 3 inside each facet"


def _shown_line(data: bytes, offset: int) -> str:
    end = data.find(b"\n", offset)
    text = data[offset : end if end >= 0 else len(data)].decode("utf-8", errors="replace").strip()
    return repr(text if len(text) <= 60 else text[:57] + "...")
