"""Wavefront OBJ input of a user's mesh: its vertices and faces as the file numbers them.

Only geometry is read: ``v`` lines (x, y, z; a fourth coordinate or a colour
is ignored) and ``f`` lines, whose corners may carry texture and normal
indices (``7``, ``7/3``, ``7//2``, ``7/3/2``) and may count back from the
latest vertex (``-1``). A face of more than three corners is split into a fan
of triangles from its first corner. Every other statement (``vt``, ``vn``,
``o``, ``g``, ``s``, ``usemtl``, ``mtllib``, ``l``, comments) is skipped.

Why not trimesh's reader: it builds a mesh for rendering, splitting a vertex
in two where its texture coordinates differ between faces (a UV seam), which
would cut the surface there, and with the file's order kept it fails on
relative indices. Here a vertex is a ``v`` line, and nothing else.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


class ObjError(ValueError):
    """A malformed line: the message names the line's number and what is wrong with it."""


def read_obj(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The vertices and triangles of an OBJ file.

    Returns
    -------
    vertices : (n, 3) float64
        One row per ``v`` line, in the file's order (row ``i`` is the file's
        vertex ``i + 1``).
    faces : (m, 3) int64
        Indices into ``vertices`` (from 0).

    Raises
    ------
    ObjError
        A ``v`` line without three numbers, an ``f`` line with fewer than three
        corners, or a corner that is not an index of a vertex listed before it.
    OSError
        The file cannot be read.
    """
    text = Path(path).read_text(encoding="utf-8", errors="replace")
    vertices: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []
    pending = ""
    for number, raw in enumerate(text.splitlines(), 1):
        line = pending + raw.split("#", 1)[0]
        if line.endswith("\\"):  # a statement continued on the next line
            pending = line[:-1] + " "
            continue
        pending = ""
        words = line.split()
        if not words:
            continue
        if words[0] == "v":
            try:
                x, y, z = (float(w) for w in words[1:4])
            except ValueError:
                raise ObjError(f"line {number}: a vertex needs three numbers x y z, got {line.strip()!r}") from None
            vertices.append((x, y, z))
        elif words[0] == "f":
            corners = [_corner(w, len(vertices), number) for w in words[1:]]
            if len(corners) < 3:
                raise ObjError(f"line {number}: a face needs at least three corners, got {line.strip()!r}")
            faces.extend((corners[0], corners[k], corners[k + 1]) for k in range(1, len(corners) - 1))
    return np.asarray(vertices, dtype=np.float64).reshape(-1, 3), np.asarray(faces, dtype=np.int64).reshape(-1, 3)


def _corner(word: str, count: int, number: int) -> int:
    """The vertex (from 0) of a face corner ``v[/vt[/vn]]``, ``count`` vertices read so far."""
    head = word.split("/", 1)[0]
    try:
        index = int(head)
    except ValueError:
        raise ObjError(f"line {number}: a face corner must start with a vertex number, got {word!r}") from None
    vertex = index - 1 if index > 0 else count + index
    if index == 0 or not 0 <= vertex < count:
        raise ObjError(f"line {number}: face corner {word!r} names no vertex (the file has {count} before this line)")
    return vertex
